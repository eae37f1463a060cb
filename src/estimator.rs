//! The estimator trait, and the buffers an estimate reuses.

use rand::Rng;

use crate::error::ParamError;
use crate::multi::Slot;
use crate::runner::run_chunks;
use crate::summary::{Estimate, Summary};
use crate::value::Value;

/// Reusable buffers, so that repeated estimates do not allocate.
///
/// The CDF resampler stores the candidates in it, the reservoirs their
/// candidates (all of them up to M = 512, else blocks of 64) and, for
/// K > 1, the K slots; it grows to its largest use and stays there.
///
/// # Example
///
/// ```
/// # use rand::SeedableRng;
/// use ris::{problems::book::Book, Estimator, Ris, Workspace};
///
/// let ris = Ris::new(16, 4)?;
/// let mut workspace = Workspace::new();
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
/// for _ in 0..10 {
///     let estimate = ris.estimate(&Book::new(), &mut workspace, &mut rng);
///     assert!(estimate.value > 0.0);
/// }
/// # Ok::<(), ris::ParamError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Workspace<T> {
    pub(crate) slots: Vec<Slot<(T, f64)>>,
    /// The reservoirs' block of candidates: M long for M ≤ 512, else
    /// [`CHUNK`](crate::ris).
    pub(crate) block: Vec<Option<(T, f64)>>,
    pub(crate) stored: Vec<(T, f64)>,
    /// The weights: all M for the CDF scan, one block for the reservoirs.
    pub(crate) weights: Vec<f64>,
}

impl<T> Default for Workspace<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T> Workspace<T> {
    /// Empty buffers; nothing is allocated until first use.
    pub const fn new() -> Self {
        Workspace {
            slots: Vec::new(),
            block: Vec::new(),
            stored: Vec::new(),
            weights: Vec::new(),
        }
    }
}

/// An estimator of `∫ f` from a problem of type `P`, in the manner of
/// rand's `Distribution<T>`: one estimator type serves every problem it
/// can read, and the problems it accepts are the `P` it is implemented
/// for.
///
/// - [`Ris`](crate::Ris) and [`ImportanceSampling`](crate::ImportanceSampling)
///   accept every [`Problem`](crate::Problem);
/// - [`StratifiedRis`](crate::StratifiedRis) a problem whose source is a
///   function of a primary uniform,
///   [`PrimarySample`](crate::stratified::PrimarySample);
/// - [`MisRis`](crate::MisRis) a problem with several sources,
///   [`Sources`](crate::mis::Sources).
///
/// An implementation provides [`estimate`](Self::estimate) (one estimate)
/// and M and K; [`run`](Self::run) makes N estimates in parallel and
/// summarises them, the same for every estimator.
///
/// `V` is the integrand's [`Value`]: `f64` unless said otherwise, so that
/// `Estimator<P>` is a scalar estimator; the crate's estimators serve every
/// `V` their problems return (`Ris` is an `Estimator<P, [f64; 3]>` of every
/// `P: Problem<[f64; 3]>`), with per-component estimates and summaries.
///
/// # Example
///
/// ```
/// use ris::problems::book::Book;
/// use ris::{Estimator, ImportanceSampling, Ris, StratifiedRis};
/// use ris::stratified::Primaries;
///
/// fn error_in_sigmas(e: &(impl Estimator<Book, Sample = f64> + Sync)) -> f64 {
///     let s = e.run(&Book::new(), 10_000, 2).unwrap();
///     s.deviation(Book::EXACT).unwrap()
/// }
/// assert!(error_in_sigmas(&ImportanceSampling) < 5.0);
/// assert!(error_in_sigmas(&Ris::new(8, 2).unwrap()) < 5.0);
/// assert!(error_in_sigmas(&StratifiedRis::new(Ris::new(8, 1).unwrap(), Primaries::Strata)) < 5.0);
/// ```
pub trait Estimator<P, V: Value = f64> {
    /// The type of the problem's candidates, which the workspace holds.
    type Sample;

    /// M, the candidates drawn per estimate.
    fn candidates(&self) -> usize;

