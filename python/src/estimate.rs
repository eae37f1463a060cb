//! `ris.estimate`: N RIS estimates over vectorised Python callables, each
//! on the keyed stream of its own index, and `ris.Summary`, their
//! mergeable, picklable summary.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple, PyType};
use ris::batch::Moments;
use ris::stream::keyed;
use ris::{DynMultiReservoir, resampling_weight};
use serde::{Deserialize, Serialize};

use crate::covered::Covered;
use crate::errors::{MergeError, OverlapError, ParamError, ShapeError, StateError};
use crate::stream::fill;
use crate::weights::Weights;

/// The version of the stored form; a summary of another is refused.
const FORMAT: u32 = 1;

/// Uniforms per call of the callables when no batch is given: large
/// enough that the Python calls cost little against NumPy's work, small
/// enough to stay in cache.
const BATCH_UNIFORMS: usize = 1 << 16;

/// The summary as pickled.
#[derive(Clone, PartialEq, Serialize, Deserialize)]
struct Stats {
    format: u32,
    seed: u64,
    candidates: u64,
    draws: u64,
    invalid: u64,
    moments: Moments,
    keys: Covered,
}

/// The summary of RIS estimates: mean, variance, standard error and the
/// counts, over the estimate indices in `keys`.
///
/// Summaries of the same seed, M and K over disjoint index ranges merge
/// into the summary of all their estimates (Chan et al.'s pairwise update
/// of mean and sum of squares, the library's `batch::Moments`).
#[pyclass(module = "ris._ris", name = "Summary")]
#[derive(Clone)]
pub struct PySummary {
    stats: Stats,
}

impl PySummary {
    /// The summary read from its bytes, checked.
    fn read(bytes: &[u8]) -> PyResult<PySummary> {
        let refuse = |e: &str| StateError::new_err(format!("not a Summary state: {e}"));
        let stats: Stats = postcard::from_bytes(bytes).map_err(|e| refuse(&e.to_string()))?;
        if stats.format != FORMAT {
            return Err(refuse("another format version"));
        }
        stats.keys.check().map_err(refuse)?;
        if stats.moments.count() != stats.keys.total() {
            return Err(refuse(
                "the count of estimates differs from the keys covered",
            ));
        }
        if stats.candidates == 0 || stats.draws == 0 {
            return Err(refuse("M or K of 0"));
        }
        Ok(PySummary { stats })
    }
}

#[pymethods]
impl PySummary {
    /// The mean of the estimates: the estimate of the integral.
    #[getter]
    fn mean(&self) -> f64 {
        self.stats.moments.mean()
    }

    /// The sample variance of one estimate (divisor N − 1); None for N < 2.
    #[getter]
    fn variance(&self) -> Option<f64> {
        self.stats.moments.sample_variance()
    }

    /// The standard error of the mean, sqrt(variance / N); None for N < 2.
    #[getter]
    fn std_error(&self) -> Option<f64> {
        let n = self.stats.moments.count() as f64;
        self.variance().map(|v| (v / n).sqrt())
    }

    /// N, the number of estimates.
    #[getter]
    fn estimates(&self) -> u64 {
        self.stats.moments.count()
    }

    /// M, the candidates per estimate.
    #[getter]
    fn candidates(&self) -> u64 {
        self.stats.candidates
    }

    /// K, the draws per estimate.
    #[getter]
    fn draws(&self) -> u64 {
        self.stats.draws
    }

    /// Candidates whose weight g/p was invalid (a NaN or negative target,
    /// a density that is not positive and finite), counted as weight 0.
    #[getter]
    fn invalid(&self) -> u64 {
        self.stats.invalid
    }

    /// The seed of the estimates' keyed streams.
    #[getter]
    fn seed(&self) -> u64 {
        self.stats.seed
    }

    /// The estimate indices (keys) summarised, as sorted `(start, end)` ranges.
    #[getter]
    fn keys(&self) -> Vec<(u64, u64)> {
        self.stats.keys.ranges().to_vec()
    }

    /// |mean − exact| / std_error, the error in standard errors; None when
    /// the standard error is undefined or 0.
    fn deviation(&self, exact: f64) -> Option<f64> {
        let s = self.std_error()?;
        (s > 0.0).then(|| (self.mean() - exact).abs() / s)
    }

