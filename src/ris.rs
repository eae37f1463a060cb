//! Resampled importance sampling over a [`Problem`], and plain importance
//! sampling.

use core::marker::PhantomData;

use rand::Rng;

use crate::cdf::scan_below;
use crate::error::ParamError;
use crate::estimator::{Estimator, Workspace};
use crate::multi::{Draws, Slot};
use crate::problem::{Candidate, Problem};
use crate::reservoir::Reservoir;
use crate::slice::SCAN_LIMIT;
use crate::sum::BLOCK;
use crate::summary::Estimate;
use crate::uniform::closed_open;
use crate::value::{Value, is_zero, map, zero, zip};
use crate::weight::{is_valid_density, is_valid_weight, resampling_weight};

/// Candidates per block handed to the reservoirs: four of the sums'
/// [`BLOCK`]s, so that the first block of an estimate, through the
/// two-pass slice path, covers the candidate counts renderers use.
/// Chosen by measurement (`callgrind` of the book's problem: against 16,
/// 20% fewer instructions at M = 100 and K = 10).
pub(crate) const CHUNK: usize = 4 * BLOCK;

/// How RIS picks its samples among the candidates.
///
/// Both have the same law; they differ in memory and speed.
///
/// # Example
///
/// ```
/// use ris::{problems::book::Book, Estimator, Resampler, Ris};
///
/// let ris = Ris::new(16, 1)?;
/// let by_reservoir = ris.run(&Book::new(), 2000, 1)?;
/// let by_scan = ris.with_resampler(Resampler::CdfScan).run(&Book::new(), 2000, 1)?;
/// let sigma = by_reservoir.std_error.unwrap().hypot(by_scan.std_error.unwrap());
/// assert!((by_reservoir.mean - by_scan.mean).abs() < 5.0 * sigma);
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Resampler {
    /// Stream the candidates through a [`Reservoir`] (K = 1) or K reservoir
    /// slots: O(K) memory.
    #[default]
    Reservoir,
    /// Store the M candidates and scan their CDF once per draw, the book's
    /// method ([`cdf::scan`](crate::cdf::scan)): O(M) memory.
    CdfScan,
}

/// Plain importance sampling: `f(x) / p(x)` for one candidate from the
/// source. RIS with M = 1 has the same law.
///
/// # Algorithm
///
/// The importance-sampling estimator `f(X)/p(X)`, `X ~ p`, unbiased where
/// `p > 0` wherever `f ≠ 0`.
///
/// # Performance
///
/// One candidate, one integrand evaluation, and no memory per estimate.
///
/// # Example
///
/// ```
/// # use rand::SeedableRng;
/// use ris::{problems::book::Book, Estimator, ImportanceSampling};
///
/// let summary = ImportanceSampling.run(&Book::new(), 10_000, 1)?;
/// assert!((summary.mean - Book::EXACT).abs() < 5.0 * summary.std_error.unwrap());
/// # Ok::<(), ris::ParamError>(())
/// ```
///
/// # Errors
///
/// A density that is not positive and finite gives the value 0 and counts
/// in [`Estimate::invalid`].
///
/// # Panics
///
/// Never, unless the problem does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImportanceSampling;

impl ImportanceSampling {
    /// M = 1.
    pub fn candidates(&self) -> usize {
        1
    }

    /// K = 1.
    pub fn draws(&self) -> usize {
        1
    }
}

impl<V: Value, P: Problem<V>> Estimator<P, V> for ImportanceSampling {
    type Sample = P::Sample;

    fn candidates(&self) -> usize {
        1
    }

    fn draws(&self) -> usize {
        1
    }

    fn estimate<R: Rng + ?Sized>(
        &self,
        problem: &P,
        _: &mut Workspace<P::Sample>,
        rng: &mut R,
    ) -> Estimate<V> {
        let candidate = problem.draw(rng);
        if is_valid_density(candidate.pdf) {
            let pdf = candidate.pdf;
            Estimate {
                value: map(problem.integrand(&candidate.sample), |f| f / pdf),
                ..Estimate::default()
            }
        } else {
            Estimate {
                invalid: 1,
                ..Estimate::default()
            }
        }
    }
}

