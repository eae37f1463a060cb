"""Weighted sampling and RIS estimates on Dask, merged in its tree reduction.

``sample`` and ``reservoir`` cut the weights (a 1-D Dask array, or a Dask
bag of numbers) into canonical blocks of ``block`` weights at global
offsets ``0, block, 2 block, ...``; block ``b`` is taken in by a
:class:`ris.Reservoir` on the keyed stream ``(seed, b)``, and the block
reservoirs are merged in ``dask.bag``'s tree reduction (``split_every`` at
a time, in block order). The blocks, their keys and the tree depend only
on the number of weights, ``block`` and ``split_every``: the result is the
same, bit for bit, for any partitioning of the input and any number of
workers, and a task that Dask retries after a lost worker computes the
same bytes again.

``estimate`` splits N RIS estimates into tasks of ``per_task`` estimates;
estimate ``e`` runs on the keyed stream ``(seed, e)``, so it is the same
whatever task or worker computes it, and the task summaries merge in the
same tree reduction.

Needs ``dask[array]`` and ``distributed`` (``pip install ./python[dask]``).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterable, Union

import dask
import dask.array as da
import dask.bag as db
import numpy as np

from ._ris import EmptyError, ParamError, Reservoir, RisError, ShapeError, Summary
from ._ris import estimate as _estimate

#: The default block: 2^22 weights (32 MiB of float64) per task.
BLOCK = 1 << 22

Merged = Union[Reservoir, Summary]


def _merge(parts: Iterable[Merged]) -> Merged:
    """The merge of ``parts`` in order, into a copy of the first (Dask
    may hold the inputs elsewhere: they are never changed)."""
    it = iter(parts)
    acc = next(it).copy()
    for part in it:
        acc.merge(part)
    return acc


def _block(chunk: np.ndarray, offset: int, k: int, seed: int, key: int, strict: bool) -> list:
    """One block's reservoir, as a bag partition of one element."""
    r = Reservoir(k, seed, key)
    r.extend(chunk, offset, strict=strict)
    return [r]


def _as_array(weights: Any) -> da.Array:
    """A 1-D float Dask array of the weights: an array as it is, a bag of
    numbers by partition (their lengths computed first)."""
    if isinstance(weights, da.Array):
        if weights.ndim != 1:
            raise ShapeError(f"weights must be one-dimensional, got {weights.ndim} dimensions")
        if weights.dtype not in (np.float64, np.float32):
            weights = weights.astype(np.float64)
        return weights
    if isinstance(weights, db.Bag):
        parts = weights.map_partitions(lambda p: np.asarray(list(p), dtype=np.float64))
        lengths = parts.map_partitions(lambda a: [len(a)]).compute()
        arrays = [
            da.from_delayed(d, shape=(n,), dtype=np.float64)
            for d, n in zip(parts.to_delayed(), lengths)
        ]
        if not arrays:
            return da.zeros(0, dtype=np.float64, chunks=1)
        return da.concatenate(arrays)
    raise TypeError(f"weights must be a dask.array.Array or a dask.bag.Bag, not {type(weights).__name__}")


def reservoir(
    weights: Any,
    k: int,
    seed: int,
    *,
    block: int = BLOCK,
    split_every: int = 8,
    strict: bool = False,
) -> db.Item:
    """The merged :class:`ris.Reservoir` of ``weights``, lazily (a
    ``dask.bag.Item``: ``.compute()`` it).

    Raises:
        ParamError: at once, for k or block below 1 or split_every below 2,
            or weights of unknown length.
        ShapeError, TypeError: at once, for weights that are not 1-D or
            not a Dask array or bag.
        The errors of :meth:`ris.Reservoir.extend`, on compute.
    """
    if block < 1 or split_every < 2:
        raise ParamError("block must be at least 1 and split_every at least 2")
    if k < 1:
        raise ParamError(f"k must be at least 1, got {k}")
    x = _as_array(weights)
    n = x.shape[0]
    if math.isnan(n):
        raise ParamError("the weights' length must be known (compute_chunk_sizes())")
    if n == 0:
        # No block: the empty reservoir of key 0.
        parts = [dask.delayed(_block, pure=True)(np.zeros(0), 0, k, seed, 0, strict)]
    else:
        blocks = (block,) * (n // block) + ((n % block,) if n % block else ())
        if x.chunks[0] != blocks:
            x = x.rechunk((blocks,))
        parts = [
            dask.delayed(_block, pure=True)(d, b * block, k, seed, b, strict)
            for b, d in enumerate(x.to_delayed().ravel())
        ]
    return db.from_delayed(parts).reduction(_merge, _merge, split_every=split_every)


def sample(weights: Any, k: int, seed: int, **options: Any) -> np.ndarray:
    """k indices drawn with replacement from a Dask array or bag of
    weights, index i with probability ``w_i / sum(w)``, computed on the
    current Dask scheduler (a ``distributed.Client`` if one is active);
    ``options`` are those of :func:`reservoir` (``block``,
    ``split_every``, ``strict``).

    The merged reservoir is checked to cover every index exactly once.

    Raises:
        EmptyError: no weight is positive.
        WeightError: strict=True and a weight is invalid.
        ParamError: k, block or split_every out of range.
    """
    r = reservoir(weights, k, seed, **options).compute()
    n = r.candidates
    if r.covered != ([(0, n)] if n else []):
        raise RisError(f"the merged reservoir covers {r.covered}, not [0, {n})")
    indices = r.indices()
    if len(indices) == 0:
        raise EmptyError(f"no positive weight among {n} ({r.invalid} invalid)")
    return indices


def _estimate_part(source, target, integrand, first, count, candidates, draws, dims, seed) -> list:
    """One task's summary, as a bag partition of one element."""
    s = _estimate(
        source,
        target,
        integrand,
        candidates=candidates,
        estimates=count,
        seed=seed,
        draws=draws,
        first=first,
        dims=dims,
    )
    return [s]


def estimate(
    source: Callable,
    target: Callable,
    integrand: Callable,
    *,
    candidates: int,
    estimates: int,
    seed: int,
    draws: int = 1,
    dims: int = 1,
    per_task: int = 4096,
    split_every: int = 8,
) -> db.Item:
    """N RIS estimates (as :func:`ris.estimate`) in tasks of ``per_task``
    keyed estimates, their summaries merged in Dask's tree reduction;
    lazily (``.compute()`` it). The callables must be picklable (Dask uses
    cloudpickle: lambdas are fine).

    Raises:
        ParamError: estimates, per_task below 1 or split_every below 2 (at
            once); the errors of :func:`ris.estimate` (on compute).
    """
    if estimates < 1 or per_task < 1 or split_every < 2:
        raise ParamError("estimates and per_task must be at least 1, split_every at least 2")
    parts = [
        dask.delayed(_estimate_part, pure=True)(
            source, target, integrand, first, min(per_task, estimates - first), candidates, draws, dims, seed
        )
        for first in range(0, estimates, per_task)
    ]
    return db.from_delayed(parts).reduction(_merge, _merge, split_every=split_every)
