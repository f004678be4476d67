"""robtrack tune: every law tunable by one procedure and one budget, seeds held out, resumable."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from tests.conftest import CONFIGS, ROOT, in_a_process_of_its_own

from robtrack.controllers import CONTROLLERS
from robtrack.errors import InputError
from robtrack.search_space import suggested_values
from robtrack.tuning import (
    TRAINING_SEED_BASE,
    OtherStudyError,
    TuneSettings,
    check_held_out,
    training_seeds,
    tune,
)

#: a tiny study: short runs on case 1, on laws whose kernels other tests compile too
QUICK = ["simulation.t_final=0.5", "simulation.record_dt=0.001"]


@pytest.mark.parametrize("law", sorted(CONTROLLERS))
def test_every_registered_law_declares_what_to_tune_and_its_midpoint_is_a_valid_scenario(law):
    from robtrack.scenario import load_scenario
    from robtrack.search_space import search_space

    spec = CONTROLLERS[law]
    assert spec.tunables, law
    space = search_space(law, "hgo")
    for key, tunable in space.items():
        # a log range lies above 0; a linear one may start at 0 (a floor)
        assert tunable.low < tunable.high, key
        assert tunable.low > 0.0 if tunable.log else tunable.low >= 0.0, key
    # a law on the observer's velocity searches the observer's ε too, as ADRC does its ESO's
    assert ("observer.eps" in space) == spec.uses_observer

    def midpoint(name: str, low: float, high: float, log: bool) -> float:
        return (low * high) ** 0.5 if log else (low + high) / 2

    values = suggested_values(midpoint, space, 2)
    overrides = [f"controller.type={law}", *(f"{k}={json.dumps(v)}" for k, v in values.items())]
    if spec.needs_P:
        overrides.append("controller.P=solve")
    scenario = load_scenario(CONFIGS / "case1.yaml", overrides)
    for key, value in values.items():
        section, name = key.split(".")
        assert getattr(getattr(scenario, section), name) == value


def test_training_seeds_are_disjoint_from_every_seed_a_result_is_reported_on():
    from robtrack.report import FULL, QUICK
    from robtrack.sweep import load_sweep

    seeds = training_seeds(10)
    assert seeds == list(range(TRAINING_SEED_BASE, TRAINING_SEED_BASE + 10))
    for sweep_file in sorted((ROOT / "configs" / "sweeps").glob("*.yaml")):
        sweep, _ = load_sweep(sweep_file)
        check_held_out(sweep.seed_list, 10)
    for horizons in (FULL, QUICK):
        largest = max(v for v in vars(horizons).values() if isinstance(v, int))
        check_held_out(range(largest), 10)
    with pytest.raises(InputError, match="training seed"):
        check_held_out([3, TRAINING_SEED_BASE + 2], 10)


def test_the_budget_is_equal_across_laws(tmp_path):
    """Two laws tuned with the same settings run the same number of simulations on the same
    training seeds, and the outputs say so."""
    studies = {}
    for law in ("computed_torque", "adrc"):
        settings = TuneSettings(law=law, trials=3, seeds=2, sampler_seed=7)
        studies[law] = tune(CONFIGS / "case1.yaml", settings, tmp_path / law, QUICK,
                            progress=False)  # fmt: skip
    budgets = {law: s["budget"] for law, s in studies.items()}
    assert budgets["adrc"] == budgets["computed_torque"] == {
        "trials": 3, "seeds_per_trial": 2, "simulations": 6}  # fmt: skip
    assert studies["adrc"]["training_seeds"] == studies["computed_torque"]["training_seeds"]
    for law, study in studies.items():
        assert study["trials_complete"] == 3 and study["sampler"]["seed"] == 7
        lines = (tmp_path / law / "trials.csv").read_text().splitlines()
        assert len(lines) == 1 + 3
        on_disk = json.loads((tmp_path / law / "study.json").read_text())
        assert on_disk["budget"] == study["budget"]
    # the tuned gains are a --set-file for run and compare
    from robtrack.scenario import load_scenario, overrides_from_file

    texts = overrides_from_file(tmp_path / "adrc" / "tuned.yaml")
    assert texts[0] == 'controller.type="adrc"'
    tuned = load_scenario(CONFIGS / "case1.yaml", texts)
    best = studies["adrc"]["best"]["overrides"]
    assert tuned.controller.omega_c == best["controller.omega_c"]
    # a resumed study must have the same settings
    with pytest.raises(OtherStudyError, match="other settings"):
        tune(CONFIGS / "case1.yaml", TuneSettings(law="adrc", trials=3, seeds=3),
             tmp_path / "adrc", QUICK, progress=False)  # fmt: skip


def test_a_study_folder_that_would_change_its_sqlite_url_is_refused(tmp_path):
    with pytest.raises(InputError, match="cannot hold"):
        tune(CONFIGS / "case1.yaml", TuneSettings(law="adrc", trials=1, seeds=1),
             tmp_path / "x?mode=ro", QUICK, progress=False)  # fmt: skip
    assert not (tmp_path / "x?mode=ro").exists()


def test_a_set_file_must_map_dotted_keys(tmp_path):
    from robtrack.scenario import overrides_from_file

    bad = tmp_path / "bad.yaml"
    bad.write_text("controller..kp: 3\n")
    with pytest.raises(InputError, match="dotted keys"):
        overrides_from_file(bad)


def test_settings_are_checked_before_anything_runs():
    for settings, message in [
        (TuneSettings(law="nope"), "unknown controller"),
        (TuneSettings(law="adrc", objective="x"), "--objective"),
        (TuneSettings(law="adrc", trials=0), "--trials"),
        (TuneSettings(law="adrc", torque_budget=-1.0), "torque-budget"),
    ]:
        with pytest.raises(InputError, match=message):
            settings.check()  # fmt: skip


def _complete_trials(folder) -> int:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        study = optuna.load_study(study_name="robtrack", storage=f"sqlite:///{folder / 'study.db'}")
    except Exception:  # not created yet
        return 0
    return len(study.get_trials(states=(optuna.trial.TrialState.COMPLETE,)))


def test_a_study_killed_mid_trial_resumes_to_its_full_budget(tmp_path):
    """A killed process leaves its trial RUNNING in study.db; the rerun marks it failed and
    runs on to the full budget. The kill is staged (a trial asked and never told) rather than
    timed: with a warm kernel cache a whole study can end between two polls of a watcher."""
    import optuna

    out = tmp_path / "study"
    settings = TuneSettings(law="adrc", trials=6, seeds=2)
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False, stop_after=2)
    assert _complete_trials(out) == 2
    storage = f"sqlite:///{out / 'study.db'}"
    orphan = optuna.load_study(study_name="robtrack", storage=storage).ask()  # left RUNNING
    study = tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    assert study["trials_complete"] == 6 == _complete_trials(out)
    assert study["budget"]["simulations"] == 12
    reloaded = optuna.load_study(study_name="robtrack", storage=storage)
    assert reloaded.trials[orphan.number].state == optuna.trial.TrialState.FAIL


@in_a_process_of_its_own
def test_trials_run_on_a_dask_cluster_too(tmp_path):
    """The same worker pool as the sweeps' (robtrack.batch.worker_pool): a local cluster on
    loopback, each trial's training runs one batch."""
    settings = TuneSettings(law="adrc", trials=2, seeds=2, workers=1)
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "dask", QUICK, progress=False,
                 executor="dask")  # fmt: skip
    assert study["trials_complete"] == 2 and study["budget"]["simulations"] == 4
    with pytest.raises(InputError, match="--executor"):
        tune(CONFIGS / "case1.yaml", settings, tmp_path / "x", QUICK, executor="threads")