    /// Merges `other` in: the summary of both sets of estimates (this
    /// one's first).
    ///
    /// Raises:
    ///     MergeError: another seed, M or K.
    ///     OverlapError: both summarise a common estimate index.
    fn merge(&mut self, other: &PySummary) -> PyResult<()> {
        let (a, b) = (&self.stats, &other.stats);
        if (a.seed, a.candidates, a.draws) != (b.seed, b.candidates, b.draws) {
            return Err(MergeError::new_err(format!(
                "summaries of (seed, M, K) = {:?} and {:?} cannot merge",
                (a.seed, a.candidates, a.draws),
                (b.seed, b.candidates, b.draws)
            )));
        }
        let keys = a.keys.union(&b.keys).map_err(|(s, e)| {
            OverlapError::new_err(format!("both summaries hold estimates of [{s}, {e})"))
        })?;
        self.stats.moments = a.moments.merge(b.moments);
        self.stats.invalid += b.invalid;
        self.stats.keys = keys;
        Ok(())
    }

    /// A copy.
    fn copy(&self) -> PySummary {
        self.clone()
    }

    /// The summary as bytes (postcard); `Summary.from_bytes` reads it back.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = postcard::to_allocvec(&self.stats).expect("a summary always serialises");
        PyBytes::new(py, &bytes)
    }

    /// The summary whose state `to_bytes` wrote, checked.
    ///
    /// Raises:
    ///     StateError: the bytes are not such a state.
    #[classmethod]
    fn from_bytes(_cls: &Bound<'_, PyType>, bytes: &[u8]) -> PyResult<PySummary> {
        PySummary::read(bytes)
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let restore = py.import("ris._ris")?.getattr("_summary_from_bytes")?;
        Ok((restore, (self.to_bytes(py),)))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, PySummary>>()
            .is_ok_and(|o| o.stats == self.stats)
    }

    fn __repr__(&self) -> String {
        format!(
            "Summary(mean={}, std_error={}, estimates={}, candidates={}, draws={}, invalid={})",
            self.mean(),
            self.std_error().map_or("None".into(), |s| s.to_string()),
            self.estimates(),
            self.stats.candidates,
            self.stats.draws,
            self.stats.invalid
        )
    }
}

/// Reads a pickled summary (the target of `Summary.__reduce__`).
#[pyfunction]
pub fn _summary_from_bytes(bytes: &[u8]) -> PyResult<PySummary> {
    PySummary::read(bytes)
}

/// A callable's output as float64 values, `expected` of them.
fn values(out: &Bound<'_, PyAny>, expected: usize, what: &str) -> PyResult<Vec<f64>> {
    let v = Weights::read(out)
        .map_err(|e| ShapeError::new_err(format!("{what}: {e}")))?
        .slice()
        .to_f64();
    if v.len() != expected {
        return Err(ShapeError::new_err(format!(
            "{what} returned {} values for {expected}",
            v.len()
        )));
    }
    Ok(v)
}

