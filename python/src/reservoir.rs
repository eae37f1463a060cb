//! `ris.Reservoir`: k weighted draws with replacement over a stream of
//! NumPy chunks at global offsets, mergeable and picklable; and
//! `ris.sample`, one reservoir over one array.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyType};
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::DynMultiReservoir;
use ris::stream::keyed;
use serde::{Deserialize, Serialize};

use crate::covered::Covered;
use crate::errors::{EmptyError, MergeError, OverlapError, ParamError, StateError, WeightError};
use crate::weights::{Slice, Weights};

/// The version of the stored form; a state of another is refused.
const FORMAT: u32 = 1;

/// The largest k: 2³¹ slots (about 48 GiB), far past any sensible use,
/// so that a mistyped k is refused rather than allocated.
const MAX_DRAWS: usize = 1 << 31;

/// The whole state, as pickled: the engine, its stream and what it has
/// taken in.
#[derive(Clone, PartialEq, Serialize, Deserialize)]
struct State {
    format: u32,
    seed: u64,
    key: u64,
    draws: DynMultiReservoir<u64>,
    rng: Xoshiro256PlusPlus,
    covered: Covered,
}

/// k independent weighted draws with replacement from a stream of weight
/// chunks, each at its global offset; its samples are global indices.
///
/// The reservoir draws from the library's keyed stream of `(seed, key)`,
/// so its result depends on the seed, the key and the chunks it took in
/// (in order), never on the process or worker that ran it. Two reservoirs
/// over disjoint index ranges merge into one over both, with the exact
/// law `w_i / Σw` in every slot.
///
/// Weights that are NaN, negative or infinite count as 0 and in
/// `invalid` (the library's policy); `strict=True` refuses them instead.
///
/// Algorithm: the library's `DynMultiReservoir`, WRSWR-SKIP (Meligrana &
/// Fazzone 2026): one shared threshold for the k slots, so a weight that
/// no slot takes costs one compare, and blocks of 16 that cannot reach it
/// are summed and skipped; a merge resamples the slots of both by their
/// weight sums (each slot keeps its own with probability Σa / (Σa + Σb)).
///
/// Performance: one pass over each chunk, the GIL released; memory O(k)
/// (a sample, a weight and a slot index per slot), nothing per weight.
/// About k ln(n/k) threshold crossings draw random numbers, and the first
/// 2·min(k, 64) weights are decided slot by slot (⌈k/4⌉ random words
/// each); docs/python.md has one run's numbers.
///
/// Example:
///     >>> import numpy as np, ris
///     >>> a = ris.Reservoir(k=4, seed=1, key=0)
///     >>> a.extend(np.array([1.0, 0.0, 3.0]), offset=0)
///     >>> b = ris.Reservoir(k=4, seed=1, key=1)
///     >>> b.extend(np.array([2.0, float("nan")]), offset=3)
///     >>> a.merge(b)
///     >>> (a.candidates, a.invalid, a.weight_sum, a.covered)
///     (5, 1, 6.0, [(0, 5)])
#[pyclass(module = "ris._ris", name = "Reservoir")]
#[derive(Clone)]
pub struct PyReservoir {
    state: State,
}

impl PyReservoir {
    /// An empty reservoir of `k` draws on the stream of `(seed, key)`.
    pub fn create(k: usize, seed: u64, key: u64) -> PyResult<PyReservoir> {
        if k == 0 || k > MAX_DRAWS {
            return Err(ParamError::new_err(format!(
                "k must be between 1 and 2^31, got {k}"
            )));
        }
        Ok(PyReservoir {
            state: State {
                format: FORMAT,
                seed,
                key,
                draws: DynMultiReservoir::new(k),
                rng: keyed(seed, key),
                covered: Covered::new(),
            },
        })
    }