def test_a_front_against_torque_variation(tmp_path):
    from robtrack.rows import read_csv

    settings = TuneSettings(law="adrc", trials=3, seeds=1, objective="front_variation")
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "front",
                 ["simulation.t_final=1.0", "output.transient=0.25"], progress=False)  # fmt: skip
    front = read_csv(tmp_path / "front" / "front.csv")
    assert study["front_size"] == len(front) >= 1
    errors = [float(r["error"]) for r in front]
    efforts = [float(r["torque_variation"]) for r in front]
    # a Pareto front: the error rises where the variation falls
    assert errors == sorted(errors) and efforts == sorted(efforts, reverse=True)


def test_the_command_line_tunes_and_refuses_bad_settings_with_exit_2(tmp_path):
    from tests.test_cli import robtrack

    out = tmp_path / "cli"
    overrides = [x for o in QUICK for x in ("--set", o)]
    proc = robtrack("tune", CONFIGS / "case1.yaml", "--law", "adrc", "--trials", "2",
                    "--seeds", "1", "--quiet", "--out", out, *overrides)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert {"study.db", "trials.csv", "tuned.yaml", "study.json"} <= {p.name for p in out.iterdir()}
    assert json.loads((out / "study.json").read_text())["trials_complete"] == 2
    again = robtrack("tune", CONFIGS / "case1.yaml", "--law", "adrc", "--trials", "3",
                     "--seeds", "1", "--quiet", "--out", out, *overrides)  # fmt: skip
    assert again.returncode == 2 and len(again.stderr.strip().splitlines()) == 1, again.stderr
    assert "trials" in again.stderr and "Traceback" not in again.stderr
    bad = robtrack("tune", CONFIGS / "case1.yaml", "--law", "nope", "--out", tmp_path / "x")
    assert bad.returncode == 2 and "unknown controller" in bad.stderr
    assert not (tmp_path / "x").exists()
    bad = robtrack("tune", CONFIGS / "case1.yaml", "--law", "adrc", "--sampler", "grid",
                   "--out", tmp_path / "x")  # fmt: skip
    assert bad.returncode == 2 and "--sampler" in bad.stderr and "cmaes" in bad.stderr
    assert not (tmp_path / "x").exists()


def test_the_report_tunes_again_where_its_folder_holds_another_study(tmp_path, monkeypatch):
    """After a change of code (the scenario hash covers robtrack's sources) or of the report's
    overrides, the report's own tuning folders hold studies a resume must not extend: the
    report tunes again from scratch, as its sweeps re-run their runs."""
    from robtrack import comparison

    monkeypatch.setattr(comparison, "TUNED_LAWS", ("adrc",))
    plan = comparison.TuningPlan(trials=2, seeds=1, budgets=(300.0,),
                                 conditions=(comparison.Condition("ideal", (0.5,)),))  # fmt: skip
    first = comparison.tune_every_law(CONFIGS, tmp_path, plan, [], 1, False)
    assert first["ideal"][0]["adrc@300"]["trials_complete"] == 2
    marker = comparison.study_folder(tmp_path, "ideal", "adrc", 300.0, 0) / "stale"
    marker.write_text("from the other study")
    again = comparison.tune_every_law(CONFIGS, tmp_path, plan, ["observer.eps=0.004"], 1, False)
    assert again["ideal"][0]["adrc@300"]["trials_complete"] == 2 and not marker.exists()
    assert (
        again["ideal"][0]["adrc@300"]["settings"]["scenario_hash"]
        != first["ideal"][0]["adrc@300"]["settings"]["scenario_hash"]
    )


