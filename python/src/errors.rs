//! The typed Python exceptions, all subclasses of `ris.RisError`, itself
//! a `ValueError`.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;

create_exception!(
    ris,
    RisError,
    PyValueError,
    "The base of every error of ris (a ValueError)."
);
create_exception!(
    ris,
    ParamError,
    RisError,
    "A parameter out of range: k, M or N of 0, a batch of 0, too many dimensions."
);
create_exception!(
    ris,
    WeightError,
    RisError,
    "A NaN, negative or infinite weight, with strict=True (otherwise it counts as 0 and in `invalid`)."
);
create_exception!(
    ris,
    EmptyError,
    RisError,
    "No positive weight: nothing to sample."
);
create_exception!(
    ris,
    OverlapError,
    RisError,
    "A chunk or a merge would take in a global index twice."
);
create_exception!(
    ris,
    MergeError,
    RisError,
    "Two reservoirs (or summaries) that cannot merge: different k, or different M and K."
);
create_exception!(
    ris,
    StateError,
    RisError,
    "Bytes that are not a state the library could have made."
);
create_exception!(
    ris,
    ShapeError,
    RisError,
    "An array of the wrong shape: weights not 1-D, or a callable's output of the wrong length."
);
