"""Output folders: only vacfix's own folders are replaced, whole, atomically, one run at a time."""

from __future__ import annotations

import errno
import fcntl
import json
import os
import signal
import time
from pathlib import Path

import pytest

from sigint import python_sigint
from vacfix.errors import OutputError
from vacfix.io import outdir
from vacfix.io.outdir import LOCK_TAG, MANIFEST, MARKER, OLD_TAG, TMP_TAG, OutputDir, listing


def write(out: Path, files: dict[str, str], **kw) -> None:
    """One run that writes ``files`` (relative paths) into ``out``."""
    with OutputDir(out, **kw) as od, od.stage() as tmp:
        for name, text in files.items():
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / name).write_text(text)


def litter(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if TMP_TAG in p.name or OLD_TAG in p.name or LOCK_TAG in p.name)


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    return work


def test_a_new_folder_has_marker_and_manifest(cwd):
    write(cwd / "out", {"plan.json": "1", "sub/a.txt": "2"})
    assert (cwd / "out" / MARKER).is_file()
    entries = json.loads((cwd / "out" / MANIFEST).read_text())["entries"]
    assert entries == ["plan.json", "sub/", "sub/a.txt"]
    assert sorted(os.listdir(cwd)) == ["out"]


def test_a_vacfix_folder_is_replaced_whole(cwd):
    write(cwd / "out", {"a.txt": "old", "old.txt": "x"})
    write(cwd / "out", {"a.txt": "new"})
    assert (cwd / "out" / "a.txt").read_text() == "new" and not (cwd / "out" / "old.txt").exists()
    assert litter(cwd) == []


def test_through_a_symlink_the_target_is_replaced_and_the_link_kept(cwd):
    real = cwd / "real"
    write(real, {"a.txt": "old"})
    (cwd / "link").symlink_to(real)
    write(cwd / "link", {"a.txt": "new"})
    assert (cwd / "link").is_symlink() and (real / "a.txt").read_text() == "new"
    assert sorted(os.listdir(cwd)) == ["link", "real"]


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize("extra", ["notes.txt", ".hidden", "photos/", "sub/mine.txt"])
def test_an_added_entry_stops_the_replace(cwd, extra, force):
    out = cwd / "out"
    write(out, {"plan.json": "1", "sub/a.txt": "2"})
    target = out / extra.rstrip("/")
    if extra.endswith("/"):
        target.mkdir()
        (target / "IMG.jpg").write_text("photo")
    else:
        target.write_text("mine")
    with pytest.raises(OutputError, match=rf"holds '{extra}', which vacfix did not write.*--force does not change this"):
        OutputDir(out, force=force)
    assert target.exists() and (out / "plan.json").exists()


def test_an_entry_added_during_the_run_stops_the_swap(cwd):
    out = cwd / "out"
    write(out, {"a.txt": "old"})
    with pytest.raises(OutputError, match="notes.txt"):
        with OutputDir(out) as od, od.stage() as tmp:
            (tmp / "a.txt").write_text("new")
            (out / "notes.txt").write_text("written while vacfix worked")
    assert (out / "a.txt").read_text() == "old" and (out / "notes.txt").exists()
    assert litter(cwd) == []


def test_no_marker_with_foreign_files_is_refused_even_with_force(cwd):
    out = cwd / "out"
    out.mkdir()
    (out / "invoice.pdf").write_text("x")
    (out / "plan.json").write_text("x")
    for force in (False, True):
        with pytest.raises(OutputError, match="was not written by vacfix: it holds 'invoice.pdf'"):
            OutputDir(out, force=force)
    assert (out / "invoice.pdf").exists()


def test_no_marker_and_only_vacfix_names_needs_force(cwd):
    out = cwd / "out"
    out.mkdir()
    (out / "plan.json").write_text("x")
    (out / "fig_ft.png").write_text("x")
    with pytest.raises(OutputError, match="no vacfix marker.*pass --force"):
        OutputDir(out)
    write(out, {"plan.json": "new"}, force=True)
    assert sorted(listing(out)) == ["plan.json"]


