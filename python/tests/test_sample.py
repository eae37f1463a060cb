"""``ris.sample`` and ``ris.Reservoir``: the law, the policy for invalid
weights, chunks at offsets, merges, pickling and the typed errors.

Law checks (chi-square, false-alarm rate 1e-6 each, ``stats.ALPHA``):
float64 in one array, float32, and chunks merged across pickling, 3 in
all, so the Bonferroni bound on a false alarm in this module is 3e-6. With
``DRAWS`` = 200 000 i.i.d. draws over 9 cells of positive weight, a law at
total-variation distance 0.01 is detected with power above 0.99
(``test_power``, computed).
"""

import copy
import pickle

import numpy as np
import pytest

import ris
from stats import ALPHA, chi_square_p, chi_square_power, law

#: Draws of each law check: the k draws of one reservoir are independent
#: given the weights, so one reservoir is one sample of DRAWS draws.
DRAWS = 200_000

#: Uneven weights, with a zero, a NaN, a negative and an infinite one
#: (weight 0: never drawn, counted as invalid).
WEIGHTS = np.array([0.5, 3.0, 0.0, 1.25, np.nan, 6.0, 2.0, -1.0, 0.75, 2.5, np.inf, 1.0, 4.0])


def test_power():
    """The power stated in the module's doc, computed (8 degrees of freedom)."""
    assert chi_square_power(8, DRAWS, 0.01) > 0.99


def test_sample_has_the_law():
    """``sample`` over a float64 array draws index i with probability
    ``w_i / sum(w)``, invalid weights as 0."""
    idx = ris.sample(WEIGHTS, DRAWS, seed=1)
    assert idx.dtype == np.int64 and idx.shape == (DRAWS,)
    assert chi_square_p(idx, law(WEIGHTS)) > ALPHA


def test_sample_of_float32_has_the_law():
    """A float32 array is read as float32 (widened exactly): the law of its values."""
    w32 = WEIGHTS.astype(np.float32)
    idx = ris.sample(w32, DRAWS, seed=2)
    assert chi_square_p(idx, law(w32.astype(np.float64))) > ALPHA


def test_chunks_merged_across_pickling_have_the_law():
    """Reservoirs over chunks at their offsets (on different keys), each
    pickled and read back, merged in a seeded random order, have the law
    of the whole array."""
    rng = np.random.default_rng(3)
    cuts = [0, 2, 3, 7, 7, 11, len(WEIGHTS)]
    parts = []
    for key, (a, b) in enumerate(zip(cuts, cuts[1:])):
        r = ris.Reservoir(DRAWS, seed=4, key=key)
        r.extend(WEIGHTS[a:b], offset=a)
        parts.append(pickle.loads(pickle.dumps(r)))
    while len(parts) > 1:
        i, j = sorted(rng.choice(len(parts), 2, replace=False))
        right = parts.pop(j)
        parts[i].merge(right)
        parts[i] = pickle.loads(pickle.dumps(parts[i]))
    r = parts[0]
    assert (r.candidates, r.invalid, r.covered) == (len(WEIGHTS), 3, [(0, len(WEIGHTS))])
    assert chi_square_p(r.indices(), law(WEIGHTS)) > ALPHA


def test_invalid_weights_are_counted_or_refused():
    """NaN, negative and infinite weights count as 0 and in ``invalid``;
    with strict=True they raise WeightError naming the global index, and
    the reservoir is left unchanged."""
    r = ris.Reservoir(8, seed=5)
    r.extend(WEIGHTS)
    assert (r.candidates, r.invalid) == (13, 3)
    assert r.weight_sum == 21.0
    s = ris.Reservoir(8, seed=5)
    before = s.to_bytes()
    with pytest.raises(ris.WeightError, match="index 104"):
        s.extend(WEIGHTS, 100, strict=True)
    assert s.to_bytes() == before
    with pytest.raises(ris.WeightError):
        ris.sample(WEIGHTS, 3, seed=1, strict=True)


