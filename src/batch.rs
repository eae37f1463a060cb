//! Batches of estimates in parallel, and their summary.

use std::time::Instant;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
#[cfg(feature = "parallel")]
use rayon::prelude::*;

use crate::error::ParamError;
use crate::estimator::{Estimator, Problem, Workspace};

/// Candidates per random stream, about. A chunk's size depends only on M,
/// never on the thread count, so the streams, and hence the results, do
/// not depend on how many threads share the work; and it is large enough
/// that a stream's `jump()` (256 steps of the generator) costs little.
const CHUNK_CANDIDATES: usize = 1 << 14;

/// The summary of a batch of N independent estimates.
///
/// # Example
///
/// ```
/// use ris::{problems::book::Book, Estimator, Ris};
///
/// let summary = Ris::new(8, 1)?.run(&Book::new(), 1000, 3)?;
/// assert_eq!((summary.estimates, summary.candidates, summary.draws), (1000, 8, 1));
/// assert_eq!(summary.candidates_drawn, 8000);
/// assert!(summary.variance.unwrap() > 0.0);
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Summary {
    /// The mean of the N estimates: the batch's estimate of `∫ f`.
    pub mean: f64,
    /// The sample variance of one estimate (divisor N − 1); `None` for
    /// N = 1, where it is undefined.
    pub variance: Option<f64>,
    /// The standard error of the mean, `√(variance / N)`; `None` for N = 1.
    pub std_error: Option<f64>,
    /// N, the number of estimates.
    pub estimates: usize,
    /// M, the candidates per estimate.
    pub candidates: usize,
    /// K, the draws per estimate.
    pub draws: usize,
    /// N · M, the candidates drawn in all.
    pub candidates_drawn: u64,
    /// Candidates with an invalid resampling weight, counted as weight 0.
    pub invalid: u64,
    /// Candidates with `g = 0` but `f ≠ 0` (only counted when the estimator
    /// checks its support).
    pub support_violations: u64,
    /// Wall-clock seconds for the whole batch.
    pub seconds: f64,
}

impl Summary {
    /// Nanoseconds of wall time per candidate drawn.
    pub fn ns_per_candidate(&self) -> f64 {
        self.seconds * 1e9 / self.candidates_drawn as f64
    }

    /// `|mean − exact| / std_error`, the error in standard errors; `None`
    /// when the standard error is undefined or zero.
    pub fn deviation(&self, exact: f64) -> Option<f64> {
        self.std_error
            .filter(|&s| s > 0.0)
            .map(|s| (self.mean - exact).abs() / s)
    }
}

/// `count` independent random streams from one seed: stream `c` is
/// `Xoshiro256PlusPlus::seed_from_u64(seed)` advanced by `c` calls of
/// `jump()`, 2¹²⁸ steps each, so no two streams overlap.
///
/// Give each parallel task its own stream, in a fixed assignment of work to
/// streams, and the results do not depend on the number of threads.
///
/// # Example
///
/// ```
/// use rand::Rng;
///
/// let mut streams = ris::batch::streams(7, 3);
/// assert_eq!(streams.len(), 3);
/// let first = streams[0].next_u64();
/// assert_ne!(first, streams[1].next_u64());
/// assert_eq!(ris::batch::streams(7, 1)[0].next_u64(), first);
/// ```
pub fn streams(seed: u64, count: usize) -> Vec<Xoshiro256PlusPlus> {
    let mut stream = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let this = stream.clone();
            stream.jump();
            this
        })
        .collect()
}

/// Running moments of a chunk of estimates (Welford), merged in a fixed
/// order (Chan et al.) so the result is the same on any thread count.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    count: f64,
    mean: f64,
    /// Σ (x − mean)².
    squares: f64,
    invalid: u64,
    violations: u64,
}

impl Moments {
    fn add(&mut self, x: f64) {
        self.count += 1.0;
        let delta = x - self.mean;
        self.mean += delta / self.count;
        self.squares += delta * (x - self.mean);
    }

    fn merge(self, other: Moments) -> Moments {
        let count = self.count + other.count;
        let delta = other.mean - self.mean;
        Moments {
            count,
            mean: self.mean + delta * other.count / count,
            squares: self.squares
                + other.squares
                + delta * delta * self.count * other.count / count,
            invalid: self.invalid + other.invalid,
            violations: self.violations + other.violations,
        }
    }
}

