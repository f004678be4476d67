"""Paired statistics (robtrack.stats, issue 27): "smaller" needs a significant paired test and a
difference beyond the tolerance; checked against scipy and on the issue's 1 % case."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from robtrack.stats import compare_paired, holm


def test_a_one_percent_difference_the_signed_rank_test_does_not_support_is_not_smaller():
    """The report's old "Theorem 2's error smaller: partly" rested on joint 2's 0.0748 vs
    0.0756 rad medians, 11 of 20 seeds, Wilcoxon p = 0.62: never "smaller"."""
    rng = np.random.default_rng(3)
    baseline = 0.0756 + 0.004 * rng.standard_normal(20)
    ours = baseline + rng.normal(-0.0008, 0.004, 20)  # about 1 % lower, noisily
    (row,) = compare_paired({"joint 2": (ours, baseline)})
    assert row.p_value > 0.05 and row.verdict != "smaller"
    # a 30 % reduction in every seed is smaller
    (clear,) = compare_paired({"joint 1": (0.7 * baseline, baseline)})
    assert clear.verdict == "smaller" and clear.a_smaller_in == 20


def test_equal_within_the_tolerance_and_the_p_value_is_scipys():
    rng = np.random.default_rng(5)
    b = 1.0 + 0.1 * rng.random(30)
    a = b * (1.0 + 0.002 * rng.standard_normal(30))
    (row,) = compare_paired({"x": (a, b)})
    assert row.verdict == "equal"
    assert row.p_value == pytest.approx(stats.wilcoxon(a, b).pvalue)
    low, high = row.interval
    assert low <= row.median_difference <= high


def test_holm_adjusts_a_family_and_a_large_difference_on_few_seeds_is_undecided():
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    (few,) = compare_paired({"x": ([0.5, 0.6, 0.4], [1.0, 1.1, 0.9])})  # 3 seeds: p ≥ 0.25
    assert few.verdict == "undecided"
    with pytest.raises(ValueError, match="not pairs"):
        compare_paired({"x": ([1.0, 2.0], [1.0])})


def test_the_table_shows_the_final_error_with_its_interval():
    """table.md gives the steady-state error as median [95 % bootstrap interval], per joint."""
    from robtrack.rows import comparison_table
    from robtrack.stats import median_interval

    values = [0.1, 0.12, 0.09, 0.15, 0.11]
    rows = [{"variant": "a", "status": "ok", "run_id": f"r{k}", "drift_verdict": "settled",
             "rms_error_final_1": v, "rms_error_final_2": 2 * v}
            for k, v in enumerate(values)]  # fmt: skip
    text = comparison_table(rows)
    for factor in (1, 2):
        mid, low, high = median_interval([factor * v for v in values])
        assert f"{mid:.4g} [{low:.3g}, {high:.3g}]" in text
    single = comparison_table(rows[:1])
    tracking = single.split("Tracking:")[1].split("\n")[4]  # the table's one row
    assert tracking.startswith("| a |") and "[" not in tracking  # one run: no interval
    # three tables, narrow enough for a page: every metric in exactly one of them
    from robtrack.rows import TABLE_GROUPS, TABLE_METRICS

    grouped = [m for _, metrics in TABLE_GROUPS for m in metrics]
    assert sorted(grouped) == sorted(m for m, _ in TABLE_METRICS) and len(set(grouped)) == len(
        grouped
    )
    assert max(line.count("|") for line in text.splitlines()) - 1 <= 8


def test_probability_of_improvement_against_a_plain_count():
    import itertools

    import numpy as np

    from robtrack.stats import probability_of_improvement

    rng = np.random.default_rng(3)
    a = rng.integers(0, 4, (3, 5)).astype(float)  # small integers: many ties
    b = rng.integers(0, 4, (4, 5)).astype(float)
    a[1, 2] = np.inf  # a loss
    count = 0.0
    for i, j, k in itertools.product(range(3), range(4), range(5)):
        count += 1.0 if a[i, k] < b[j, k] else 0.5 if a[i, k] == b[j, k] else 0.0
    assert probability_of_improvement(a, b) == pytest.approx(count / 60)


def test_restart_comparisons_say_when_the_sign_is_the_tuning_runs():
    from robtrack.stats import compare_restarts

    seeds = 12
    base = [1.0 + 0.01 * k for k in range(seeds)]
    better = [[0.5 * v for v in base]] * 5
    clear = compare_restarts("a vs b", better, [base] * 5)
    assert clear.verdict == "smaller" and clear.probability == 1.0 and clear.low > 0.5
    assert clear.pairs_smaller == clear.pairs == 25
    assert compare_restarts("b vs a", [base] * 5, better).verdict == "larger"
    # one tuning run of a is better than b, another worse: the sign is the tuning's
    flipping = [[0.5 * v for v in base], [2.0 * v for v in base]]
    mixed = compare_restarts("a vs b", flipping, [base])
    assert mixed.verdict == "undecided: depends on the tuning run"
    assert (mixed.pairs_smaller, mixed.pairs_larger, mixed.pairs) == (1, 1, 2)
    # a diverged run is a loss, not a dropped pair
    diverged = compare_restarts("a vs b", [[None] * seeds], [base])
    assert diverged.verdict == "larger" and diverged.probability == 0.0
    # too few seeds to decide, however clear
    few = compare_restarts("a vs b", [[0.5, 0.5, 0.5]] * 2, [[1.0, 1.0, 1.0]] * 2)
    assert few.probability == 1.0 and few.verdict == "undecided (fewer than 12 seeds)"
    # identical laws: one half, undecided
    same = compare_restarts("a vs a", [base] * 3, [base] * 3)
    assert same.probability == 0.5 and same.verdict == "undecided"
    with pytest.raises(ValueError, match="same seeds"):
        compare_restarts("x", [[1.0, 2.0]], [[1.0]])


def test_performance_profile():
    from robtrack.stats import performance_profile

    assert performance_profile([0.1, 0.2, None, 0.4], [0.0, 0.15, 0.2, 1.0]) == [
        0.0, 0.25, 0.5, 0.75]  # fmt: skip


def test_a_tuning_run_that_found_no_feasible_gains_loses_on_every_seed():
    """robtrack.comparison.restart_comparisons: a law whose tuning run found nothing feasible
    (no variant in that restart's held-out runs) counts that run as lost on every seed, so a
    law is not ranked by its lucky tuning runs alone."""
    from robtrack.comparison import restart_comparisons

    def runs(variant, error, seeds=range(12)):
        return [{"variant": variant, "seed": s, "summary": {
            "diverged": False, "rms_error_final": [error, error], "peak_torque": [1.0, 1.0],
            "torque_variation_rate": [1.0, 1.0]}} for s in seeds]  # fmt: skip

    # theorem1 is better than adrc in the one tuning run that found gains, absent in four
    by_restart = {0: runs("theorem1@150", 0.01) + runs("adrc@150", 0.02)}
    by_restart |= {k: runs("adrc@150", 0.02) for k in range(1, 5)}
    found = {c.label: c for c in restart_comparisons(by_restart)}
    lucky = found["theorem1@150 vs adrc, joint 1"]
    assert lucky.probability == pytest.approx(0.2)  # 1 of 5 tuning runs wins, 4 lose
    assert lucky.verdict != "smaller"