/// Resampled importance sampling: M candidates, K resampled draws, and the
/// estimate `(1/K) Σ_k f(y_k) · W_k`.
///
/// # Algorithm
///
/// Talbot et al. (2005): draw `x₁ … x_M ~ p`, weigh each by
/// `w_j = g(x_j)/p(x_j)`, pick `y` with probability `w_j / Σw`, and estimate
/// `f(y)/g(y) · (1/M) Σw`, which is `f(y) · W` with the contribution weight
/// `W = Σw / (M · g(y))` (Bitterli et al. 2020). It is unbiased wherever
/// `g > 0` covers `f ≠ 0`. With K draws, the K samples are drawn
/// independently, with replacement, from the same candidates, and their
/// estimates averaged (the book's §2.5). A vector integrand (a
/// [`Value`], RGB or `[f64; N]`) is estimated component by component from
/// the same selections: the weights and `W` depend on the scalar target
/// only.
///
/// The selection is made by a [`Reservoir`] (K = 1) or K reservoir slots as
/// in [`MultiReservoir`](crate::MultiReservoir), in one pass and O(K)
/// memory; or, for comparison, by [`Resampler::CdfScan`], which stores the
/// candidates and scans their CDF.
///
/// # Performance
///
/// Per estimate: M candidates sampled and their targets evaluated, K integrand evaluations
/// (and K multiply-adds per component of their value),
/// and random numbers: K for the CDF scan, which reads the M weights again
/// per draw; for the reservoir K up to M = 512, which it takes in one
/// block by its two-pass path, and about `K ln(M/64)` more past it, where
/// it streams blocks of 64 after the first. Memory: the workspace's
/// candidates (all M for the CDF scan; up to 512 for the reservoir).
/// Repeated estimates reuse a [`Workspace`] and do not allocate.
///
/// # Example
///
/// ```
/// use ris::{problems::book::Book, Estimator, Ris};
///
/// let summary = Ris::new(32, 1)?.run(&Book::new(), 20_000, 7)?;
/// let sigma = summary.std_error.unwrap();
/// assert!((summary.mean - Book::EXACT).abs() < 4.0 * sigma);
/// # Ok::<(), ris::ParamError>(())
/// ```
///
/// # Errors
///
/// [`Ris::new`] rejects M = 0 or K = 0 with a [`ParamError`]. A candidate
/// whose target is NaN or negative, or whose density is not positive,
/// counts as weight 0 and in [`Estimate::invalid`]; an estimate with no
/// positive weight is exactly 0.
///
/// # Panics
///
/// Never, unless the problem does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ris {
    candidates: usize,
    draws: usize,
    resampler: Resampler,
    check_support: bool,
}

impl Ris {
    /// RIS with `candidates` (M) candidates and `draws` (K) draws per
    /// estimate, resampled by reservoir.
    ///
    /// # Errors
    ///
    /// [`ParamError::ZeroCandidates`] or [`ParamError::ZeroDraws`].
    pub fn new(candidates: usize, draws: usize) -> Result<Ris, ParamError> {
        if candidates == 0 {
            return Err(ParamError::ZeroCandidates);
        }
        if draws == 0 {
            return Err(ParamError::ZeroDraws);
        }
        Ok(Ris {
            candidates,
            draws,
            resampler: Resampler::Reservoir,
            check_support: false,
        })
    }

    /// The same estimator with another resampler.
    pub fn with_resampler(self, resampler: Resampler) -> Ris {
        Ris { resampler, ..self }
    }

    /// The resampler in use.
    pub fn resampler(&self) -> Resampler {
        self.resampler
    }

    /// M, the candidates per estimate.
    pub fn candidates(&self) -> usize {
        self.candidates
    }

    /// K, the draws per estimate.
    pub fn draws(&self) -> usize {
        self.draws
    }

