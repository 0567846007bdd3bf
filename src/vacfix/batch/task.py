"""What runs on a Dask worker: one part, from its files to its plan folder's bytes.

The worker reads the mesh (the client sends only paths), hashes the inputs, and skips the part
when the hash equals the one in its folder's part.json; otherwise it plans the part and draws its
folder into a local temporary folder, and returns the files' bytes. The client commits them
(:mod:`vacfix.batch.folder`), so only the client writes the batch's output folder: a cluster's
workers need read access to the inputs, not to the output. Any failure is data
(:class:`PartOutcome` with an exit code and a one-line message), never an exception, so that one
broken part does not stop the others.
"""

from __future__ import annotations

import os
import socket
import tempfile
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from vacfix.batch.catalog import PartSpec
from vacfix.batch.fingerprint import Fingerprint, fingerprint
from vacfix.config import Config
from vacfix.errors import ScrewFileError, VacfixError

Status = Literal["planned", "skipped", "failed"]


@dataclass(frozen=True)
class PartTask:
    """One part's task: what the worker needs (small: paths and parameters, no mesh)."""

    spec: PartSpec
    config: Config
    """The part's parameters (the run's, with the part's own values)."""
    cup: str
    """Cup catalogue name or cup file (the part's, else the run's)."""
    report: bool
    """Draw the figures, the cell sheet and report.html."""
    previous: dict[str, Any] | None = None
    """The part folder's recorded inputs ({"sha256": ..., "components": ...}); equal hash: skip."""


@dataclass(frozen=True)
class PartOutcome:
    """What a worker reports for one part."""

    name: str
    folder: str
    status: Status
    exit_code: int
    """0 the plan holds every screw, 1 it fails some, 2 bad input, 3 unexpected error (for skipped: the recorded one)."""
    message: str = ""
    """One line: why it failed (file and fix), or the plan's headline."""
    fingerprint: Fingerprint | None = None
    """The inputs hash (None when an input could not be read)."""
    files: tuple[tuple[str, bytes], ...] = ()
    """The plan folder's files (relative path, bytes), for the client to commit."""
    time_s: float = 0.0
    """Wall time of the task on the worker (s)."""
    peak_rss_mb: float = 0.0
    """Largest resident memory of the worker process during the task (MB)."""
    start_rss_mb: float = 0.0
    """Resident memory of the worker process when the task started (MB)."""
    worker: str = ""
    """host:pid of the worker process."""
    timings: dict[str, float] = field(default_factory=dict)
    """The pipeline's stage times (s)."""
    changed: tuple[str, ...] = ()
    """The inputs that differ from the part folder's record (why it was planned again)."""
    detail: str = ""
    """The traceback of an unexpected error."""


def worker_id() -> str:
    """host:pid of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def worker_info() -> dict[str, Any]:
    """What the client checks on every worker before submitting (the worker imports vacfix to run this)."""
    import platform

    from vacfix import __version__

    return {"vacfix": __version__, "python": platform.python_version(), "worker": worker_id(), "cpus": os.cpu_count()}


def ignore_interrupts() -> None:
    """SIGINT off in a local cluster's worker: Ctrl-C reaches the whole process group, and the client,
    not each worker, stops the batch (it cancels the queue and closes the cluster)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class _PeakRss:
    """Samples this process's resident memory in a thread (psutil; without it, the process's lifetime peak)."""

    def __init__(self, interval_s: float = 0.02) -> None:
        self.interval = interval_s
        self.peak = 0
        self.start = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        try:
            import psutil

            self._proc: Any = psutil.Process()
        except ImportError:  # pragma: no cover - psutil comes with distributed
            self._proc = None

    def _rss(self) -> int:
        if self._proc is not None:
            return int(self._proc.memory_info().rss)
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024

    def __enter__(self) -> _PeakRss:
        self.start = self.peak = self._rss()
        if self._proc is not None:
            self._thread = threading.Thread(target=self._run, name="vacfix-rss", daemon=True)
            self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.wait(self.interval):
            self.peak = max(self.peak, self._rss())

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.peak = max(self.peak, self._rss())


