//! RIS with candidates from several sources (multiple importance sampling).

use core::marker::PhantomData;

use rand::Rng;

use crate::error::ParamError;
use crate::estimator::{Estimator, Workspace};
use crate::ris::{CandidateSet, Resampler, Ris};
use crate::summary::Estimate;
use crate::value::Value;

/// A problem whose candidates come from several sources, each with a
/// density it can evaluate at any point: light and BSDF sampling in a
/// renderer.
///
/// The integrand's value is `V`, `f64` unless said otherwise, or any
/// [`Value`] (RGB, `[f64; N]`), as for [`Problem`](crate::Problem).
///
/// A draw that finds nothing (a BSDF direction that meets no light) is
/// still one of the `M_s` candidates: make the sample an `Option`, with
/// target 0 and any positive, finite density at `None`. Its weight `0 / p`
/// is then a valid 0, never selected and not counted in
/// [`Estimate::invalid`](crate::Estimate::invalid), so it counts towards M
/// and the integrand is never asked about it.
///
/// # Example
///
/// ```
/// use ris::problems::book::{MultiSource, Source};
/// use ris::mis::Sources;
///
/// let book = MultiSource::new(vec![Source::Uniform, Source::Linear]);
/// assert_eq!(book.sources(), 2);
/// assert_eq!(book.pdf(1, &1.0), 0.5);
/// ```
pub trait Sources<V: Value = f64> {
    /// A candidate's type.
    type Sample: Clone;

    /// S, the number of sources.
    fn sources(&self) -> usize;

    /// Draws a candidate from source `source` (in `0..S`).
    fn draw_from<R: Rng + ?Sized>(&self, source: usize, rng: &mut R) -> Self::Sample;

    /// The density `p_s(x)` of source `source` at `x`; 0 where it cannot
    /// draw `x`.
    fn pdf(&self, source: usize, sample: &Self::Sample) -> f64;

    /// The target `g(x) ≥ 0`.
    fn target(&self, sample: &Self::Sample) -> f64;

    /// The integrand `f(x)`.
    fn integrand(&self, sample: &Self::Sample) -> V;
}

/// The resampling weights of candidates from several sources.
///
/// # Example
///
/// ```
/// assert_eq!(ris::mis::MisWeights::default(), ris::mis::MisWeights::Balance);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum MisWeights {
    /// `w = g(x) / Σ_s (M_s/M) p_s(x)`: the balance heuristic. Needs every
    /// source's density at every candidate; unbiased as long as the
    /// sources together cover g's support.
    #[default]
    Balance,
    /// `w = g(x) / p_s(x)` for the source `s` that drew `x`: needs only that
    /// density, but every source must cover g's support on its own.
    Constant,
}

impl MisWeights {
    /// The density a candidate `x` from source `source` is weighed by,
    /// `w = g(x) / density`, with `counts[s] = M_s` and `pdf(s) = p_s(x)`:
    /// the mixture `Σ_s (M_s/M) p_s(x)` (sources with no candidates left
    /// out) for the balance heuristic, `p_source(x)` for constant weights.
    ///
    /// A renderer that weighs its own candidates from several sources (as
    /// `ris render --method mis` does) calls this with its own densities.
    ///
    /// # Example
    ///
    /// ```
    /// use ris::mis::MisWeights;
    ///
    /// // Three candidates from source 0 (p₀ = 0.5), one from source 1 (p₁ = 2).
    /// let pdf = |s: usize| [0.5, 2.0][s];
    /// assert_eq!(MisWeights::Balance.density(&[3, 1], 1, pdf), 0.75 * 0.5 + 0.25 * 2.0);
    /// assert_eq!(MisWeights::Constant.density(&[3, 1], 1, pdf), 2.0);
    /// ```
    pub fn density(self, counts: &[usize], source: usize, pdf: impl Fn(usize) -> f64) -> f64 {
        match self {
            MisWeights::Balance => {
                let total = counts.iter().sum::<usize>() as f64;
                counts
                    .iter()
                    .enumerate()
                    .filter(|&(_, &m)| m > 0)
                    .map(|(s, &m)| m as f64 / total * pdf(s))
                    .sum()
            }
            MisWeights::Constant => pdf(source),
        }
    }
}

