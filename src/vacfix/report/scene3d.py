"""The 3D view's data: plotly traces whose arrays travel as one typed binary blob.

:func:`build_scene` turns a plan into traces (the display mesh, one layer of
points per stage, the cups, the screws with their axes, the COM) whose
arrays refer into a :class:`Payload` (float32 coordinates, uint16/uint32
indices); :func:`build_scene_payload` compresses the blob for the page and
:func:`read_scene` reads both back from a written report.html.
"""

from __future__ import annotations

import base64
import json
import math
import zlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.record import KEPT, STAGE_TITLES, STAGES
from vacfix.report.assets import ZLEVEL
from vacfix.report.data import PlanView
from vacfix.report.display_mesh import cup_meshes, decimate

MAX_DISPLAY_POINTS = 120_000
"""Stage points shown in the 3D view; above this the layers hidden at first are thinned (and say so)."""


class Payload:
    """Typed arrays packed into one binary blob; a trace refers to one as ``{"$a": index}``."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.index: list[tuple[str, int, int]] = []
        self.size = 0

    def add(self, values: NDArray[Any], kind: str) -> dict[str, int]:
        """kind: 'f4' (coordinates), 'u2' or 'u4' (indices)."""
        arr = np.ascontiguousarray(values, dtype={"f4": "<f4", "u2": "<u2", "u4": "<u4"}[kind]).reshape(-1)
        raw = arr.tobytes()
        self.index.append((kind, self.size, int(arr.size)))
        pad = (-len(raw)) % 4  # typed-array views need aligned offsets
        self.parts.append(raw + b"\0" * pad)
        self.size += len(raw) + pad
        return {"$a": len(self.index) - 1}

    def coords(self, xyz: NDArray[np.float64]) -> dict[str, dict[str, int]]:
        """x, y, z of an (N, 3) array as float32 arrays."""
        return {"x": self.add(xyz[:, 0], "f4"), "y": self.add(xyz[:, 1], "f4"), "z": self.add(xyz[:, 2], "f4")}

    def indices(self, faces: NDArray[np.int64]) -> dict[str, dict[str, int]]:
        kind = "u2" if faces.size == 0 or int(faces.max()) < 65536 else "u4"
        return {"i": self.add(faces[:, 0], kind), "j": self.add(faces[:, 1], kind), "k": self.add(faces[:, 2], kind)}

    def blob(self) -> bytes:
        return b"".join(self.parts)


STAGE_COLOURS = ["#fdae61", "#abd9e9", "#bababa", "#d73027", "#f46d43", "#1a9850"]


def build_scene(view: PlanView, vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None
                ) -> tuple[dict[str, Any], bytes, str]:
    """The 3D view as plotly traces (arrays by reference), the arrays' blob, and a note on the mesh shown."""
    pay = Payload()
    data: list[dict[str, Any]] = []
    note = "no mesh given: points, cups and screws only"
    if vertices is not None and faces is not None and len(faces):
        v, f, cell = decimate(vertices, faces)
        note = (f"mesh decimated for display from {len(faces):,} to {len(f):,} faces (clusters of {cell:.2f} mm)" if cell
                else f"mesh of {len(f):,} faces")
        data.append({"type": "mesh3d", **pay.coords(v), **pay.indices(f), "color": "#cccccc", "opacity": 0.35, "flatshading": True,
                     "name": f"mesh ({len(f):,} faces shown)", "showlegend": True, "hoverinfo": "skip"})
    pts = view.points
    shown = ("kept", "continuity", "seal")
    n_shown = int(np.count_nonzero(np.isin(view.dropped_at, [KEPT, STAGES.index("continuity"), STAGES.index("seal")])))
    hidden_budget = max(MAX_DISPLAY_POINTS - n_shown, 1)
    n_hidden = len(pts) - n_shown
    every = max(1, math.ceil(n_hidden / hidden_budget))
    for k, stage in enumerate(list(STAGES) + ["kept"]):
        idx = np.flatnonzero(view.dropped_at == k)
        if idx.size == 0:
            continue
        name = f"P4 candidates ({idx.size:,})" if k == KEPT else f"dropped: {STAGE_TITLES[stage]} ({idx.size:,})"
        if stage not in shown and every > 1:
            idx = idx[::every]
            name += f", every {every}th shown"
        data.append({"type": "scatter3d", "mode": "markers", **pay.coords(pts[idx]), "marker": {"size": 1.6, "color": STAGE_COLOURS[k]},
                     "name": name, "hoverinfo": "skip", "visible": True if stage in shown else "legendonly"})
    for n, c in view.configs.items():
        chosen = n == view.chosen_n
        cv, cf = cup_meshes(c.points, c.normals, view.radius)
        data.append({"type": "mesh3d", **pay.coords(cv), **pay.indices(cf), "color": "#2166ac" if chosen else "#92c5de", "opacity": 0.9,
                     "name": f"{n}P cups" + (" (the plan)" if chosen else ""), "showlegend": True, "hoverinfo": "name",
                     "visible": True if chosen else "legendonly"})
    s = view.screw_positions
    data.append({"type": "scatter3d", "mode": "markers+text", "x": _r(s[:, 0]), "y": _r(s[:, 1]), "z": _r(s[:, 2]), "text": view.screw_ids,
                 "marker": {"size": 4, "color": "black"}, "name": "screws", "textposition": "top center"})
    tail = s - 25.0 * view.screw_axes
    line: list[list[float | None]] = [[], [], []]
    for a, b in zip(tail, s):
        for d in range(3):
            line[d] += [round(float(a[d]), 2), round(float(b[d]), 2), None]
    data.append({"type": "scatter3d", "mode": "lines", "x": line[0], "y": line[1], "z": line[2], "line": {"color": "black", "width": 4},
                 "name": "screw axes (tool push)", "hoverinfo": "skip"})
    data.append({"type": "scatter3d", "mode": "markers", "x": _r(view.com[:1]), "y": _r(view.com[1:2]), "z": _r(view.com[2:3]),
                 "marker": {"size": 6, "color": "red", "symbol": "diamond"}, "name": "COM"})
    layout = {"scene": {"aspectmode": "data", "xaxis": {"title": {"text": "x [mm]"}}, "yaxis": {"title": {"text": "y [mm]"}},
                        "zaxis": {"title": {"text": "z [mm]"}}},
              "margin": {"l": 0, "r": 0, "t": 30, "b": 0}, "height": 640, "legend": {"itemsizing": "constant"},
              "title": {"text": "3D view (click legend entries to toggle layers)"}}
    spec = {"data": data, "layout": layout, "config": {"displaylogo": False, "responsive": True}, "arrays": pay.index}
    return spec, pay.blob(), note


