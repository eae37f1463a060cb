"""Exact weighted sampling with replacement and RIS estimates, from NumPy.

The compiled core (``ris._ris``) is the Rust library ``ris-reservoir``:

- :func:`sample`: k indices with replacement, index i with probability
  ``w_i / sum(w)``, in one pass over a NumPy array, O(k) memory, no copy of
  a contiguous float64 or float32 array.
- :class:`Reservoir`: the same over a stream of chunks at global offsets,
  with ``merge`` (exact: the law of one reservoir over both streams) and
  pickling.
- :func:`uniforms`: the library's keyed streams, so that a part's result
  depends on its key and not on which worker ran it.
- :func:`estimate` and :class:`Summary`: RIS estimates over vectorised
  callables, each estimate on the keyed stream of its index.
- :mod:`ris.dask`: ``sample`` over a Dask array or bag and ``estimate``
  split into keyed tasks, merged in Dask's tree reduction.

NaN, negative and infinite weights count as 0 and in ``invalid`` (the
library's policy); ``strict=True`` raises :class:`WeightError` instead.
Every error is a :class:`RisError` (a ``ValueError``).
"""

from ._ris import (
    EmptyError,
    MergeError,
    OverlapError,
    ParamError,
    Reservoir,
    RisError,
    ShapeError,
    StateError,
    Summary,
    WeightError,
    estimate,
    sample,
    uniforms,
)

__all__ = [
    "EmptyError",
    "MergeError",
    "OverlapError",
    "ParamError",
    "Reservoir",
    "RisError",
    "ShapeError",
    "StateError",
    "Summary",
    "WeightError",
    "estimate",
    "sample",
    "uniforms",
]
