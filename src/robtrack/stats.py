"""Paired statistics behind every "better": laws compared run by run over shared seeds.

Two laws run on the same seeds give pairs (a_i, b_i) of a metric (say the RMS error over the
final window). :func:`compare_paired` states, for each comparison of a family (one table's, or
one verdict's joints), the medians, the median paired difference a − b with a bootstrap
confidence interval (scipy.stats.bootstrap, percentile, seeded), the two-sided Wilcoxon
signed-rank p-value (scipy.stats.wilcoxon), its Holm adjustment over the family, and a verdict:

- ``smaller`` / ``larger``: the adjusted p-value is below :data:`ALPHA` and the median
  difference is beyond the practical-equivalence tolerance, :data:`TOLERANCE` (5 %) of the
  baseline's median;
- ``equal``: the confidence interval lies within that tolerance;
- ``undecided``: neither (too few seeds, or a difference the test does not support and the
  interval does not exclude).

So a 1 % difference that 11 of 20 seeds show is never "smaller".
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

#: family-wise significance level (Holm)
ALPHA = 0.05
#: practical equivalence: differences within this fraction of the baseline's median are "equal"
TOLERANCE = 0.05
#: bootstrap resamples and confidence level of the paired median difference's interval
RESAMPLES, CONFIDENCE = 2000, 0.95


@dataclass(frozen=True)
class PairedComparison:
    """One paired comparison of a metric between law a and baseline b."""

    label: str
    pairs: int
    median_a: float
    median_b: float
    median_difference: float  # median of a_i − b_i
    interval: tuple[float, float]  # its bootstrap confidence interval
    a_smaller_in: int  # pairs where a_i < b_i
    p_value: float  # two-sided Wilcoxon signed-rank
    p_adjusted: float  # Holm over the family
    verdict: str  # smaller / larger / equal / undecided

    def text(self, unit: str = "") -> str:
        """One line: medians, the difference with its interval, the counts and the p-value."""
        low, high = self.interval
        return (f"{self.label}: {self.median_a:.3g} vs {self.median_b:.3g}{unit} (medians), "
                f"difference {self.median_difference:+.2g} [{low:+.2g}, {high:+.2g}] "
                f"({CONFIDENCE:.0%} CI), smaller in {self.a_smaller_in} of {self.pairs}, "
                f"Holm p = {self.p_adjusted:.2g}: {self.verdict}")  # fmt: skip


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of a family of p-values (monotone, at most 1)."""
    order = sorted(range(len(p_values)), key=lambda i: p_values[i])
    adjusted = [1.0] * len(p_values)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p_values) - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def _bootstrap_median(values: np.ndarray, seed: int) -> tuple[float, float]:
    """The percentile bootstrap interval (:data:`CONFIDENCE`) of the median of ``values``."""
    from scipy import stats

    if values.size < 2 or np.ptp(values) == 0.0:
        middle = float(np.median(values)) if values.size else math.nan
        return middle, middle
    result = stats.bootstrap((values,), np.median, n_resamples=RESAMPLES,
                             confidence_level=CONFIDENCE, method="percentile",
                             random_state=np.random.default_rng(seed))  # fmt: skip
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def median_interval(values: Sequence[float | None], seed: int = 0) -> tuple[float, float, float]:
    """(median, low, high): a metric over seeds with the bootstrap interval of its median
    (values that are None or NaN, metrics a run could not measure, are left out)."""
    finite = np.array([v for v in values if v is not None and not math.isnan(v)], dtype=float)
    if finite.size == 0:
        return math.nan, math.nan, math.nan
    low, high = _bootstrap_median(finite, seed)
    return float(np.median(finite)), low, high


def _one(label: str, a: np.ndarray, b: np.ndarray, seed: int) -> tuple[dict, float]:
    from scipy import stats

    differences = a - b
    if differences.size < 2 or np.all(differences == 0.0):
        p = 1.0
    else:
        p = float(stats.wilcoxon(a, b, zero_method="wilcox", alternative="two-sided").pvalue)
    low, high = _bootstrap_median(differences, seed)
    return {"label": label, "pairs": int(differences.size),
            "median_a": float(np.median(a)), "median_b": float(np.median(b)),
            "median_difference": float(np.median(differences)), "interval": (low, high),
            "a_smaller_in": int((differences < 0).sum())}, p  # fmt: skip