@pytest.mark.parametrize("sampler", ["tpe", "cmaes"])
def test_a_study_is_the_same_on_one_worker_or_two(tmp_path, sampler):
    """Trials run in rounds, told in trial order: the sequence of suggestions and the best
    trial depend on the settings and the seed, never on how many workers ran it or which of a
    round's trials finished first (the report's tuned gains moved between runs before)."""
    import csv

    def trials(workers: int) -> list[dict[str, str]]:
        settings = TuneSettings(law="adrc", trials=12, seeds=1, sampler_seed=3, workers=workers,
                                sampler=sampler)  # fmt: skip
        tune(CONFIGS / "case1.yaml", settings, tmp_path / str(workers), QUICK, progress=False)
        with open(tmp_path / str(workers) / "trials.csv", newline="") as f:
            return [{k: v for k, v in row.items() if k.startswith("param_") or k == "error"}
                    for row in csv.DictReader(f)]  # fmt: skip

    serial, parallel = trials(1), trials(2)
    # past TPE's 10 random start-up trials the suggestions depend on what was told, and when
    assert len(serial) == 12 and serial == parallel


def test_cmaes_is_told_a_value_that_ranks_feasible_then_short_then_over_budget_then_lost():
    from robtrack.tuning import INFEASIBLE_ERROR, ranked_value

    feasible = ranked_value(0.02, [0, -10, -5, 0, 0])
    short = ranked_value(0.01, [0, -10, -5, 1, 0])  # good at 10 s, did not go on
    over = ranked_value(0.005, [0, 30, -5, 0, 0])
    both = ranked_value(0.001, [0, 30, 100, 0, 0])
    lost = ranked_value(float("nan"), [1, 1e12, 1e12, 0, 0])
    assert feasible == 0.02
    assert feasible < short < over < both < lost
    assert ranked_value(0.3, [0, 0, 0, 1, 0]) < ranked_value(0.001, [0, 1, 0, 1, 0])
    assert lost <= INFEASIBLE_ERROR * 9


def test_cmaes_starts_from_the_best_feasible_trial_of_the_family(tmp_path):
    """--family-first --sampler cmaes: the scenario's values, then the hand family's points,
    then CMA-ES centred on the best feasible of them (x0), sampling every tunable."""
    import optuna

    from robtrack.study_storage import STUDY_NAME
    from robtrack.tuning import _feasible, _sampler

    settings = TuneSettings(law="slotine_li", trials=16, seeds=1, sampler="cmaes",
                            family_first=True)  # fmt: skip
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "c", QUICK, progress=False)
    assert study["trials_complete"] == 16
    stored = optuna.load_study(study_name=STUDY_NAME,
                               storage=f"sqlite:///{tmp_path / 'c' / 'study.db'}")  # fmt: skip
    trials = stored.trials
    family = [t for t in trials if "family_factor" in t.user_attrs]
    assert trials[0].user_attrs.get("scenario_start") and len(family) > 4
    queued = 1 + len(family)
    assert all("family_factor" in t.user_attrs for t in trials[1:queued])
    sampled = trials[queued:]
    assert sampled and all(any(k.startswith("cma:") for k in t.system_attrs) for t in sampled)
    best = min((t for t in trials[:queued] if _feasible(t)), key=lambda t: t.values[0])

    class Prefix:  # the study as it stood when CMA-ES took over
        directions = stored.directions

        @staticmethod
        def get_trials(deepcopy=False, states=None):
            return [t for t in trials[:queued] if states is None or t.state in states]

    assert _sampler(settings, 0, Prefix)._x0 == best.params


def test_a_resumed_study_asks_what_the_uninterrupted_one_asked(tmp_path):
    """Each trial's sampler is seeded from the sampler's seed and the trial's place in the
    sequence, so a study stopped after a round and killed inside the next (its trial left
    RUNNING, then failed on resume) goes on to the very trials of the study that ran through."""
    import csv

    import optuna

    settings = TuneSettings(law="adrc", trials=12, seeds=1, sampler_seed=5, workers=1)

    def trials(out) -> list[dict[str, str]]:
        with open(out / "trials.csv", newline="") as f:
            return [{k: v for k, v in row.items() if k.startswith("param_") or k == "error"}
                    for row in csv.DictReader(f)]  # fmt: skip

    tune(CONFIGS / "case1.yaml", settings, tmp_path / "through", QUICK, progress=False)
    out = tmp_path / "resumed"
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False, stop_after=6)
    storage = f"sqlite:///{out / 'study.db'}"
    optuna.load_study(study_name="robtrack", storage=storage).ask()  # a killed round's trial
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    # past TPE's 10 random start-up trials, so the resumed trials depend on what was told
    through = trials(tmp_path / "through")
    assert len(through) == 12 and trials(out) == through