    /// Counts the candidates where `g = 0` but `f ≠ 0`, where RIS is biased.
    ///
    /// This costs one integrand evaluation per candidate, so it is off by
    /// default; use it to validate a target, not in production.
    pub fn check_support(self, check: bool) -> Ris {
        Ris {
            check_support: check,
            ..self
        }
    }

    /// One estimate from a candidate set, with no support check: what the
    /// stratified and multiple-source estimators return.
    pub(crate) fn estimate_set<C, R>(
        &self,
        set: &mut C,
        workspace: &mut Workspace<C::Sample>,
        rng: &mut R,
    ) -> Estimate<C::Value>
    where
        C: CandidateSet,
        R: Rng + ?Sized,
    {
        let (value, invalid) = self.resample(set, workspace, rng);
        Estimate {
            value,
            invalid,
            support_violations: 0,
        }
    }

    /// One estimate from any candidate set: the resampling shared by every
    /// RIS estimator of the crate. Returns the estimate and the number of
    /// invalid weights. A vector value is scaled and summed component by
    /// component, each by the scalar steps.
    ///
    /// Inline into each estimator (one caller per candidate set), so that
    /// a caller's constant problem reaches the candidate loop.
    #[inline(always)]
    pub(crate) fn resample<C, R>(
        &self,
        set: &mut C,
        workspace: &mut Workspace<C::Sample>,
        rng: &mut R,
    ) -> (C::Value, u64)
    where
        C: CandidateSet,
        R: Rng + ?Sized,
    {
        match (self.resampler, self.draws) {
            (Resampler::Reservoir, 1) => {
                let mut reservoir = Reservoir::new();
                self.blocks(
                    set,
                    &mut workspace.block,
                    &mut workspace.weights,
                    rng,
                    |weights, samples, rng| take_block(&mut reservoir, weights, samples, rng),
                );
                let value = match reservoir.sample() {
                    Some((y, g)) => {
                        let w = reservoir.contribution_weight(*g);
                        map(set.integrand(y), |f| f * w)
                    }
                    None => zero(),
                };
                (value, reservoir.invalid())
            }
            (Resampler::Reservoir, draws) => {
                let mut slots = core::mem::take(&mut workspace.slots);
                slots.clear();
                slots.resize_with(draws, || Slot::EMPTY);
                let mut state = Draws::with_slots(slots);
                self.blocks(
                    set,
                    &mut workspace.block,
                    &mut workspace.weights,
                    rng,
                    |weights, samples, rng| {
                        state.extend_with(weights, |j| samples[j].clone().expect("filled"), rng);
                    },
                );
                let mut sum = zero();
                for slot in &state.slots {
                    if let Some((y, g)) = &slot.sample {
                        let w = state.contribution_weight(*g);
                        sum = zip(sum, set.integrand(y), |s, f| s + f * w);
                    }
                }
                workspace.slots = state.slots;
                (map(sum, |s| s / draws as f64), state.invalid)
            }
            (Resampler::CdfScan, draws) => {
                let Workspace {
                    stored, weights, ..
                } = workspace;
                stored.clear();
                weights.clear();
                let (mut total, mut invalid) = (0.0, 0);
                for j in 0..self.candidates {
                    let (sample, target, pdf) = set.candidate(j, rng);
                    let mut weight = resampling_weight(target, pdf);
                    if !is_valid_weight(weight) {
                        invalid += 1;
                        weight = 0.0;
                    }
                    total += weight;
                    stored.push((sample, target));
                    weights.push(weight);
                }
                let mut sum = zero();
                for _ in 0..draws {
                    if let Some(i) = scan_below(weights, total, closed_open(rng)) {
                        let (y, g) = &stored[i];
                        let m = self.candidates as f64;
                        sum = zip(sum, set.integrand(y), |s, f| s + f * total / (m * g));
                    }
                }
                (map(sum, |s| s / draws as f64), invalid)
            }
        }
    }