def compare_paired(
    family: Mapping[str, tuple[Sequence[float], Sequence[float]]],
    tolerance: float = TOLERANCE, alpha: float = ALPHA, seed: int = 0,
) -> list[PairedComparison]:  # fmt: skip
    """The paired comparisons of a family: label → (a values, b values), paired by position
    (the same seeds in the same order); see the module docstring for the verdicts."""
    rows, p_values = [], []
    for k, (label, (a, b)) in enumerate(family.items()):
        a_arr, b_arr = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if a_arr.shape != b_arr.shape:
            raise ValueError(f"{label}: {a_arr.size} and {b_arr.size} values are not pairs")
        row, p = _one(label, a_arr, b_arr, seed + k)
        rows.append(row)
        p_values.append(p)
    out = []
    for row, p, p_adj in zip(rows, p_values, holm(p_values), strict=True):
        margin = tolerance * abs(row["median_b"])
        low, high = row["interval"]
        if p_adj < alpha and abs(row["median_difference"]) > margin:
            verdict = "smaller" if row["median_difference"] < 0 else "larger"
        elif -margin <= low and high <= margin:
            verdict = "equal"
        else:
            verdict = "undecided"
        out.append(PairedComparison(**row, p_value=p, p_adjusted=p_adj, verdict=verdict))
    return out


# --- the tuning run as a unit of inference ------------------------------------------------------

#: the confidence level of the probability of improvement's interval (per comparison, not
#: adjusted over a family: the report says so)
IMPROVEMENT_CONFIDENCE = 0.95
#: the fewest shared seeds on which a restart comparison may decide: below, a bootstrap over a
#: handful of seeds gives intervals narrower than the data support
MIN_RESTART_SEEDS = 12


@dataclass(frozen=True)
class RestartComparison:
    """Law a against law b when each was tuned several times (restarts: sampler seeds) and every
    tuning was run on the same held-out seeds: a metric where smaller is better (a diverged run
    counts as +∞, a loss)."""

    label: str
    #: restarts of a and of b, and held-out seeds
    restarts: tuple[int, int]
    seeds: int
    #: P(a's metric < b's): a random restart of each on a random shared seed (ties count ½)
    probability: float
    #: its stratified bootstrap interval (restarts of each law and seeds resampled)
    low: float
    high: float
    #: restart pairs (i, j) whose median paired difference over the seeds is below / above
    #: −/+ TOLERANCE of b's median (the practical-equivalence band), of all pairs
    pairs_smaller: int
    pairs_larger: int
    pairs: int
    verdict: str


def probability_of_improvement(a: np.ndarray, b: np.ndarray) -> float:
    """P(A < B) + ½ P(A = B) for A a random row (restart) of ``a`` and B a random row of ``b``
    on the same random column (seed): the two arrays are (restarts, seeds), ∞ for a loss."""
    smaller = a[:, None, :] < b[None, :, :]
    tied = a[:, None, :] == b[None, :, :]
    return float(np.mean(smaller + 0.5 * tied))


