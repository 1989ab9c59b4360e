"""How sure a difference is: standard errors and paired tests for repeated random train/test splits.

The 25 seeded 70/30 splits overlap (every capture is in about 30 % of the test sides), so the
scores of two splits are correlated and the plain standard error ``s / sqrt(J)`` understates the
uncertainty of their mean. Nadeau and Bengio (2003, "Inference for the generalization error",
Machine Learning 52) correct the variance of the mean of J such scores to
``(1/J + n_test/n_train) s^2``; the corrected resampled t-test uses it with J - 1 degrees of
freedom. Across affordances (different label columns, so no shared split structure) the mean
differences are compared with the Wilcoxon signed-rank test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["TestResult", "standard_error", "corrected_standard_error", "corrected_resampled_ttest",
           "wilcoxon_signed_rank", "verdict"]


@dataclass(frozen=True)
class TestResult:
    """A paired comparison of A against B: mean difference A - B, its standard error, statistic, p."""

    mean_difference: float
    standard_error: float
    statistic: float
    p_value: float
    n: int

    def significant(self, alpha: float) -> bool:
        return bool(np.isfinite(self.p_value) and self.p_value < alpha)


def _finite(values) -> np.ndarray:
    values = np.asarray(values, dtype=np.float64).ravel()
    return values[np.isfinite(values)]


def standard_error(values) -> float:
    """The plain standard error of the mean, ``s / sqrt(n)`` (sample std, ddof = 1); NaN below 2 values."""
    values = _finite(values)
    if len(values) < 2:
        return float("nan")
    return float(values.std(ddof=1) / np.sqrt(len(values)))


def corrected_standard_error(values, test_train_ratio: float) -> float:
    """Nadeau and Bengio's standard error of the mean of J resampled-split scores:
    ``sqrt((1/J + n_test/n_train) s^2)``; NaN below 2 values."""
    values = _finite(values)
    if len(values) < 2:
        return float("nan")
    if not test_train_ratio >= 0:
        raise ValueError(f"test/train ratio must be non-negative, got {test_train_ratio}")
    return float(np.sqrt((1.0 / len(values) + test_train_ratio) * values.var(ddof=1)))


def _paired_differences(a, b, what: str) -> np.ndarray:
    """``a - b`` of two paired sequences of equal length, pairs with a NaN dropped."""
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise ValueError(f"paired {what} need equal lengths, got {a.shape} and {b.shape}")
    return _finite(a - b)


def corrected_resampled_ttest(a, b, test_train_ratio: float) -> TestResult:
    """The corrected resampled t-test of paired per-split scores ``a`` against ``b`` (two-sided).

    Parameters
    ----------
    a, b : array-like of shape (J,)
        Scores of two methods on the same J splits (pairs with a NaN are dropped).
    test_train_ratio : float
        n_test / n_train of the splits (0.3 / 0.7 for the paper's protocol).

    Returns
    -------
    TestResult with ``statistic`` t on J - 1 degrees of freedom. Identical differences give
    p = 1 when they are all zero and p = 0 otherwise (no variance: the sign is certain).
    """
    diff = _paired_differences(a, b, "scores")
    n = len(diff)
    if n < 2:
        return TestResult(float(diff.mean()) if n else float("nan"), float("nan"), float("nan"), float("nan"), n)
    mean = float(diff.mean())
    se = corrected_standard_error(diff, test_train_ratio)
    if se == 0.0:
        return TestResult(mean, 0.0, 0.0 if mean == 0 else float(np.sign(mean) * np.inf), 1.0 if mean == 0 else 0.0, n)
    t = mean / se
    p = float(2.0 * stats.t.sf(abs(t), df=n - 1))
    return TestResult(mean, se, float(t), p, n)


def wilcoxon_signed_rank(a, b) -> TestResult:
    """The two-sided Wilcoxon signed-rank test of paired values ``a`` against ``b`` (e.g. per-affordance
    mean F1 of two methods). Zero differences are dropped (Wilcoxon's method); fewer than one
    non-zero difference gives p = NaN (no evidence either way). ``statistic`` is the smaller rank sum
    and ``standard_error`` the plain standard error of the differences.
    """
    diff = _paired_differences(a, b, "values")
    n = len(diff)
    mean = float(diff.mean()) if n else float("nan")
    se = standard_error(diff)
    if not np.any(diff != 0):
        return TestResult(mean, se, float("nan"), float("nan"), n)
    res = stats.wilcoxon(diff, zero_method="wilcox", alternative="two-sided")
    return TestResult(mean, se, float(res.statistic), float(res.pvalue), n)


def verdict(result: TestResult, alpha: float) -> str:
    """``better`` / ``worse`` when the difference is significant at ``alpha``, else ``no significant difference``."""
    if not result.significant(alpha):
        return "no significant difference"
    return "better" if result.mean_difference > 0 else "worse"