    /// Draws the M candidates, all at once when M ≤ [`SCAN_LIMIT`] and
    /// else in blocks of [`CHUNK`] (their weights in `weights`, their
    /// `(sample, target)` pairs in `samples`, workspace buffers reused from
    /// estimate to estimate) and hands each block to `resample`: a
    /// reservoir takes the first block, all of M when M ≤ [`SCAN_LIMIT`],
    /// by its two-pass slice path, and then skips whole sub-blocks that
    /// cannot reach its next acceptance, so resampling costs about a
    /// vector add per candidate. (At M = 100, one block took 0.78–0.95 of
    /// the time of a block of 64 and one of 36 in `ris compare`, K = 1 to
    /// 16; past the two-pass limit the small block keeps the workspace in
    /// cache.)
    #[inline]
    fn blocks<C, R, F>(
        &self,
        set: &mut C,
        samples: &mut Vec<Option<(C::Sample, f64)>>,
        weights: &mut Vec<f64>,
        rng: &mut R,
        mut resample: F,
    ) where
        C: CandidateSet,
        R: Rng + ?Sized,
        F: FnMut(&[f64], &mut [Option<(C::Sample, f64)>], &mut R),
    {
        // Both buffers kept from estimate to estimate: a block array on the
        // stack would be zeroed on every estimate.
        let chunk = if self.candidates <= SCAN_LIMIT {
            self.candidates
        } else {
            CHUNK
        };
        if samples.len() < chunk {
            samples.resize_with(chunk, || None);
        }
        weights.resize(chunk, 0.0);
        let mut done = 0;
        while done < self.candidates {
            let n = (self.candidates - done).min(chunk);
            // Both sliced to the block first: one counted loop, where
            // `take(n)` over the longer buffer added an exit test and kept
            // the loop's state on the stack (docs/performance.md, "The
            // estimate's candidate loop").
            for (j, (sample, weight)) in samples[..n]
                .iter_mut()
                .zip(weights[..n].iter_mut())
                .enumerate()
            {
                let (x, target, pdf) = set.candidate(done + j, rng);
                *sample = Some((x, target));
                *weight = resampling_weight(target, pdf);
            }
            resample(&weights[..n], samples, rng);
            done += n;
        }
    }
}

/// One block into the reservoir, out of line: inline, the engine's
/// registers would spill the candidate loop's around its calls.
#[inline(never)]
fn take_block<T, R: Rng + ?Sized>(
    reservoir: &mut Reservoir<(T, f64)>,
    weights: &[f64],
    samples: &mut [Option<(T, f64)>],
    rng: &mut R,
) {
    reservoir.extend_with(weights, |j| samples[j].take().expect("filled"), rng);
}

/// The M candidates of one estimate, however they are drawn: candidate `j`
/// with its target `g` and the density `p` it is weighed by, `w = g / p`,
/// the density that makes `Σw / M` unbiased for `∫ g` (the source density
/// for independent candidates, the mixture density for stratified or
/// multiple-source ones). [`Ris::resample`] turns the pair into the
/// weight, by the crate's one [policy](crate::weight).
pub(crate) trait CandidateSet {
    type Sample: Clone;
    /// The integrand's value.
    type Value: Value;

    /// Candidate `j` of M, its target and the density it is weighed by.
    fn candidate<R: Rng + ?Sized>(&mut self, j: usize, rng: &mut R) -> (Self::Sample, f64, f64);

    /// The integrand at a selected sample.
    fn integrand(&self, sample: &Self::Sample) -> Self::Value;
}

/// Independent candidates from a problem's source, counting support
/// violations when asked.
struct Independent<'a, P, V> {
    problem: &'a P,
    check_support: bool,
    violations: u64,
    value: PhantomData<fn() -> V>,
}

impl<V: Value, P: Problem<V>> CandidateSet for Independent<'_, P, V> {
    type Sample = P::Sample;
    type Value = V;

    #[inline]
    fn candidate<R: Rng + ?Sized>(&mut self, _: usize, rng: &mut R) -> (P::Sample, f64, f64) {
        let Candidate { sample, pdf } = self.problem.draw(rng);
        let target = self.problem.target(&sample);
        if self.check_support && !(target > 0.0) && !is_zero(&self.problem.integrand(&sample)) {
            self.violations += 1;
        }
        (sample, target, pdf)
    }

    fn integrand(&self, sample: &P::Sample) -> V {
        self.problem.integrand(sample)
    }
}

