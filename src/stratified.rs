//! RIS with stratified or low-discrepancy candidates.

use std::fmt;
use std::marker::PhantomData;
use std::sync::Arc;

use rand::Rng;

use crate::estimator::{Estimator, Workspace};
use crate::problem::{Candidate, Problem};
use crate::ris::{CandidateSet, Ris};
use crate::summary::Estimate;
use crate::uniform::closed_open;
use crate::value::Value;

/// A problem whose source is a pure function of a primary uniform, in the
/// style of pbrt's samplers: candidate `x = T(u)` for `u ∈ [0, 1)`, with
/// further dimensions, if any, from the random source.
///
/// # Example
///
/// ```
/// use rand::SeedableRng;
/// use ris::{problems::book::Book, stratified::PrimarySample};
///
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// // Book's source p(x) = x/2 is x = 2√u.
/// assert_eq!(Book::new().draw_at(0.25, &mut rng).sample, 1.0);
/// ```
pub trait PrimarySample<V: Value = f64>: Problem<V> {
    /// The candidate for primary uniform `u` (its first dimension), with its
    /// density. With `u` uniform on [0, 1) it has the law of
    /// [`draw`](Problem::draw).
    fn draw_at<R: Rng + ?Sized>(&self, u: f64, rng: &mut R) -> Candidate<Self::Sample>;
}

/// Points `u_j ∈ [0, 1)` for candidates `j = 0 … M−1`, before rotation: a
/// low-discrepancy sequence or the user's own sampler.
pub trait PrimarySequence: Send + Sync {
    /// Point `j` of a set of `m`.
    fn point(&self, j: usize, m: usize) -> f64;
}

/// The van der Corput sequence in base 2: the radical inverse of `j`.
///
/// # Example
///
/// ```
/// use ris::stratified::{PrimarySequence, VanDerCorput};
///
/// let points: Vec<f64> = (0..4).map(|j| VanDerCorput.point(j, 4)).collect();
/// assert_eq!(points, [0.0, 0.5, 0.25, 0.75]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VanDerCorput;

impl PrimarySequence for VanDerCorput {
    fn point(&self, j: usize, _: usize) -> f64 {
        (j as u64).reverse_bits() as f64 * (1.0 / 18_446_744_073_709_551_616.0)
    }
}

/// How candidate `j` of `M` gets its primary uniform.
#[derive(Clone)]
#[non_exhaustive]
pub enum Primaries {
    /// Jittered strata: `u_j = (j + ξ_j) / M` with independent `ξ_j` in
    /// [0, 1), so candidate `j` lies in stratum [j/M, (j+1)/M).
    Strata,
    /// A point set rotated by one uniform shift per estimate (Cranley and
    /// Patterson 1976): `u_j = frac(point(j) + ξ)`.
    Rotated(Arc<dyn PrimarySequence>),
}

impl fmt::Debug for Primaries {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Primaries::Strata => f.write_str("Strata"),
            Primaries::Rotated(_) => f.write_str("Rotated(..)"),
        }
    }
}

/// RIS whose M candidates have stratified (or rotated low-discrepancy)
/// primary uniforms instead of independent ones.
///
/// # Algorithm
///
/// Candidate `j` has primary uniform `u_j`, uniform on its stratum
/// [j/M, (j+1)/M) (or, rotated, uniform on [0, 1) for each `j`). Its density
/// is `p_j(x)`, and the mixture of the candidates' densities is the source:
/// `(1/M) Σ_j p_j = p`. Resampling weights `w_j = g(x_j)/p(x_j)` are then
/// the balance-heuristic weights `g / Σ_k p_k · M` of generalized RIS for
/// non-identical candidates (Lin et al. 2022), whose MIS weights
/// `p_j / Σ_k p_k` sum to 1: the estimate `f(y) · Σw / (M g(y))` stays
/// unbiased, with the usual weights, the same reservoir and the same
/// contribution weight. (Talbot et al. 2005 note that stratified candidates
/// keep RIS unbiased.) A rotated sequence must be rotated, as here: fixed
/// points would give a deterministic, biased estimator.
///
/// # Performance
///
/// As [`Ris`], plus one primary uniform per candidate (strata) or one per
/// estimate (rotation).
///
/// # Example
///
/// ```
/// use ris::{problems::book::Book, stratified::Primaries, Estimator, Ris, StratifiedRis};
///
/// let iid = Ris::new(8, 1)?.run(&Book::new(), 50_000, 1)?;
/// let stratified = StratifiedRis::new(Ris::new(8, 1)?, Primaries::Strata).run(&Book::new(), 50_000, 1)?;
/// assert!(stratified.variance < iid.variance);
/// assert!(stratified.deviation(Book::EXACT).unwrap() < 4.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
///
/// # Errors
///
/// [`run`](Estimator::run) returns
/// [`ParamError::ZeroEstimates`](crate::ParamError::ZeroEstimates) for
/// N = 0; invalid weights count as in [`Ris`].
///
/// # Panics
///
/// Never, unless the problem does.
#[derive(Debug, Clone)]
pub struct StratifiedRis {
    ris: Ris,
    primaries: Primaries,
}

