"""Ctrl-C and SIGTERM at any moment: exit 130 / 143, one line, no traceback, nothing written.

Each child gets SIGINT's default disposition: a process started from a
background job (``nohup ... &``) inherits SIGINT as ignored, and so would the
child, which would then (rightly) ignore the test's Ctrl-C.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sigint import default_sigint

QUICK = ["--nmax", "2", "--no-report", "--quiet"]


def spawn(*args: str, cwd: Path | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "vacfix", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=cwd, preexec_fn=default_sigint)


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("warning:")]
    assert "Traceback" not in err, err
    assert len(lines) == 1, err
    return lines[0]


def test_the_test_children_get_thedefault_sigint_disposition():
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)  # as in a background job
    try:
        out = subprocess.run([sys.executable, "-c", "import signal; print(signal.getsignal(signal.SIGINT))"],
                             capture_output=True, text=True, preexec_fn=default_sigint).stdout
    finally:
        signal.signal(signal.SIGINT, old)
    assert "default_int_handler" in out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_keeps_previous_folder_and_no_litter(tmp_path, sig):
    from vacfix.cli.main import main

    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), *QUICK]) in (0, 1)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # Interrupt a second run in the middle of writing its report (the slowest part).
    proc = spawn("demo", "--out", str(out), "--quiet", "--nmax", "2")
    deadline = time.time() + 120
    while time.time() < deadline and not any(".vacfix-tmp" in p.name for p in tmp_path.iterdir()):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == (130 if sig == signal.SIGINT else 143), err
    assert one_line(err) == f"vacfix: {'interrupted' if sig == signal.SIGINT else 'terminated'}; nothing was written"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo"]
    assert not _still_running(str(out))  # nor a forked child still drawing figures


def _still_running(marker: str) -> list[int]:
    """Processes whose command line holds marker (a forked child has its parent's)."""
    found = []
    for entry in Path("/proc").iterdir():
        try:
            cmd = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if marker.encode() in cmd and entry.name.isdigit():
            found.append(int(entry.name))
    return found


def test_interrupt_while_the_figures_are_drawn_on_two_cores(tmp_path):
    # The report's force figures are drawn on a forked child meanwhile: the run still ends at once, with its
    # one line, nothing written, and no process of it left behind.
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one core: vacfix forks no child to draw figures")
    out = tmp_path / "demo"
    proc = spawn("demo", "--out", str(out), "--nmax", "2")
    _read_until(proc, "drawing the figures")
    deadline = time.monotonic() + 30
    while not _children(proc.pid) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    assert _children(proc.pid), "no forked child drew figures"
    proc.send_signal(signal.SIGINT)
    t = time.monotonic()
    _, rest = proc.communicate(timeout=120)
    assert time.monotonic() - t < 10
    assert proc.returncode == 130, rest
    assert one_line(rest) == "vacfix: interrupted; nothing was written"
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == []
    assert not _still_running(str(out))


def _read_until(proc: subprocess.Popen[str], text: str) -> None:
    """Read the command's progress lines until one holds text."""
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if text in line:
            return
    raise AssertionError(f"no progress line with {text!r}: " + "".join(seen))


def _children(pid: int) -> list[int]:
    """The live processes whose parent is pid."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if fields[0] != "Z" and int(fields[1]) == pid:
            found.append(int(entry.name))
    return found


def test_interrupt_during_the_long_search_is_prompt(tmp_path):
    # The 3-module search on the example runs for seconds in compiled code; it expands in steps and
    # reports progress about every second, so an interrupt takes effect at the next step.
    out = tmp_path / "demo"
    proc = spawn("demo", "--out", str(out), "--no-report", "--nmin", "3", "--time-limit", "0")
    _read_until(proc, "configurations scored")
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    assert proc.returncode == 130, rest
    assert "interrupted; nothing was written" in rest and "Traceback" not in rest
    assert "configurations scored" not in rest  # stopped at the next step, not at the end of the search
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == []


# Ctrl-C while the command starts: the imports of numpy, scipy, trimesh, numba (some of which
# catch BaseException around optional imports, which used to swallow the interrupt).
EARLY = [0.15, 0.25, 0.35, 0.5, 0.7, 0.9, 1.1, 1.4, 1.7, 2.0, 2.4, 2.8]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_in_the_first_seconds(tmp_path, sig):
    for k, delay in enumerate(EARLY):
        work = tmp_path / f"run{k}"
        work.mkdir()
        proc = spawn("demo", "--out", "demo", *QUICK, cwd=work)
        time.sleep(delay)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        assert os.listdir(work) == [], (delay, os.listdir(work))
        if sig == signal.SIGTERM and proc.returncode == -signal.SIGTERM:
            # Before vacfix's handler is installed, SIGTERM's default action ends the process
            # (the shell's status 143): silently, and before anything could be written.
            assert err == "", err
            continue
        if sig == signal.SIGINT and proc.returncode == -signal.SIGINT and k == 0:
            # Only at the first delay, on a loaded machine: a Ctrl-C while the interpreter starts (site, the
            # editable install's path hooks) or imports the package's first lines, before vacfix.cli's
            # handler exists, is Python's: it ends the process by SIGINT (the shell's 130), before
            # anything could be written (measured: 1 in 6 runs at 0.15 s with both cores busy). Seen once in
            # CI: vacfix.cli's import guard had already printed its line when the process ended by SIGINT
            # all the same; either way the user sees at most that one line and nothing on disk.
            assert err == "" or one_line(err) == "vacfix: interrupted; nothing was written", err
            continue
        assert proc.returncode == (130 if sig == signal.SIGINT else 143), (delay, proc.returncode, err)
        assert one_line(err).startswith(f"vacfix: {'interrupted' if sig == signal.SIGINT else 'terminated'}"), (delay, err)


def test_ctrl_c_while_bad_input_is_reported_is_still_130(tmp_path):
    # A plain bad-input run is over in a fraction of a second; a Ctrl-C in that time is 130 or the run's 2.
    proc = spawn("plan", str(tmp_path / "none.stl"), "--screws", "x.yaml", "--out", str(tmp_path / "o"))
    time.sleep(0.15)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode == -signal.SIGINT:
        # As in the test above: a Ctrl-C while the command line itself loads (vacfix.cli's import guard printed
        # its one line) has been seen to end the process by SIGINT all the same (the shell's 130), on a loaded
        # CI machine; the user sees that one line and nothing on disk.
        assert err == "" or one_line(err) == "vacfix: interrupted; nothing was written", err
        return
    assert proc.returncode in (2, 130), err
    one_line(err)


def test_ctrl_c_before_the_handlers_are_in_place_is_one_line_and_130(monkeypatch, capsys):
    """A Ctrl-C in the first moments of start-up, before vacfix's handlers are installed, is Python's
    KeyboardInterrupt: main still answers with the one line and 130 (seen in CI on a slow machine: a
    traceback and death by SIGINT, at 0.15 s into a bad-input run)."""
    import importlib

    cli_main = importlib.import_module("vacfix.cli.main")  # the module (vacfix.cli.main is also the name of its function)

    def interrupted_install(keep_blocked: bool = False):
        raise KeyboardInterrupt

    from vacfix.io import signals

    monkeypatch.setattr(signals, "_committed", [])  # what the (skipped) installation clears: nothing of this run is written
    monkeypatch.setattr(cli_main, "install_signal_handlers", interrupted_install)
    assert cli_main.main(["plan", "none.stl", "--screws", "x.yaml"]) == 130
    assert capsys.readouterr().err.strip() == "vacfix: interrupted; nothing was written"