impl<V: Value, P: Problem<V>> Estimator<P, V> for Ris {
    type Sample = P::Sample;

    fn candidates(&self) -> usize {
        self.candidates
    }

    fn draws(&self) -> usize {
        self.draws
    }

    #[inline]
    fn estimate<R: Rng + ?Sized>(
        &self,
        problem: &P,
        workspace: &mut Workspace<P::Sample>,
        rng: &mut R,
    ) -> Estimate<V> {
        let mut set = Independent {
            problem,
            check_support: self.check_support,
            violations: 0,
            value: PhantomData,
        };
        let (value, invalid) = self.resample(&mut set, workspace, rng);
        Estimate {
            value,
            invalid,
            support_violations: set.violations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A source over {0, 1, 2, 3} with scripted targets and integrand.
    struct Table {
        pdf: [f64; 4],
        target: [f64; 4],
        integrand: [f64; 4],
    }

    impl Problem for Table {
        type Sample = usize;
        fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> Candidate<usize> {
            let i = (rng.next_u64() % 4) as usize;
            Candidate {
                sample: i,
                pdf: self.pdf[i],
            }
        }
        fn target(&self, i: &usize) -> f64 {
            self.target[*i]
        }
        fn integrand(&self, i: &usize) -> f64 {
            self.integrand[*i]
        }
    }

    fn rng() -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(11)
    }

    #[test]
    fn new_rejects_zero() {
        assert_eq!(Ris::new(0, 1), Err(ParamError::ZeroCandidates));
        assert_eq!(Ris::new(1, 0), Err(ParamError::ZeroDraws));
        let ris = Ris::new(3, 2).unwrap();
        assert_eq!((ris.candidates(), ris.draws()), (3, 2));
        assert_eq!(ris.resampler(), Resampler::Reservoir);
        assert_eq!(
            ris.with_resampler(Resampler::CdfScan).resampler(),
            Resampler::CdfScan
        );
    }

    #[test]
    fn target_proportional_to_integrand_is_exact() {
        // g = f makes f(y)·W = Σw/M whatever y is: the estimate is the mean
        // weight, for every resampler and K.
        let problem = Table {
            pdf: [0.25; 4],
            target: [1.0, 2.0, 3.0, 4.0],
            integrand: [1.0, 2.0, 3.0, 4.0],
        };
        for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
            for draws in [1, 3] {
                let ris = Ris::new(5, draws).unwrap().with_resampler(resampler);
                let mut ws = Workspace::new();
                let mut rng = rng();
                let e = ris.estimate(&problem, &mut ws, &mut rng);
                assert!(e.value > 0.0 && e.value <= 16.0, "{e:?}");
                assert_eq!(e.invalid, 0);
            }
        }
    }

    /// A workspace kept across estimators of either resampler, any M and
    /// K (its buffers left at other lengths by the previous one) gives
    /// every estimate bit for bit what a fresh workspace gives.
    #[test]
    fn a_shared_workspace_changes_no_estimate() {
        let problem = Table {
            pdf: [0.25; 4],
            target: [0.5, 2.0, 0.0, 4.0],
            integrand: [1.0, -2.0, 3.0, 5.0],
        };
        let mut configs = Vec::new();
        for candidates in [200, 3, 64, 8, 100, 1, 65] {
            for draws in [1, 3] {
                for resampler in [Resampler::CdfScan, Resampler::Reservoir] {
                    configs.push((candidates, draws, resampler));
                }
            }
        }
        // Forwards and backwards: each M follows both larger and smaller.
        let mut shared = Workspace::new();
        let order = configs.iter().chain(configs.iter().rev());
        for (seed, &(candidates, draws, resampler)) in (0..).zip(order) {
            let ris = Ris::new(candidates, draws)
                .unwrap()
                .with_resampler(resampler);
            let mut r1 = Xoshiro256PlusPlus::seed_from_u64(seed);
            let mut r2 = Xoshiro256PlusPlus::seed_from_u64(seed);
            let a = ris.estimate(&problem, &mut shared, &mut r1);
            let b = ris.estimate(&problem, &mut Workspace::new(), &mut r2);
            assert_eq!(
                (a.value.to_bits(), a.invalid),
                (b.value.to_bits(), b.invalid),
                "M = {candidates}, K = {draws}, {resampler:?}"
            );
        }
    }