/// N RIS estimates of `∫ f`, estimate `first + e` on the library's keyed
/// stream of `(seed, first + e)`, so each estimate is the same whatever
/// batch, task or worker computes it.
///
/// Per estimate: M candidates from `source`, resampling weights
/// `w = g(x)/p(x)`, K draws `y_k` with replacement by one reservoir pass
/// (index j with probability `w_j / Σw`), and the estimate
/// `(1/K) Σ_k f(y_k) · W_k` with `W_k = Σw / (M g(y_k))` (Talbot et al.
/// 2005).
///
/// The callables are vectorised, called once per batch of estimates:
///
/// - `source(u)`: `u` is a float64 array of shape (n, dims) of keyed
///   uniforms in [0, 1); returns `(x, pdf)`, `x` any array whose first
///   axis has n entries (the candidates), `pdf` their n densities.
/// - `target(x)`: the n targets `g(x)`.
/// - `integrand(x)`: the integrand at the selected candidates
///   (`x[indices]`), one value each.
///
/// A NaN or negative target, or a density that is not positive and
/// finite, gives an invalid weight: it counts as 0 and in
/// `Summary.invalid` (the library's policy).
///
/// Raises:
///     ParamError: M, N, K or dims of 0, a batch of 0, or first + N past 2^63.
///     ShapeError: a callable returned the wrong number of values.
///     Any exception a callable raises, as it is.
///
/// Example:
///     >>> import numpy as np, ris
///     >>> s = ris.estimate(
///     ...     lambda u: (2.0 * np.sqrt(u[:, 0]), np.sqrt(u[:, 0])),
///     ...     lambda x: x * np.sin(x),
///     ...     lambda x: x * x * np.sin(x),
///     ...     candidates=32, estimates=2000, seed=1)
///     >>> bool(abs(s.mean - (4 * np.sin(2) - 2 * np.cos(2) - 2)) < 5 * s.std_error)
///     True
#[pyfunction]
#[pyo3(signature = (source, target, integrand, *, candidates, estimates, seed, draws = 1, first = 0, dims = 1, batch = None))]
#[allow(clippy::too_many_arguments)]
pub fn estimate(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    target: &Bound<'_, PyAny>,
    integrand: &Bound<'_, PyAny>,
    candidates: usize,
    estimates: u64,
    seed: u64,
    draws: usize,
    first: u64,
    dims: usize,
    batch: Option<usize>,
) -> PyResult<PySummary> {
    if candidates == 0 || estimates == 0 || draws == 0 || dims == 0 || batch == Some(0) {
        return Err(ParamError::new_err(
            "candidates, estimates, draws, dims and batch must be positive",
        ));
    }
    let end = first
        .checked_add(estimates)
        .filter(|&e| e <= i64::MAX as u64)
        .ok_or_else(|| ParamError::new_err("first + estimates must be below 2^63"))?;
    let per_estimate = candidates
        .checked_mul(dims)
        .ok_or_else(|| ParamError::new_err("candidates · dims overflows"))?;
    let batch = batch.unwrap_or((BATCH_UNIFORMS / per_estimate).max(1)) as u64;
    let (m, k) = (candidates, draws);
    let mut moments = Moments::new();
    let mut invalid = 0;
    let mut u = Vec::new();
    let mut start = first;
    while start < end {
        let count = batch.min(end - start) as usize;
        let n = count * m;
        let mut rngs = Vec::with_capacity(count);
        u.clear();
        for e in 0..count as u64 {
            let mut rng = keyed(seed, start + e);
            fill(&mut rng, &mut u, per_estimate);
            rngs.push(rng);
        }
        let uniforms = PyArray1::from_slice(py, &u).reshape([n, dims])?;
        let drawn = source.call1((uniforms,))?;
        let drawn = drawn
            .downcast::<PyTuple>()
            .map_err(|_| ShapeError::new_err("source must return a tuple (x, pdf)"))?;
        if drawn.len() != 2 {
            return Err(ShapeError::new_err("source must return a tuple (x, pdf)"));
        }
        let (x, pdf) = (drawn.get_item(0)?, drawn.get_item(1)?);
        let pdf = values(&pdf, n, "source's pdf")?;
        let g = values(&target.call1((&x,))?, n, "target")?;
        let w: Vec<f64> = g
            .iter()
            .zip(&pdf)
            .map(|(&g, &p)| resampling_weight(g, p))
            .collect();
        // Each estimate's K selections and their W, by one reservoir pass
        // over its M weights on its own stream.
        let mut picks: Vec<i64> = Vec::with_capacity(count * k);
        let mut weights: Vec<f64> = Vec::with_capacity(count * k);
        let mut owners: Vec<usize> = Vec::with_capacity(count * k);
        for (e, rng) in rngs.iter_mut().enumerate() {
            let mut r = DynMultiReservoir::new(k);
            r.extend_with(&w[e * m..(e + 1) * m], |j| e * m + j, rng);
            invalid += r.invalid();
            for &j in r.samples() {
                picks.push(j as i64);
                weights.push(r.contribution_weight(g[j]));
                owners.push(e);
            }
        }
        let mut sums = vec![0.0; count];
        if !picks.is_empty() {
            let selected = x.get_item(PyArray1::from_vec(py, picks))?;
            let f = values(&integrand.call1((selected,))?, owners.len(), "integrand")?;
            for ((&e, &fw), &wk) in owners.iter().zip(&f).zip(&weights) {
                sums[e] += fw * wk;
            }
        }
        // An estimate without a positive weight is 0 (W = 0).
        for s in sums {
            moments.add(s / k as f64);
        }
        start += count as u64;
    }
    let mut keys = Covered::new();
    keys.insert(first, end)
        .expect("an empty set takes any range");
    Ok(PySummary {
        stats: Stats {
            format: FORMAT,
            seed,
            candidates: m as u64,
            draws: k as u64,
            invalid,
            moments,
            keys,
        },
    })
}