impl StratifiedRis {
    /// `ris` (its M, K and resampler) with candidates placed by `primaries`.
    pub fn new(ris: Ris, primaries: Primaries) -> StratifiedRis {
        StratifiedRis { ris, primaries }
    }

    /// M, the candidates per estimate.
    pub fn candidates(&self) -> usize {
        self.ris.candidates()
    }

    /// K, the draws per estimate.
    pub fn draws(&self) -> usize {
        self.ris.draws()
    }
}

impl<V: Value, P: PrimarySample<V>> Estimator<P, V> for StratifiedRis {
    type Sample = P::Sample;

    fn candidates(&self) -> usize {
        self.ris.candidates()
    }

    fn draws(&self) -> usize {
        self.ris.draws()
    }

    fn estimate<R: Rng + ?Sized>(
        &self,
        problem: &P,
        workspace: &mut Workspace<P::Sample>,
        rng: &mut R,
    ) -> Estimate<V> {
        let shift = match self.primaries {
            Primaries::Strata => 0.0,
            Primaries::Rotated(_) => closed_open(rng),
        };
        let mut set = Stratified {
            problem,
            primaries: &self.primaries,
            candidates: self.ris.candidates(),
            shift,
            value: PhantomData,
        };
        self.ris.estimate_set(&mut set, workspace, rng)
    }
}

/// The stratified candidates of one estimate.
struct Stratified<'a, P, V> {
    problem: &'a P,
    primaries: &'a Primaries,
    candidates: usize,
    shift: f64,
    value: PhantomData<fn() -> V>,
}

impl<V: Value, P: PrimarySample<V>> CandidateSet for Stratified<'_, P, V> {
    type Sample = P::Sample;
    type Value = V;

    fn candidate<R: Rng + ?Sized>(&mut self, j: usize, rng: &mut R) -> (P::Sample, f64, f64) {
        let m = self.candidates as f64;
        let u = match self.primaries {
            // (j + ξ)/M < 1 for ξ < 1 in exact arithmetic; rounding could
            // reach 1, which the clamp keeps inside [0, 1).
            Primaries::Strata => ((j as f64 + closed_open(rng)) / m).min(1.0 - f64::EPSILON / 2.0),
            Primaries::Rotated(points) => {
                let u = points.point(j, self.candidates) + self.shift;
                if u >= 1.0 { u - 1.0 } else { u }
            }
        };
        let Candidate { sample, pdf } = self.problem.draw_at(u, rng);
        let target = self.problem.target(&sample);
        (sample, target, pdf)
    }

    fn integrand(&self, sample: &P::Sample) -> V {
        self.problem.integrand(sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::book::Book;
    use crate::{ParamError, Resampler};

    #[test]
    fn van_der_corput_fills_the_unit_interval() {
        let points: Vec<f64> = (0..8).map(|j| VanDerCorput.point(j, 8)).collect();
        assert_eq!(points, [0.0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875]);
    }

    #[test]
    fn one_candidate_per_stratum() {
        struct Identity;
        impl Problem for Identity {
            type Sample = f64;
            fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<f64> {
                self.draw_at(closed_open(rng), rng)
            }
            fn target(&self, _: &f64) -> f64 {
                1.0
            }
            fn integrand(&self, _: &f64) -> f64 {
                1.0
            }
        }
        impl PrimarySample for Identity {
            fn draw_at<R: Rng + ?Sized>(&self, u: f64, _: &mut R) -> Candidate<f64> {
                Candidate {
                    sample: u,
                    pdf: 1.0,
                }
            }
        }
        use rand::SeedableRng;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let primaries = Primaries::Strata;
        let mut set = Stratified {
            problem: &Identity,
            primaries: &primaries,
            candidates: 5,
            shift: 0.0,
            value: PhantomData,
        };
        for j in 0..5 {
            let (u, g, pdf) = set.candidate(j, &mut rng);
            assert!(u >= j as f64 / 5.0 && u < (j + 1) as f64 / 5.0, "{j}: {u}");
            assert_eq!((g, pdf), (1.0, 1.0), "target and density");
        }
        assert_eq!(set.integrand(&0.3), 1.0);
    }

    #[test]
    fn every_resampler_and_rotation_runs() {
        for primaries in [
            Primaries::Strata,
            Primaries::Rotated(Arc::new(VanDerCorput)),
        ] {
            for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
                for k in [1, 3] {
                    let ris = Ris::new(8, k).unwrap().with_resampler(resampler);
                    let s = StratifiedRis::new(ris, primaries.clone())
                        .run(&Book::new(), 2000, 3)
                        .unwrap();
                    assert!(
                        s.deviation(Book::EXACT).unwrap() < 5.0,
                        "{primaries:?} {resampler:?} {k}"
                    );
                    assert_eq!((s.candidates, s.draws), (8, k));
                }
            }
        }
        assert_eq!(format!("{:?}", Primaries::Strata), "Strata");
        assert_eq!(Ris::new(3, 1).unwrap().candidates(), 3);
    }

    #[test]
    fn zero_estimates_is_an_error() {
        let s = StratifiedRis::new(Ris::new(2, 1).unwrap(), Primaries::Strata);
        assert_eq!(s.run(&Book::new(), 0, 1), Err(ParamError::ZeroEstimates));
    }
}
