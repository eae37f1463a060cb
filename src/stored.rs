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

/// The engine's state as stored, shared by the three reservoirs: the
/// compensated, scaled weight sum, what decides the next candidate and
/// the counts. The bound that pushes compare against is a function of the
/// threshold, and is recomputed on reading rather than trusted.
pub(crate) mod draws {
    use serde::{Deserialize, Serialize};

    use crate::error::is_valid_weight;
    use crate::sum::WeightSum;

    /// The weight sum as stored: `(hi + lo) · 2^exponent` with `scale =
    /// 2^−exponent` (see [`WeightSum`]).
    #[derive(Serialize, Deserialize)]
    pub(crate) struct Sum {
        hi: f64,
        lo: f64,
        scale: f64,
    }

    impl Sum {
        /// The stored form of `sum`.
        pub(crate) fn of(sum: &WeightSum) -> Sum {
            let (hi, lo, scale) = sum.parts();
            Sum { hi, lo, scale }
        }

        /// The sum, checked ([`WeightSum::from_parts`]).
        pub(crate) fn read(self) -> Result<WeightSum, &'static str> {
            WeightSum::from_parts(self.hi, self.lo, self.scale)
        }
    }

    /// What decides the next candidate: direct per-slot coins from the
    /// scaled running sum `at`, a threshold marked at `at` whose root is
    /// drawn when a push reaches it, or a threshold at `at` with its root
    /// in (0, 1].
    #[derive(Serialize, Deserialize)]
    #[serde(rename_all = "snake_case")]
    pub(crate) enum Next {
        Direct { at: f64 },
        Deferred { at: f64 },
        Threshold { at: f64, root: f64 },
    }

    /// Checks the weight of one slot as pushed and that it has a sample
    /// exactly when it has a weight (the engine never takes a zero one).
    pub(crate) fn check_slot(filled: bool, weight: f64) -> Result<(), &'static str> {
        if !is_valid_weight(weight) {
            return Err("weight: negative or not finite");
        }
        match (filled, weight > 0.0) {
            (true, false) => Err("weight: a sample without weight"),
            (false, true) => Err("weight: a weight without sample"),
            _ => Ok(()),
        }
    }
}

/// `Reservoir<T>` as stored: the sample and its weight, then the engine.
pub(crate) mod reservoir {
    use alloc::format;
    use alloc::string::String;

    use serde::{Deserialize, Serialize, Serializer};

    use super::draws::{Next, Sum, check_slot};
    use crate::multi::{Cell, Draws};
    use crate::reservoir::Reservoir;

    /// `Reservoir` as stored, over `X = T` to read and `X = &T` to write.
    #[derive(Serialize, Deserialize)]
    #[serde(rename = "Reservoir")]
    pub(crate) struct Stored<X> {
        sample: Option<X>,
        weight: f64,
        sum: Sum,
        next: Next,
        candidates: u64,
        invalid: u64,
    }

    /// Written through a borrowed view, so that `T` need not be `Clone`
    /// (serde's `into` would clone the reservoir).
    impl<T: Serialize> Serialize for Reservoir<T> {
        fn serialize<Z: Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
            let draws = &self.draws;
            Stored {
                sample: self.sample.as_ref(),
                weight: draws.slots[0].weight,
                sum: Sum::of(&draws.sum),
                next: draws.stored_next(),
                candidates: draws.candidates,
                invalid: draws.invalid,
            }
            .serialize(serializer)
        }
    }

    impl<T> TryFrom<Stored<T>> for Reservoir<T> {
        type Error = String;

        fn try_from(s: Stored<T>) -> Result<Self, Self::Error> {
            let error = |e| format!("Reservoir: {e}");
            let filled = s.sample.is_some();
            check_slot(filled, s.weight).map_err(error)?;
            let slot = Cell {
                sample: (),
                weight: s.weight,
                order: (),
            };
            let sum = s.sum.read().map_err(error)?;
            let draws = Draws::from_stored([slot], filled, sum, s.next, s.candidates, s.invalid)
                .map_err(error)?;
            Ok(Reservoir {
                sample: s.sample,
                draws,
            })
        }
    }
}

/// `MultiReservoir<T, K>` and `DynMultiReservoir<T>` as stored: the
/// slots (sample, weight as pushed, entry of the slot permutation), then
/// the engine.
pub(crate) mod multi {
    use alloc::format;
    use alloc::string::String;
    use alloc::vec::Vec;

    use serde::{Deserialize, Serialize, Serializer};