    /// Takes in `weights` at global indices `offset, offset + 1, …`, with
    /// the GIL released during the pass.
    pub fn take(
        &mut self,
        py: Python<'_>,
        weights: &Weights<'_>,
        offset: u64,
        strict: bool,
    ) -> PyResult<()> {
        let len = weights.len() as u64;
        let end = offset
            .checked_add(len)
            .filter(|&end| end <= i64::MAX as u64)
            .ok_or_else(|| ParamError::new_err("offset + len(weights) must be below 2^63"))?;
        let slice = weights.slice();
        if let Some((i, w)) = strict.then(|| slice.first_invalid()).flatten() {
            return Err(WeightError::new_err(format!(
                "weight {w} at index {} is NaN, negative or infinite",
                offset + i as u64
            )));
        }
        let mut covered = self.state.covered.clone();
        covered.insert(offset, end).map_err(|(a, b)| {
            OverlapError::new_err(format!(
                "indices [{a}, {b}) overlap the indices already taken in: {:?}",
                self.state.covered.ranges()
            ))
        })?;
        let State { draws, rng, .. } = &mut self.state;
        py.allow_threads(|| match slice {
            Slice::F64(ws) => draws.extend_with(ws, |i| offset + i as u64, rng),
            Slice::F32(ws) => draws.extend_with(ws, |i| offset + i as u64, rng),
        });
        self.state.covered = covered;
        Ok(())
    }

    /// The selected global indices, none when no weight was positive.
    pub fn picks(&self) -> Vec<i64> {
        self.state.draws.samples().map(|&i| i as i64).collect()
    }

    /// The state read from its bytes, checked.
    fn read(bytes: &[u8]) -> PyResult<PyReservoir> {
        let refuse = |e: &str| StateError::new_err(format!("not a Reservoir state: {e}"));
        let state: State = postcard::from_bytes(bytes).map_err(|e| refuse(&e.to_string()))?;
        if state.format != FORMAT {
            return Err(refuse("another format version"));
        }
        state.covered.check().map_err(refuse)?;
        if state.draws.candidates() != state.covered.total() {
            return Err(refuse("candidates differ from the indices covered"));
        }
        if !state.draws.samples().all(|&i| state.covered.contains(i)) {
            return Err(refuse("a sample outside the indices covered"));
        }
        Ok(PyReservoir { state })
    }
}

#[pymethods]
impl PyReservoir {
    /// An empty reservoir of `k` draws on the keyed stream of `(seed, key)`.
    ///
    /// Raises:
    ///     ParamError: k is 0 or above 2^31.
    #[new]
    #[pyo3(signature = (k, seed, key = 0))]
    fn new(k: usize, seed: u64, key: u64) -> PyResult<PyReservoir> {
        PyReservoir::create(k, seed, key)
    }

    /// Takes in a chunk of weights, `weights[i]` at global index
    /// `offset + i`. A C-contiguous float64 or float32 array is read in
    /// place (no copy); anything else is converted to float64 once.
    ///
    /// Raises:
    ///     OverlapError: some index of the chunk was taken in before.
    ///     WeightError: strict=True and a weight is NaN, negative or
    ///         infinite (the reservoir is unchanged).
    ///     ShapeError: the weights are not one-dimensional.
    ///     ParamError: offset + len(weights) reaches 2^63.
    #[pyo3(signature = (weights, offset = 0, *, strict = false))]
    fn extend(
        &mut self,
        py: Python<'_>,
        weights: &Bound<'_, PyAny>,
        offset: u64,
        strict: bool,
    ) -> PyResult<()> {
        let weights = Weights::read(weights)?;
        self.take(py, &weights, offset, strict)
    }

    /// Merges `other` into this reservoir (its stream draws the merge):
    /// the result has the law of one reservoir over both streams.
    /// `other` is left as it was.
    ///
    /// Raises:
    ///     MergeError: the two have different k.
    ///     OverlapError: the two took in a common global index.
    fn merge(&mut self, other: &PyReservoir) -> PyResult<()> {
        let (a, b) = (self.state.draws.draws(), other.state.draws.draws());
        if a != b {
            return Err(MergeError::new_err(format!(
                "reservoirs of k = {a} and k = {b} cannot merge"
            )));
        }
        let covered = self
            .state
            .covered
            .union(&other.state.covered)
            .map_err(|(a, b)| {
                OverlapError::new_err(format!("both reservoirs took in indices of [{a}, {b})"))
            })?;
        let State { draws, rng, .. } = &mut self.state;
        draws.merge(other.state.draws.clone(), rng);
        self.state.covered = covered;
        Ok(())
    }

    /// A copy, which continues with the same numbers.
    fn copy(&self) -> PyReservoir {
        self.clone()
    }

    fn __copy__(&self) -> PyReservoir {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyReservoir {
        self.clone()
    }

    /// The k selected global indices (int64, with repeats), in slot
    /// order; an empty array when no weight was positive.
    fn indices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(py, self.picks())
    }

