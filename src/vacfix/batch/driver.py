"""The batch on Dask distributed: an in-process LocalCluster by default, or an existing scheduler.

Both are one code path: :func:`connect` gives a ``distributed.Client``, and :func:`run_batch`
submits one task per part (:func:`vacfix.batch.task.run_part`: paths and parameters go out,
the worker reads the mesh), takes the results as they complete, commits each part's folder in
this process (:class:`vacfix.batch.folder.BatchDir`), and writes ``summary.csv``,
``index.html`` and ``batch.json`` at the end, also when the batch is stopped (Ctrl-C): a rerun
skips every part whose folder's inputs hash matches and plans the rest.
"""

from __future__ import annotations

import datetime as _dt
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
from vacfix.batch.fingerprint import part_record
from vacfix.batch.folder import INDEX, STATE_SCHEMA, STATE_VERSION, SUMMARY, BatchDir
from vacfix.batch.progress import BatchProgress
from vacfix.batch.summary import PartRow, counts, index_html, row_from_folder, summary_csv, try_row_from_folder
from vacfix.batch.task import PartOutcome, PartTask, ignore_interrupts, run_part, worker_info
from vacfix.config import Config
from vacfix.errors import ConfigError, OutputError, VacfixError

ONE_THREAD = {"VACFIX_WORKERS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""A local worker's environment: one thread each for vacfix's k-d queries and BLAS, so N workers use N cores."""
EXTRA_HINT = "pip install 'vacfix[batch]' (or pip install 'dask[distributed]')"
CONNECT_TIMEOUT_S = 10.0
"""How long a batch tries to reach an existing scheduler."""
WORKER_WAIT_S = 60.0
"""How long a batch on an existing scheduler waits for its first worker."""
STATE_EVERY_S = 2.0
"""batch.json is rewritten at most this often during a run (and at its end)."""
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


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _catalog_inputs(cat: Catalog) -> list[str]:
    files = [cat.source] if os.path.isfile(cat.source) else []
    for p in cat.parts:
        files += [f for f in p.inputs if os.path.exists(f)]
    return files


@dataclass
class _Run:
    """The bookkeeping of one run (this process only)."""

    bd: BatchDir
    cat: Catalog
    rows: dict[str, PartRow] = field(default_factory=dict)
    cached: dict[str, PartRow] = field(default_factory=dict)
    previous: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Each part folder's recorded inputs when the run started."""
    outcomes: list[PartOutcome] = field(default_factory=list)
    planned: int = 0
    failed: int = 0
    skipped: int = 0
    t0: float = field(default_factory=time.perf_counter)
    saved: float = 0.0

    def record(self, spec: PartSpec, outcome: PartOutcome, row: PartRow) -> None:
        self.rows[spec.folder] = row
        setattr(self, row.status, getattr(self, row.status) + 1)
        entry: dict[str, Any] = {"name": spec.name, "status": row.status, "exit_code": row.exit_code, "message": row.message,
                 "inputs_sha256": outcome.fingerprint.sha256 if outcome.fingerprint else None, "time_s": round(outcome.time_s, 3),
                 "peak_rss_mb": round(outcome.peak_rss_mb, 1), "worker": outcome.worker, "finished_utc": _now()}
        if outcome.changed:
            entry["changed"] = list(outcome.changed)
        if outcome.detail:
            entry["traceback"] = outcome.detail[-4000:]
        self.bd.state["parts"][spec.folder] = entry
        self.outcomes.append(_without_files(outcome))
        if time.perf_counter() - self.saved > STATE_EVERY_S:
            self.bd.save_state()
            self.saved = time.perf_counter()

    def progress(self, workers: int, last: str) -> BatchProgress:
        return BatchProgress(total=len(self.cat.parts), planned=self.planned, failed=self.failed, skipped=self.skipped,
                             elapsed_s=time.perf_counter() - self.t0, last=last, workers=workers)


def _without_files(o: PartOutcome) -> PartOutcome:
    import dataclasses

    return dataclasses.replace(o, files=())


def _failed_row(spec: PartSpec, code: int, message: str, outcome: PartOutcome | None = None) -> PartRow:
    return PartRow(part=spec.name, folder=spec.folder, status="failed", exit_code=code, verdict="error", message=message,
                   time_s=round(outcome.time_s, 3) if outcome else None,
                   peak_rss_mb=round(outcome.peak_rss_mb, 1) if outcome else None)


def _survey(run: _Run) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """Each part folder's recorded inputs (for the skip test) and the parts whose folders cannot be written."""
    from vacfix.batch.fingerprint import read_part_file

    previous: dict[str, dict[str, Any]] = {}
    blocked: dict[str, str] = {}
    for spec in run.cat.parts:
        where = run.bd.path / spec.folder
        if not os.path.lexists(where) and not run.bd.has_litter(spec.folder):
            continue
        try:
            run.bd.recover_part(spec.folder, spec.inputs)  # puts back a folder a kill left aside; refuses foreign files
        except OutputError as exc:
            blocked[spec.folder] = " ".join(str(exc).split())
            continue
        row = try_row_from_folder(run.bd.path, spec.name, spec.folder, "skipped")
        if row is None:
            continue  # not a complete batch part (a plain plan folder, or damaged): planned again
        rec = read_part_file(where)
        previous[spec.folder] = {"sha256": rec.inputs_sha256, "components": rec.inputs, "exit_code": rec.exit_code}
        run.cached[spec.folder] = row
    return previous, blocked


def _take(run: _Run, spec: PartSpec, outcome: PartOutcome) -> str:
    """Commit or record one outcome; returns the progress line's tail."""
    if outcome.status == "planned":
        assert outcome.fingerprint is not None
        record = part_record(spec.name, outcome.fingerprint, exit_code=outcome.exit_code, time_s=outcome.time_s,
                             peak_rss_mb=outcome.peak_rss_mb, worker=outcome.worker, finished_utc=_now(), timings=outcome.timings,
                             message=outcome.message)
        try:
            run.bd.commit_part(spec.folder, outcome.files, record, spec.inputs)
            row = row_from_folder(run.bd.path, spec.name, spec.folder, "planned", message=outcome.message)
        except VacfixError as exc:
            run.record(spec, outcome, _failed_row(spec, 2, " ".join(str(exc).split()), outcome))
            return f"{spec.name}: failed (cannot write its folder)"
        run.record(spec, outcome, row)
        return f"{spec.name}: {outcome.message} ({outcome.time_s:.1f} s)"
    if outcome.status == "skipped":
        row = run.cached.get(spec.folder) or row_from_folder(run.bd.path, spec.name, spec.folder, "skipped")
        run.record(spec, outcome, row)
        return f"{spec.name}: unchanged, skipped"
    run.record(spec, outcome, _failed_row(spec, outcome.exit_code, outcome.message, outcome))
    return f"{spec.name}: failed (exit {outcome.exit_code})"


def _lost(spec: PartSpec, exc: BaseException) -> PartOutcome:
    """The outcome of a task whose worker died or whose result could not be read."""
    name = type(exc).__name__
    if name == "KilledWorker":
        msg = ("the worker planning it died (out of memory, or a crash) as often as Dask allows: see the worker's log; "
               "give the workers more memory (dask worker --memory-limit) or fewer threads each")
    else:
        msg = f"the task failed on the cluster ({name}: {' '.join(str(exc).split())[:200]})"
    return PartOutcome(name=spec.name, folder=spec.folder, status="failed", exit_code=3, message=msg)


def _committed_unrecorded(run: _Run, spec: PartSpec) -> PartRow | None:
    """The row of a part whose folder this run committed just before it was stopped (its inputs hash is new)."""
    from vacfix.batch.fingerprint import read_part_file

    row = try_row_from_folder(run.bd.path, spec.name, spec.folder, "planned")
    if row is None:
        return None
    before = run.previous.get(spec.folder, {}).get("sha256")
    try:
        now = read_part_file(run.bd.path / spec.folder).inputs_sha256
    except VacfixError:
        return None
    return row if now != before else None


def _finish(run: _Run, interrupted: bool, scheduler: str, n_workers: int) -> list[PartRow]:
    rows: list[PartRow] = []
    for spec in run.cat.parts:
        row = run.rows.get(spec.folder)
        if row is None:
            row = _committed_unrecorded(run, spec)
        if row is None:
            old = run.cached.get(spec.folder)
            note = "the batch stopped before this part" + ("; its folder holds an earlier plan" if old else "")
            row = PartRow(part=spec.name, folder=spec.folder, status="not run", exit_code=None, message=note,
                          report=old.report if old else "")
        rows.append(row)
    c = counts(rows)
    run.bd.state.update({"finished_utc": _now(), "interrupted": interrupted, "counts": c, "scheduler": scheduler,
                         "workers": n_workers, "elapsed_s": round(time.perf_counter() - run.t0, 3)})
    run.bd.write(SUMMARY, summary_csv(rows))
    run.bd.write(INDEX, index_html(rows, title=f"vacfix batch: {Path(run.cat.source).name}", catalog=run.cat.source))
    run.bd.save_state()
    return rows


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
    bd = BatchDir(out, [p.folder for p in cat.parts], inputs=_catalog_inputs(cat), force=force)  # refuses before any work
    # The cluster first: a batch that cannot start (no scheduler, no worker, workers without vacfix) writes nothing.
    with quiet_dask(), connect(scheduler, workers, len(cat.parts)) as cluster:
        address, n_workers = cluster.address, cluster.n_workers
        warnings = check_workers(cluster)
        with bd:
            from vacfix import __version__

            bd.state.update({"schema": STATE_SCHEMA, "schema_version": STATE_VERSION, "vacfix": __version__,
                             "catalog": cat.source, "started_utc": _now()})
            bd.save_state()
            run = _Run(bd, cat)
            interrupted = True
            try:
                previous, blocked = _survey(run)
                run.previous = previous
                for spec in cat.parts:
                    if spec.folder in blocked:
                        run.record(spec, PartOutcome(spec.name, spec.folder, "failed", 2, blocked[spec.folder]),
                                   _failed_row(spec, 2, blocked[spec.folder]))
                todo = [p for p in cat.parts if p.folder not in blocked]
                run.t0 = time.perf_counter()
                say(run.progress(n_workers, ""))
                _submit_and_collect(run, cluster, todo, configs, previous, cup, report, say)
                interrupted = False
            finally:
                rows = _finish(run, interrupted, address, n_workers)
    return BatchResult(out=bd.path, rows=tuple(rows), outcomes=tuple(run.outcomes), elapsed_s=time.perf_counter() - run.t0,
                       workers=n_workers, scheduler=address, warnings=tuple(cat.warnings) + tuple(warnings))


def _submit_and_collect(run: _Run, cluster: Cluster, todo: list[PartSpec], configs: dict[str, Config],
                        previous: dict[str, dict[str, Any]], cup: str, report: bool,
                        say: Callable[[BatchProgress], None]) -> None:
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
                outcome = _lost(spec, exc)
            fut.release()
            last = _take(run, spec, outcome)
            check_interrupted()
            say(run.progress(cluster.n_workers, last))
    finally:
        if futures:  # stopped: drop what is queued (a running task finishes on its worker; its result is discarded)
            try:
                client.cancel(list(futures), force=True)
            except Exception:  # noqa: BLE001 - the cluster may already be gone
                pass