    use super::draws::{Next, Sum, check_slot};
    use crate::multi::{Cell, Draws, DynMultiReservoir, MultiReservoir, Slot};

    /// One slot as stored: its sample, its weight as pushed and its entry
    /// of the slot permutation.
    #[derive(Serialize, Deserialize)]
    #[serde(rename = "Slot")]
    pub(crate) struct StoredSlot<X> {
        sample: Option<X>,
        weight: f64,
        order: usize,
    }

    /// `MultiReservoir` and `DynMultiReservoir` as stored, over `X = T`
    /// to read and `X = &T` to write.
    #[derive(Serialize, Deserialize)]
    #[serde(rename = "MultiReservoir")]
    pub(crate) struct Stored<X> {
        slots: Vec<StoredSlot<X>>,
        sum: Sum,
        next: Next,
        candidates: u64,
        invalid: u64,
    }

    /// The borrowed view of an engine over `slots`, to write.
    fn view<'a, T: Clone, S>(draws: &Draws<S>, slots: &'a [Slot<T>]) -> Stored<&'a T> {
        Stored {
            slots: slots
                .iter()
                .map(|slot| StoredSlot {
                    sample: slot.sample.as_ref(),
                    weight: slot.weight,
                    order: slot.order,
                })
                .collect(),
            sum: Sum::of(&draws.sum),
            next: draws.stored_next(),
            candidates: draws.candidates,
            invalid: draws.invalid,
        }
    }

    /// The slots of a stored engine, checked: at least one; each with a
    /// sample exactly when it has a valid positive weight; all filled or
    /// none (the first positive weight fills every slot); when filled,
    /// entries that are a permutation of the slot indices, and when
    /// empty, the entries of new slots (0). Returns the slots and whether
    /// they are filled.
    fn slots<T>(stored: Vec<StoredSlot<T>>) -> Result<(Vec<Slot<T>>, bool), &'static str> {
        let k = stored.len();
        let Some(first) = stored.first() else {
            return Err("slots: none");
        };
        let filled = first.sample.is_some();
        let mut seen = alloc::vec![false; k];
        for slot in &stored {
            if slot.sample.is_some() != filled {
                return Err("slots: some filled and some empty");
            }
            check_slot(filled, slot.weight)?;
            if filled {
                match seen.get_mut(slot.order) {
                    Some(seen) if !*seen => *seen = true,
                    _ => return Err("order: not a permutation of the slots"),
                }
            } else if slot.order != 0 {
                return Err("order: an empty slot's entry is not 0");
            }
        }
        let slots = stored
            .into_iter()
            .map(|s| Cell {
                sample: s.sample,
                weight: s.weight,
                order: s.order,
            })
            .collect();
        Ok((slots, filled))
    }

    impl<T: Clone + Serialize, const K: usize> Serialize for MultiReservoir<T, K> {
        fn serialize<Z: Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
            view(&self.draws, &self.draws.slots).serialize(serializer)
        }
    }

    impl<T: Clone + Serialize> Serialize for DynMultiReservoir<T> {
        fn serialize<Z: Serializer>(&self, serializer: Z) -> Result<Z::Ok, Z::Error> {
            view(&self.draws, &self.draws.slots).serialize(serializer)
        }
    }

    impl<T: Clone, const K: usize> TryFrom<Stored<T>> for MultiReservoir<T, K> {
        type Error = String;

        fn try_from(s: Stored<T>) -> Result<Self, Self::Error> {
            let error = |e| format!("MultiReservoir: {e}");
            let count = s.slots.len();
            let (slots, filled) = slots(s.slots).map_err(error)?;
            let slots: [Slot<T>; K] = slots.try_into().map_err(|_| {
                format!("MultiReservoir: slots: {count} stored, but this type has K = {K}")
            })?;
            let sum = s.sum.read().map_err(error)?;
            Draws::from_stored(slots, filled, sum, s.next, s.candidates, s.invalid)
                .map(|draws| MultiReservoir { draws })
                .map_err(error)
        }
    }

    impl<T: Clone> TryFrom<Stored<T>> for DynMultiReservoir<T> {
        type Error = String;

        fn try_from(s: Stored<T>) -> Result<Self, Self::Error> {
            let error = |e| format!("DynMultiReservoir: {e}");
            let (slots, filled) = slots(s.slots).map_err(error)?;
            let sum = s.sum.read().map_err(error)?;
            Draws::from_stored(slots, filled, sum, s.next, s.candidates, s.invalid)
                .map(|draws| DynMultiReservoir { draws })
                .map_err(error)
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
