"""The batch on Dask distributed: an in-process LocalCluster by default, or an existing scheduler.

Both are one code path: :func:`connect` gives a ``distributed.Client``, and :func:`run_batch`
submits one task per part (:func:`vacfix.batch.task.run_part`: paths and parameters go out,
the worker reads the mesh), takes the results as they complete, commits each part's folder in
this process (:class:`vacfix.batch.folder.BatchDir`), and writes ``summary.csv``,
``index.html`` and ``batch.json`` at the end, also when the batch is stopped (Ctrl-C): a rerun
skips every part whose folder's inputs hash matches and plans the rest.
"""

from __future__ import annotations

import logging
import os
import re
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vacfix.batch.catalog import Catalog, PartSpec, catalog_of
from vacfix.batch.folder import STATE_SCHEMA, STATE_VERSION, BatchDir
from vacfix.batch.outcomes import STATE_EVERY_S, Run, catalog_inputs, failed_row, finish, lost, survey, take, utc_now
from vacfix.batch.progress import BatchProgress
from vacfix.batch.summary import PartRow, counts
from vacfix.batch.task import PartOutcome, PartTask, ignore_interrupts, run_part, worker_info
from vacfix.config import Config
from vacfix.errors import ConfigError

__all__ = [
    "CONNECT_TIMEOUT_S",
    "EXTRA_HINT",
    "ONE_THREAD",
    "STATE_EVERY_S",
    "WORKER_WAIT_S",
    "BatchError",
    "BatchResult",
    "Cluster",
    "check_address",
    "check_workers",
    "connect",
    "quiet_dask",
    "require_dask",
    "run_batch",
]

