//! Batches of estimates in parallel, and their summary.
//!
//! [`Estimator::run`] runs a batch; this module holds what it is made of,
//! for code that runs its own parallel work the same way: one random
//! stream per chunk of work ([`streams`], [`per_stream`]), and running
//! moments merged in chunk order ([`Moments`]), so that results do not
//! depend on the thread count.

use crate::error::ParamError;
use crate::estimator::Estimator;
pub use crate::moments::Moments;
pub use crate::stream::{per_stream, streams};
pub use crate::summary::Summary;
use crate::value::Value;

/// `estimator.run(problem, estimates, seed)`, as a function: see
/// [`Estimator::run`].
///
/// # Errors
///
/// As [`Estimator::run`].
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
pub fn run<E, P, V>(
    estimator: &E,
    problem: &P,
    estimates: usize,
    seed: u64,
) -> Result<Summary<V>, ParamError>
where
    V: Value,
    E: Estimator<P, V> + Sync,
    P: Sync,
    E::Sample: Send,
{
    estimator.run(problem, estimates, seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problems::book::Book;
    use crate::runner::CHUNK_CANDIDATES;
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

    /// The progress hook hears of every estimate, once per chunk, and
    /// changes nothing in the result.
    #[test]
    fn progress_hears_of_every_estimate() {
        use std::sync::atomic::{AtomicU64, Ordering};
        let ris = Ris::new(64, 2).unwrap();
        let estimates = 60 * 256 + 17;
        let (finished, calls) = (AtomicU64::new(0), AtomicU64::new(0));
        let counted = ris
            .run_with_progress(&Book::new(), estimates, 42, &|n| {
                finished.fetch_add(n, Ordering::Relaxed);
                calls.fetch_add(1, Ordering::Relaxed);
            })
            .unwrap();
        assert_eq!(finished.into_inner(), estimates as u64);
        assert_eq!(calls.into_inner(), 61, "one call per chunk");
        let plain = run(&ris, &Book::new(), estimates, 42).unwrap();
        assert_eq!(bits(&counted), bits(&plain));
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
    fn summary_accounts_for_the_work() {
        let s = run(&Ris::new(10, 2).unwrap(), &Book::new(), 130, 5).unwrap();
        assert_eq!((s.estimates, s.candidates, s.draws), (130, 10, 2));
        assert_eq!(s.candidates_drawn, 1300);
        assert!(s.seconds > 0.0 && s.ns_per_candidate() > 0.0);
        assert_eq!(s.invalid, 0);
        assert!(s.deviation(Book::EXACT).unwrap() < 6.0);
    }
}