    #[test]
    fn invalid_targets_and_pdfs_are_counted() {
        let problem = Table {
            pdf: [0.25, 0.0, 0.25, 0.25],
            target: [f64::NAN, 1.0, -1.0, 0.0],
            integrand: [1.0; 4],
        };
        for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
            for draws in [1, 2] {
                let ris = Ris::new(40, draws).unwrap().with_resampler(resampler);
                let e = ris.estimate(&problem, &mut Workspace::new(), &mut rng());
                // Every candidate is invalid but those of index 3 (weight 0):
                // no positive weight, so the estimate is exactly 0.
                assert_eq!(e.value, 0.0);
                assert!(e.invalid > 20 && e.invalid < 40, "{e:?}");
            }
        }
    }

    /// One policy: a density that is not positive and finite makes a
    /// candidate invalid for importance sampling and for RIS alike, with
    /// every resampler.
    #[test]
    fn one_policy_for_a_bad_density() {
        for bad in [f64::INFINITY, 0.0, -1.0, f64::NAN] {
            let problem = Table {
                pdf: [bad; 4],
                target: [1.0; 4],
                integrand: [1.0; 4],
            };
            let e = ImportanceSampling.estimate(&problem, &mut Workspace::new(), &mut rng());
            assert_eq!((e.value, e.invalid), (0.0, 1), "{bad}");
            for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
                for draws in [1, 2] {
                    let ris = Ris::new(3, draws).unwrap().with_resampler(resampler);
                    let e = ris.estimate(&problem, &mut Workspace::new(), &mut rng());
                    assert_eq!(
                        (e.value, e.invalid),
                        (0.0, 3),
                        "{bad} {resampler:?} {draws}"
                    );
                }
            }
        }
    }

    #[test]
    fn support_violations_are_counted_only_when_asked() {
        let problem = Table {
            pdf: [0.25; 4],
            target: [1.0, 1.0, 0.0, 1.0],
            integrand: [1.0; 4],
        };
        let ris = Ris::new(100, 1).unwrap();
        let e = ris.estimate(&problem, &mut Workspace::new(), &mut rng());
        assert_eq!(e.support_violations, 0);
        let e = ris
            .check_support(true)
            .estimate(&problem, &mut Workspace::new(), &mut rng());
        assert!(e.support_violations > 0);
    }

    #[test]
    fn importance_sampling_is_f_over_p() {
        let problem = Table {
            pdf: [0.5, 0.0, 0.25, 0.25],
            target: [1.0; 4],
            integrand: [3.0; 4],
        };
        let mut rng = rng();
        for _ in 0..100 {
            let e = ImportanceSampling.estimate(&problem, &mut Workspace::new(), &mut rng);
            assert!(
                [(6.0, 0), (12.0, 0), (0.0, 1)].contains(&(e.value, e.invalid)),
                "{e:?}"
            );
        }
        assert_eq!(
            (ImportanceSampling.candidates(), ImportanceSampling.draws()),
            (1, 1)
        );
    }

    #[test]
    fn workspace_is_reused() {
        let problem = Table {
            pdf: [0.25; 4],
            target: [1.0; 4],
            integrand: [1.0; 4],
        };
        let mut ws = Workspace::new();
        let mut rng = rng();
        Ris::new(8, 3)
            .unwrap()
            .estimate(&problem, &mut ws, &mut rng);
        let slots = ws.slots.as_ptr();
        Ris::new(8, 3)
            .unwrap()
            .estimate(&problem, &mut ws, &mut rng);
        assert_eq!(ws.slots.as_ptr(), slots);
        assert_eq!(ws.slots.len(), 3);
    }
}