def compare_restarts(label: str, a: Sequence[Sequence[float]], b: Sequence[Sequence[float]],
                     seed: int = 0, resamples: int = RESAMPLES) -> RestartComparison:  # fmt: skip
    """Compare two laws over restarts × seeds (``a``: restarts × seeds of law a's metric, NaN or
    None for a diverged run, which is a loss; ``b`` likewise, on the same seeds in the same
    order). The verdict:

    - ``undecided: depends on the tuning run`` when some restart pair has a smaller and another
      a larger median paired difference (beyond the equivalence band): the sign is the tuning's;
    - ``undecided (fewer than 12 seeds)`` on fewer than :data:`MIN_RESTART_SEEDS` shared seeds;
    - ``smaller`` / ``larger`` when the interval of the probability of improvement lies above /
      below ½;
    - ``undecided`` otherwise.

    The interval is a stratified bootstrap (Agarwal et al. 2021, rliable's reporting):
    restarts of each law and the shared seeds are resampled with replacement, ``resamples``
    times, seeded; percentile interval at :data:`IMPROVEMENT_CONFIDENCE`."""
    x = _losses(a)
    y = _losses(b)
    if x.shape[1] != y.shape[1] or x.shape[1] < 1 or min(len(x), len(y)) < 1:
        raise ValueError(f"{label}: needs restarts × seeds of both laws on the same seeds")
    probability = probability_of_improvement(x, y)
    seeds = x.shape[1]
    low = high = math.nan
    if seeds >= MIN_RESTART_SEEDS:  # below, no interval is worth its cost: nothing is decided
        rng = np.random.default_rng(seed)
        # drawn resample by resample (restarts of a, of b, then seeds), the order the
        # intervals of the reports so far were drawn in, then evaluated all at once
        ia = np.empty((resamples, len(x)), dtype=np.int64)
        ib = np.empty((resamples, len(y)), dtype=np.int64)
        ks = np.empty((resamples, seeds), dtype=np.int64)
        for k in range(resamples):
            ia[k] = rng.integers(0, len(x), len(x))
            ib[k] = rng.integers(0, len(y), len(y))
            ks[k] = rng.integers(0, seeds, seeds)
        # every resample at once: (resamples, restarts, seeds) of each law on the same seeds
        xa = x[ia[:, :, None], ks[:, None, :]]
        yb = y[ib[:, :, None], ks[:, None, :]]
        wins = (xa[:, :, None, :] < yb[:, None, :, :]) + 0.5 * (xa[:, :, None, :] ==
                                                               yb[:, None, :, :])  # fmt: skip
        draws = wins.mean(axis=(1, 2, 3))
        tail = (1.0 - IMPROVEMENT_CONFIDENCE) / 2
        low, high = (float(v) for v in np.quantile(draws, [tail, 1.0 - tail]))
    smaller = larger = 0
    for row_a in x:
        for row_b in y:
            difference = _median_difference(row_a, row_b)
            band = TOLERANCE * abs(float(np.median(row_b))) if np.isfinite(row_b).all() else 0.0
            smaller += difference < -band
            larger += difference > band
    pairs = len(x) * len(y)
    if smaller and larger:
        verdict = "undecided: depends on the tuning run"
    elif x.shape[1] < MIN_RESTART_SEEDS:
        verdict = f"undecided (fewer than {MIN_RESTART_SEEDS} seeds)"
    elif low > 0.5:
        verdict = "smaller"
    elif high < 0.5:
        verdict = "larger"
    else:
        verdict = "undecided"
    return RestartComparison(label, (len(x), len(y)), x.shape[1], probability, low, high,
                             smaller, larger, pairs, verdict)  # fmt: skip


def _losses(values: Sequence[Sequence[float | None]]) -> np.ndarray:
    array = np.array([[math.inf if v is None else float(v) for v in row] for row in values],
                     dtype=float)  # fmt: skip
    return np.where(np.isnan(array), math.inf, array)


def _median_difference(a: np.ndarray, b: np.ndarray) -> float:
    """The median of a − b over the seeds, a loss on either side counted as ±∞ (both: 0)."""
    with np.errstate(invalid="ignore"):
        difference = a - b
    difference[np.isinf(a) & np.isinf(b)] = 0.0
    return float(np.median(difference))


def performance_profile(values: Sequence[float | None],
                        thresholds: Sequence[float]) -> list[float]:  # fmt: skip
    """The fraction of runs (every restart and seed of a law) whose metric is at most each of
    ``thresholds`` (a diverged run, None or NaN, never is): rliable's performance profile for a
    metric where smaller is better."""
    x = _losses([list(values)])[0]
    return [float(np.mean(x <= t)) for t in thresholds]