/// Runs `estimates` independent estimates in parallel with rayon (with the
/// default `parallel` feature; without it, on the calling thread) and
/// summarises them.
///
/// The estimates are cut into chunks of `C = max(1, ⌊2¹⁴ / M⌋)` estimates;
/// chunk `c` draws from the stream `Xoshiro256PlusPlus::seed_from_u64(seed)`
/// advanced by `c` calls of `jump()` (2¹²⁸ steps each, so the streams never
/// overlap), and estimate `i` is the `(i mod C)`-th estimate of chunk
/// `i / C`. The chunks' moments are merged in chunk order. For a given
/// seed, estimator and N, the summary, but for `seconds`, is therefore
/// bit-identical whatever the thread count.
///
/// # Errors
///
/// [`ParamError::ZeroEstimates`] when `estimates` is 0.
///
/// # Example
///
/// ```
/// use ris::{batch::run, problems::book::Book, Ris};
///
/// let a = run(&Ris::new(4, 2)?, &Book::new(), 500, 9)?;
/// let b = run(&Ris::new(4, 2)?, &Book::new(), 500, 9)?;
/// assert_eq!(a.mean.to_bits(), b.mean.to_bits());
/// # Ok::<(), ris::ParamError>(())
/// ```
pub fn run<E, P>(
    estimator: &E,
    problem: &P,
    estimates: usize,
    seed: u64,
) -> Result<Summary, ParamError>
where
    E: Estimator + Sync,
    P: Problem + Sync,
    P::Sample: Send,
{
    run_with(
        estimator.candidates(),
        estimator.draws(),
        estimates,
        seed,
        |workspace, rng| estimator.estimate(problem, workspace, rng),
    )
}