    /// Each slot's `w_y / Σw` (float64); an empty array when no weight was
    /// positive.
    fn probabilities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let d = &self.state.draws;
        let count = d.samples().len();
        PyArray1::from_vec(py, (0..count).map(|k| d.sample_probability(k)).collect())
    }

    /// k, the number of draws.
    #[getter]
    fn k(&self) -> usize {
        self.state.draws.draws()
    }

    /// The seed of the reservoir's stream.
    #[getter]
    fn seed(&self) -> u64 {
        self.state.seed
    }

    /// The key of the reservoir's stream.
    #[getter]
    fn key(&self) -> u64 {
        self.state.key
    }

    /// Σw over the valid weights taken in (`inf` only past float64's range).
    #[getter]
    fn weight_sum(&self) -> f64 {
        self.state.draws.weight_sum()
    }

    /// ln Σw, finite whenever a weight was positive, even past float64's range.
    #[getter]
    fn log_weight_sum(&self) -> f64 {
        self.state.draws.log_weight_sum()
    }

    /// How many weights were taken in, invalid ones included.
    #[getter]
    fn candidates(&self) -> u64 {
        self.state.draws.candidates()
    }

    /// How many weights were NaN, negative or infinite (counted as 0).
    #[getter]
    fn invalid(&self) -> u64 {
        self.state.draws.invalid()
    }

    /// The global indices taken in, as sorted disjoint `(start, end)` ranges.
    #[getter]
    fn covered(&self) -> Vec<(u64, u64)> {
        self.state.covered.ranges().to_vec()
    }

    /// The state as bytes (postcard): the engine, its stream and the
    /// indices covered; `Reservoir.from_bytes` reads it back.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = postcard::to_allocvec(&self.state).expect("a state always serialises");
        PyBytes::new(py, &bytes)
    }

    /// The reservoir whose state `to_bytes` wrote, checked.
    ///
    /// Raises:
    ///     StateError: the bytes are not such a state.
    #[classmethod]
    fn from_bytes(_cls: &Bound<'_, PyType>, bytes: &[u8]) -> PyResult<PyReservoir> {
        PyReservoir::read(bytes)
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let restore = py.import("ris._ris")?.getattr("_reservoir_from_bytes")?;
        Ok((restore, (self.to_bytes(py),)))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, PyReservoir>>()
            .is_ok_and(|o| o.state == self.state)
    }

    fn __repr__(&self) -> String {
        format!(
            "Reservoir(k={}, seed={}, key={}, candidates={}, invalid={}, weight_sum={:e})",
            self.k(),
            self.state.seed,
            self.state.key,
            self.candidates(),
            self.invalid(),
            self.weight_sum()
        )
    }
}

/// Reads a pickled reservoir (the target of `Reservoir.__reduce__`).
#[pyfunction]
pub fn _reservoir_from_bytes(bytes: &[u8]) -> PyResult<PyReservoir> {
    PyReservoir::read(bytes)
}

/// k indices drawn with replacement from `weights`, index i with
/// probability `w_i / Σw`, in one pass, with O(k) memory and no copy of a
/// C-contiguous float64 or float32 array.
///
/// The draws come from the keyed stream of `(seed, key)`; the result is
/// `Reservoir(k, seed, key)` after `extend(weights, 0)`. NaN, negative and
/// infinite weights count as 0 (`strict=True` refuses them); use a
/// `Reservoir` to see how many there were.
///
/// Raises:
///     ParamError: k is 0 or above 2^31.
///     EmptyError: no weight is positive.
///     WeightError: strict=True and a weight is invalid.
///     ShapeError: the weights are not one-dimensional.
///
/// Example:
///     >>> import numpy as np, ris
///     >>> idx = ris.sample(np.array([0.0, 1.0, 3.0]), k=5, seed=7)
///     >>> idx.shape, bool(np.all(idx >= 1))
///     ((5,), True)
#[pyfunction]
#[pyo3(signature = (weights, k, seed, *, key = 0, strict = false))]
pub fn sample<'py>(
    py: Python<'py>,
    weights: &Bound<'py, PyAny>,
    k: usize,
    seed: u64,
    key: u64,
    strict: bool,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let weights = Weights::read(weights)?;
    let mut r = PyReservoir::create(k, seed, key)?;
    r.take(py, &weights, 0, strict)?;
    let picks = r.picks();
    if picks.is_empty() {
        return Err(EmptyError::new_err(format!(
            "no positive weight among {} ({} invalid)",
            r.candidates(),
            r.invalid()
        )));
    }
    Ok(PyArray1::from_vec(py, picks))
}