def _collect(folder: Path) -> tuple[tuple[str, bytes], ...]:
    """Every file under folder as (relative posix path, bytes), sorted."""
    out = []
    for dirpath, _dirs, files in os.walk(folder):
        for f in files:
            full = Path(dirpath) / f
            out.append((full.relative_to(folder).as_posix(), full.read_bytes()))
    return tuple(sorted(out))


def _pose(spec: PartSpec) -> dict[str, Any]:
    return {"units": spec.units, "up": spec.up, "transform": spec.transform, "mass_kg": spec.mass_kg, "com": spec.com,
            "density_g_cm3": spec.density_g_cm3}


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _headline(plan: Any) -> str:
    chosen = plan.chosen
    if chosen is None:
        return "no admissible configuration"
    if plan.holds_all:
        return f"{chosen.n} modules hold every screw"
    return f"{chosen.n} modules; fails screw(s) {', '.join(str(v.screw.id) for v in chosen.failing)}"


def run_part(task: PartTask) -> PartOutcome:
    """Plan one part (or skip it); never raises for the part's own failures.

    Returns:
        The outcome: ``planned`` with the folder's files, ``skipped`` (inputs unchanged), or
        ``failed`` with exit code 2 (bad input: the message names the file and the fix) or 3
        (unexpected: the traceback is in ``detail``).
    """
    import numpy as np

    spec = task.spec
    t0 = time.perf_counter()
    fp: Fingerprint | None = None
    base: dict[str, Any] = {"name": spec.name, "folder": spec.folder, "worker": worker_id()}
    with _PeakRss() as rss:
        try:
            if spec.screws is None:
                raise ScrewFileError(f"{spec.where}: no screw file beside the mesh: add "
                                     f"{Path(spec.mesh).stem}.screws.yaml (see the screw format in the README)")
            fp = fingerprint(spec.mesh, spec.screws, task.cup, _pose(spec), task.config, task.report)
            prev = task.previous or {}
            if prev.get("sha256") == fp.sha256:
                outcome = PartOutcome(status="skipped", exit_code=int(prev.get("exit_code", 0)), fingerprint=fp, **base)
            else:
                from vacfix.io.folder import write_plan_folder
                from vacfix.pipeline import plan as make_plan

                transform = None if spec.transform is None else np.asarray(spec.transform, dtype=np.float64).reshape(4, 4)
                result = make_plan(spec.mesh, spec.screws, config=task.config, cup=task.cup, units=spec.units, up=spec.up,
                                   transform=transform, mass_kg=spec.mass_kg, com=spec.com, density_g_cm3=spec.density_g_cm3)
                with tempfile.TemporaryDirectory(prefix="vacfix-batch-") as tmp:
                    write_plan_folder(Path(tmp), result, report=task.report)
                    files = _collect(Path(tmp))
                outcome = PartOutcome(status="planned", exit_code=0 if result.holds_all else 1, message=_headline(result),
                                      fingerprint=fp, files=files, timings=dict(result.timings),
                                      changed=tuple(fp.changed(prev.get("components"))), **base)
        except VacfixError as exc:
            outcome = PartOutcome(status="failed", exit_code=2, message=_one_line(str(exc)), fingerprint=fp, **base)
        except Exception as exc:  # a bug, or the environment (memory): recorded, the other parts go on
            outcome = PartOutcome(status="failed", exit_code=3, message=_one_line(f"unexpected error ({exc!r}); this is a bug"),
                                  fingerprint=fp, detail=traceback.format_exc(), **base)
    import dataclasses

    return dataclasses.replace(outcome, time_s=time.perf_counter() - t0, peak_rss_mb=rss.peak / 2**20,
                               start_rss_mb=rss.start / 2**20)