def test_a_study_interrupted_inside_a_round_stores_the_rounds_before_and_resumes_to_them(
    tmp_path, monkeypatch
):
    """The rounds run on a copy in memory and study.db is written after each: an interrupt
    inside a round leaves study.db and study.json at the last whole round (the writer's work
    under way completed), and the resume goes on to the very trials of the study that ran
    through, numbered alike."""
    import csv

    import optuna

    import robtrack.batch

    settings = TuneSettings(law="adrc", trials=8, seeds=1, sampler_seed=3, workers=1)

    def trials(out) -> list[dict[str, str]]:
        with open(out / "trials.csv", newline="") as f:
            return [{k: v for k, v in row.items() if k.startswith("param_") or k in ("error",
                     "trial")} for row in csv.DictReader(f)]  # fmt: skip

    tune(CONFIGS / "case1.yaml", settings, tmp_path / "through", QUICK, progress=False)
    real = robtrack.batch.execute_batch
    calls = []

    def interrupted(batch):
        calls.append(1)
        if len(calls) == 6:  # the first trial of the third round
            raise KeyboardInterrupt
        return real(batch)

    monkeypatch.setattr(robtrack.batch, "execute_batch", interrupted)
    out = tmp_path / "resumed"
    with pytest.raises(KeyboardInterrupt):
        tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    stored = optuna.load_study(study_name="robtrack", storage=f"sqlite:///{out / 'study.db'}")
    assert [t.state for t in stored.trials] == [optuna.trial.TrialState.COMPLETE] * 4
    assert json.loads((out / "study.json").read_text())["storage"]["trials"] == 4
    monkeypatch.setattr(robtrack.batch, "execute_batch", real)
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    assert trials(out) == trials(tmp_path / "through") and len(trials(out)) == 8


def _context(settings, summary):
    from robtrack.search_space import search_space
    from robtrack.tuning import _StudyContext

    ranges = {k: tuple(v) for k, v in summary["settings"]["ranges"].items()}
    horizons = tuple(summary["fidelity"]["horizons"])
    return _StudyContext(settings, search_space(settings.law, "hgo"), ranges, 2, None, horizons)


def _tiny_study(out):
    settings = TuneSettings(law="adrc", trials=2, seeds=1)
    return settings, tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "folder", "fifo"])
def test_a_damaged_study_db_exits_2_naming_the_file(tmp_path, damage):
    import os

    from tests.test_cli import robtrack

    out = tmp_path / "study"
    _tiny_study(out)
    db = out / "study.db"
    if damage == "garbage":
        db.write_bytes(os.urandom(8192))
    elif damage == "truncated":
        db.write_bytes(db.read_bytes()[:6000])
    elif damage == "folder":
        db.unlink()
        db.mkdir()
    else:
        db.unlink()
        os.mkfifo(db)
    sets = [arg for text in QUICK for arg in ("--set", text)]
    proc = robtrack("tune", CONFIGS / "case1.yaml", "--law", "adrc", "--trials", "2",
                    "--seeds", "1", "--out", out, *sets)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert str(db) in line and "SELECT" not in line and "sqlite:" not in line, line


def test_a_tampered_study_cannot_put_a_foreign_key_into_tuned_yaml(tmp_path):
    """Overrides injected into the storage (a file path, a raised budget) never reach
    tuned.yaml: the keys are rebuilt from the trials' parameters, within the law's ranges, and
    a storage its study.json does not vouch for is refused (exit 2)."""
    import sqlite3

    from robtrack.study_storage import UntrustedStudyError

    out = tmp_path / "study"
    settings, first = _tiny_study(out)
    db = out / "study.db"
    tuned = (out / "tuned.yaml").read_text()
    with sqlite3.connect(db) as connection:
        connection.execute(
            "UPDATE trial_user_attributes SET value_json = ? WHERE key = 'overrides'",
            (json.dumps({"robot.description": "/etc/passwd", "simulation.t_final": 1e9}),),
        )
    connection.close()
    # resuming: the storage no longer matches the digest study.json vouches for
    with pytest.raises(UntrustedStudyError, match="vouches"):
        tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    assert (out / "tuned.yaml").read_text() == tuned
    # even written from such a storage directly, the outputs hold the law's keys only
    import optuna

    from robtrack.study_storage import Snapshot, StoredStudy
    from robtrack.tuning import _write_outputs

    study = optuna.load_study(study_name="robtrack", storage=f"sqlite:///{db}")
    from robtrack.io import write_json, write_text
    from robtrack.yaml_files import dump_yaml

    context = _context(settings, first)
    _write_outputs(Snapshot.of(study), context, out, StoredStudy(study), [0], "case1.yaml", [],
                   first["settings"], CONTROLLERS["adrc"], "x", write_json, write_text,
                   dump_yaml)  # fmt: skip
    text = (out / "tuned.yaml").read_text()
    assert "passwd" not in text and "t_final" not in text
    assert set(json.loads((out / "study.json").read_text())["best"]["overrides"]) == {
        f"controller.{key}" for key in CONTROLLERS["adrc"].tunables}  # fmt: skip
    # a parameter outside the law's range is refused, naming the file
    with sqlite3.connect(db) as connection:
        connection.execute("UPDATE trial_params SET param_value = 1e9")
    connection.close()
    study = optuna.load_study(study_name="robtrack", storage=f"sqlite:///{db}")
    with pytest.raises(UntrustedStudyError, match="declared range"):
        _write_outputs(Snapshot.of(study), context, out, StoredStudy(study), [0],
                       "case1.yaml", [], first["settings"], CONTROLLERS["adrc"], "x",
                       write_json, write_text, dump_yaml)  # fmt: skip


@pytest.mark.parametrize("case", ["settings deleted", "no study.json", "foreign study"])
def test_a_study_db_without_what_vouches_for_it_is_refused(tmp_path, case):
    import sqlite3

    import optuna

    from robtrack.study_storage import UntrustedStudyError

    out = tmp_path / "study"
    settings, _ = _tiny_study(out)
    db = out / "study.db"
    if case == "settings deleted":
        with sqlite3.connect(db) as connection:
            connection.execute("DELETE FROM study_user_attributes WHERE key = 'settings'")
        connection.close()
    elif case == "no study.json":
        (out / "study.json").unlink()
    else:
        optuna.create_study(storage=f"sqlite:///{db}", study_name="someone-else")
    with pytest.raises(UntrustedStudyError):
        tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)


