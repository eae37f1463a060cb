//! Reuse of finished reservoirs across domains (pixels, frames): ReSTIR's
//! spatial and temporal reuse, as generalised RIS.
//!
//! - [`Finished`]: a reservoir's sample, its contribution weight W, the
//!   target p̂ at its sample and its confidence M, in 16 bytes for a `u32`
//!   sample in `f32` (24 in `f64`);
//! - [`Combiner`]: combines finished reservoirs into one for this domain,
//!   one neighbour at a time (constant and pairwise MIS);
//! - [`Reuse`]: the same over a slice of finished reservoirs, with any of
//!   the four [`ReuseWeights`];
//! - [`Shift`]: how a sample moves between domains, with both Jacobians
//!   ([`Identity`] for domains that share their samples);
//! - [`Combined`]: the result, with its probability and its cost.
//!
//! The library holds no geometry: the caller moves samples between domains
//! (a [`Shift`]) and evaluates each domain's target where the weights need
//! it.

mod combine;
mod combiner;
mod finished;
mod packed;
mod selection;
mod shift;
mod weights;

pub use combine::Reuse;
pub use combiner::Combiner;
pub use finished::Finished;
pub use packed::{Packed32, Packed64};
pub use shift::{Identity, Shift};
pub use weights::ReuseWeights;

use crate::error::ReuseError;
use crate::weight::Weight;

/// A value made whatever its inputs, or the error that came with it: the
/// `try_` form of a plain method.
fn strict<C>((c, e): (C, Option<ReuseError>)) -> Result<C, ReuseError> {
    e.map_or(Ok(c), Err)
}

/// The result of a combination ([`Combiner::finish`], [`Reuse::combine`]):
/// the finished reservoir for this domain, paired with its probability and
/// what it cost.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Combined<T, F: Weight = f64> {
    /// The sample selected, its W, this domain's target p̂(y) at it, and
    /// the confidence `min(ΣM_i, cap)`; empty, holding the canonical
    /// input's sample as its stand-in, when nothing was selected.
    pub reservoir: Finished<T, F>,
    /// Which input's sample was selected: the index in the slice for
    /// [`Reuse::combine`]; for a [`Combiner`], 0 for the canonical input
    /// and n for the n-th neighbour added. `None` when no input had a
    /// positive weight. The result may still be empty after a selection:
    /// when W is lost in `F` (beyond its range, or rounded to 0).
    pub selected: Option<usize>,
    /// `w_y / Σw`, the probability with which it was selected; 0 when
    /// nothing was.
    pub sample_probability: f64,
    /// Σw, whose logarithm [`log_weight_sum`](Self::log_weight_sum)
    /// takes when asked, not at every combination.
    log_weight_sum: selection::LogWeightSum,
    /// Calls of the target functions.
    pub evaluations: u64,
    /// Values that were invalid and counted as 0: targets, Jacobians and
    /// shifted W that were NaN, negative or infinite, and a result's W
    /// lost in `F`.
    pub invalid: u32,
}

impl<T, F: Weight> Combined<T, F> {
    /// `ln Σw`, the logarithm of the inputs' resampling weights' sum:
    /// finite even when Σw exceeds `f64::MAX`; `-inf` when no input had a
    /// positive weight. Computed when called (one `ln`), not at every
    /// combination.
    ///
    /// ```
    /// use ris::reuse::{Combiner, Finished, Identity};
    ///
    /// // Weights m · p̂ · W: 2 · 1 · 0.5 for the canonical, 2 · 3 · 1 for
    /// // the neighbour (constant MIS: m = M).
    /// let mut combiner = Combiner::constant(Finished::new(0u32, 0.5, 1.0, 2));
    /// let neighbour = Finished::new(1u32, 1.0, 3.0, 2);
    /// combiner.add_with_uniform(neighbour, &Identity, |_| 3.0, |_| 3.0, 0.5);
    /// let combined = combiner.finish_with_uniform(0.5);
    /// assert!((combined.log_weight_sum() - 7f64.ln()).abs() < 1e-15);
    /// ```
    pub fn log_weight_sum(&self) -> f64 {
        self.log_weight_sum.value()
    }
}
