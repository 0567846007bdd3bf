"""The CLI and its streams and files: pipes, encodings, full disks, damaged plans."""

from __future__ import annotations

import errno
import os
import re
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from vacfix.cli.main import main
from vacfix.errors import PlanFileError

QUICK = ["--nmax", "2", "--no-report", "--quiet"]


def vacfix(*args: str, env: dict[str, str] | None = None, cwd: Path | None = None, **kw) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "vacfix", *args], capture_output=True, text=True, cwd=cwd,
                          env=dict(os.environ, **(env or {})), timeout=300, **kw)


def test_a_closed_stdout_pipe_does_not_change_the_exit_code(tmp_path):
    # --press 400: the plan fails screws, exit 1; `| true` closes the pipe before the summary is printed.
    alone = vacfix("demo", "--out", str(tmp_path / "a"), *QUICK, "--press", "400")
    assert alone.returncode == 1
    piped = subprocess.run(f"{sys.executable} -m vacfix demo --out {tmp_path / 'b'} {' '.join(QUICK)} --press 400 | true; "
                           "exit ${PIPESTATUS[0]}", shell=True, executable="/bin/bash", capture_output=True, text=True, timeout=300)
    assert piped.returncode == 1, piped.stderr
    assert "Traceback" not in piped.stderr and "BrokenPipe" not in piped.stderr
    assert (tmp_path / "b" / "plan.json").exists()


def test_an_ascii_terminal_gets_escapes_not_a_crash(tmp_path):
    proc = vacfix("demo", "--out", str(tmp_path / "o"), "--nmax", "2", "--no-report", env={"PYTHONIOENCODING": "ascii"})
    assert proc.returncode in (0, 1), proc.stderr
    assert "Traceback" not in proc.stderr and "N\\xb7mm" in proc.stdout + proc.stderr


def test_a_full_disk_while_writing_is_exit_2_with_path_and_reason(tmp_path):
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, resource.RLIM_INFINITY))

    out = tmp_path / "demo"
    proc = vacfix("demo", "--out", str(out), *QUICK, preexec_fn=limit)
    assert proc.returncode == 2, proc.stderr
    line = [ln for ln in proc.stderr.splitlines() if ln.startswith("vacfix: error")]
    assert len(line) == 1 and re.search(rf"cannot write '{re.escape(str(out))}/[\w.]+': the file is too large", line[0]), line
    assert "Traceback" not in proc.stderr and sorted(os.listdir(tmp_path)) == []


def test_an_os_error_outside_the_output_folder_is_exit_2(tmp_path, monkeypatch, capsys):
    import vacfix.cli.commands as commands

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", "/var/tmp/x")

    monkeypatch.setattr(commands, "load_part", full)
    assert main(["demo", "--out", str(tmp_path / "o"), *QUICK]) == 2
    err = capsys.readouterr().err
    assert "cannot write '/var/tmp/x': the disk is full" in err and "Traceback" not in err
    assert os.listdir(tmp_path) == []


def test_a_plan_file_error_from_the_reader_is_exit_2(tmp_path, monkeypatch, capsys):
    import vacfix.io.plan_file as plan_file

    (tmp_path / "plan.json").write_text("{}")

    def damaged(path):
        raise PlanFileError(f"'{path}': inputs.mesh.transform must be a 4x4 matrix, got 2x2: re-run `vacfix plan`")

    monkeypatch.setattr(plan_file, "read_plan", damaged)
    assert main(["report", str(tmp_path / "plan.json"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "inputs.mesh.transform must be a 4x4 matrix" in err
    assert sorted(os.listdir(tmp_path)) == ["plan.json"]


@pytest.mark.parametrize("args", [["--debug"], []])
def test_debug_shows_the_traceback_of_a_bug_only(tmp_path, monkeypatch, capsys, args):
    import vacfix.cli.commands as commands

    def bug(*a, **k):
        raise ZeroDivisionError("simulated bug")

    monkeypatch.setattr(commands, "load_part", bug)
    argv = ["demo", "--out", str(tmp_path / "o"), *QUICK, *args]
    if args:
        with pytest.raises(ZeroDivisionError):
            main(argv)
    else:
        assert main(argv) == 3
        assert "this is a bug" in capsys.readouterr().err