def test_a_folder_named_study_json_exits_2(tmp_path):
    out = tmp_path / "study"
    settings, _ = _tiny_study(out)
    (out / "study.json").unlink()
    (out / "study.json").mkdir()
    with pytest.raises(InputError, match=r"study\.json"):
        tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)


def test_every_study_starts_from_the_scenarios_own_values(tmp_path):
    """Trial 0 is the scenario's gains (a value outside the declared range widens it), so the
    tuned law is never worse than the file on its training runs, and the outputs say when no
    trial beat it."""
    import optuna

    gains = ["controller.omega_o=600", "controller.omega_c=12"]  # ω_o above its range's 300
    settings = TuneSettings(law="adrc", trials=3, seeds=1)
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "s", [*QUICK, *gains],
                 progress=False)  # fmt: skip
    assert study["start"]["trial"] == 0
    assert study["start"]["parameters"] == {"omega_o": 600.0, "omega_c": 12.0}
    assert study["search_space"]["omega_o"] == {"low": 5.0, "high": 600.0, "log": True}
    assert study["settings"]["ranges"]["omega_c"] == [1.0, 60.0]  # inside: as declared
    storage = f"sqlite:///{tmp_path / 's' / 'study.db'}"
    trials = optuna.load_study(study_name="robtrack", storage=storage).trials
    assert trials[0].params == {"omega_o": 600.0, "omega_c": 12.0}
    best = study["best"]["values"][0]
    assert best <= study["start"]["values"][0]
    # one trial: the scenario's own values are the best, and tuned.yaml says so
    one = tune(CONFIGS / "case1.yaml", TuneSettings(law="adrc", trials=1, seeds=1),
               tmp_path / "one", [*QUICK, *gains], progress=False)  # fmt: skip
    assert one["best_is_start"] and one["best"]["trial"] == 0
    assert "the scenario's own values" in (tmp_path / "one" / "tuned.yaml").read_text()


def test_a_start_killed_mid_trial_is_queued_again(tmp_path):
    import optuna

    out = tmp_path / "s"
    settings = TuneSettings(law="adrc", trials=2, seeds=1)
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False, stop_after=0)
    storage = f"sqlite:///{out / 'study.db'}"
    # the start is queued in the working copy only: study.db holds no trial yet
    stored = optuna.load_study(study_name="robtrack", storage=storage)
    assert stored.get_trials() == []
    # a trial a killed process left running in study.db (queued or running: never finished)
    orphan = stored.ask()
    assert orphan.params == {}
    study = tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    assert study["start"] is not None and study["start"]["trial"] == 1
    assert study["trials_complete"] == 2


def test_the_convergence_rule():
    from robtrack.tuning import converged

    assert not converged([None, None, None], 1, 0.01)
    assert not converged([1.0, 0.5], 2, 0.01)  # fewer trials than the window
    assert converged([1.0, 0.5, 0.5, 0.4999], 2, 0.01)  # 0.02 % over the last 2
    assert not converged([1.0, 0.5, 0.5, 0.45], 2, 0.01)  # 10 %
    assert not converged([None, None, 0.5], 2, 0.01)  # not feasible over the whole window


def test_a_study_stops_when_it_converges_and_says_whether_a_fixed_budget_did(tmp_path):
    # a loose tolerance and a short window: it stops long before the 40 trials it may take
    settings = TuneSettings(law="adrc", trials=40, seeds=1, tolerance=0.9,
                            patience_per_parameter=1)  # fmt: skip
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "c", QUICK, progress=False)
    assert study["convergence"]["converged"] and study["convergence"]["patience"] == 2
    assert study["trials_complete"] < 10
    curve = study["convergence_curve"]
    assert len(curve) == study["trials_complete"]
    import itertools

    assert all(b <= a for a, b in itertools.pairwise(curve) if a is not None)
    # resumed, a converged study runs nothing more
    again = tune(CONFIGS / "case1.yaml", settings, tmp_path / "c", QUICK, progress=False)
    assert again["trials_complete"] == study["trials_complete"]
    fixed = tune(CONFIGS / "case1.yaml", TuneSettings(law="adrc", trials=2, seeds=1),
                 tmp_path / "f", QUICK, progress=False)  # fmt: skip
    assert fixed["convergence"]["stopping"] is False
    assert fixed["convergence"]["converged"] is False  # 2 trials are less than the window (20)


def test_an_incumbent_at_an_end_of_its_range_is_flagged():
    from robtrack.search_space import limited_by_range, near_bound
    from robtrack.tunable import Tunable

    assert near_bound(297.6, 5.0, 300.0, log=True) == "high"  # ADRC's ω_o in the issue
    assert near_bound(5.1, 5.0, 300.0, log=True) == "low"
    assert near_bound(40.0, 5.0, 300.0, log=True) is None
    space = {"controller.omega_o": Tunable(5.0, 300.0),
             "controller.boundary_floor": Tunable(0.0, 1.0, log=False)}  # fmt: skip
    ranges = {"omega_o": (5.0, 300.0), "boundary_floor": (0.0, 1.0)}
    # a linear floor at 0 is where δ0 is off, not a limit
    found = limited_by_range({"omega_o": 297.6, "boundary_floor": 0.0}, space, 2, ranges)
    assert found == {"omega_o": "high"}


