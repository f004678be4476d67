"""robtrack replaces or deletes only what it wrote: every existing path at ``--out`` that is not
a robtrack output of the same kind is refused (exit 2, one line naming it) and left
byte-identical."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from tests.conftest import CONFIGS
from tests.test_cli import robtrack

RUN = ("run", str(CONFIGS / "case1.yaml"), "--no-plots", "--set", "simulation.t_final=0.2")


def snapshot(root: Path) -> dict[str, tuple]:
    """Every entry under ``root`` (links not followed): its kind, bytes or link target, mode,
    inode and modification time: what "byte-identical, nothing touched" compares."""
    found: dict[str, tuple] = {}
    for folder, dirs, files in os.walk(root, followlinks=False):
        for name in [".", *dirs, *files]:
            path = Path(folder) / name if name != "." else Path(folder)
            info = os.lstat(path)
            if os.path.islink(path):
                content: object = os.readlink(path)
            elif path.is_file():
                content = path.read_bytes()
            else:
                content = None
            found[str(path.relative_to(root.parent))] = (content, info.st_mode, info.st_ino,
                                                          info.st_mtime_ns)  # fmt: skip
    return found


def refused(proc, path: Path) -> None:
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert str(path) in lines[0] and "nothing was changed" in lines[0], lines[0]


def user_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "mine"
    (folder / "sub").mkdir(parents=True)
    (folder / "notes.txt").write_text("keep")
    (folder / "sub" / "data.csv").write_text("1,2\n")
    return folder


def test_run_into_a_folder_robtrack_did_not_write_is_refused_and_leaves_it_untouched(tmp_path):
    folder = user_folder(tmp_path)
    before = snapshot(tmp_path)
    refused(robtrack(*RUN, "--out", folder), folder)
    assert snapshot(tmp_path) == before  # not even a lock file beside it


def test_a_folder_holding_only_robtrack_like_files_but_no_marker_is_refused(tmp_path):
    folder = tmp_path / "old"
    folder.mkdir()
    (folder / "summary.json").write_text("{}")
    before = snapshot(tmp_path)
    refused(robtrack(*RUN, "--out", folder), folder)
    assert snapshot(tmp_path) == before


def test_run_onto_a_file_is_refused_and_the_file_kept(tmp_path):
    path = tmp_path / "results.txt"
    path.write_text("keep")
    before = snapshot(tmp_path)
    refused(robtrack(*RUN, "--out", path), path)
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("points_to", ["user folder", "robtrack run", "nothing"])
def test_a_symlink_at_out_is_refused_never_renamed(tmp_path, points_to):
    link = tmp_path / "link"
    if points_to == "user folder":
        target = user_folder(tmp_path)
    elif points_to == "robtrack run":
        target = tmp_path / "run"
        assert robtrack(*RUN, "--out", target).returncode == 0
    else:
        target = tmp_path / "gone"
    link.symlink_to(target)
    before = snapshot(tmp_path)
    refused(robtrack(*RUN, "--out", link), link)
    assert snapshot(tmp_path) == before


def test_out_dot_in_a_users_folder_is_refused(tmp_path):
    folder = user_folder(tmp_path)
    before = snapshot(tmp_path)
    proc = robtrack(*RUN, "--out", ".", cwd=folder)
    refused(proc, folder)
    assert snapshot(tmp_path) == before


def test_out_home_is_refused(tmp_path, monkeypatch):
    home = tmp_path / "home"
    (home / ".config").mkdir(parents=True)
    (home / ".bashrc").write_text("export A=1\n")
    monkeypatch.setenv("HOME", str(home))
    before = snapshot(tmp_path)
    proc = robtrack(*RUN, "--out", os.path.expanduser("~"))
    refused(proc, home)
    assert snapshot(tmp_path) == before


def test_an_empty_folder_is_filled_in_place_and_a_robtrack_run_replaced(tmp_path):
    folder = tmp_path / "empty"
    folder.mkdir()
    inode = os.lstat(folder).st_ino
    assert robtrack(*RUN, "--out", folder).returncode == 0
    assert os.lstat(folder).st_ino == inode  # the same folder (a shell's cwd stays valid)
    assert {".robtrack", "summary.json", "scenario.yaml", "trace.h5"} <= set(os.listdir(folder))
    (folder / "stale.txt").write_text("from an earlier run of robtrack's")
    assert robtrack(*RUN, "--out", folder).returncode == 0  # a robtrack run: replaced whole
    assert not (folder / "stale.txt").exists()
    assert [p for p in tmp_path.iterdir() if ".old-" in p.name or ".tmp-" in p.name] == []


def test_an_output_of_another_kind_is_refused(tmp_path):
    folder = tmp_path / "run"
    assert robtrack(*RUN, "--out", folder).returncode == 0
    before = snapshot(tmp_path)
    sweep = CONFIGS / "sweeps" / "case1_seeds.yaml"
    proc = robtrack("compare", sweep, "--out", folder, "--workers", "1")
    assert proc.returncode == 2 and "holds a robtrack run output" in proc.stderr, proc.stderr
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command", ["compare", "tune", "report", "plot"])
def test_every_command_refuses_a_users_folder(tmp_path, command):
    folder = user_folder(tmp_path)
    if command == "compare":
        args = ("compare", CONFIGS / "sweeps" / "case1_seeds.yaml", "--workers", "1")
    elif command == "tune":
        args = ("tune", CONFIGS / "case1.yaml", "--law", "slotine_li", "--trials", "1")
    elif command == "report":
        args = ("report", "--quick")
    else:
        run = tmp_path / "run"
        assert robtrack(*RUN, "--out", run).returncode == 0
        args = ("plot", run / "trace.h5")
    before = snapshot(tmp_path)
    refused(robtrack(*args, "--out", folder), folder)
    assert snapshot(tmp_path) == before


def test_leftovers_that_are_not_robtrack_folders_are_never_removed(tmp_path):
    from robtrack.io import tidy_leftovers

    (tmp_path / ".x.old-1").mkdir()
    (tmp_path / ".x.old-1" / "notes.txt").write_text("mine")
    (tmp_path / ".x.tmp-2").write_text("a file")
    (tmp_path / ".y.old-3").symlink_to(tmp_path / ".x.old-1")
    before = snapshot(tmp_path)
    tidy_leftovers(tmp_path)
    assert snapshot(tmp_path) == before


def test_a_staging_folder_whose_writer_was_killed_while_marking_it_is_tidied(tmp_path):
    """Found by the SIGKILL test on a clean clone: a kill between write_marker's temporary file
    and its rename left `.run.tmp-*` holding only `.robtrack.<pid>.tmp`, neither marked nor
    empty, so no later writer removed it. Such a staging folder is robtrack's; a user's file of
    another name beside the temporary one still keeps the folder."""
    from robtrack.io import tidy_leftovers

    killed = tmp_path / ".run.tmp-abc123"
    killed.mkdir()
    (killed / ".robtrack.4242.tmp").write_text('{"robtrack": "run"')  # cut short
    mine = tmp_path / ".run.tmp-def456"
    mine.mkdir()
    (mine / ".robtrack.4243.tmp").write_text("")
    (mine / "notes.txt").write_text("mine")
    not_staging = tmp_path / ".run.old-aaa"
    not_staging.mkdir()
    (not_staging / ".robtrack.4244.tmp").write_text("")
    tidy_leftovers(tmp_path, "run")
    assert not killed.exists()
    assert (mine / "notes.txt").read_text() == "mine" and not_staging.exists()


@pytest.mark.parametrize("command", ["tune", "plot"])
def test_a_dangling_symlink_or_a_read_only_folder_at_out_exits_2(tmp_path, command):
    run = tmp_path / "run"
    assert robtrack(*RUN, "--out", run).returncode == 0
    if command == "tune":
        args = ("tune", CONFIGS / "case1.yaml", "--law", "adrc", "--trials", "1", "--seeds", "1",
                "--set", "simulation.t_final=0.2")  # fmt: skip
    else:
        args = ("plot", run / "trace.h5")
    link = tmp_path / "dangling"
    link.symlink_to(tmp_path / "nowhere")
    proc = robtrack(*args, "--out", link)
    refused(proc, link)
    assert os.readlink(link) == str(tmp_path / "nowhere")
    if os.geteuid() == 0:
        return  # root writes into read-only folders: the rest cannot be shown as root
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        proc = robtrack(*args, "--out", locked / "inside")
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert str(locked) in proc.stderr
    finally:
        locked.chmod(0o755)


def test_a_run_robtrack_wrote_before_the_marker_is_replaced_and_one_with_a_users_file_is_not(
    tmp_path,
):
    """Outputs of robtrack before the marker (an old results/case1 under `make run`) hold only
    robtrack's file names and a summary.json with its keys: they are replaced; a user's file
    beside them makes the folder the user's."""
    import json

    old = tmp_path / "case1"
    (old / "figures").mkdir(parents=True)
    (old / "summary.json").write_text(json.dumps({"provenance": {}, "scenario_sha256": "x"}))
    (old / "scenario.yaml").write_text("name: case1\n")
    (old / "trace.h5").write_bytes(b"old")
    mixed = tmp_path / "mixed"
    shutil.copytree(old, mixed)
    (mixed / "notes.txt").write_text("mine")
    before = snapshot(mixed)
    refused(robtrack(*RUN, "--out", mixed), mixed)
    assert snapshot(mixed) == before
    assert robtrack(*RUN, "--out", old).returncode == 0
    assert (old / ".robtrack").is_file() and (old / "trace.h5").read_bytes() != b"old"
