"""vacfix batch on a real Dask cluster: a catalogue of real meshes plus a broken part.

One LocalCluster (2 worker processes) is started by the first run, through the embedded default
path; the later runs share one module-wide LocalCluster through ``scheduler=Client``, which is
the same code path as ``--scheduler`` and keeps the file well under a minute and a half.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from conftest import SHARED_MESHES, load_cases
from sigint import default_sigint

pytest.importorskip("distributed")

from vacfix.batch import BatchResult, run_batch  # noqa: E402
from vacfix.batch.fingerprint import PART_FILE, read_part_file  # noqa: E402
from vacfix.config import Config  # noqa: E402
from vacfix.examples import CASING_MASS_KG, CASING_MESH, CASING_SCREWS  # noqa: E402
from vacfix.io.outdir import MARKER, OLD_TAG, TMP_TAG, read_manifest  # noqa: E402
from vacfix.io.plan_file import read_plan  # noqa: E402

SHARED = ["enclosure", "featuretype"]
"""The two smallest shared meshes (under 3,500 faces each)."""
FAST = Config().replace(time_limit_s=0.5)
PARTS = ("casing", "enclosure", "featuretype", "broken")
GOOD = PARTS[:3]


def _case(name: str) -> dict[str, Any]:
    case = next((c for c in load_cases() if c["name"] == name), None)
    if case is None:
        pytest.skip(f"shared mesh case {name!r} not available")
    return case


def write_catalog(folder: Path, enclosure_press: float = 18.0, name: str = "catalog.yaml", casing_limit: float | None = None) -> Path:
    """casing (the bundled example), two shared meshes, and a part whose mesh is not a mesh."""
    rows: list[dict[str, Any]] = [{"name": "casing", "mesh": str(CASING_MESH), "screws": str(CASING_SCREWS),
                                   "mass_kg": CASING_MASS_KG}]
    for n in SHARED:
        c = _case(n)
        rows.append({"name": n, "mesh": str(SHARED_MESHES / c["file"]), "screws": str(SHARED_MESHES / c["screws"]),
                     "units": c["units"], "up": c["up"], "mass_kg": c["mass_kg"]})
    rows[1]["press_n"] = enclosure_press  # a per-part parameter
    if casing_limit is not None:
        rows[0]["time_limit_s"] = casing_limit
    (folder / "broken.stl").write_text("solid nothing\nendsolid nothing\n")
    rows.append({"name": "broken", "mesh": "broken.stl", "screws": str(SHARED_MESHES / _case("enclosure")["screws"])})
    path = folder / name
    path.write_text(json.dumps({"defaults": {"time_limit_s": 0.5}, "parts": rows}, indent=1))  # JSON is YAML
    return path


def assert_complete(part: Path) -> None:
    """A part folder as vacfix batch commits it: marker, manifest, every listed file, plan.json, part.json."""
    assert (part / MARKER).is_file(), part
    manifest = read_manifest(part)
    assert manifest is not None and "plan.json" in manifest and PART_FILE in manifest, part
    for entry in manifest:
        assert (part / entry.rstrip("/")).exists(), f"{part}: {entry} listed but missing"
    read_plan(part / "plan.json")
    read_part_file(part)


def snapshot(out: Path) -> dict[str, bytes]:
    return {p: (out / p / PART_FILE).read_bytes() for p in GOOD}


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A LocalCluster of 2 worker processes for the runs after the first."""
    import distributed

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None, silence_logs=40) as lc, \
            distributed.Client(lc, set_as_default=False) as client:
        yield client


@pytest.fixture(scope="module")
def first(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, BatchResult]:
    """The first run: the embedded LocalCluster with 2 workers."""
    root = tmp_path_factory.mktemp("batch")
    catalog = write_catalog(root)
    result = run_batch(catalog, root / "out", config=FAST, report=False, workers=2)
    return root, catalog, result


def copy_run(first: tuple[Path, Path, BatchResult], tmp_path: Path) -> tuple[Path, Path]:
    root, _, result = first
    shutil.copytree(root, tmp_path / "b", symlinks=True)
    return tmp_path / "b", tmp_path / "b" / "out"


