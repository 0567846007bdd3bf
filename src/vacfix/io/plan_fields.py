"""Typed access to plan.json's objects: every read checks the value's type and names the field that is wrong."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.errors import ConfigError, CupModelError, PlanFileError, ScrewFileError


class _Fields:
    """Typed access to a JSON object that names the path of whatever is wrong."""

    def __init__(self, data: Any, path: str, source: str) -> None:
        if not isinstance(data, dict):
            raise PlanFileError(f"'{source}': {path or 'the file'} must be an object, got {type(data).__name__}: the file is damaged or "
                                "not a vacfix plan; re-run `vacfix plan`")
        self.data, self.path, self.source = data, path, source

    def _where(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str, what: str) -> PlanFileError:
        return PlanFileError(f"'{self.source}': field {self._where(key)} {what}: the file is damaged or edited; re-run `vacfix plan`")

    def get(self, key: str) -> Any:
        if key not in self.data:
            raise self.fail(key, "is missing")
        return self.data[key]

    def obj(self, key: str) -> _Fields:
        return _Fields(self.get(key), self._where(key), self.source)

    def opt_obj(self, key: str) -> _Fields | None:
        v = self.get(key)
        return None if v is None else _Fields(v, self._where(key), self.source)

    def str_(self, key: str) -> str:
        v = self.get(key)
        if not isinstance(v, str):
            raise self.fail(key, f"must be text, got {v!r:.60}")
        return v

    def bool_(self, key: str) -> bool:
        v = self.get(key)
        if not isinstance(v, bool):
            raise self.fail(key, f"must be true or false, got {v!r:.60}")
        return v

    def int_(self, key: str, lo: int | None = None) -> int:
        v = self.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or (lo is not None and v < lo):
            raise self.fail(key, f"must be an integer{'' if lo is None else f' >= {lo}'}, got {v!r:.60}")
        return v

    def num(self, key: str, none: float | None = None) -> float:
        """A number; None (JSON null) maps to ``none`` when given (e.g. inf for 'never')."""
        v = self.get(key)
        if v is None and none is not None:
            return none
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(key, f"must be a finite number, got {v!r:.60}")
        return float(v)

    def array(self, key: str, shape: tuple[int | None, ...], none: float | None = None) -> NDArray[np.float64]:
        v = self.get(key)
        try:
            arr = np.array(v, dtype=object)
            missing = np.frompyfunc(lambda x: x is None, 1, 1)(arr).astype(bool)
            arr = np.where(missing, none if none is not None else np.nan, arr).astype(np.float64)
        except (TypeError, ValueError):
            raise self.fail(key, "must be an array of numbers") from None
        if arr.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
            want = " x ".join("n" if s is None else str(s) for s in shape)
            raise self.fail(key, f"must have shape {want}, got {' x '.join(map(str, arr.shape)) or 'a scalar'}")
        if not np.all(np.isfinite(arr) | (np.isinf(arr) & (none is not None))):
            raise self.fail(key, "holds a value that is not a finite number")
        return arr

    def list_(self, key: str) -> list[Any]:
        v = self.get(key)
        if not isinstance(v, list):
            raise self.fail(key, f"must be a list, got {type(v).__name__}")
        return v


def _typed(kind: type, data: dict[str, Any], f: _Fields, key: str) -> Any:
    try:
        return kind(**data)
    except (TypeError, ConfigError, CupModelError, ScrewFileError) as exc:
        raise f.fail(key, f"is not valid ({str(exc).splitlines()[0][:160]})") from None


def _opt_dict(f: _Fields, key: str) -> dict[str, Any] | None:
    v = f.data.get(key)
    if v is not None and not isinstance(v, dict):
        raise f.fail(key, "must be an object or null")
    return v
