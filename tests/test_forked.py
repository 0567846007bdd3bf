"""The forked helper: the child's result when it delivers, the same work done here when it cannot."""

from __future__ import annotations

import os
import time

import pytest

from vacfix._forked import Forked, fork_allowed

PARENT = os.getpid()


def _pid_and_list() -> tuple[int, list[int]]:
    return os.getpid(), list(range(100_000))


def _fails_in_the_child() -> int:
    if os.getpid() != PARENT:
        raise RuntimeError("only in the child")
    return os.getpid()


def _dies_in_the_child() -> int:
    if os.getpid() != PARENT:
        os._exit(0)  # leaves without a word: an empty message
    return os.getpid()


def _late_in_the_child() -> int:
    if os.getpid() != PARENT:
        time.sleep(30)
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
    assert pid != PARENT  # a different process did the work ...
    assert big == list(range(100_000))  # ... and sent more than one pipe buffer back whole
    assert _gone(pid)


@pytest.mark.parametrize("work", [_fails_in_the_child, _dies_in_the_child])
def test_a_child_that_fails_or_says_nothing_leaves_the_work_to_the_parent(work):
    with Forked(work, allowed=True) as job:
        assert job.result() == PARENT


def test_an_error_of_the_work_itself_reaches_the_caller_from_the_parent():
    def broken() -> int:
        raise ValueError("bad plan")

    with Forked(broken, allowed=True) as job, pytest.raises(ValueError, match="bad plan"):
        job.result()


def test_a_late_child_is_killed_and_the_parent_does_the_work():
    t = time.monotonic()
    with Forked(_late_in_the_child, allowed=True) as job:
        pid = job._pid
        assert job.result(late_s=0.3) == PARENT
    assert time.monotonic() - t < 10
    assert pid is not None and _gone(pid)


def test_leaving_the_block_early_kills_and_reaps_the_child():
    t = time.monotonic()
    with pytest.raises(KeyboardInterrupt), Forked(_late_in_the_child, allowed=True) as job:
        pid = job._pid
        raise KeyboardInterrupt
    assert time.monotonic() - t < 10
    assert pid is not None and _gone(pid)


def test_without_fork_the_work_runs_here(monkeypatch):
    assert not Forked(_pid_and_list, allowed=False).forked
    assert Forked(_pid_and_list, allowed=False).result()[0] == PARENT
    monkeypatch.setenv("VACFIX_WORKERS", "1")  # a batch's worker: one core each
    assert not fork_allowed()
    assert not Forked(_pid_and_list).forked