def test_successive_halvings_promotion_rule():
    """ASHA's rule (Li et al. 2020; Optuna's SuccessiveHalvingPruner): the best ⌊n/η⌋ of the n
    trials that reached a horizon go on, the best one while n < 2η; an infeasible trial never."""
    from robtrack.tuning import promoted

    assert promoted(0.5, [0.5], 3)  # the first trial always goes on
    assert not promoted(0.6, [0.5, 0.6], 3)  # n = 2 < 2η: only the best
    assert promoted(0.4, [0.5, 0.6, 0.4], 3)
    competing = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]  # n = 7, η = 3: the best 2
    assert promoted(0.2, competing, 3) and not promoted(0.3, competing, 3)
    assert promoted(0.3, competing, 2)  # η = 2: the best 3
    assert not promoted(None, [None, 0.5], 3)  # infeasible at this horizon
    assert promoted(0.5, [None, None, 0.5], 3)  # the others infeasible: it is the best


def test_a_multi_fidelity_study_chooses_only_among_trials_that_finished_the_longest(tmp_path):
    """With horizons 0.3 → 0.6 s, every trial runs the first; the ones that go on run the
    second, and only those can be feasible: the chosen gains are judged at the longest horizon,
    trials.csv says how far each went and study.json what it cost."""
    import csv

    settings = TuneSettings(law="adrc", trials=8, seeds=1, horizons=(0.3, 0.6),
                            reduction_factor=2)  # fmt: skip
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "m", QUICK[1:], progress=False)
    fidelity = study["fidelity"]
    assert fidelity["horizons"] == [0.3, 0.6] and fidelity["reduction_factor"] == 2
    per = fidelity["trials_per_horizon"]
    assert per[0] == 8 and 1 <= per[1] < 8  # the start goes on; not every trial does
    assert fidelity["simulated_seconds"] == pytest.approx(8 * 0.3 + per[1] * 0.6)
    assert fidelity["share_of_single_fidelity"] < 1.0
    with open(tmp_path / "m" / "trials.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert sorted({float(r["horizon"]) for r in rows}) == [0.3, 0.6]
    assert all(r["feasible"] == "False" for r in rows if float(r["horizon"]) < 0.6)
    assert study["best"] is not None
    best = next(r for r in rows if int(r["trial"]) == study["best"]["trial"])
    assert float(best["horizon"]) == 0.6
    # the same study on two workers, stopped after two rounds and resumed: the horizons'
    # decisions are made in trial order from what was told, never from a killed trial
    two = TuneSettings(**{**settings.__dict__, "workers": 2})
    tune(CONFIGS / "case1.yaml", two, tmp_path / "m2", QUICK[1:], progress=False, stop_after=4)
    again = tune(CONFIGS / "case1.yaml", two, tmp_path / "m2", QUICK[1:], progress=False)
    assert again["fidelity"] == fidelity and again["best"]["trial"] == study["best"]["trial"]
    with open(tmp_path / "m2" / "trials.csv", newline="") as f:
        assert list(csv.DictReader(f)) == rows


def test_horizons_are_checked_before_anything_runs():
    for bad in ((10.0, 5.0), (0.0,), (1.0, float("inf")), tuple(range(1, 11))):
        with pytest.raises(InputError, match="--horizons"):
            TuneSettings(law="adrc", horizons=bad).check()
    with pytest.raises(InputError, match="--reduction-factor"):
        TuneSettings(law="adrc", reduction_factor=1).check()


def test_a_drifting_training_run_makes_a_trial_infeasible_when_asked():
    from robtrack.tuning import CONSTRAINTS, _constraints, drifting_runs

    runs = [{"status": "ok", "summary": {"drift_verdict": v}} for v in ("drifting", "settled")]
    runs.append({"status": "diverged", "summary": None})
    assert drifting_runs(runs) == 1
    metrics = {"diverged": 0, "failed": 0, "peak_torque": 1.0, "torque_variation": 1.0}
    asked = _constraints(metrics, TuneSettings(law="adrc", no_drifting=True), 0, 1)
    assert dict(zip(CONSTRAINTS, asked, strict=True))["runs_drifting"] == 1.0
    assert all(v <= 0 for v in _constraints(metrics, TuneSettings(law="adrc"), 0, 1))


@pytest.mark.parametrize("law", sorted(CONTROLLERS))
def test_every_registered_hand_family_turns_tunables_only(law):
    """The hand family (the protocol's yardstick) scales declared tunables, never a key the
    tuner cannot search; every law the report compares declares one."""
    from robtrack.comparison import TUNED_LAWS

    spec = CONTROLLERS[law]
    assert set(spec.hand_family) <= set(spec.tunables)
    assert all(exponent != 0 for exponent in spec.hand_family.values())
    if law in TUNED_LAWS:
        assert spec.hand_family


def test_the_hand_family_runs_its_points_after_the_scenarios_own_values(tmp_path, monkeypatch):
    """--hand-family: trial 0 is the scenario's gains (factor 1), then each factor whose point
    lies within the ranges, the family's keys scaled by s**exponent and nothing else moved;
    the best feasible one is tuned.yaml as for a tuning."""
    from robtrack.tuning import FAMILY_FACTORS

    settings = TuneSettings(law="slotine_li", trials=1, seeds=1, hand_family=True)
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "f", QUICK, progress=False)
    family = study["hand_family"]
    assert family["keys"] == {"controller.slotine_lambda": 1.0, "controller.slotine_kd": 1.0}
    assert set(family["factors"]) <= set(FAMILY_FACTORS) and 1.0 in family["factors"]
    assert study["trials_complete"] == len(family["factors"]) > 4
    start = study["start"]["parameters"]
    import csv

    with open(tmp_path / "f" / "trials.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ratios = sorted(float(r["param_slotine_kd"]) / start["slotine_kd"] for r in rows)
    assert ratios == pytest.approx(family["factors"])
    for r in rows:
        s = float(r["param_slotine_kd"]) / start["slotine_kd"]
        assert float(r["param_slotine_lambda"]) == pytest.approx(start["slotine_lambda"] * s)
        assert float(r["param_slotine_gamma"]) == start["slotine_gamma"]
    assert family["best_factor"] in family["factors"]
    import dataclasses

    monkeypatch.setitem(CONTROLLERS, "adrc", dataclasses.replace(CONTROLLERS["adrc"],
                                                                 hand_family={}))  # fmt: skip
    with pytest.raises(InputError, match="hand family"):
        TuneSettings(law="adrc", hand_family=True).check()


def test_studies_tuned_at_once_on_a_shared_pool_are_the_studies_tuned_one_by_one(
    tmp_path, monkeypatch
):
    """The report tunes two studies at a time on one pool of workers: each study is still a
    function of its own settings and seed, so the trials equal those of the serial tuning."""
    from robtrack import comparison

    monkeypatch.setattr(comparison, "TUNED_LAWS", ("adrc", "hinf"))
    ideal = comparison.Condition("ideal", (0.3, 0.6))
    plan = comparison.TuningPlan(trials=4, seeds=1, budgets=(300.0,), conditions=(ideal,))
    serial = comparison.tune_every_law(CONFIGS, tmp_path / "one", plan, QUICK[1:], 1, False)
    shared = comparison.tune_every_law(CONFIGS, tmp_path / "two", plan, QUICK[1:], 2, False)
    for name in ("adrc@300", "hinf@300"):
        a, b = serial["ideal"][0][name], shared["ideal"][0][name]
        assert a["convergence_curve"] == b["convergence_curve"] and a["fidelity"] == b["fidelity"]
        law = name.split("@")[0]
        rows = [(tmp_path / run / "ideal" / f"{law}-300" / "trials.csv").read_text()
                for run in ("one", "two")]  # fmt: skip
        assert rows[0] == rows[1]


def test_a_range_end_is_pushed_out_while_the_incumbent_sits_at_it():
    from robtrack.search_space import WIDEN_FACTOR, widened_range, widened_ranges, widenings
    from robtrack.tunable import Tunable

    assert widened_range(1.0, 400.0, True, 0, 2) == (1.0, 400.0 * WIDEN_FACTOR**2)
    assert widened_range(0.0, 1.0, False, 3, 1) == (0.0, 2.0)  # a linear floor at 0 stays
    assert widenings((0.25, 1600.0), (1.0, 400.0), True, 2) == (1, 1)
    assert widenings((0.25, 1601.0), (1.0, 400.0), True, 2) is None
    assert widenings((1.0, 400.0 * 4**3), (1.0, 400.0), True, 2) is None  # beyond the most
    space = {"controller.kp": Tunable(1.0, 400.0, log=True, per_joint=True)}
    base = {"kp_1": (1.0, 400.0), "kp_2": (1.0, 400.0)}
    # the incumbent at kp_2's high end: that end, and only it, goes out once per trial told
    first = widened_ranges(space, 2, base, None, {"kp_1": 20.0, "kp_2": 390.0}, 2)
    assert first == {"kp_1": (1.0, 400.0), "kp_2": (1.0, 1600.0)}
    second = widened_ranges(space, 2, base, first, {"kp_1": 20.0, "kp_2": 1500.0}, 2)
    assert second["kp_2"] == (1.0, 6400.0)
    third = widened_ranges(space, 2, base, second, {"kp_1": 20.0, "kp_2": 6300.0}, 2)
    assert third == second  # at most 2 widenings per end
    # an incumbent that moved away keeps the range it has (a range never shrinks)
    assert widened_ranges(space, 2, base, second, {"kp_1": 20.0, "kp_2": 50.0}, 2) == second


def test_a_study_that_widens_goes_past_a_binding_range_and_a_resume_asks_alike(
    tmp_path, monkeypatch
):
    """ADRC's observer bandwidth with a declared range that binds (5–6 rad/s): with --widen 2
    the incumbent's end is pushed out (×4, twice at most), later trials are asked over the
    wider range, study.json says so, and a study stopped and resumed asks the trials of the
    one that ran through."""
    import csv
    import dataclasses

    from robtrack.tunable import Tunable

    spec = CONTROLLERS["adrc"]
    narrow = dict(spec.tunables)
    narrow["omega_o"] = Tunable(5.0, 6.0, log=True)
    monkeypatch.setitem(CONTROLLERS, "adrc", dataclasses.replace(spec, tunables=narrow))
    settings = TuneSettings(law="adrc", trials=12, seeds=1, sampler_seed=0, widen=2)
    given = [*QUICK, "controller.omega_o=6"]

    def rows(out):
        with open(out / "trials.csv", newline="") as f:
            return [{k: v for k, v in r.items() if k.startswith("param_") or k == "error"}
                    for r in csv.DictReader(f)]  # fmt: skip

    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "w", given, progress=False)
    assert study["search_space"]["omega_o"]["high"] == 6.0
    assert study["widened"]["omega_o"]["high"] in (24.0, 96.0)
    assert max(float(r["param_omega_o"]) for r in rows(tmp_path / "w")) > 6.0
    out = tmp_path / "resumed"
    tune(CONFIGS / "case1.yaml", settings, out, given, progress=False, stop_after=6)
    tune(CONFIGS / "case1.yaml", settings, out, given, progress=False)
    assert rows(out) == rows(tmp_path / "w")
    with pytest.raises(InputError, match="--widen"):
        TuneSettings(law="adrc", widen=1, sampler="cmaes").check()


