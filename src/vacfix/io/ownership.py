"""What vacfix owns in an output folder: its names, the marker and manifest, stale temporaries, protected folders.

A folder vacfix writes holds a marker (:data:`MARKER`) and a manifest
(:data:`MANIFEST`): the list of every entry vacfix wrote into it. Folders
written before the manifest existed are judged by :data:`VACFIX_NAMES`.
Temporary (``TMP_TAG``) and old (``OLD_TAG``) folders a killed run left are
stale when they hold vacfix's marker or nothing. :func:`protected_reason`
names the folders vacfix never replaces. The rules that use all this are in
:mod:`vacfix.io.outdir`.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Iterable
from pathlib import Path

MARKER = ".vacfix-output"
"""File that marks a folder as written by vacfix."""
MANIFEST = ".vacfix-manifest"
"""JSON list of every entry vacfix wrote into the folder (folders end in '/')."""
TMP_TAG = ".vacfix-tmp-"
OLD_TAG = ".vacfix-old-"
LOCK_TAG = ".vacfix-lock"

VACFIX_NAMES = re.compile(
    r"^(?:plan\.json|candidates\.json|stages\.ply|stages\.npz|table1\.(?:csv|md|tex)|report\.html|sim\.(?:json|md)"
    r"|scene\.xml|scene\.part\.stl|cell_sheet\.(?:pdf|png|csv)|fig_[A-Za-z0-9_.-]+\.(?:png|pdf)"
    r"|frames_screw[^/]*/|frames_screw[^/]*/frame_[0-9]+\.png)$"
)
"""Entries vacfix writes into an output folder (for folders without a manifest)."""

_SHOWN = 5


def listing(folder: Path, known: set[str] | None = None, limit: int | None = None, skip: Iterable[str] = ()) -> list[str]:
    """Entries under ``folder`` as relative paths (folders end in '/'), without the marker and manifest.

    Symbolic links are entries, never followed. With ``known``, a folder not
    in it is listed but not entered (everything in it is unknown too), and
    the walk stops after ``limit`` unknown entries. Top-level names in
    ``skip`` are left out altogether.
    """
    out: list[str] = []
    unknown = 0
    skipped = set(skip)
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        rel = os.path.relpath(dirpath, folder)
        prefix = "" if rel == "." else rel.replace(os.sep, "/") + "/"
        keep = []
        for d in sorted(dirnames):
            if prefix == "" and d in skipped:
                continue
            full = os.path.join(dirpath, d)
            name = prefix + d + ("" if os.path.islink(full) else "/")
            out.append(name)
            if known is not None and name not in known:
                unknown += 1
            elif not os.path.islink(full):
                keep.append(d)
        dirnames[:] = keep
        for f in sorted(filenames):
            name = prefix + f
            if prefix == "" and f in (MARKER, MANIFEST):
                continue
            out.append(name)
            if known is not None and name not in known:
                unknown += 1
        if limit is not None and unknown >= limit:
            break
    return out


def read_manifest(folder: Path) -> set[str] | None:
    """The entries vacfix wrote into ``folder``, or None without a (readable) manifest."""
    try:
        data = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    entries = data.get("entries") if isinstance(data, dict) else None
    if not isinstance(entries, list) or not all(isinstance(e, str) for e in entries):
        return None
    return set(entries)


def write_manifest(folder: Path, entries: Iterable[str]) -> None:
    """Write the manifest atomically (a temporary file, then a rename)."""
    from vacfix import __version__

    tmp = folder / (MANIFEST + ".new")
    tmp.write_text(json.dumps({"written_by": f"vacfix {__version__}", "entries": sorted(set(entries))}, indent=0) + "\n",
                   encoding="utf-8")
    os.replace(tmp, folder / MANIFEST)


def _is_stale_temp(path: Path) -> bool:
    """A temporary folder a run left: vacfix's name, and vacfix's marker or nothing inside."""
    try:
        return path.is_dir() and not path.is_symlink() and ((path / MARKER).is_file() or not any(path.iterdir()))
    except OSError:
        return False


def remove_folder(path: Path) -> None:
    """Delete a folder vacfix owns, its marker last: a kill half-way leaves it recognisable as stale."""
    try:
        entries = list(os.scandir(path))
    except OSError:
        return
    for e in entries:
        if e.name == MARKER:
            continue
        try:
            if e.is_dir(follow_symlinks=False):
                shutil.rmtree(e.path, ignore_errors=True)
            else:
                os.unlink(e.path)
        except OSError:
            pass
    try:
        os.unlink(path / MARKER)
    except OSError:
        pass
    try:
        os.rmdir(path)
    except OSError:
        pass


def _inner_temps(folder: Path) -> list[Path]:
    try:
        return [p for p in folder.iterdir() if p.name.startswith(TMP_TAG) and _is_stale_temp(p)]
    except OSError:
        return []


def _owned(folder: Path) -> tuple[set[str] | None, bool]:
    """(manifest entries or None, whether the marker is there)."""
    return read_manifest(folder), (folder / MARKER).is_file()


def foreign_entries(folder: Path, limit: int = _SHOWN + 1) -> tuple[list[str], bool]:
    """Entries of ``folder`` that vacfix did not write (up to ``limit``), and whether it has vacfix's marker.

    With a manifest, foreign means not in it; without one, not named like
    vacfix's outputs (:data:`VACFIX_NAMES`). vacfix's own stale temporary
    folders are not counted.
    """
    manifest, marked = _owned(folder)
    temps = {p.name for p in _inner_temps(folder)}
    if manifest is not None and marked:
        names = [n for n in listing(folder, manifest, limit, skip=temps) if n not in manifest]
    else:
        names = []
        for n in listing(folder, skip=temps):
            if not VACFIX_NAMES.match(n):
                names.append(n)
                if len(names) >= limit:
                    break
    return names[:limit], marked


def _names(entries: list[str]) -> str:
    shown = ", ".join(f"'{e}'" for e in entries[:_SHOWN])
    return shown + (" and more" if len(entries) > _SHOWN else "")


def _within(inner: Path, outer: Path) -> bool:
    return inner == outer or outer in inner.parents


def protected_reason(target: Path, inputs: Iterable[str | Path] = ()) -> str | None:
    """Why ``target`` (a resolved path) must never be replaced, or None."""
    if target == Path(target.anchor):
        return "is the root folder"
    try:
        home = Path(os.path.realpath(Path.home()))
    except (RuntimeError, KeyError):
        home = None
    if home is not None and target == home:
        return "is your home folder"
    try:
        cwd = Path(os.path.realpath(os.getcwd()))
    except OSError:
        cwd = None
    if cwd is not None and _within(cwd, target):
        return "is the working directory" if cwd == target else "is a folder above the working directory"
    for p in inputs:
        rp = Path(os.path.realpath(p))
        if rp != target and _within(rp, target):
            return f"holds the input file '{p}'"
    return None


def recover(target: Path, parent: Path) -> None:
    """Put back a folder a killed fallback swap left aside; remove stale temporaries (call it under the lock).

    Args:
        target: the resolved output folder.
        parent: the folder that holds it, where killed runs leave their temporary and old folders.
    """
    prefix = f".{target.name}"
    try:
        beside = [p for p in parent.iterdir() if p.name.startswith((prefix + TMP_TAG, prefix + OLD_TAG))]
    except OSError:
        beside = []
    stale = [p for p in beside if _is_stale_temp(p)]
    if not os.path.lexists(target):
        olds = sorted((p for p in stale if OLD_TAG in p.name and (p / MARKER).is_file()), key=lambda p: p.stat().st_mtime)
        if olds:
            os.rename(olds[-1], target)
            stale.remove(olds[-1])
    if target.is_dir() and (target / MARKER).is_file():
        stale += _inner_temps(target)
    for p in stale:
        remove_folder(p)