/// RIS over `M = M_1 + … + M_S` candidates, `M_s` from source `s`.
///
/// # Algorithm
///
/// Talbot et al. (2005) and generalized RIS (Lin et al. 2022): candidate
/// `x_j` from source `s_j` gets the resampling weight
/// `w_j = m_j(x_j) · g(x_j) / p_{s_j}(x_j) · M` in units where the estimate
/// is `f(y) · Σw / (M g(y))`, with MIS weights `m_j` that sum to 1 over the
/// candidates wherever `g > 0`:
///
/// - the balance heuristic `m_j(x) = p_{s_j}(x) / Σ_k p_{s_k}(x)` gives
///   `w = g(x) / Σ_s (M_s/M) p_s(x)`, the weight of one candidate from the
///   mixture density; the `m_j` sum to 1 wherever some source can draw `x`;
/// - constant weights `m_j = 1/M` give `w = g(x) / p_{s_j}(x)`; they sum to
///   1 only where every source can draw `x`, and where one cannot, its
///   share of `∫ g` is silently lost: a bias.
///
/// `E[Σw/M] = Σ_s (M_s/M) ∫ g · (M m_s p_s / (M_s p_s)) = ∫ g` under either
/// condition, which is what makes `f(y) W` unbiased.
///
/// # Performance
///
/// As [`Ris`], plus S density evaluations per candidate for the balance
/// heuristic (one for constant weights).
///
/// # Example
///
/// ```
/// use ris::problems::book::{Book, MultiSource, Source};
/// use ris::mis::MisWeights;
/// use ris::{Estimator, MisRis};
///
/// let book = MultiSource::new(vec![Source::Uniform, Source::Linear]);
/// let ris = MisRis::new(&[4, 4], 1, MisWeights::Balance)?;
/// let s = ris.run(&book, 50_000, 1)?;
/// assert!(s.deviation(Book::EXACT).unwrap() < 4.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
///
/// # Errors
///
/// [`MisRis::new`] rejects counts that sum to 0 and K = 0;
/// [`run`](Estimator::run) rejects N = 0 and a problem whose number of
/// sources differs from the number of counts ([`ParamError::SourceCount`]).
///
/// # Panics
///
/// [`estimate`](Estimator::estimate) panics when the problem's number of sources
/// differs from the number of counts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MisRis {
    counts: Vec<usize>,
    ris: Ris,
    weights: MisWeights,
}

impl MisRis {
    /// RIS with `counts[s]` candidates from source `s` and `draws` (K)
    /// draws per estimate, weighted by `weights`, resampled by reservoir.
    ///
    /// # Errors
    ///
    /// [`ParamError::ZeroCandidates`] when the counts sum to 0,
    /// [`ParamError::ZeroDraws`] when K is 0.
    pub fn new(counts: &[usize], draws: usize, weights: MisWeights) -> Result<MisRis, ParamError> {
        let total = counts
            .iter()
            .try_fold(0usize, |t, &c| t.checked_add(c))
            .ok_or(ParamError::ZeroCandidates)?;
        Ok(MisRis {
            counts: counts.to_vec(),
            ris: Ris::new(total, draws)?,
            weights,
        })
    }

    /// The same estimator with another resampler.
    pub fn with_resampler(self, resampler: Resampler) -> MisRis {
        MisRis {
            ris: self.ris.with_resampler(resampler),
            ..self
        }
    }

    /// M, the candidates per estimate.
    pub fn candidates(&self) -> usize {
        self.ris.candidates()
    }

    /// K, the draws per estimate.
    pub fn draws(&self) -> usize {
        self.ris.draws()
    }

    /// The candidates per source, `M_1 … M_S`.
    pub fn counts(&self) -> &[usize] {
        &self.counts
    }
}

impl<V: Value, P: Sources<V>> Estimator<P, V> for MisRis {
    type Sample = P::Sample;

    fn candidates(&self) -> usize {
        self.ris.candidates()
    }

    fn draws(&self) -> usize {
        self.ris.draws()
    }

    /// [`ParamError::SourceCount`] when the problem's number of sources
    /// differs from the number of counts.
    fn check(&self, problem: &P) -> Result<(), ParamError> {
        if problem.sources() == self.counts.len() {
            Ok(())
        } else {
            Err(ParamError::SourceCount)
        }
    }

    /// # Panics
    ///
    /// When `problem.sources()` differs from the number of counts.
    fn estimate<R: Rng + ?Sized>(
        &self,
        problem: &P,
        workspace: &mut Workspace<P::Sample>,
        rng: &mut R,
    ) -> Estimate<V> {
        assert_eq!(problem.sources(), self.counts.len(), "one count per source");
        let mut set = FromSources {
            problem,
            counts: &self.counts,
            weights: self.weights,
            value: PhantomData,
        };
        self.ris.estimate_set(&mut set, workspace, rng)
    }
}