/// [`run`] for any one-estimate function: the batch runner of every
/// estimator in the crate.
pub(crate) fn run_with<S, F>(
    candidates: usize,
    draws: usize,
    estimates: usize,
    seed: u64,
    estimate: F,
) -> Result<Summary, ParamError>
where
    F: Fn(&mut Workspace<S>, &mut Xoshiro256PlusPlus) -> crate::Estimate + Sync,
{
    if estimates == 0 {
        return Err(ParamError::ZeroEstimates);
    }
    let start = Instant::now();
    let chunk = (CHUNK_CANDIDATES / candidates.max(1)).max(1);
    let chunks = estimates.div_ceil(chunk);
    let chunk_moments = |(c, mut rng): (usize, Xoshiro256PlusPlus)| {
        let mut workspace = Workspace::new();
        let mut moments = Moments::default();
        let len = chunk.min(estimates - c * chunk);
        for _ in 0..len {
            let e = estimate(&mut workspace, &mut rng);
            moments.add(e.value);
            moments.invalid += e.invalid;
            moments.violations += e.support_violations;
        }
        moments
    };
    // The same chunks, streams and merge order either way.
    #[cfg(feature = "parallel")]
    let moments: Vec<Moments> = streams(seed, chunks)
        .into_par_iter()
        .enumerate()
        .map(chunk_moments)
        .collect();
    #[cfg(not(feature = "parallel"))]
    let moments: Vec<Moments> = streams(seed, chunks)
        .into_iter()
        .enumerate()
        .map(chunk_moments)
        .collect();
    let total = moments
        .into_iter()
        .reduce(Moments::merge)
        .expect("at least one chunk");
    let seconds = start.elapsed().as_secs_f64();
    let variance = (estimates > 1).then(|| total.squares / (total.count - 1.0));
    Ok(Summary {
        mean: total.mean,
        variance,
        std_error: variance.map(|v| (v / total.count).sqrt()),
        estimates,
        candidates,
        draws,
        candidates_drawn: (estimates as u64).saturating_mul(candidates as u64),
        invalid: total.invalid,
        support_violations: total.violations,
        seconds,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::book::Book;
    use crate::{ImportanceSampling, Resampler, Ris};

    fn on_threads(threads: usize, f: impl FnOnce() -> Summary + Send) -> Summary {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(f)
    }

    fn bits(s: &Summary) -> (u64, u64, u64) {
        (
            s.mean.to_bits(),
            s.variance.unwrap().to_bits(),
            s.std_error.unwrap().to_bits(),
        )
    }

    /// Bit-identical summaries on 1, 2, 3 and 7 threads, over enough
    /// chunks that the work is really split. `run_with` cuts N estimates
    /// into chunks of `C = max(1, ⌊2¹⁴ / M⌋)` estimates, one random stream
    /// each: at M = 64, C = 256, and N = 60·C + 17 gives 61 chunks (the
    /// last one partial), more than any of the thread counts and divisible
    /// by none of 2, 3 and 7, so the chunks are spread unevenly and finish
    /// in an order that depends on the pool. Only the chunk-ordered merge
    /// keeps the floating-point sums, and so the bits, the same. (N = 1000
    /// at M = 16 would be a single chunk of 1024: nothing in parallel.)
    #[test]
    fn bit_identical_on_any_thread_count() {
        const M: usize = 64;
        let chunk = (CHUNK_CANDIDATES / M).max(1);
        let estimates = 60 * chunk + 17;
        let chunks = estimates.div_ceil(chunk);
        let threads = [1, 2, 3, 7];
        assert_eq!((chunk, chunks), (256, 61));
        assert!(
            threads
                .iter()
                .all(|&t| chunks > t && (t == 1 || !chunks.is_multiple_of(t)))
        );
        for resampler in [Resampler::Reservoir, Resampler::CdfScan] {
            for draws in [1, 4] {
                let ris = Ris::new(M, draws).unwrap().with_resampler(resampler);
                let summaries: Vec<Summary> = threads
                    .iter()
                    .map(|&t| on_threads(t, || run(&ris, &Book::new(), estimates, 42).unwrap()))
                    .collect();
                let key = |s: &Summary| {
                    (
                        bits(s),
                        s.invalid,
                        s.support_violations,
                        s.estimates,
                        s.candidates_drawn,
                    )
                };
                for (s, t) in summaries.iter().zip(threads) {
                    assert_eq!(
                        key(s),
                        key(&summaries[0]),
                        "{resampler:?}, K = {draws}: {t} threads against 1"
                    );
                }
            }
        }
    }

    #[test]
    fn seeds_change_the_result() {
        let ris = Ris::new(4, 1).unwrap();
        let a = run(&ris, &Book::new(), 200, 1).unwrap();
        let b = run(&ris, &Book::new(), 200, 2).unwrap();
        assert_ne!(a.mean, b.mean);
    }

    #[test]
    fn zero_estimates_is_an_error() {
        assert_eq!(
            run(&ImportanceSampling, &Book::new(), 0, 1),
            Err(ParamError::ZeroEstimates)
        );
    }

    #[test]
    fn one_estimate_has_no_variance() {
        let s = run(&Ris::new(3, 1).unwrap(), &Book::new(), 1, 1).unwrap();
        assert_eq!(
            (s.variance, s.std_error, s.deviation(0.0)),
            (None, None, None)
        );
        assert!(s.mean.is_finite());
    }

    #[test]
    fn moments_match_two_pass_formulas() {
        let xs: Vec<f64> = (0..200).map(|i| ((i * 37) % 101) as f64 / 7.0).collect();
        let mut left = Moments::default();
        let mut right = Moments::default();
        xs[..77].iter().for_each(|&x| left.add(x));
        xs[77..].iter().for_each(|&x| right.add(x));
        let m = left.merge(right);
        let mean = xs.iter().sum::<f64>() / 200.0;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 199.0;
        assert!((m.mean - mean).abs() < 1e-12);
        assert!((m.squares / 199.0 - var).abs() < 1e-10);
    }

    #[test]
    fn summary_accounts_for_the_work() {
        let s = run(&Ris::new(10, 2).unwrap(), &Book::new(), 130, 5).unwrap();
        assert_eq!((s.estimates, s.candidates, s.draws), (130, 10, 2));
        assert_eq!(s.candidates_drawn, 1300);
        assert!(s.seconds > 0.0 && s.ns_per_candidate() > 0.0);
        assert_eq!(s.invalid, 0);
        assert!(s.deviation(Book::EXACT).unwrap() < 6.0);
    }
}
