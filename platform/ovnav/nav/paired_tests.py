"""Significance tests for two policies evaluated on the same episodes, and for two recipes over training runs.

    p = mcnemar_exact(only_a=6, only_b=4, alternative="greater")   # 0.377: does A succeed more often?
    p = paired_t(spl_a, spl_b)                                       # two-sided paired t-test
    p = unpaired_t(sr_per_run_a, sr_per_run_b, "greater")          # do A's runs score higher than B's?

McNemar's exact test looks only at the discordant episodes (solved by one policy and not the other):
under the null each is equally likely to favour either, so ``only_a`` ~ Binomial(only_a + only_b, 1/2).
"""

import math
import warnings

import numpy as np

ALTERNATIVES = ("two-sided", "greater", "less")
"""``greater``: A's successes (or values) exceed B's; ``less`` the reverse."""


def _check(alternative: str) -> None:
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative {alternative!r}: choose one of {', '.join(ALTERNATIVES)}")


def mcnemar_exact(only_a: int, only_b: int, alternative: str = "greater") -> float:
    """Exact McNemar p-value from the discordant counts; 1.0 when there are none."""
    from scipy.stats import binomtest

    _check(alternative)
    if only_a < 0 or only_b < 0:
        raise ValueError(f"discordant counts must be >= 0, got {only_a} and {only_b}")
    if only_a + only_b == 0:
        return 1.0
    return float(binomtest(only_a, only_a + only_b, 0.5, alternative=alternative).pvalue)


def paired_t(a, b, alternative: str = "two-sided") -> float:
    """Paired t-test p-value of (N,) values ``a`` against ``b``; NaN when it is undefined (fewer than
    two pairs, or every difference the same)."""
    from scipy.stats import ttest_rel

    _check(alternative)
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError(f"paired values need equal 1-D shapes, got {a.shape} and {b.shape}")
    diff = a - b
    if diff.size < 2 or np.allclose(diff, diff[0]):
        return math.nan
    return float(ttest_rel(a, b, alternative=alternative).pvalue)


def unpaired_t(a, b, alternative: str = "two-sided") -> float:
    """Student's unpaired t-test p-value of values ``a`` against ``b`` (one per training run, say); NaN when it
    is undefined (fewer than two values on a side, or no variance in either). One side of identical values is
    fine: the pooled variance comes from the other (scipy's precision warning about it is silenced)."""
    from scipy.stats import ttest_ind

    _check(alternative)
    a, b = np.asarray(a, np.float64).ravel(), np.asarray(b, np.float64).ravel()
    if a.size < 2 or b.size < 2 or (np.ptp(a) == 0 and np.ptp(b) == 0):
        return math.nan
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Precision loss occurred", RuntimeWarning)
        return float(ttest_ind(a, b, alternative=alternative).pvalue)