def test_a_trial_asked_over_a_range_no_widening_gives_is_refused():
    from optuna.distributions import FloatDistribution
    from optuna.trial import create_trial

    from robtrack.search_space import search_space
    from robtrack.study_storage import UntrustedStudyError
    from robtrack.tuning import checked_overrides

    space = search_space("adrc", None)
    ranges = {"omega_o": (5.0, 300.0), "omega_c": (1.0, 60.0)}

    def trial(high):
        return create_trial(params={"omega_o": 1000.0, "omega_c": 10.0},
                            distributions={"omega_o": FloatDistribution(5.0, high, log=True),
                                           "omega_c": FloatDistribution(1.0, 60.0, log=True)},
                            value=0.1)  # fmt: skip

    assert checked_overrides(trial(1200.0), space, 2, ranges, "adrc", Path("s.db"), widen=1)
    for high, widen in ((1200.0, 0), (4800.0, 1), (1000.5, 2)):
        with pytest.raises(UntrustedStudyError, match="range"):
            checked_overrides(trial(high), space, 2, ranges, "adrc", Path("s.db"), widen=widen)


def test_a_pickle_in_study_db_is_never_unpickled(tmp_path):
    """Optuna's CMA-ES keeps its optimizer pickled in a trial's system attributes; study.db is
    an input, so the working copy drops them: a crafted one placed there (which would write a
    file when unpickled) does nothing on resume, and the study goes on."""
    import pickle
    import sqlite3

    settings = TuneSettings(law="adrc", trials=12, seeds=1, sampler="cmaes")
    out = tmp_path / "c"
    tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False, stop_after=10)
    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    with sqlite3.connect(out / "study.db") as connection:
        rows = connection.execute("SELECT COUNT(*) FROM trial_system_attributes WHERE key LIKE "
                                  "'cma:optimizer%'").fetchone()  # fmt: skip
        assert rows[0] > 0  # CMA-ES did store its optimizer there
        crafted = json.dumps(pickle.dumps(Payload()).hex())
        connection.execute("UPDATE trial_system_attributes SET value_json = ? WHERE key LIKE "
                           "'cma:optimizer%'", (crafted,))  # fmt: skip
    connection.close()
    study = tune(CONFIGS / "case1.yaml", settings, out, QUICK, progress=False)
    assert not marker.exists()
    assert study["trials_complete"] == 12


