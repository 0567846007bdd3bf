"""The bookkeeping of one batch run, in the driver's process: each outcome committed and recorded, the rows at the end.

:func:`survey` reads what earlier runs left in the batch folder (the inputs each part
folder records, the folders that cannot be written); :meth:`Run.record` keeps each
outcome in ``batch.json`` (rewritten at most every :data:`STATE_EVERY_S`);
:func:`take` commits a planned part's folder; :func:`finish` writes ``summary.csv``,
``index.html`` and ``batch.json``, also when the batch was stopped. Nothing here
talks to Dask: :mod:`vacfix.batch.driver` does.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from vacfix.batch.catalog import Catalog, PartSpec
from vacfix.batch.fingerprint import part_record, read_part_file
from vacfix.batch.folder import INDEX, SUMMARY, BatchDir
from vacfix.batch.progress import BatchProgress
from vacfix.batch.summary import PartRow, counts, index_html, row_from_folder, summary_csv, try_row_from_folder
from vacfix.batch.task import PartOutcome
from vacfix.errors import OutputError, VacfixError

STATE_EVERY_S = 2.0
"""batch.json is rewritten at most this often during a run (and at its end)."""


def utc_now() -> str:
    """The time now, UTC, to the second (ISO 8601, as batch.json records it)."""
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def catalog_inputs(cat: Catalog) -> list[str]:
    """The catalogue's files and every part's input files that exist (no output folder may hold one)."""
    files = [cat.source] if os.path.isfile(cat.source) else []
    for p in cat.parts:
        files += [f for f in p.inputs if os.path.exists(f)]
    return files


@dataclass
class Run:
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
        """Keep one part's row and its entry in batch.json (saved at most every STATE_EVERY_S)."""
        self.rows[spec.folder] = row
        setattr(self, row.status, getattr(self, row.status) + 1)
        entry: dict[str, Any] = {"name": spec.name, "status": row.status, "exit_code": row.exit_code, "message": row.message,
                 "inputs_sha256": outcome.fingerprint.sha256 if outcome.fingerprint else None, "time_s": round(outcome.time_s, 3),
                 "peak_rss_mb": round(outcome.peak_rss_mb, 1), "worker": outcome.worker, "finished_utc": utc_now()}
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
        """The counts so far, for the progress line."""
        return BatchProgress(total=len(self.cat.parts), planned=self.planned, failed=self.failed, skipped=self.skipped,
                             elapsed_s=time.perf_counter() - self.t0, last=last, workers=workers)


def _without_files(o: PartOutcome) -> PartOutcome:
    """The outcome without its files' bytes (they are in the part's folder by now)."""
    return dataclasses.replace(o, files=())


def failed_row(spec: PartSpec, code: int, message: str, outcome: PartOutcome | None = None) -> PartRow:
    """The summary row of a part that failed (with its time and memory when it ran)."""
    return PartRow(part=spec.name, folder=spec.folder, status="failed", exit_code=code, verdict="error", message=message,
                   time_s=round(outcome.time_s, 3) if outcome else None,
                   peak_rss_mb=round(outcome.peak_rss_mb, 1) if outcome else None)


def survey(run: Run) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """Each part folder's recorded inputs (for the skip test) and the parts whose folders cannot be written."""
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


def take(run: Run, spec: PartSpec, outcome: PartOutcome) -> str:
    """Commit or record one outcome; returns the progress line's tail."""
    if outcome.status == "planned":
        assert outcome.fingerprint is not None
        record = part_record(spec.name, outcome.fingerprint, exit_code=outcome.exit_code, time_s=outcome.time_s,
                             peak_rss_mb=outcome.peak_rss_mb, worker=outcome.worker, finished_utc=utc_now(), timings=outcome.timings,
                             message=outcome.message)
        try:
            run.bd.commit_part(spec.folder, outcome.files, record, spec.inputs)
            row = row_from_folder(run.bd.path, spec.name, spec.folder, "planned", message=outcome.message)
        except VacfixError as exc:
            run.record(spec, outcome, failed_row(spec, 2, " ".join(str(exc).split()), outcome))
            return f"{spec.name}: failed (cannot write its folder)"
        run.record(spec, outcome, row)
        return f"{spec.name}: {outcome.message} ({outcome.time_s:.1f} s)"
    if outcome.status == "skipped":
        row = run.cached.get(spec.folder) or row_from_folder(run.bd.path, spec.name, spec.folder, "skipped")
        run.record(spec, outcome, row)
        return f"{spec.name}: unchanged, skipped"
    run.record(spec, outcome, failed_row(spec, outcome.exit_code, outcome.message, outcome))
    return f"{spec.name}: failed (exit {outcome.exit_code})"


def lost(spec: PartSpec, exc: BaseException) -> PartOutcome:
    """The outcome of a task whose worker died or whose result could not be read."""
    name = type(exc).__name__
    if name == "KilledWorker":
        msg = ("the worker planning it died (out of memory, or a crash) as often as Dask allows: see the worker's log; "
               "give the workers more memory (dask worker --memory-limit) or fewer threads each")
    else:
        msg = f"the task failed on the cluster ({name}: {' '.join(str(exc).split())[:200]})"
    return PartOutcome(name=spec.name, folder=spec.folder, status="failed", exit_code=3, message=msg)


def _committed_unrecorded(run: Run, spec: PartSpec) -> PartRow | None:
    """The row of a part whose folder this run committed just before it was stopped (its inputs hash is new)."""
    row = try_row_from_folder(run.bd.path, spec.name, spec.folder, "planned")
    if row is None:
        return None
    before = run.previous.get(spec.folder, {}).get("sha256")
    try:
        now = read_part_file(run.bd.path / spec.folder).inputs_sha256
    except VacfixError:
        return None
    return row if now != before else None


def finish(run: Run, interrupted: bool, scheduler: str, n_workers: int) -> list[PartRow]:
    """Every part's row in catalogue order ("not run" where the batch stopped first); summary.csv, index.html and
    batch.json written."""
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
    run.bd.state.update({"finished_utc": utc_now(), "interrupted": interrupted, "counts": c, "scheduler": scheduler,
                         "workers": n_workers, "elapsed_s": round(time.perf_counter() - run.t0, 3)})
    run.bd.write(SUMMARY, summary_csv(rows))
    run.bd.write(INDEX, index_html(rows, title=f"vacfix batch: {Path(run.cat.source).name}", catalog=run.cat.source))
    run.bd.save_state()
    return rows
