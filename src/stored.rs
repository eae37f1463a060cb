//! The serialised forms of the library's state, behind the `serde` feature.
//!
//! Each type serialises its fields as they are, so that a state sent to
//! another process and read back continues exactly as it would have: the
//! same law, and the same numbers from the same stream. Deserialising
//! checks every invariant that the library keeps, and refuses a state it
//! could not have made (a negative count, a sum that is not finite)
//! with a message naming the field, rather than sampling from it with a
//! wrong law.

#[cfg(feature = "estimators")]
pub(crate) mod moments {
    use serde::{Deserialize, Serialize};

    use crate::batch::Moments;
    use crate::value::Value;

    /// `Moments` as stored: the count, the mean and the sum of squared
    /// deviations.
    #[derive(Serialize, Deserialize)]
    #[serde(rename = "Moments")]
    pub(crate) struct Stored<V> {
        count: u64,
        mean: V,
        squares: V,
    }

    impl<V: Value> From<Moments<V>> for Stored<V> {
        fn from(m: Moments<V>) -> Self {
            let (count, mean, squares) = m.parts();
            Stored {
                count,
                mean,
                squares,
            }
        }
    }

    impl<V: Value> TryFrom<Stored<V>> for Moments<V> {
        type Error = &'static str;

        fn try_from(s: Stored<V>) -> Result<Self, Self::Error> {
            // Counts are exact in the f64 the moments keep them in.
            if s.count > 1 << 53 {
                return Err("Moments: count beyond 2^53");
            }
            // A sum of squares is never negative (NaN stands for NaN
            // values, which the moments carry as they are).
            if (0..V::COMPONENTS).any(|c| s.squares.component(c) < 0.0) {
                return Err("Moments: negative sum of squares");
            }
            let none = (0..V::COMPONENTS)
                .all(|c| s.mean.component(c) == 0.0 && s.squares.component(c) == 0.0);
            if s.count == 0 && !none {
                return Err("Moments: no values, but a mean or a sum of squares");
            }
            Ok(Moments::from_parts(s.count, s.mean, s.squares))
        }
    }
}