def test_broken_part_is_recorded_and_the_others_plan(first: tuple[Path, Path, BatchResult]) -> None:
    root, _, result = first
    out = root / "out"
    by = {r.part: r for r in result.rows}
    assert [r.part for r in result.rows] == list(PARTS)
    assert result.workers == 2 and len({o.worker for o in result.outcomes}) == 2  # both processes planned parts
    assert {p: by[p].status for p in PARTS} == {"casing": "planned", "enclosure": "planned", "featuretype": "planned",
                                                "broken": "failed"}
    assert by["broken"].exit_code == 2 and "broken.stl" in by["broken"].message
    assert not (out / "broken").exists()
    for p in GOOD:
        assert_complete(out / p)
        pf = read_plan(out / p / "plan.json")
        assert by[p].modules == pf.chosen_n and by[p].exit_code == (0 if pf.holds_all else 1)
        assert by[p].peak_rss_mb is not None and by[p].peak_rss_mb > 50
    # The per-part parameter reached the planner; the run's time limit came from the catalogue's defaults.
    assert read_plan(out / "enclosure" / "plan.json").config.press_n == 18.0
    assert read_part_file(out / "casing").inputs["config"]["time_limit_s"] == 0.5
    # summary.csv and index.html: one row per part, links to files that exist
    import csv

    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["part"] for r in rows] == list(PARTS) and rows[3]["status"] == "failed" and rows[3]["exit_code"] == "2"
    assert rows[0]["report"] == "casing/plan.json" and (out / rows[0]["report"]).is_file()
    html = (out / "index.html").read_text()
    assert html.count('href="') == 3 and 'href="enclosure/plan.json"' in html
    state = json.loads((out / "batch.json").read_text())
    assert state["interrupted"] is False and state["counts"]["failed"] == 1 and state["counts"]["planned"] == 3
    assert result.exit_code == 1


def test_rerun_skips_every_finished_part(first: tuple[Path, Path, BatchResult], tmp_path: Path, cluster: Any) -> None:
    root, out = copy_run(first, tmp_path)
    before = snapshot(out)
    result = run_batch(root / "catalog.yaml", out, config=FAST, report=False, scheduler=cluster)
    status = {r.part: r.status for r in result.rows}
    assert status == {"casing": "skipped", "enclosure": "skipped", "featuretype": "skipped", "broken": "failed"}
    assert snapshot(out) == before  # not one byte of a finished part rewritten
    skipped = {o.name: o for o in result.outcomes if o.status == "skipped"}
    assert set(skipped) == set(GOOD) and all(o.time_s < 1.0 for o in skipped.values())
    # a skipped row says what the folder holds (the headline recorded when it was planned)
    first_rows = {r.part: r for r in first[2].rows}
    for r in result.rows[:3]:
        assert (r.modules, r.verdict, r.message) == (first_rows[r.part].modules, first_rows[r.part].verdict,
                                                    first_rows[r.part].message)


def test_changed_parameter_reruns_exactly_the_affected_parts(first: tuple[Path, Path, BatchResult], tmp_path: Path,
                                                             cluster: Any) -> None:
    root, out = copy_run(first, tmp_path)
    before = snapshot(out)
    catalog = write_catalog(root, enclosure_press=12.0, name="catalog2.yaml")
    result = run_batch(catalog, out, config=FAST, report=False, scheduler=cluster)
    status = {r.part: r.status for r in result.rows}
    assert status == {"casing": "skipped", "enclosure": "planned", "featuretype": "skipped", "broken": "failed"}
    planned = [o for o in result.outcomes if o.status == "planned"]
    assert [o.name for o in planned] == ["enclosure"] and planned[0].changed == ("press_n",)
    after = snapshot(out)
    assert after["casing"] == before["casing"] and after["featuretype"] == before["featuretype"]
    assert after["enclosure"] != before["enclosure"]
    assert read_plan(out / "enclosure" / "plan.json").config.press_n == 12.0
    assert_complete(out / "enclosure")
    # and a run-wide parameter reaches every part
    result = run_batch(catalog, out, config=FAST.replace(mu=0.45), report=False, scheduler=cluster)
    assert {r.part: r.status for r in result.rows} == {**status, "casing": "planned", "enclosure": "planned",
                                                       "featuretype": "planned"}