    /// K, the draws (integrand evaluations) per estimate.
    fn draws(&self) -> usize;

    /// Whether the estimator can estimate `problem` at all; [`run`](Self::run)
    /// asks before it starts. Every problem of type `P`, unless the
    /// estimator says otherwise.
    ///
    /// # Errors
    ///
    /// The [`ParamError`] that makes the pair unusable, for example
    /// [`ParamError::SourceCount`] for a [`MisRis`](crate::MisRis) with a
    /// count per source for another number of sources.
    fn check(&self, problem: &P) -> Result<(), ParamError> {
        let _ = problem;
        Ok(())
    }

    /// One estimate of `∫ f`, reusing `workspace`'s buffers.
    ///
    /// # Panics
    ///
    /// Where [`check`](Self::check) fails, if the estimator says so.
    fn estimate<R: Rng + ?Sized>(
        &self,
        problem: &P,
        workspace: &mut Workspace<Self::Sample>,
        rng: &mut R,
    ) -> Estimate<V>;

    /// N estimates in parallel, summarised.
    ///
    /// The estimates are cut into chunks of `C = max(1, ⌊2¹⁴ / M⌋)`
    /// estimates; chunk `c` takes its random numbers from the stream
    /// `Xoshiro256PlusPlus::seed_from_u64(seed)` advanced by `c` calls of
    /// `jump()` (2¹²⁸ steps each, so the streams never overlap; see
    /// [`batch::streams`](crate::batch::streams)), and estimate `i` is the
    /// `(i mod C)`-th estimate of chunk `i / C`. The chunks run in parallel
    /// with rayon (with the default `parallel` feature; without it, on the
    /// calling thread), and their moments are merged in chunk order. For a
    /// given seed, estimator and N, the summary, but for `seconds`, is
    /// therefore bit-identical whatever the thread count.
    ///
    /// # Errors
    ///
    /// [`ParamError::ZeroEstimates`] when `estimates` is 0, and what
    /// [`check`](Self::check) returns.
    ///
    /// # Example
    ///
    /// ```
    /// use ris::{problems::book::Book, Estimator, Ris};
    ///
    /// let a = Ris::new(4, 2)?.run(&Book::new(), 500, 9)?;
    /// let b = Ris::new(4, 2)?.run(&Book::new(), 500, 9)?;
    /// assert_eq!(a.mean.to_bits(), b.mean.to_bits());
    /// # Ok::<(), ris::ParamError>(())
    /// ```
    fn run(&self, problem: &P, estimates: usize, seed: u64) -> Result<Summary<V>, ParamError>
    where
        Self: Sync,
        P: Sync,
        Self::Sample: Send,
    {
        self.run_with_progress(problem, estimates, seed, &|_| {})
    }

    /// [`run`](Self::run), calling `progress(n)` as each chunk's `n`
    /// estimates finish (from the thread that ran them): the calls add up
    /// to N, and the results are those of [`run`](Self::run).
    ///
    /// # Errors
    ///
    /// As [`run`](Self::run).
    ///
    /// # Example
    ///
    /// ```
    /// use std::sync::atomic::{AtomicU64, Ordering};
    /// use ris::{problems::book::Book, Estimator, Ris};
    ///
    /// let finished = AtomicU64::new(0);
    /// let ris = Ris::new(4096, 1)?;
    /// let counted = ris.run_with_progress(&Book::new(), 10, 3, &|n| {
    ///     finished.fetch_add(n, Ordering::Relaxed);
    /// })?;
    /// assert_eq!(finished.into_inner(), 10);
    /// assert_eq!(counted.mean, ris.run(&Book::new(), 10, 3)?.mean);
    /// # Ok::<(), ris::ParamError>(())
    /// ```
    fn run_with_progress(
        &self,
        problem: &P,
        estimates: usize,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Summary<V>, ParamError>
    where
        Self: Sync,
        P: Sync,
        Self::Sample: Send,
    {
        self.check(problem)?;
        run_chunks(
            (self.candidates(), self.draws()),
            estimates,
            seed,
            progress,
            |workspace, rng| self.estimate(problem, workspace, rng),
        )
    }
}
