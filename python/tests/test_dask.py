"""``ris.dask`` on a ``distributed.LocalCluster`` of worker processes,
started and stopped here: the merged law, the same result for any
partitioning and any number of workers, and a worker killed mid-run.

Law checks (chi-square at 1e-6 each, ``stats.ALPHA``): the merged sample
of an array and of a bag, 2 checks, and one z-test of the RIS estimate
at |z| < 4.89 (1e-6): a Bonferroni bound of 3e-6 for the module. With
``DRAWS`` = 100 000 draws over the 37 cells of positive weight, a law at
total-variation distance 0.02 is detected with power above 0.99
(``test_power``, computed).
"""

import os
import signal
import sys
import time

import cloudpickle
import dask
import dask.array as da
import dask.bag as db
import numpy as np
import pytest
from distributed import Client, LocalCluster

import ris
import ris.dask as rd
import book
from book import EXACT, integrand, source, target
from stats import ALPHA, chi_square_p, chi_square_power, law

# The workers unpickle this module's functions by value (they cannot
# import a test module).
cloudpickle.register_pickle_by_value(sys.modules[__name__])
cloudpickle.register_pickle_by_value(book)

DRAWS = 100_000

#: 40 weights with a zero, a NaN and a negative one, in blocks of 7.
WEIGHTS = np.concatenate([np.linspace(0.5, 4.0, 37), [0.0, np.nan, -1.0]])[
    np.random.default_rng(0).permutation(40)
]


def cluster(workers: int) -> LocalCluster:
    """A cluster of ``workers`` processes with one thread each, on localhost."""
    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        host="127.0.0.1",
        silence_logs=40,
    )


@pytest.fixture(scope="module")
def two():
    with cluster(2) as c, Client(c) as client:
        yield client


def test_power():
    """The power stated in the module's doc, computed (36 degrees of freedom)."""
    assert chi_square_power(36, DRAWS, 0.02) > 0.99


def test_merged_sample_has_the_law(two):
    """A Dask array in blocks of 7 and a bag of 6 partitions: the block
    reservoirs merged in the tree reduction draw ``w_i / sum(w)``."""
    x = da.from_array(WEIGHTS, chunks=11)
    idx = rd.sample(x, DRAWS, seed=1, block=7, split_every=3)
    assert chi_square_p(idx, law(WEIGHTS)) > ALPHA
    bag = db.from_sequence(WEIGHTS.tolist(), npartitions=6)
    idx = rd.sample(bag, DRAWS, seed=2, block=7, split_every=2)
    assert chi_square_p(idx, law(WEIGHTS)) > ALPHA


#: Weights for the reproducibility tests: 200 000 of them, in blocks of 2^14.
BIG = np.random.default_rng(5).random(200_000) ** 3
BLOCK = 1 << 14


def big_sample(x):
    return rd.reservoir(x, 500, seed=7, block=BLOCK, split_every=4).compute()


def test_same_result_for_any_partitioning_and_workers(two):
    """The merged reservoir is the same, bit for bit, for arrays chunked
    three ways and a bag, on 2 workers, 3 workers and the synchronous
    scheduler in this process."""
    inputs = [
        da.from_array(BIG, chunks=BLOCK),
        da.from_array(BIG, chunks=12_345),
        da.from_array(BIG, chunks=100_000),
        db.from_sequence(BIG.tolist(), npartitions=7),
    ]
    reference = big_sample(inputs[0])
    assert reference.covered == [(0, len(BIG))] and reference.candidates == len(BIG)
    for x in inputs:
        assert big_sample(x) == reference
    with cluster(3) as c, Client(c):
        for x in inputs[:2]:
            assert big_sample(x) == reference
    with dask.config.set(scheduler="sync"):
        assert big_sample(inputs[1]) == reference
    assert rd.reservoir(inputs[0], 500, seed=8, block=BLOCK).compute() != reference


def slow(block):
    """The identity, after 0.25 s: tasks long enough to kill a worker
    among them."""
    time.sleep(0.25)
    return block


def test_a_killed_worker_changes_nothing(two):
    """A worker process killed (SIGKILL) while the run is in flight: Dask
    reruns its tasks on the restarted worker, and the merged reservoir is
    bit-identical to an undisturbed run, with every index taken in once."""
    x = da.from_array(BIG, chunks=BLOCK).map_blocks(slow, dtype=np.float64)
    with dask.config.set(scheduler="sync"):
        undisturbed = big_sample(da.from_array(BIG, chunks=BLOCK))
    future = two.compute(rd.reservoir(x, 500, seed=7, block=BLOCK, split_every=4))
    # Wait until some blocks are done and held by a worker, then kill it.
    deadline = time.time() + 30
    while not any(two.has_what().values()):
        assert time.time() < deadline, "no task finished"
        time.sleep(0.05)
    holder = max(two.has_what().items(), key=lambda kv: len(kv[1]))[0]
    pid = two.run(os.getpid, workers=[holder])[holder]
    assert not future.done()
    # The blocks it holds are still needed by merges to come: lost with it,
    # they are computed again.
    os.kill(pid, signal.SIGKILL)
    result = future.result(timeout=120)
    assert result == undisturbed
    assert result.covered == [(0, len(BIG))] and result.candidates == len(BIG)
    # The killed process is gone (its nanny started another).
    assert pid not in two.run(os.getpid).values()


def test_estimate_in_keyed_tasks(two):
    """N = 20 000 estimates in tasks of 1 500: unbiased (|z| < 4.89), the
    same summary on 2 workers and in this process, and the same estimates
    (mean to rounding) as one call of ``ris.estimate``."""
    job = rd.estimate(source, target, integrand, candidates=8, estimates=20_000, seed=3,
                      draws=2, per_task=1500, split_every=3)
    s = job.compute()
    assert s.keys == [(0, 20_000)] and s.estimates == 20_000
    assert s.deviation(EXACT) < 4.89
    with dask.config.set(scheduler="sync"):
        assert job.compute() == s
    one = ris.estimate(source, target, integrand, candidates=8, estimates=20_000, seed=3, draws=2)
    assert s.mean == pytest.approx(one.mean, rel=1e-12)
    assert s.variance == pytest.approx(one.variance, rel=1e-9)


def test_errors_are_typed(two):
    """No positive weight (an empty array, a bag of NaN and zeros) raises
    EmptyError; a block of 0, split_every of 1 or k of 0 ParamError;
    weights that are not 1-D ShapeError; another type TypeError."""
    with pytest.raises(ris.EmptyError):
        rd.sample(da.zeros(0, chunks=1), 3, seed=1)
    with pytest.raises(ris.EmptyError):
        rd.sample(db.from_sequence([0.0, float("nan"), -1.0], npartitions=2), 3, seed=1)
    x = da.ones(10, chunks=5)
    for bad in (dict(block=0), dict(split_every=1)):
        with pytest.raises(ris.ParamError):
            rd.sample(x, 3, seed=1, **bad)
    with pytest.raises(ris.ParamError):
        rd.sample(x, 0, seed=1)
    with pytest.raises(ris.ShapeError):
        rd.sample(da.ones((2, 2)), 3, seed=1)
    with pytest.raises(TypeError):
        rd.sample(np.ones(3), 3, seed=1)