def _r(values: NDArray[np.float64]) -> list[float]:
    """Coordinates as JSON numbers, to 0.01 mm."""
    return [round(float(x), 2) for x in values]


Scene = tuple[dict[str, Any], str, str]
"""The 3D view ready to embed: the trace spec, the arrays' blob (deflated, base64) and a note on the mesh shown."""


def build_scene_payload(view: PlanView, vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None) -> Scene:
    """:func:`build_scene` with its blob compressed for the page (numpy and zlib: fine on a worker thread)."""
    spec, blob, note = build_scene(view, vertices, faces)
    return spec, base64.b64encode(zlib.compress(blob, ZLEVEL)).decode("ascii"), note


def read_scene(page: str) -> tuple[dict[str, Any], list[NDArray[Any]]]:
    """The 3D view's trace spec and arrays back from a report.html's text (for tests and tools)."""
    import re

    def block(tag_id: str) -> str:
        m = re.search(rf'<script type="application/[a-z-]+" id="{tag_id}">(.*?)</script>', page, re.S)
        if m is None:
            raise ValueError(f"report.html has no {tag_id} block")
        return m.group(1)

    spec = json.loads(block("scene-spec"))
    blob = zlib.decompress(base64.b64decode("".join(block("scene-data").split())))
    arrays = [np.frombuffer(blob, dtype={"f4": "<f4", "u2": "<u2", "u4": "<u4"}[k], count=n, offset=o) for k, o, n in spec["arrays"]]
    return spec, arrays