def test_errors_are_typed():
    """Each bad input raises its own RisError subclass (a ValueError)."""
    with pytest.raises(ris.ParamError):
        ris.Reservoir(0, seed=1)
    with pytest.raises(ris.ParamError):
        ris.sample(np.ones(3), 0, seed=1)
    with pytest.raises(ris.EmptyError):
        ris.sample(np.array([0.0, np.nan, -2.0]), 3, seed=1)
    with pytest.raises(ris.ShapeError):
        ris.sample(np.ones((2, 2)), 3, seed=1)
    r = ris.Reservoir(4, seed=1)
    r.extend(np.ones(10), offset=5)
    with pytest.raises(ris.OverlapError):
        r.extend(np.ones(2), offset=14)
    other = ris.Reservoir(4, seed=1, key=1)
    other.extend(np.ones(3), offset=0)
    other.extend(np.ones(3), offset=14)
    with pytest.raises(ris.OverlapError):
        r.merge(other)
    assert r.covered == [(5, 15)]
    with pytest.raises(ris.MergeError):
        r.merge(ris.Reservoir(5, seed=1))
    with pytest.raises(ris.ParamError):
        r.extend(np.ones(2), offset=2**63 - 1)
    with pytest.raises(ris.StateError):
        ris.Reservoir.from_bytes(r.to_bytes()[:-3])
    assert issubclass(ris.RisError, ValueError)
    for e in (ris.ParamError, ris.WeightError, ris.EmptyError, ris.OverlapError,
              ris.MergeError, ris.StateError, ris.ShapeError):
        assert issubclass(e, ris.RisError)


def test_a_state_that_lies_is_refused():
    """A stored state whose covered indices do not match its candidate
    count (a chunk counted twice, or lost) is refused on reading."""
    r = ris.Reservoir(2, seed=1)
    r.extend(np.ones(300), offset=0)
    b = bytearray(r.to_bytes())
    # The covered range (0, 300) is stored last, as two varints: 0 and 300
    # (0xac 0x02). Make it (0, 301): one index claimed but never taken in.
    assert b[-2:] == bytes([0xAC, 0x02])
    b[-2] = 0xAD
    with pytest.raises(ris.StateError, match="candidates differ"):
        ris.Reservoir.from_bytes(bytes(b))


def test_pickled_and_copied_reservoirs_continue_the_same():
    """A reservoir pickled, copied or read from bytes is equal to the
    original and continues with the same numbers."""
    r = ris.Reservoir(16, seed=9, key=3)
    r.extend(np.linspace(0, 1, 1000), offset=0)
    for twin in (pickle.loads(pickle.dumps(r)), copy.deepcopy(r), r.copy(),
                 ris.Reservoir.from_bytes(r.to_bytes())):
        assert twin == r
        more = np.linspace(2, 0, 777, dtype=np.float32)
        twin.extend(more, offset=1000)
        again = r.copy()
        again.extend(more, offset=1000)
        assert twin == again
        assert np.array_equal(twin.indices(), again.indices())


def test_keys_and_seeds_decide_the_draws():
    """The draws depend on (seed, key) only: the same pair gives the same
    indices, another key or seed other ones; ``uniforms`` is the same
    keyed stream for every call."""
    w = np.random.default_rng(0).random(10_000)
    a = ris.sample(w, 50, seed=1, key=2)
    assert np.array_equal(a, ris.sample(w, 50, seed=1, key=2))
    assert not np.array_equal(a, ris.sample(w, 50, seed=1, key=3))
    assert not np.array_equal(a, ris.sample(w, 50, seed=2, key=2))
    u = ris.uniforms(1, 2, 1000)
    assert np.array_equal(u, ris.uniforms(1, 2, 1000))
    assert ((u >= 0) & (u < 1)).all() and not np.array_equal(u, ris.uniforms(1, 3, 1000))


def test_other_inputs_are_converted_once():
    """A strided view, an integer array and a list give the draws of their
    float64 contiguous copy."""
    w = np.random.default_rng(1).random(2000)
    view = w[::2]
    assert np.array_equal(ris.sample(view, 20, seed=4), ris.sample(view.copy(), 20, seed=4))
    ints = np.arange(100)
    assert np.array_equal(ris.sample(ints, 20, seed=4), ris.sample(ints.astype(float), 20, seed=4))
    assert np.array_equal(ris.sample([1, 2, 3], 5, seed=4), ris.sample(np.array([1.0, 2, 3]), 5, seed=4))