def test_kill_midway_leaves_no_half_written_part_folder(first: tuple[Path, Path, BatchResult], tmp_path: Path,
                                                        cluster: Any) -> None:
    """SIGKILL of the client in the middle of replacing a part folder (between its two renames) while
    the other worker is still planning; every part folder in view is then complete, and the rerun finishes."""
    root, out = copy_run(first, tmp_path)
    env = {**os.environ, "VACFIX_TEST_CRASH_AT": "between-renames", "VACFIX_SWAP": "rename"}
    address = cluster.scheduler.address  # the warm module cluster: the client is what gets killed
    cmd = [sys.executable, "-m", "vacfix", "batch", str(root / "catalog.yaml"), "--out", str(out), "--scheduler", address,
           "--no-report", "--press", "19", "--quiet"]
    proc = subprocess.Popen(cmd, env=env, cwd=tmp_path, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # anything the client started
        except ProcessLookupError:
            pass
    assert proc.returncode == -signal.SIGKILL, err.decode()[-2000:]
    entries = sorted(os.listdir(out))
    aside = [e for e in entries if OLD_TAG in e]
    assert len(aside) == 1 and aside[0].split(OLD_TAG)[0] in (".casing", ".featuretype"), entries  # killed mid-swap ...
    visible = [e for e in entries if not e.startswith(".")]
    for p in set(visible) & set(GOOD):
        assert_complete(out / p)  # ... and every part folder in view is whole
    assert set(visible) <= {*GOOD, "batch.json", "summary.csv", "index.html"}
    # The rerun puts the folder back, plans everything with the new press, and leaves no litter.
    result = run_batch(root / "catalog.yaml", out, config=FAST.replace(press_n=19.0), report=False, scheduler=cluster)
    # enclosure's own press_n (18) wins over the run's 19: it is unchanged and skipped
    assert {r.part: r.status for r in result.rows} == {"casing": "planned", "enclosure": "skipped",
                                                       "featuretype": "planned", "broken": "failed"}
    for p in GOOD:
        assert_complete(out / p)
    assert read_plan(out / "casing" / "plan.json").config.press_n == 19.0
    assert not [e for e in os.listdir(out) if OLD_TAG in e or TMP_TAG in e or e.startswith(".") and e != ".vacfix-batch.lock"]


def test_ctrl_c_stops_cleanly_and_a_rerun_continues(tmp_path: Path, cluster: Any) -> None:
    """SIGINT to the whole process group (what a terminal's Ctrl-C does) once the first part is written."""
    catalog = write_catalog(tmp_path, casing_limit=2.0)  # casing is still being planned when the signal comes
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "vacfix", "batch", str(catalog), "--out", str(out), "--workers", "2",
                             "--no-report"], cwd=tmp_path, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + 90
        # A finished part folder (pathlib's "*" also matches the hidden temporary folder a part is written
        # in before its rename: a signal then found nothing finished, seen once on a loaded machine).
        while (not [p for p in out.glob("*/part.json") if not p.parent.name.startswith(".")] and time.monotonic() < deadline
               and proc.poll() is None):
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    text = err.decode()
    assert proc.returncode == 130, text[-2000:]
    assert "run the same command again to continue" in text
    assert "Dask Worker process" not in text and "nanny.py" not in text  # the workers ignore the signal
    state = json.loads((out / "batch.json").read_text())
    assert state["interrupted"] is True
    import csv

    rows = {r["part"]: r for r in csv.DictReader((out / "summary.csv").open())}
    done = [p for p in GOOD if (out / p).exists()]
    assert done and "casing" not in done, (os.listdir(out), (out / "summary.csv").read_text(), text[-1500:])
    assert rows["casing"]["status"] == "not run"
    for p in done:
        assert_complete(out / p)
        assert rows[p]["status"] == "planned"
    # the rerun plans what is left and skips what was finished
    result = run_batch(catalog, out, config=FAST, report=False, scheduler=cluster)
    status = {r.part: r.status for r in result.rows}
    assert all(status[p] == "skipped" for p in done) and status["casing"] == "planned"
    assert {status[p] for p in GOOD if p not in done} <= {"planned"} and status["broken"] == "failed"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_cli_on_a_separate_scheduler_and_worker(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from vacfix.cli.main import main

    c = _case("enclosure")
    catalog = tmp_path / "parts.csv"
    catalog.write_text("name,mesh,screws,units,up,mass_kg\n"
                       f"enc,{SHARED_MESHES / c['file']},{SHARED_MESHES / c['screws']},{c['units']},{c['up']},{c['mass_kg']}\n"
                       f"missing,{tmp_path / 'nope.stl'},{SHARED_MESHES / c['screws']},mm,+Z,0.1\n")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = str(Path(sys.executable).parent / "dask")
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                                       "--name", "vacfix-test-worker"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
        code = main(["batch", str(catalog), "--out", str(tmp_path / "out"), "--scheduler", address, "--no-report",
                     "--time-limit", "0.5"])
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    cap = capsys.readouterr()
    assert code == 1, cap.err
    assert "2 parts: 1 planned, 0 unchanged (skipped), 1 failed" in cap.out
    assert "missing: failed (exit 2)" in cap.out and "nope.stl" in cap.out
    assert_complete(tmp_path / "out" / "enc")
    state = json.loads((tmp_path / "out" / "batch.json").read_text())
    assert state["scheduler"] == address and state["workers"] == 1
    assert state["parts"]["enc"]["worker"].split(":")[-1] != str(os.getpid())  # planned in the worker process


def test_without_dask_batch_names_the_extra(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    from vacfix.cli.main import main

    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` raises ImportError
    catalog = write_catalog(tmp_path)
    code = main(["batch", str(catalog), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert "vacfix[batch]" in err and "Dask" in err
    assert not (tmp_path / "out").exists()


def test_no_worker_on_the_scheduler_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from vacfix.batch import driver
    from vacfix.cli.main import main

    monkeypatch.setattr(driver, "CONNECT_TIMEOUT_S", 2.0)

    port = _free_port()  # nothing listens there
    start = time.perf_counter()
    code = main(["batch", str(write_catalog(tmp_path)), "--out", str(tmp_path / "out"), "--scheduler",
                 f"tcp://127.0.0.1:{port}"])
    err = capsys.readouterr().err
    assert code == 2 and f"cannot reach the Dask scheduler at --scheduler tcp://127.0.0.1:{port}" in err
    assert time.perf_counter() - start < 30
    assert not (tmp_path / "out").exists()  # a batch that cannot start writes nothing


# --- the catalogue and the progress line (no cluster) -------------------------------------------


def test_csv_and_folder_catalogues(tmp_path: Path) -> None:
    from vacfix.batch import load_catalog

    (tmp_path / "a.stl").write_text("solid a\nendsolid a\n")
    (tmp_path / "a.screws.yaml").write_text("screws: []\n")
    (tmp_path / "b part.stl").write_text("solid b\nendsolid b\n")
    (tmp_path / "orphan.screws.yaml").write_text("screws: []\n")
    cat = load_catalog(tmp_path)
    assert [(p.name, p.folder, p.screws is not None) for p in cat.parts] == [("a", "a", True), ("b part", "b_part", False)]
    assert len(cat.warnings) == 1 and "orphan.screws.yaml" in cat.warnings[0]
    csv_path = tmp_path / "c.csv"
    csv_path.write_text('name,mesh,screws,up,com,press_n,time_limit_s\nx,a.stl,a.screws.yaml,z,"1,2,3",20,\n')
    (p,) = load_catalog(csv_path).parts
    assert p.mesh == str(tmp_path / "a.stl") and p.up == "+Z" and p.com == (1.0, 2.0, 3.0)
    assert dict(p.params) == {"press_n": 20.0}  # the empty cell is "not given"
    assert p.config(FAST).press_n == 20.0 and p.config(FAST).time_limit_s == 0.5


@pytest.mark.parametrize(("text", "message"), [
    ("name,mesh,presss_n\nx,a.stl,3\n", "header column 3: unknown column 'presss_n' (did you mean 'press_n'?)"),
    ("name,mesh\nx,a.stl\nx,b.stl\n", "share the name"),
    ("name,mesh,press_n\nx,a.stl,-3\n", "line 2"),
    ("name,screws\nx,a.screws.yaml\n", "no 'mesh' column"),
])
def test_bad_catalogue_names_the_row_and_the_field(tmp_path: Path, text: str, message: str) -> None:
    from vacfix.batch import CatalogError, load_catalog

    path = tmp_path / "c.csv"
    path.write_text(text)
    with pytest.raises(CatalogError) as info:
        load_catalog(path)
    assert message in str(info.value) and "c.csv" in str(info.value)


def test_progress_eta_counts_only_worked_parts() -> None:
    from vacfix.batch import BatchProgress, format_bar

    p = BatchProgress(total=10, planned=2, failed=1, skipped=3, elapsed_s=30.0)
    assert p.done == 6 and p.eta_s == pytest.approx(4 * 30.0 / 3)  # skipped parts cost nothing
    assert BatchProgress(total=4, skipped=2, elapsed_s=5.0).eta_s is None
    assert format_bar(p, 10) == "[######----]  6/10  planned 2  failed 1  skipped 3  ETA 40s"
