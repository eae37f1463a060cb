"""``ris.estimate`` and ``ris.Summary``: unbiased estimates, keyed
estimates that do not depend on the batch, merges, pickling, the policy
for invalid weights and the typed errors.

Statistical checks: two z-tests of a mean against the exact integral at
|z| < 4.89 (two-sided false-alarm rate 1e-6 each, the normal quantile of
1 − 5e-7), so the Bonferroni bound in this module is 2e-6. At N = 40 000
estimates the standard error is about 0.004, so a bias of 0.04 (1.6% of
the integral) is a shift of about 10 standard errors and detected with
power above 0.9999.
"""

import pickle

import numpy as np
import pytest

import ris
from book import EXACT, integrand, source, target

#: |z| bound of a two-sided test at 1e-6.
Z = 4.89

def run(**kw):
    args = dict(candidates=8, estimates=40_000, seed=1, draws=2)
    args.update(kw)
    return ris.estimate(source, target, integrand, **args)


def test_the_mean_is_unbiased():
    """The mean of N = 40 000 estimates (M = 8, K = 2) lies within 4.89
    standard errors of the integral."""
    s = run()
    assert (s.estimates, s.candidates, s.draws, s.invalid) == (40_000, 8, 2, 0)
    assert s.deviation(EXACT) < Z


def test_estimates_do_not_depend_on_the_batch():
    """Estimate e runs on the keyed stream (seed, e): any batch size gives
    the same summary bit for bit."""
    a = run(estimates=3000)
    assert a == run(estimates=3000, batch=7)
    assert a == run(estimates=3000, batch=1)
    assert a != run(estimates=3000, seed=2)


def test_summaries_merge_over_keys():
    """Summaries of [0, 1000) and [1000, 3000) merge into the summary of
    [0, 3000): the same count and keys, mean and variance to rounding."""
    whole = run(estimates=3000)
    left, right = run(estimates=1000), run(estimates=2000, first=1000)
    left.merge(right)
    assert left.keys == whole.keys == [(0, 3000)]
    assert left.estimates == whole.estimates
    assert left.mean == pytest.approx(whole.mean, rel=1e-12)
    assert left.variance == pytest.approx(whole.variance, rel=1e-9)
    with pytest.raises(ris.OverlapError):
        left.merge(run(estimates=10, first=2990))
    with pytest.raises(ris.MergeError):
        left.merge(run(estimates=10, first=5000, candidates=4))
    back = pickle.loads(pickle.dumps(left))
    assert back == left and back.mean == left.mean


def test_invalid_weights_count_as_zero():
    """A density of 0 (or a negative target) makes the candidate's weight
    invalid: it counts in ``invalid`` and is never selected, and the
    estimate over the rest is still unbiased for its integral."""
    def half_source(u):
        x, p = source(u)
        # Candidates with u < 0.25 (x < 1) get density 0: invalid.
        return x, np.where(x < 1.0, 0.0, p)

    s = ris.estimate(half_source, target, lambda x: np.where(x < 1.0, np.nan, integrand(x)),
                     candidates=8, estimates=40_000, seed=3)
    assert 0.2 < s.invalid / (8 * 40_000) < 0.3
    # Selected candidates all have x >= 1 (the integrand is NaN below), and
    # invalid weights as 0 make it RIS with the target g · 1[x ≥ 1], so
    # it estimates ∫₁² x² sin x dx = (4 sin 2 − 2 cos 2) − (2 sin 1 + cos 1).
    exact = (4 * np.sin(2) - 2 * np.cos(2)) - (2 * np.sin(1) + np.cos(1))
    assert np.isfinite(s.mean)
    assert s.deviation(exact) < Z


def test_callable_errors_are_typed():
    """A source or target returning the wrong shape raises ShapeError; an
    exception inside a callable reaches the caller as it is; M, N or K of
    0 raises ParamError."""
    with pytest.raises(ris.ShapeError, match="tuple"):
        ris.estimate(lambda u: u[:, 0], target, integrand, candidates=4, estimates=3, seed=1)
    with pytest.raises(ris.ShapeError, match="target"):
        ris.estimate(source, lambda x: x[:-1], integrand, candidates=4, estimates=3, seed=1)
    with pytest.raises(ZeroDivisionError):
        ris.estimate(source, lambda x: 1 / 0, integrand, candidates=4, estimates=3, seed=1)
    for bad in (dict(candidates=0), dict(estimates=0), dict(draws=0), dict(batch=0)):
        with pytest.raises(ris.ParamError):
            run(**bad)