def test_an_empty_folder_is_fine_without_force(cwd):
    (cwd / "out").mkdir()
    write(cwd / "out", {"a": "1"})
    assert (cwd / "out" / "a").exists()


def test_a_marker_without_manifest_is_judged_by_vacfix_names(cwd):
    out = cwd / "out"
    out.mkdir()
    (out / MARKER).write_text("old vacfix")
    (out / "plan.json").write_text("x")
    (out / "frames_screw0").mkdir()
    (out / "frames_screw0" / "frame_000.png").write_text("x")
    write(out, {"plan.json": "new"})  # written by an older vacfix: replaced
    (out / "invoice.pdf").write_text("x")
    (out / MANIFEST).unlink()
    with pytest.raises(OutputError, match="invoice.pdf"):
        OutputDir(out)


@pytest.mark.parametrize("where, why", [
    (".", "is the working directory"),
    ("sub/..", "is the working directory"),
    ("..", "is a folder above the working directory"),
    ("/", "is the root folder"),
])
def test_protected_folders_are_never_replaced(cwd, where, why):
    with pytest.raises(OutputError, match=why):
        OutputDir(where, force=True)


def test_home_and_the_inputs_folder_are_never_replaced(cwd, tmp_path):
    with pytest.raises(OutputError, match="is your home folder"):
        OutputDir(tmp_path / "home", force=True)
    inputs = tmp_path / "data" / "inputs"
    inputs.mkdir(parents=True)
    (inputs / "part.stl").write_text("solid")
    with pytest.raises(OutputError, match="holds the input file"):
        OutputDir(inputs, force=True, inputs=[inputs / "part.stl"])
    with pytest.raises(OutputError, match="holds the input file"):  # a folder above the input too
        OutputDir(tmp_path / "data", force=True, inputs=[inputs / "part.stl"])


def test_a_second_run_on_the_same_folder_refuses_at_once(cwd):
    out = cwd / "out"
    with OutputDir(out):
        with pytest.raises(OutputError, match=rf"another vacfix run \(process {os.getpid()}\) is writing"):
            with OutputDir(out):
                pass
    assert litter(cwd) == []  # the lock file goes with the run
    write(out, {"a": "1"})  # and the lock is free again


def test_a_lock_left_by_a_killed_run_is_taken_over(cwd):
    (cwd / f".out{LOCK_TAG}").write_text("12345\n")  # no process holds it
    write(cwd / "out", {"a": "1"})
    assert litter(cwd) == []


def test_stale_temporaries_are_removed_by_the_next_run(cwd):
    out = cwd / "out"
    write(out, {"a": "1"})
    for name in (f".out{TMP_TAG}dead1", f".out{OLD_TAG}dead2"):
        (cwd / name).mkdir()
        (cwd / name / MARKER).write_text("x")
    (cwd / f".out{TMP_TAG}empty").mkdir()
    (out / f"{TMP_TAG}inner").mkdir()
    (out / f"{TMP_TAG}inner" / MARKER).write_text("x")
    foreign = cwd / f".out{TMP_TAG}notours"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("x")  # vacfix's name, but not vacfix's content: kept
    write(out, {"a": "2"})
    assert sorted(os.listdir(cwd)) == sorted(["out", foreign.name])
    assert sorted(os.listdir(out)) == sorted([MARKER, MANIFEST, "a"])


def test_fallback_two_renames_and_recovery_of_a_missing_target(cwd, monkeypatch):
    out = cwd / "out"
    write(out, {"a": "old"})
    monkeypatch.setenv("VACFIX_SWAP", "rename")
    write(out, {"a": "new"})
    assert (out / "a").read_text() == "new" and litter(cwd) == []
    # What a kill between the two renames leaves: the old folder aside, the new one under its temporary name.
    os.rename(out, cwd / f".out{OLD_TAG}x")
    (cwd / f".out{TMP_TAG}y").mkdir()
    (cwd / f".out{TMP_TAG}y" / MARKER).write_text("x")
    with OutputDir(out):
        assert (out / "a").read_text() == "new"  # put back before anything else
    assert litter(cwd) == []


