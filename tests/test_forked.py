"""The forked helper: the child's result when it delivers, the same work done here when it cannot."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

import vacfix._forked as forked
from vacfix._forked import Forked, fork_allowed
from vacfix.io import signals

PARENT = os.getpid()


def _pid_and_list() -> tuple[int, list[int]]:
    return os.getpid(), list(range(100_000))


def _fails_in_the_child() -> int:
    if os.getpid() != PARENT:
        raise RuntimeError("only in the child")
    return os.getpid()


def _dies_in_the_child() -> int:
    if os.getpid() != PARENT:
        os._exit(0)  # leaves without a word: an empty message, exit code 0
    return os.getpid()


def _sleeps_in_the_child() -> int:
    if os.getpid() != PARENT:
        time.sleep(30)  # stuck: no CPU used
    return os.getpid()


def _busy_in_the_child() -> int:
    end = time.monotonic() + 1.5
    while os.getpid() != PARENT and time.monotonic() < end:
        pass  # slow, but working
    return os.getpid()


def _gone(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


def test_the_result_comes_from_a_child_process():
    with Forked(_pid_and_list, allowed=True) as job:
        assert job.forked
        pid, big = job.result()
        assert job.delivered
    assert pid != PARENT  # a different process did the work ...
    assert big == list(range(100_000))  # ... and sent more than one pipe buffer back whole
    assert _gone(pid)
    assert job.result()[0] == pid  # asked again: the same result, no second run


@pytest.mark.parametrize("work", [_fails_in_the_child, _dies_in_the_child])
def test_a_child_that_fails_or_says_nothing_leaves_the_work_to_the_parent(work):
    with Forked(work, allowed=True) as job:
        assert job.result() == PARENT
        assert not job.delivered


def test_an_error_of_the_work_itself_reaches_the_caller_from_the_parent():
    def broken() -> int:
        raise ValueError("bad plan")

    with Forked(broken, allowed=True) as job, pytest.raises(ValueError, match="bad plan"):
        job.result()


def test_a_stuck_child_is_killed_and_the_parent_does_the_work(monkeypatch):
    monkeypatch.setattr(forked, "STUCK_S", 0.5)
    t = time.monotonic()
    with Forked(_sleeps_in_the_child, allowed=True) as job:
        pid = job._pid
        assert job.result() == PARENT and not job.delivered
    assert time.monotonic() - t < 10
    assert pid is not None and _gone(pid)


def test_a_slow_child_that_works_is_waited_for(monkeypatch):
    monkeypatch.setattr(forked, "STUCK_S", 0.5)
    with Forked(_busy_in_the_child, allowed=True) as job:
        assert job.result() != PARENT and job.delivered


def test_leaving_the_block_early_kills_and_reaps_the_child():
    t = time.monotonic()
    with pytest.raises(KeyboardInterrupt), Forked(_sleeps_in_the_child, allowed=True) as job:
        pid = job._pid
        raise KeyboardInterrupt
    assert time.monotonic() - t < 10
    assert pid is not None and _gone(pid)


def test_a_ctrl_c_while_waiting_for_the_child_is_raised_at_once(monkeypatch):
    monkeypatch.setattr(signals, "_active", [True])
    with Forked(_sleeps_in_the_child, allowed=True) as job:
        pid = job._pid
        monkeypatch.setattr(signals, "_received", [signal.SIGINT])
        t = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            job.result()
        assert time.monotonic() - t < 2
    assert pid is not None and _gone(pid)


def test_an_old_interrupt_outside_a_command_does_not_stop_a_library_call(monkeypatch):
    monkeypatch.setattr(signals, "_received", [signal.SIGINT])  # a command interrupted earlier in this process
    with Forked(_busy_in_the_child, allowed=True) as job:
        assert job.result() != PARENT and job.delivered


def test_a_failed_fork_leaves_the_work_here(monkeypatch):
    def no_fork() -> int:
        raise OSError("Resource temporarily unavailable")

    monkeypatch.setattr(os, "fork", no_fork)
    with Forked(_pid_and_list, allowed=True) as job:
        assert not job.forked
        assert job.result()[0] == PARENT


def test_children_reaped_by_someone_else_still_deliver():
    old = signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the kernel reaps every child at once
    try:
        with Forked(_busy_in_the_child, allowed=True) as job:
            assert job.result() != PARENT and job.delivered
    finally:
        signal.signal(signal.SIGCHLD, old)


def test_a_child_does_not_fork_again():
    with Forked(fork_allowed, allowed=True) as job:
        assert job.result() is False and job.delivered


def test_only_the_main_thread_forks(monkeypatch):
    monkeypatch.setattr(forked, "cores_to_use", lambda: 2)
    assert fork_allowed()
    seen = []
    t = threading.Thread(target=lambda: seen.append(fork_allowed()))
    t.start()
    t.join()
    assert seen == [False]  # a worker thread of a host application (a Dask task, a GUI) does the work itself


def test_without_fork_the_work_runs_here(monkeypatch):
    assert not Forked(_pid_and_list, allowed=False).forked
    assert Forked(_pid_and_list, allowed=False).result()[0] == PARENT
    monkeypatch.setenv("VACFIX_WORKERS", "1")  # a batch's worker: one core each
    assert not fork_allowed()
    assert not Forked(_pid_and_list).forked


def test_a_closed_stdout_does_not_stop_the_fork(monkeypatch):
    import io

    gone = io.StringIO()
    gone.close()
    monkeypatch.setattr("sys.stdout", gone)
    with Forked(_pid_and_list, allowed=True) as job:
        assert job.result()[0] != PARENT and job.delivered