def test_trials_stored_once_per_round_read_back_as_optunas_own_add_trials_stores_them(tmp_path):
    """study.db's rows are written in one transaction per round (study_storage._add_finished);
    read back by Optuna they are the trials Optuna's own add_trials would have stored: numbers,
    states, times, parameters with their distributions, values (an infinite one too),
    intermediate values, user and system attributes (constraints)."""
    import optuna

    from robtrack.study_storage import StoredStudy, open_study, working_copy

    memory = optuna.create_study(storage=optuna.storages.InMemoryStorage())
    for k in range(5):
        trial = memory.ask()
        x = trial.suggest_float("kp_1", 1.0, 400.0 * 4 ** (k // 3), log=True)
        trial.suggest_float("delta", 0.0, 1.0)
        trial.set_user_attr("metrics", {"error": 0.1 * k, "diverged": 0, "nan": float("nan")})
        trial.set_user_attr("rung_errors", [0.2, None])
        trial.set_constraint("runs_lost", float(k % 2))
        trial.report(0.5 * x, step=0)
        if k == 3:
            memory.tell(trial, state=optuna.trial.TrialState.FAIL)
        else:
            memory.tell(trial, math.inf if k == 4 else 0.01 * x)
    trials = sorted(memory.get_trials(deepcopy=False), key=lambda t: t.number)
    ours = StoredStudy(open_study(tmp_path / "ours.db", ["minimize"], None))
    assert ours.persist(trials[:2]) == 2 and ours.persist(trials) == 3  # one round, the next
    theirs = open_study(tmp_path / "theirs.db", ["minimize"], None)
    theirs.add_trials(trials)

    def read(db):
        return optuna.load_study(study_name="robtrack", storage=f"sqlite:///{db}").trials

    assert read(tmp_path / "ours.db") == read(tmp_path / "theirs.db")
    assert [t.number for t in read(tmp_path / "ours.db")] == [0, 1, 2, 3, 4]
    copy = working_copy(
        optuna.load_study(study_name="robtrack", storage=f"sqlite:///{tmp_path / 'ours.db'}"), None
    )
    assert len(copy.trials) == 5


def test_a_trial_solved_its_p_once_and_its_runs_give_what_runs_solving_their_own_give(tmp_path):
    """A law that needs P has it solved once per trial, in the tuning process, and its runs
    told it: the trial's error is bit for bit that of robtrack run on tuned.yaml, which solves
    P itself, on the same training seed."""
    from robtrack.experiment import simulate_summarized
    from robtrack.scenario import load_scenario, overrides_from_file

    settings = TuneSettings(law="theorem1", trials=3, seeds=1, sampler_seed=2)
    study = tune(CONFIGS / "case1.yaml", settings, tmp_path / "t1", QUICK, progress=False)
    texts = overrides_from_file(tmp_path / "t1" / "tuned.yaml")
    assert 'controller.P="solve"' in texts
    seed = study["training_seeds"][0]
    scenario = load_scenario(CONFIGS / "case1.yaml", [*QUICK, *texts, f"switching.seed={seed}"])
    _, summary = simulate_summarized(scenario)
    assert max(summary["rms_error_final"]) == study["best"]["metrics"]["error"]
