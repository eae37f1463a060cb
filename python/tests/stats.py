"""The chi-square test and its power, shared by the Python tests.

Every law check fails at p < ``ALPHA`` = 1e-6, as in the Rust tests
(``tests/common``); each test module states how many checks it runs, so
that the Bonferroni bound on a false alarm anywhere in it is that number
times ``ALPHA``.
"""

import numpy as np
from scipy import stats

#: The false-alarm rate of one chi-square check.
ALPHA = 1e-6


def law(weights) -> np.ndarray:
    """``w_i / sum(w)`` with the invalid weights (NaN, negative, infinite) as 0."""
    w = np.asarray(weights, dtype=np.float64)
    w = np.where(np.isfinite(w) & (w >= 0), w, 0.0)
    return w / w.sum()


def chi_square_p(indices, probabilities) -> float:
    """The p-value of Pearson's chi-square test of the sampled indices
    against ``probabilities``, over the cells of positive probability
    (each must expect at least 5); any index of probability 0 gives 0."""
    p = np.asarray(probabilities)
    counts = np.bincount(np.asarray(indices), minlength=len(p))
    if counts[p == 0].any():
        return 0.0
    positive = p > 0
    expected = p[positive] * len(indices)
    assert expected.min() >= 5, "a cell expects fewer than 5"
    return float(stats.chisquare(counts[positive], expected).pvalue)


def chi_square_power(df: int, trials: int, distance: float) -> float:
    """The power at ``ALPHA`` against a law at total-variation distance
    ``distance``: the noncentrality is at least ``4 · trials · distance²``
    (since (Σ|d|)² ≤ Σ d²/p), and the power is the noncentral chi-square's
    tail beyond the critical value."""
    critical = stats.chi2.isf(ALPHA, df)
    return float(stats.ncx2.sf(critical, df, 4 * trials * distance**2))