/// The candidates of one estimate, `M_s` from each source in turn.
struct FromSources<'a, P, V> {
    problem: &'a P,
    counts: &'a [usize],
    weights: MisWeights,
    value: PhantomData<fn() -> V>,
}

impl<V: Value, P: Sources<V>> CandidateSet for FromSources<'_, P, V> {
    type Sample = P::Sample;
    type Value = V;

    fn candidate<R: Rng + ?Sized>(&mut self, j: usize, rng: &mut R) -> (P::Sample, f64, f64) {
        let mut source = 0;
        let mut end = self.counts[0];
        while j >= end {
            source += 1;
            end += self.counts[source];
        }
        let x = self.problem.draw_from(source, rng);
        let g = self.problem.target(&x);
        let pdf = self
            .weights
            .density(self.counts, source, |s| self.problem.pdf(s, &x));
        (x, g, pdf)
    }

    fn integrand(&self, sample: &P::Sample) -> V {
        self.problem.integrand(sample)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Estimator;
    use crate::problems::book::{Book, MultiSource, Source};

    #[test]
    fn new_checks_its_counts() {
        assert_eq!(
            MisRis::new(&[0, 0], 1, MisWeights::Balance),
            Err(ParamError::ZeroCandidates)
        );
        assert_eq!(
            MisRis::new(&[], 1, MisWeights::Balance),
            Err(ParamError::ZeroCandidates)
        );
        assert_eq!(
            MisRis::new(&[1], 0, MisWeights::Balance),
            Err(ParamError::ZeroDraws)
        );
        let ris = MisRis::new(&[3, 0, 2], 2, MisWeights::Constant).unwrap();
        assert_eq!((ris.candidates(), ris.counts()), (5, &[3, 0, 2][..]));
    }

    #[test]
    fn run_checks_the_number_of_sources() {
        let book = MultiSource::new(vec![Source::Uniform, Source::Linear]);
        let ris = MisRis::new(&[4], 1, MisWeights::Balance).unwrap();
        assert_eq!(ris.run(&book, 10, 1), Err(ParamError::SourceCount));
        let ris = MisRis::new(&[4, 4], 1, MisWeights::Balance).unwrap();
        assert_eq!(ris.run(&book, 0, 1), Err(ParamError::ZeroEstimates));
    }

    #[test]
    fn candidates_come_from_their_sources() {
        use rand::SeedableRng;
        let book = MultiSource::new(vec![Source::Left, Source::Linear]);
        let counts = [2, 3];
        let mut set = FromSources {
            problem: &book,
            counts: &counts,
            weights: MisWeights::Constant,
            value: PhantomData,
        };
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
        for _ in 0..200 {
            for j in 0..2 {
                let (x, g, pdf) = set.candidate(j, &mut rng);
                assert!(x <= 1.0, "candidate {j} from the left source: {x}");
                assert_eq!(g, book.target(&x));
                assert!((pdf - 1.0).abs() < 1e-15, "{pdf}");
            }
        }
        set.weights = MisWeights::Balance;
        let (x, g, pdf) = set.candidate(4, &mut rng);
        let mixture = 0.4 * Source::Left.pdf(x) + 0.6 * Source::Linear.pdf(x);
        assert_eq!(g, book.target(&x));
        assert!(
            (pdf - mixture).abs() <= 1e-15 * mixture,
            "{pdf} vs {mixture}"
        );
        assert_eq!(
            set.integrand(&1.0),
            crate::Problem::integrand(&Book::new(), &1.0)
        );
    }

    #[test]
    fn every_resampler_runs() {
        let book = MultiSource::new(vec![Source::Uniform, Source::Linear]);
        for weights in [MisWeights::Balance, MisWeights::Constant] {
            for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
                for k in [1, 3] {
                    let ris = MisRis::new(&[3, 5], k, weights)
                        .unwrap()
                        .with_resampler(resampler);
                    let s = ris.run(&book, 4000, 2).unwrap();
                    assert!(
                        s.deviation(Book::EXACT).unwrap() < 5.0,
                        "{weights:?} {resampler:?} {k}"
                    );
                    assert_eq!((s.candidates, s.draws), (8, k));
                }
            }
        }
    }
}