def test_update_mode_adds_files_and_keeps_everything_else(cwd):
    out = cwd / "out"
    write(out, {"plan.json": "1", "report.html": "old"})
    (out / "photos").mkdir()
    (out / "photos" / "rig.jpg").write_text("photo")
    with OutputDir(out, mode="update") as od, od.stage() as tmp:
        (tmp / "report.html").write_text("new")
        (tmp / "frames_screw0").mkdir()
        (tmp / "frames_screw0" / "frame_000.png").write_text("f")
    assert (out / "report.html").read_text() == "new" and (out / "photos" / "rig.jpg").exists()
    manifest = set(json.loads((out / MANIFEST).read_text())["entries"])
    assert {"plan.json", "report.html", "frames_screw0/", "frames_screw0/frame_000.png"} <= manifest
    assert "photos/" not in manifest and litter(cwd) == []
    with OutputDir(out, mode="update") as od, od.stage() as tmp:  # a vacfix subfolder is replaced too
        (tmp / "frames_screw0").mkdir()
        (tmp / "frames_screw0" / "frame_001.png").write_text("g")
    assert os.listdir(out / "frames_screw0") == ["frame_001.png"]


def test_update_mode_never_overwrites_an_entry_it_did_not_write(cwd):
    out = cwd / "out"
    write(out, {"plan.json": "1"})
    (out / "report.html").write_text("the user's own")
    with pytest.raises(OutputError, match="already holds 'report.html', which vacfix did not write"):
        with OutputDir(out, mode="update") as od, od.stage() as tmp:
            (tmp / "report.html").write_text("new")
    assert (out / "report.html").read_text() == "the user's own" and litter(cwd) == []


def test_update_mode_needs_a_vacfix_folder(cwd):
    (cwd / "Downloads").mkdir()
    (cwd / "Downloads" / "plan.json").write_text("{}")
    with pytest.raises(OutputError, match="was not written by vacfix.*NEW_FOLDER"):
        OutputDir(cwd / "Downloads", mode="update", force=True)
    assert os.listdir(cwd / "Downloads") == ["plan.json"]


@pytest.mark.parametrize("code, reason", [(errno.ENOSPC, "the disk is full"), (errno.EACCES, "permission denied")])
def test_write_errors_name_the_path_and_the_reason(cwd, code, reason):
    out = cwd / "out"
    write(out, {"a": "old"})
    with pytest.raises(OutputError, match=rf"cannot write '{out}/plan.json': {reason}.*nothing was replaced"):
        with OutputDir(out) as od, od.stage() as tmp:
            raise OSError(code, os.strerror(code), str(tmp / "plan.json"))
    assert (out / "a").read_text() == "old" and litter(cwd) == []


@pytest.fixture
def sigint_handled():
    """Python's KeyboardInterrupt on SIGINT, also when the test run inherited SIGINT as ignored."""
    with python_sigint():
        yield


def test_a_swallowed_interrupt_still_stops_the_commit(cwd, sigint_handled):
    out = cwd / "out"
    restore = outdir.install_signal_handlers()
    try:
        with pytest.raises(KeyboardInterrupt):
            with OutputDir(out) as od, od.stage() as tmp:
                (tmp / "a").write_text("1")
                swallowed = False
                try:
                    os.kill(os.getpid(), signal.SIGINT)
                    deadline = time.monotonic() + 10
                    while time.monotonic() < deadline:  # the interrupt arrives between bytecodes
                        pass
                except KeyboardInterrupt:
                    swallowed = True  # what a library's `except BaseException` does
                assert swallowed
    finally:
        restore()
    assert not out.exists() and litter(cwd) == []


def test_parents_created_for_a_run_that_fails_are_removed(cwd):
    with pytest.raises(RuntimeError):
        with OutputDir(cwd / "a" / "b" / "out"):
            raise RuntimeError("the work failed")
    assert os.listdir(cwd) == []


def test_lock_is_an_flock(cwd):
    fd = os.open(cwd / f".out{LOCK_TAG}", os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        with pytest.raises(OutputError, match="another vacfix run"):
            OutputDir(cwd / "out").__enter__()
    finally:
        os.close(fd)
