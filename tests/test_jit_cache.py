"""The compiled kernels' disk cache follows every source file, not only the one that holds the kernel."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from vacfix._jit import FINGERPRINT, refresh_cache, sources_fingerprint


def _package(tmp_path: Path) -> Path:
    root = tmp_path / "pkg"
    (root / "search" / "__pycache__").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "search" / "kernels.py").write_text("def k(): pass\n")
    (root / "search" / "bounds.py").write_text("def b(): pass\n")
    return root


def test_an_edit_of_another_file_removes_the_cached_kernels(tmp_path: Path) -> None:
    root = _package(tmp_path)
    assert refresh_cache(root)  # first time: nothing known, stamp written
    cached = root / "search" / "__pycache__" / "kernels.k-1.py311.nbi"
    cached.write_bytes(b"index")
    assert not refresh_cache(root) and cached.exists()  # nothing changed: the cache stays
    bounds = root / "search" / "bounds.py"
    bounds.write_text("def b(): return 1\n")
    os.utime(bounds, ns=(1, 10**18))  # a different mtime whatever the clock's resolution
    assert refresh_cache(root)
    assert not cached.exists()  # kernels.py did not change, but what it calls did
    assert (root / "__pycache__" / FINGERPRINT).read_text().strip() == sources_fingerprint(root)


def test_a_package_folder_that_cannot_be_written_is_left_alone(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = _package(tmp_path)
    cached = root / "search" / "__pycache__" / "kernels.k-1.py311.nbi"
    cached.write_bytes(b"index")

    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "unlink", refuse)  # a read-only install: nothing can be removed or written
    assert refresh_cache(root) is False
    assert cached.exists()
