"""The booklet's integral, shared by the estimate tests:
∫₀² x² sin x dx = 4 sin 2 − 2 cos 2 − 2, with the source p(x) = x/2
(x = 2√u) and the target g(x) = x sin x."""

import numpy as np

#: ∫₀² x² sin x dx.
EXACT = 4 * np.sin(2) - 2 * np.cos(2) - 2


def source(u):
    """x = 2 sqrt(u) has density p(x) = x/2 on [0, 2]."""
    x = 2.0 * np.sqrt(u[:, 0])
    return x, x / 2.0


def target(x):
    return x * np.sin(x)


def integrand(x):
    return x * x * np.sin(x)
