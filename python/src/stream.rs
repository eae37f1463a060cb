//! `ris.uniforms`: the library's keyed streams, from Python.

use numpy::PyArray1;
use pyo3::prelude::*;
use rand::RngExt;
use rand_xoshiro::Xoshiro256PlusPlus;
use ris::stream::keyed;

/// `n` uniforms in [0, 1) from `rng` (53 random bits each).
pub fn fill(rng: &mut Xoshiro256PlusPlus, out: &mut Vec<f64>, n: usize) {
    out.extend((0..n).map(|_| rng.random::<f64>()));
}

/// `n` uniforms in [0, 1) (float64) from the library's keyed stream of
/// `(seed, key)`: the same numbers for the same pair on every machine and
/// worker, independent of every other key. The stream is
/// `ris::stream::keyed` (xoshiro256++ seeded by a SplitMix64 hash of the
/// pair).
///
/// Example:
///     >>> import ris
///     >>> a = ris.uniforms(seed=3, key=10, n=4)
///     >>> bool((a == ris.uniforms(3, 10, 4)).all()), bool((a != ris.uniforms(3, 11, 4)).all())
///     (True, True)
#[pyfunction]
pub fn uniforms(py: Python<'_>, seed: u64, key: u64, n: usize) -> Bound<'_, PyArray1<f64>> {
    let mut out = Vec::with_capacity(n);
    fill(&mut keyed(seed, key), &mut out, n);
    PyArray1::from_vec(py, out)
}
