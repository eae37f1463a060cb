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

pub(crate) mod finished {
    use serde::de::{self, Deserializer};
    use serde::{Deserialize, Serialize, Serializer};

    use crate::reuse::Finished;
    use crate::weight::Weight;

    /// `Finished` as stored: W, p̂(y), M and the sample (or the stand-in
    /// of an empty reservoir).
    #[derive(Serialize)]
    #[serde(rename = "Finished")]
    struct StoredRef<'a, T, F> {
        contribution_weight: F,
        target: F,
        confidence: u32,
        sample: &'a T,
    }

    #[derive(Deserialize)]
    #[serde(rename = "Finished")]
    struct Stored<T, F> {
        contribution_weight: F,
        target: F,
        confidence: u32,
        sample: T,
    }

    impl<T: Serialize, F: Weight + Serialize> Serialize for Finished<T, F> {
        fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
            let (contribution_weight, target, confidence, sample) = self.parts();
            StoredRef {
                contribution_weight,
                target,
                confidence,
                sample,
            }
            .serialize(serializer)
        }
    }

    impl<'de, T, F> Deserialize<'de> for Finished<T, F>
    where
        T: Deserialize<'de>,
        F: Weight + Deserialize<'de>,
    {
        fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            let s = Stored::<T, F>::deserialize(deserializer)?;
            let (w, g) = (s.contribution_weight.to_f64(), s.target.to_f64());
            // A finished reservoir has both W and p̂ positive, or both 0.
            if (w > 0.0) != (g > 0.0) {
                return Err(de::Error::custom(
                    "Finished: contribution_weight and target must both be positive or both 0",
                ));
            }
            Finished::try_new(s.sample, s.contribution_weight, s.target, s.confidence)
                .map_err(|e| de::Error::custom(format_args!("Finished: {e}")))
        }
    }
}
