"""YAML and JSON inputs, parsed with limits, and the checks every input field shares.

YAML anchors and aliases are allowed (``axis: *down``), but before anything is
built the event stream is scanned: nesting deeper than :data:`MAX_DEPTH`, a
recursive alias, or more than :data:`MAX_NODES` values once every alias is
expanded (a "billion laughs" file) is refused with one short message. YAML's
1.1 rules read ``1e308`` and ``5e0`` as strings; vacfix's loader reads them as
the numbers everyone means (YAML 1.2). Values are quoted in messages through
:func:`short`, so a huge value never becomes a huge message.

The field helpers (:func:`number`, :func:`vector`, :func:`check_keys`) make
one rule hold for every file: booleans and strings are not numbers, every
number is finite and in its range, and an unknown key is an error that
suggests the nearest known one.
"""

from __future__ import annotations

import difflib
import json
import math
import re
import reprlib
from collections.abc import Iterable
from typing import Any

from vacfix.errors import VacfixError

MAX_DEPTH = 32
"""Deepest nesting of lists and mappings accepted in an input file."""
MAX_NODES = 200_000
"""Most values (scalars, lists, mappings) after expanding every alias."""

_LOADER: list[Any] = []


def _loader() -> Any:
    """The safe loader with YAML 1.2 exponent floats (``1e308``, ``5e0``); built on first use, so that
    importing this module does not import yaml."""
    if not _LOADER:
        import yaml

        base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

        class Loader(base):  # type: ignore[misc, valid-type]
            pass

        Loader.add_implicit_resolver(
            "tag:yaml.org,2002:float",
            re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
            list("-+0123456789."),
        )
        _LOADER.append(Loader)
    return _LOADER[0]


_repr = reprlib.Repr()
_repr.maxstring = 40
_repr.maxother = 40
_repr.maxlist = 4
_repr.maxdict = 3
_repr.maxlevel = 2


def short(value: Any) -> str:
    """A bounded repr of a value for messages (never more than ~100 characters)."""
    text = _repr.repr(value)
    return text if len(text) <= 100 else text[:97] + "..."


def closest(word: str, options: Iterable[str]) -> str | None:
    """The option nearest to a misspelt word, if one is near."""
    close = difflib.get_close_matches(str(word), list(options), n=1, cutoff=0.6)
    return close[0] if close else None


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """' (did you mean 'axis'?)' for a near miss, else ''."""
    near = closest(word, options)
    return f" (did you mean '{near}'?)" if near else ""


def _scan(text: str, source: str, error: type[VacfixError]) -> None:
    """Refuse deep nesting, recursive aliases and alias bombs before building anything."""
    import yaml

    sizes: dict[str, int] = {}  # anchor -> values in the anchored node, aliases expanded
    stack: list[list[Any]] = [[None, 0]]  # open collections: [anchor, values so far]
    total = 0
    try:
        for event in yaml.parse(text, Loader=_loader()):
            if isinstance(event, yaml.ScalarEvent):
                total += 1
                stack[-1][1] += 1
                if event.anchor:
                    sizes[event.anchor] = 1
            elif isinstance(event, yaml.AliasEvent):
                if any(event.anchor == a for a, _ in stack):
                    raise error(f"{source}: the alias *{event.anchor} refers to a value that contains it "
                                "(a recursive alias): write the values out")
                if event.anchor not in sizes:
                    raise error(f"{source}: the alias *{event.anchor} has no anchor &{event.anchor} before it")
                total += sizes[event.anchor]
                stack[-1][1] += sizes[event.anchor]
            elif isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
                total += 1
                stack.append([event.anchor, 1])
                if len(stack) - 1 > MAX_DEPTH:
                    raise error(f"{source}: lists and mappings are nested more than {MAX_DEPTH} deep: "
                                "this is not a vacfix input file")
            elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
                anchor, n = stack.pop()
                if anchor:
                    sizes[anchor] = n
                stack[-1][1] += n
            if total > MAX_NODES:
                raise error(f"{source}: its values, with every alias expanded, number more than {MAX_NODES:,} "
                            "(an alias bomb?): write the values out instead of nesting aliases")
    except yaml.YAMLError:
        return  # the loader reports syntax errors, with their position


def parse_text(text: str, source: str, kind: str, error: type[VacfixError]) -> Any:
    """Parsed YAML or JSON (``kind`` "yaml" or "json"), or ``error`` with one short line.

    ``source`` names the file in messages (e.g. "screw file 'a.yaml'").
    """
    if kind == "json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise error(f"{source} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
        except RecursionError:
            raise error(f"{source}: lists and objects are nested too deep: this is not a vacfix input file") from None
    import yaml

    _scan(text, source, error)
    try:
        return yaml.load(text, Loader=_loader())  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        lines = str(exc).strip().splitlines()
        problem = getattr(exc, "problem", None) or getattr(exc, "context", None) or (lines[0] if lines else type(exc).__name__)
        problem = str(problem)[:160]
        raise error(f"{source} is not valid YAML: {problem}{where}") from None
    except RecursionError:
        raise error(f"{source}: lists and mappings are nested too deep: this is not a vacfix input file") from None


# --- field checks ---------------------------------------------------------------------


def is_number(value: Any) -> bool:
    """int or float, and not a boolean."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def number(value: Any, where: str, field: str, error: type[VacfixError], *, lo: float | None = None, hi: float | None = None,
           lo_open: bool = False, unit: str = "", fix: str = "") -> float:
    """A finite number in [lo, hi] (open at lo if ``lo_open``), or ``error`` naming where and field."""
    tail = f": {fix}" if fix else ""
    if not is_number(value):
        kind = "a boolean" if isinstance(value, bool) else ("text" if isinstance(value, str) else type(value).__name__)
        raise error(f"{where}: {field} must be a number{' (' + unit + ')' if unit else ''}, got {short(value)} ({kind}){tail}")
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise error(f"{where}: {field} must be a finite number, got {short(value)}{tail}")
    if lo is not None and (v < lo or (lo_open and v == lo)):
        raise error(f"{where}: {field} must be {'>' if lo_open else '>='} {lo:g}{' ' + unit if unit else ''}, got {v:g}{tail}")
    if hi is not None and v > hi:
        raise error(f"{where}: {field} must be at most {hi:g}{' ' + unit if unit else ''}, got {v:g}{tail}")
    return v


def vector(value: Any, where: str, field: str, error: type[VacfixError], *, n: int = 3, limit: float = 1e6,
           fix: str = "") -> list[float]:
    """``n`` finite numbers, each of magnitude at most ``limit``."""
    tail = f": {fix}" if fix else ""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise error(f"{where}: {field} must be a list of {n} numbers, got {short(value)}{tail}")
    return [number(v, where, f"{field}[{k}]", error, lo=-limit, hi=limit, fix=fix) for k, v in enumerate(value)]


def check_keys(mapping: dict[Any, Any], known: Iterable[str], where: str, error: type[VacfixError]) -> None:
    """Refuse keys outside ``known``, suggesting the nearest known key."""
    names = list(known)
    for key in mapping:
        if not isinstance(key, str) or key not in names:
            raise error(f"{where}: unknown key {short(key)}{did_you_mean(str(key), names)}; "
                        f"the keys are {', '.join(names)}")
