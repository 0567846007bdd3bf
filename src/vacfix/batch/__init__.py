"""A whole product catalogue: ``vacfix batch`` on Dask distributed, local by default, a cluster when it grows.

* :mod:`vacfix.batch.catalog`: the catalogue (YAML, CSV, or a folder of ``PART.stl`` + ``PART.screws.yaml``).
* :mod:`vacfix.batch.parts` and :mod:`vacfix.batch.rows`: a catalogue's parts, and one row's checked values.
* :mod:`vacfix.batch.fingerprint`: a part's inputs hash, recorded in its folder's ``part.json``.
* :mod:`vacfix.batch.task`: what a worker runs for one part (it reads the mesh; failures are data).
* :mod:`vacfix.batch.folder`: the batch folder (its own files, part folders, nothing else; atomic writes).
* :mod:`vacfix.batch.driver`: the Dask driver (:func:`run_batch`), a LocalCluster or a scheduler's address.
* :mod:`vacfix.batch.outcomes`: the run's bookkeeping: each outcome committed and recorded, the rows at the end.
* :mod:`vacfix.batch.summary`: ``summary.csv`` and ``index.html``.
* :mod:`vacfix.batch.progress`: counts, ETA and the progress bar.

Dask is the ``[batch]`` extra; this package imports it only when a batch runs, so the rest of
vacfix (and ``vacfix batch --help``) works without it.
"""

from vacfix.batch.catalog import Catalog, CatalogError, PartSpec, load_catalog
from vacfix.batch.driver import EXTRA_HINT, BatchError, BatchResult, require_dask, run_batch
from vacfix.batch.progress import BatchProgress, ProgressBar, format_bar
from vacfix.batch.summary import COLUMNS, PartRow
from vacfix.batch.task import PartOutcome, PartTask, run_part

__all__ = [
    "COLUMNS",
    "EXTRA_HINT",
    "BatchError",
    "BatchProgress",
    "BatchResult",
    "Catalog",
    "CatalogError",
    "PartOutcome",
    "PartRow",
    "PartSpec",
    "PartTask",
    "ProgressBar",
    "format_bar",
    "load_catalog",
    "require_dask",
    "run_batch",
    "run_part",
]