ONE_THREAD = {"VACFIX_WORKERS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""A local worker's environment: one thread each for vacfix's k-d queries and BLAS, so N workers use N cores."""
EXTRA_HINT = "pip install 'vacfix[batch]' (or pip install 'dask[distributed]')"
CONNECT_TIMEOUT_S = 10.0
"""How long a batch tries to reach an existing scheduler."""
WORKER_WAIT_S = 60.0
"""How long a batch on an existing scheduler waits for its first worker."""
_ADDRESS = re.compile(r"^(?:[a-z][a-z0-9+]*://)?(?:\[[0-9a-fA-F:.]+\]|[^\s/:\[\]]+)(?::\d{1,5})?/?$")


class BatchError(ConfigError):
    """A batch cannot start: Dask is missing, the scheduler cannot be reached, the workers lack vacfix."""


@dataclass(frozen=True)
class BatchResult:
    """What a batch did."""

    out: Path
    """The batch folder."""
    rows: tuple[PartRow, ...]
    """One per catalogue part, in catalogue order (what summary.csv holds)."""
    outcomes: tuple[PartOutcome, ...]
    """This run's worker outcomes, in completion order (without the files' bytes)."""
    elapsed_s: float
    """Wall time from the first submission to the last result."""
    workers: int
    """Workers of the cluster when the batch started."""
    scheduler: str
    """The scheduler's address ('local' clusters give theirs too)."""
    warnings: tuple[str, ...] = field(default_factory=tuple)

    @property
    def counts(self) -> dict[str, int]:
        """Parts per status and how many hold every screw."""
        return counts(list(self.rows))

    @property
    def exit_code(self) -> int:
        """0 every part planned and holds every screw; 1 some part fails a screw or failed to plan."""
        return 0 if self.rows and all(r.ok for r in self.rows) else 1


def require_dask() -> Any:
    """Import distributed, or say which extra installs it."""
    try:
        import distributed
    except ImportError:
        raise BatchError(f"vacfix batch runs on Dask distributed, which is not installed: {EXTRA_HINT}") from None
    return distributed


def check_address(address: str) -> str:
    """A scheduler address (tcp://host:8786, host:8786, tls://...), or BatchError naming --scheduler."""
    a = address.strip()
    if not a or not _ADDRESS.match(a):
        raise BatchError(f"--scheduler {address!r} is not a Dask scheduler address: give one like tcp://10.0.0.5:8786")
    return a


@dataclass
class Cluster:
    """The client and where it runs."""

    client: Any
    address: str
    n_workers: int
    local: bool


@contextmanager
def connect(scheduler: str | Any | None, workers: int | None, n_parts: int) -> Iterator[Cluster]:
    """A Dask client: on ``scheduler`` (an address or a ``distributed.Client``), else on a new LocalCluster.

    The local cluster has ``workers`` processes (default: one per core, at most one per part) of one
    thread each; Dask already limits each worker's BLAS/OpenMP pools to one thread.
    """
    distributed = require_dask()
    if scheduler is not None and workers is not None:
        raise BatchError("--workers sets the size of the local cluster; with --scheduler the cluster's own workers "
                         "plan the parts: drop --workers (or --scheduler)")
    if scheduler is not None and not isinstance(scheduler, str):  # an existing Client: the caller owns it
        yield Cluster(scheduler, str(scheduler.scheduler.address), _n_workers(scheduler), False)
        return
    if scheduler is not None:
        address = check_address(scheduler)
        try:
            client = distributed.Client(address, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise BatchError(f"cannot reach the Dask scheduler at --scheduler {address} ({' '.join(str(exc).split())[:160]}): "
                             "start one there with `dask scheduler`, or check the address and port") from None
        try:
            try:
                client.wait_for_workers(1, timeout=WORKER_WAIT_S)
            except TimeoutError:
                raise BatchError(f"no worker joined the scheduler at {address} within {WORKER_WAIT_S:g} s: start some with "
                                 f"`dask worker {address} --nthreads 1` on machines that have vacfix installed") from None
            yield Cluster(client, address, _n_workers(client), False)
        finally:
            client.close()
        return
    n = workers or max(1, min(os.cpu_count() or 1, n_parts))
    # The scheduler's HTTP server always starts: on a free port of the loopback, never a fixed one a neighbour uses.
    cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR, env=ONE_THREAD)
    try:
        client = distributed.Client(cluster, set_as_default=False)
        try:
            client.run(ignore_interrupts)
            yield Cluster(client, str(cluster.scheduler_address), n, True)
        finally:
            client.close()
    finally:
        cluster.close()


@contextmanager
def quiet_dask(level: int = logging.ERROR) -> Iterator[None]:
    """Dask's own INFO lines (workers joining, comms closing at shutdown) off while a batch runs; restored after."""
    loggers = [logging.getLogger(n) for n in ("distributed", "tornado")]
    old = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(max(level, lg.level))
    try:
        yield
    finally:
        for lg, lv in zip(loggers, old):
            lg.setLevel(lv)


def _n_workers(client: Any) -> int:
    return len(client.scheduler_info(n_workers=-1)["workers"]) if _takes_n_workers(client) else len(client.scheduler_info()["workers"])


def _takes_n_workers(client: Any) -> bool:
    import inspect

    return "n_workers" in inspect.signature(client.scheduler_info).parameters


def check_workers(cluster: Cluster) -> list[str]:
    """Every worker imports this vacfix version (the tasks run vacfix there); warnings for people.

    Raises:
        BatchError: a worker cannot import vacfix, or has another version.
    """
    from vacfix import __version__

    try:
        info = cluster.client.run(worker_info)
    except Exception as exc:  # the worker's ImportError (or a deserialisation error) comes back as is
        raise BatchError(f"the workers of {cluster.address} cannot run vacfix ({type(exc).__name__}: {str(exc)[:120]}): "
                         f"install vacfix {__version__} with its [batch] extra on every worker") from None
    wrong = {a: i["vacfix"] for a, i in info.items() if i.get("vacfix") != __version__}
    if wrong:
        shown = ", ".join(f"{a} has {v}" for a, v in list(wrong.items())[:3])
        raise BatchError(f"the workers run another vacfix than this one ({__version__}): {shown}: install vacfix "
                         f"{__version__} on every worker, so that every part is planned by the same code")
    return []


# --- the run ------------------------------------------------------------------------------------


def run_batch(
    catalog: str | Path | Catalog | Iterable[PartSpec],
    out: str | Path,
    *,
    config: Config | None = None,
    cup: str = "sgb10",
    report: bool = True,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    force: bool = False,
    progress: Callable[[BatchProgress], None] | None = None,
) -> BatchResult:
    """Plan every part of a catalogue on Dask; each part's plan folder in ``out/PART/``.

    Args:
        catalog: a YAML/CSV catalogue, a folder of ``PART.stl`` + ``PART.screws.yaml`` pairs, a
            :class:`~vacfix.batch.catalog.Catalog`, or PartSpecs.
        out: the batch folder (new, empty, or one an earlier batch wrote).
        config: the parameters of every part (a part's own catalogue values override them).
        cup: the cup of every part without its own.
        report: draw each part's figures, cell sheet and report.html.
        workers: processes of the local cluster (default: one per core, at most one per part).
        scheduler: an existing Dask scheduler's address (``tcp://host:8786``) or a
            ``distributed.Client``; the parts then run on its workers, which need this vacfix
            and the input files at the catalogue's paths.
        force: use an ``out`` without batch.json that holds only vacfix's part folders.
        progress: called after every part with the counts and an ETA.

    Returns:
        The rows of summary.csv and this run's outcomes.

    Raises:
        CatalogError: the catalogue is malformed (before any work).
        OutputError: ``out`` holds someone else's files, or another batch is writing it.
        BatchError: Dask is missing, the scheduler cannot be reached, the workers lack vacfix.
        KeyboardInterrupt: stopped; every part finished so far is kept, and summary.csv says so.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise BatchError(f"--workers must be a whole number >= 1, got {workers!r}")
    require_dask()
    cat = catalog_of(catalog)
    base = config or Config()
    configs = cat.config_of(base)  # every part's parameters checked before any work
    if isinstance(scheduler, str):
        check_address(scheduler)
    say = progress or (lambda _p: None)
    bd = BatchDir(out, [p.folder for p in cat.parts], inputs=catalog_inputs(cat), force=force)  # refuses before any work
    # The cluster first: a batch that cannot start (no scheduler, no worker, workers without vacfix) writes nothing.
    with quiet_dask(), connect(scheduler, workers, len(cat.parts)) as cluster:
        address, n_workers = cluster.address, cluster.n_workers
        warnings = check_workers(cluster)
        with bd:
            run = _start(bd, cat)
            interrupted = True
            try:
                _run_parts(run, cluster, configs, cup, report, say)
                interrupted = False
            finally:
                rows = finish(run, interrupted, address, n_workers)
    return BatchResult(out=bd.path, rows=tuple(rows), outcomes=tuple(run.outcomes), elapsed_s=time.perf_counter() - run.t0,
                       workers=n_workers, scheduler=address, warnings=tuple(cat.warnings) + tuple(warnings))


def _start(bd: BatchDir, cat: Catalog) -> Run:
    """The run's bookkeeping, after batch.json records who started it on which catalogue."""
    from vacfix import __version__

    bd.state.update({"schema": STATE_SCHEMA, "schema_version": STATE_VERSION, "vacfix": __version__,
                     "catalog": cat.source, "started_utc": utc_now()})
    bd.save_state()
    return Run(bd, cat)


def _run_parts(run: Run, cluster: Cluster, configs: dict[str, Config], cup: str, report: bool,
               say: Callable[[BatchProgress], None]) -> None:
    """The parts whose folders cannot be written recorded as failed, every other part planned on the cluster."""
    previous, blocked = survey(run)
    run.previous = previous
    for spec in run.cat.parts:
        if spec.folder in blocked:
            run.record(spec, PartOutcome(spec.name, spec.folder, "failed", 2, blocked[spec.folder]),
                       failed_row(spec, 2, blocked[spec.folder]))
    todo = [p for p in run.cat.parts if p.folder not in blocked]
    run.t0 = time.perf_counter()
    say(run.progress(cluster.n_workers, ""))
    _submit_and_collect(run, cluster, todo, configs, previous, cup, report, say)


def _submit_and_collect(run: Run, cluster: Cluster, todo: list[PartSpec], configs: dict[str, Config],
                        previous: dict[str, dict[str, Any]], cup: str, report: bool,
                        say: Callable[[BatchProgress], None]) -> None:
    """One task per part; each outcome taken as it completes (queued tasks cancelled when stopped)."""
    from distributed import as_completed

    from vacfix.io.outdir import check_interrupted

    client = cluster.client
    token = uuid.uuid4().hex[:8]
    futures: dict[Any, PartSpec] = {}
    try:
        for k, spec in enumerate(todo):
            task = PartTask(spec=spec, config=configs[spec.folder], cup=spec.cup or cup, report=report,
                            previous=previous.get(spec.folder))
            fut = client.submit(run_part, task, key=f"vacfix-part-{k:05d}-{spec.folder[:40]}-{token}", pure=False, retries=0)
            futures[fut] = spec
        for fut in as_completed(list(futures), loop=client.loop):
            spec = futures.pop(fut)
            try:
                outcome = fut.result()
            except Exception as exc:  # the worker died, or the task never ran
                outcome = lost(spec, exc)
            fut.release()
            last = take(run, spec, outcome)
            check_interrupted()
            say(run.progress(cluster.n_workers, last))
    finally:
        if futures:  # stopped: drop what is queued (a running task finishes on its worker; its result is discarded)
            try:
                client.cancel(list(futures), force=True)
            except Exception:  # noqa: BLE001 - the cluster may already be gone
                pass
