"""report.html: one self-contained page, a few MB, that works offline.

What it holds: the judge's verdict as the plan says it, all three models
side by side per screw, the placement, the search, the warnings, the
MuJoCo check when there is one, an interactive 3D view (the mesh, one
toggleable layer of points per stage, the cups, the screws with their axes,
the COM), the figures and the parameters.

How it stays small: plotly.js (4.8 MB) and the 3D view's arrays travel
deflate-compressed and base64-encoded inside the page and are inflated by
the browser's own ``DecompressionStream``; the arrays are typed (float32
coordinates, uint16/uint32 indices) rather than JSON numbers; the mesh is
decimated for display by vertex clustering with each cluster's vertex
placed by its quadric error (so flat faces, edges and the silhouette stay
where they are); the figures are half-size 256-colour copies of the print
PNGs. Nothing is fetched from a network.
"""

from __future__ import annotations

import base64
import dataclasses
import functools
import html
import json
import math
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.record import KEPT, STAGE_TITLES, STAGES
from vacfix.report.data import MODEL_TITLES, PlanView
from vacfix.results import Configuration, ModelVerdict, ScrewVerdict, fmt_press

MAX_DISPLAY_FACES = 24_000
"""Faces of the mesh shown in the 3D view (the mesh is decimated above this)."""

MAX_DISPLAY_POINTS = 120_000
"""Stage points shown in the 3D view; above this the layers hidden at first are thinned (and say so)."""

ZLEVEL = 6
"""Deflate level of what the page carries compressed."""


# --- the display mesh ------------------------------------------------------------------------


def decimate(vertices: NDArray[np.float64], faces: NDArray[np.int64], max_faces: int = MAX_DISPLAY_FACES
             ) -> tuple[NDArray[np.float64], NDArray[np.int64], float]:
    """A display mesh of at most max_faces faces by vertex clustering on a grid.

    Each cluster's vertex minimises the summed squared distance to the planes
    of the faces around its vertices (Lindstrom's out-of-core simplification),
    regularised toward the cluster's mean and clamped to its cell, so every
    output vertex stays within one cell of the surface and sharp edges and the
    silhouette are kept rather than rounded off.

    Returns:
        (V', 3) vertices, (F', 3) faces, and the cell size used (mm; 0 when the
        mesh was small enough as it was).
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    if len(f) <= max_faces:
        return v, f, 0.0
    tri = v[f]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    normal = cross / np.where(twice_area > 0, twice_area, 1.0)[:, None]
    plane = np.column_stack([normal, -np.einsum("ij,ij->i", normal, tri[:, 0])])  # (F, 4)
    quad_face = 0.5 * twice_area[:, None, None] * plane[:, :, None] * plane[:, None, :]  # (F, 4, 4), area-weighted
    lo = v.min(axis=0)
    cell = math.sqrt(0.5 * float(twice_area.sum()) / (0.5 * max_faces))  # a cluster per two output faces, on the surface
    for _ in range(40):
        key = np.floor((v - lo) / cell).astype(np.int64)
        dims = key.max(axis=0) + 1
        flat = (key[:, 0] * dims[1] + key[:, 1]) * dims[2] + key[:, 2]
        cells, cluster = np.unique(flat, return_inverse=True)
        cluster = cluster.reshape(-1)
        g = cluster[f]
        ok = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])
        g = g[ok]
        _, first = np.unique(np.sort(g, axis=1), axis=0, return_index=True)
        g = g[np.sort(first)]
        if len(g) <= max_faces:
            break
        cell *= max(1.05, math.sqrt(len(g) / max_faces))
    k = len(cells)
    # Each face's quadric goes to the clusters of its three corners: bincounts per entry, no per-vertex array.
    owner = cluster[f]  # (F, 3)
    weights = quad_face.reshape(-1, 16)
    quad = np.zeros((k, 16))
    for e in range(16):
        for c in range(3):
            quad[:, e] += np.bincount(owner[:, c], weights=weights[:, e], minlength=k)
    quad3 = quad.reshape(k, 4, 4)
    count = np.bincount(cluster, minlength=k).astype(np.float64)
    mean = np.column_stack([np.bincount(cluster, weights=v[:, c], minlength=k) for c in range(3)]) / count[:, None]
    a = quad3[:, :3, :3]
    b = -quad3[:, :3, 3]
    # Regularise toward the mean: where the faces pin only one or two directions (a flat patch, an edge),
    # the free directions take the mean.
    lam = 1e-3 * np.trace(a, axis1=1, axis2=2)[:, None] / 3.0 + 1e-12
    x = np.linalg.solve(a + lam[:, :, None] * np.eye(3), (b + lam * mean)[:, :, None])[:, :, 0]
    home = np.floor((mean - lo) / cell)
    x = np.clip(x, lo + home * cell, lo + (home + 1) * cell)
    x = np.where(np.isfinite(x), x, mean)
    used, g = np.unique(g, return_inverse=True)
    return x[used], g.reshape(-1, 3).astype(np.int64), float(cell)


def _cup_meshes(points: NDArray[np.float64], normals: NDArray[np.float64], radius: float, height: float = 6.0, k: int = 24
                ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Closed cylinders below the contacts, each top disk in the local tangent plane, as one mesh."""
    verts: list[NDArray[np.float64]] = []
    tris: list[list[int]] = []
    for p, nrm in zip(points, normals):
        n = nrm / np.linalg.norm(nrm)
        a = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        t = np.linspace(0, 2 * np.pi, k, endpoint=False)
        top = p + radius * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)
        base = int(sum(len(x) for x in verts))
        verts.append(np.vstack([top, top - [0, 0, height], p, p - [0, 0, height]]))
        for i in range(k):
            j = (i + 1) % k
            tris += [[base + i, base + j, base + k + i], [base + j, base + k + j, base + k + i], [base + 2 * k, base + i, base + j],
                     [base + 2 * k + 1, base + k + j, base + k + i]]
    return np.vstack(verts), np.array(tris, dtype=np.int64)


# --- the 3D view's payload ---------------------------------------------------------------------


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
        cv, cf = _cup_meshes(c.points, c.normals, view.radius)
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
    return [round(float(x), 2) for x in values]


@functools.cache
def plotly_js_deflated() -> str:
    """plotly.min.js from the installed plotly package, deflated and base64-encoded (computed once per process)."""
    from plotly.offline import get_plotlyjs

    return base64.b64encode(zlib.compress(get_plotlyjs().encode("utf-8"), ZLEVEL)).decode("ascii")


LOADER = """
(function () {
  var el = document.getElementById('view3d');
  function say(msg) { el.innerHTML = '<p class="warn">' + msg + '</p>'; }
  if (typeof DecompressionStream === 'undefined') {
    say('The 3D view needs a browser with DecompressionStream (Chrome 80+, Firefox 113+, Safari 16.4+).');
    return;
  }
  function bytes(id) {
    var s = atob(document.getElementById(id).textContent.replace(/\\s+/g, ''));
    var b = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) b[i] = s.charCodeAt(i);
    return b;
  }
  function inflate(id) {
    return new Response(new Blob([bytes(id)]).stream().pipeThrough(new DecompressionStream('deflate'))).arrayBuffer();
  }
  Promise.all([inflate('plotly-js'), inflate('scene-data')]).then(function (r) {
    var script = document.createElement('script');
    script.textContent = new TextDecoder().decode(r[0]);
    document.head.appendChild(script);
    var spec = JSON.parse(document.getElementById('scene-spec').textContent);
    var types = {f4: Float32Array, u2: Uint16Array, u4: Uint32Array};
    var arrays = spec.arrays.map(function (a) { return new types[a[0]](r[1], a[1], a[2]); });
    function fill(o) {
      if (Array.isArray(o)) return o.map(fill);
      if (o && typeof o === 'object') {
        if ('$a' in o) return arrays[o['$a']];
        var out = {};
        for (var k in o) out[k] = fill(o[k]);
        return out;
      }
      return o;
    }
    el.textContent = '';
    return Plotly.newPlot(el, fill(spec.data), spec.layout, spec.config);
  }).catch(function (e) { say('The 3D view could not be drawn: ' + e); });
})();
"""


def _b64_block(tag_id: str, data: str) -> str:
    lines = "\n".join(data[i:i + 4096] for i in range(0, len(data), 4096))
    return f'<script type="application/octet-stream" id="{tag_id}">\n{lines}\n</script>'


def _json_block(tag_id: str, value: Any) -> str:
    text = json.dumps(value, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return f'<script type="application/json" id="{tag_id}">{text}</script>'


Scene = tuple[dict[str, Any], str, str]
"""The 3D view ready to embed: the trace spec, the arrays' blob (deflated, base64) and a note on the mesh shown."""


def build_scene_payload(view: PlanView, vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None) -> Scene:
    """:func:`build_scene` with its blob compressed for the page (numpy and zlib: fine on a worker thread)."""
    spec, blob, note = build_scene(view, vertices, faces)
    return spec, base64.b64encode(zlib.compress(blob, ZLEVEL)).decode("ascii"), note


def scene_html(scene: Scene, plotly_js: str) -> str:
    """The 3D view: its div, the compressed plotly.js and arrays, the trace spec and the loader."""
    spec, data, note = scene
    return (f'<div id="view3d" style="height:640px"><p class="note">loading the 3D view…</p></div><p class="note">{html.escape(note)}.</p>'
            + _b64_block("plotly-js", plotly_js) + _b64_block("scene-data", data) + _json_block("scene-spec", spec)
            + f"<script>{LOADER}</script>")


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


# --- the page's text ---------------------------------------------------------------------------


def _table(header: Sequence[str], rows: Sequence[Sequence[str]], classes: Sequence[Sequence[str]] | None = None, tid: str = "") -> str:
    out = [f"<table{f' id={chr(34)}{tid}{chr(34)}' if tid else ''}><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
           + "</tr></thead><tbody>"]
    for k, r in enumerate(rows):
        cls = classes[k] if classes else [""] * len(r)
        out.append("<tr>" + "".join(f'<td class="{c}">{html.escape(v)}</td>' if c else f"<td>{html.escape(v)}</td>" for v, c in zip(r, cls))
                   + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _n(v: float, digits: int = 2) -> str:
    return fmt_press(v) if digits == 2 else ("never" if not math.isfinite(v) else f"{v:.{digits}f}")


def _inf(v: float) -> str:
    """A bound: '∞' when there is none."""
    return "∞" if not math.isfinite(v) else f"{v:.2f}"


def _ids(verdicts: Sequence[ScrewVerdict]) -> str:
    return ", ".join(v.screw.id for v in verdicts)


def model_order(judge: str) -> tuple[str, str, str]:
    """The columns: the judge first, then the LP bound, then the other model."""
    return (judge, "lp", "point" if judge == "compliance" else "compliance")


def model_cell(model: str, v: ScrewVerdict) -> tuple[str, str]:
    """One model's verdict on one screw in words, and its cell class."""
    m: ModelVerdict = getattr(v, model)
    word = "holds" if m.holds else "FAILS"
    if model == "lp":
        text = (f"{word} · at most {_n(m.threshold)} N with any distribution" if math.isfinite(m.threshold)
                else f"{word} · some distribution holds at any press")
    else:
        limit = f" ({m.limit})" if m.limit else ""
        if not math.isfinite(m.threshold):
            text = f"{word} · no limit at any press"
        elif m.threshold <= 0.0:
            text = f"{word} · not even under gravity alone{limit}"
        else:
            text = f"{word} · first limit {_n(m.threshold)} N{limit}"
        if model == "point" and not v.in_equilibrium:
            text += f" · not an equilibrium (residual {v.residual_moment:.1f} N·mm, {v.residual_force:.2f} N)"
    return text, "ok" if m.holds else "fail"


def _model_summary(model: str, c: Configuration, judge: str) -> str:
    failing = [v for v in c.verdicts if not getattr(v, model).holds]
    title = MODEL_TITLES[model] + (" (the judge)" if model == judge else "")
    if model == "lp":
        if not failing:
            return (f"{title}: some cup-force distribution holds every screw, the most for the worst screw "
                    f"{_n(c.worst_by('lp'))} N: an upper bound on any fixture with these contacts, not what passive balloons do")
        return f"{title}: no cup-force distribution at all holds screw(s) {_ids(failing)}, so no fixture with these contacts can"
    if not failing:
        text = f"{title}: holds every screw (worst first limit {_n(c.worst_by(model))} N)"
    else:
        text = f"{title}: fails screw(s) " + ", ".join(f"{v.screw.id} ({getattr(v, model).limit or 'fails'} at {_n(getattr(v, model).threshold)} N)"
                                                       for v in failing)
    if model == "point":
        off = [v for v in c.verdicts if not v.in_equilibrium]
        if off:
            text += f"; its least-squares forces are not an equilibrium for screw(s) {_ids(off)}"
    return text


def headline(view: PlanView) -> tuple[str, bool]:
    """The plan's verdict in one sentence, exactly as the plan says it, and whether it is a 'holds'."""
    pf = view.plan
    c = view.chosen
    press = f"{view.press:g} N"
    if c is None:
        return (f"No plan: no admissible configuration of {pf.config.n_min}-{pf.config.n_max} balloon hands "
                f"({pf.cup.name}) for this part (see the warnings).", False)
    holds = bool(pf.holds_all and c.holds_all)
    judge = MODEL_TITLES[view.judge]
    if holds:
        verdict = f"holds every screw at {press}"
    else:
        verdict = (f"does NOT hold every screw at {press}: {len(c.failing)} of {len(c.verdicts)} fail ("
                   + "; ".join(f"screw {v.screw.id}: {v.verdict.limit or 'fails'} at {_n(v.threshold)} N" for v in c.failing) + ")")
    others = [m for m in model_order(view.judge)[1:] if not c.holds_all_by(m)]
    doubt = ""
    if holds and others:
        doubt = (" The " + " and the ".join(MODEL_TITLES[m] for m in others) + (" do" if len(others) > 1 else " does")
                 + " not hold every screw: see the verdicts per screw.")
    return (f"{c.n} balloon hands ({pf.cup.name}): {verdict}, by the {judge} (the judge of the {pf.config.profile} profile)."
            + doubt, holds)


def headline_class(view: PlanView) -> str:
    """'ok' (the judge holds every screw and so do the other models), 'mixed' (the judge holds, another model does not), 'fails'."""
    c = view.chosen
    _, holds = headline(view)
    if c is None or not holds:
        return "fails"
    return "ok" if all(c.holds_all_by(m) for m in ("compliance", "lp", "point")) else "mixed"


def verdict_table(view: PlanView, c: Configuration) -> str:
    """Per screw: the judge, the LP bound and the other model side by side, and the forces at the required press."""
    order = model_order(view.judge)
    header = ["screw"] + [MODEL_TITLES[m] + (" — the judge" if m == view.judge else "") for m in order]
    header += ["cup forces N (compliance)", "moves mm / tilts °", "contact forces N (point)"]
    rows, classes = [], []
    for v in c.verdicts:
        cells = [model_cell(m, v) for m in order]
        rows.append([v.screw.id] + [t for t, _ in cells] + [", ".join(f"{x:.2f}" for x in v.cup_forces),
                                                             f"{v.displacement_mm:.3f} / {v.tilt_deg:.3f}",
                                                             ", ".join(f"{x:.2f}" for x in v.point_forces)])
        classes.append([""] + [k for _, k in cells] + ["", "", "fail" if np.any(v.point_forces < -view.f_max) else ""])
    return _table(header, rows, classes, tid=f"verdicts-{c.n}")


def placement_table(view: PlanView, c: Configuration) -> str:
    stroke = view.cup.stroke_mm
    rows, classes = [], []
    for m in c.modules:
        inside = -1e-6 <= m.extension_mm <= stroke + 1e-6
        rows.append([str(m.id), f"{m.x:.1f}", f"{m.y:.1f}", f"{m.contact_z:.2f}", f"{m.tilt_deg:.1f}", f"{m.seat_flatness_mm:.2f}",
                     f"{m.extension_mm:.1f}" + ("" if inside else " (outside the stroke!)")])
        classes.append(["", "", "", "", "", "", "" if inside else "fail"])
    return (_table(["module", "x mm", "y mm", "contact z mm", "tilt °", "seat flatness mm", f"extension mm (stroke 0-{stroke:g})"], rows, classes,
                   tid=f"placement-{c.n}")
            + f"<p class='note'>Table plane at z = {c.table_z_mm:.1f} mm for this configuration (each module's base "
            f"{view.cup.base_height_mm:g} mm high at zero extension); COM margin {c.margin:.1f} mm. "
            "The cell sheet gives the coordinates from the reference corner.</p>")


def search_table(view: PlanView) -> str:
    pf = view.plan
    rows, classes = [], []
    for n in range(pf.config.n_min, pf.config.n_max + 1):
        if n not in pf.configurations:
            rows.append([f"{n}", "not searched: fewer modules hold every screw", "", "", "", "", ""])
            classes.append([""] * 7)
            continue
        c = pf.configurations[n]
        if c is None:
            rows.append([f"{n}", "no admissible configuration (see the warnings)", "", "", "", "", ""])
            classes.append([""] * 7)
            continue
        s = c.search
        gap = 0.0 if s.proven else (s.bound - s.worst if math.isfinite(s.bound) else math.inf)
        counts = ", ".join(f"{k} {v:,}" for k, v in s.counts.items())
        rows.append([f"{n}" + (" (the plan)" if n == pf.chosen_n else ""), "proven optimum" if s.proven else "stopped at the time limit",
                     _n(s.worst), _inf(s.bound), _inf(max(gap, 0.0)), f"{s.time_s:.1f}", counts])
        classes.append(["", "ok" if s.proven else "fail", "", "", "", "", ""])
    return (_table(["modules", "search", "best: worst screw's first limit N", "bound N", "gap N", "time s", "counts"], rows, classes,
                   tid="search")
            + "<p class='note'>The bound is proven: no configuration of that many modules has a worst screw above it. "
            "A search stopped by its time limit returns the best found; rerun with --time-limit 0 to prove the optimum.</p>")


def _sim_section(sim: dict[str, Any]) -> str:
    result = sim.get("simulation", sim) if isinstance(sim.get("simulation"), dict) else sim
    rows, classes = [], []

    def word(x: Any) -> str:
        return "" if x is None else ("holds" if x else "FAILS")

    def cls(x: Any) -> str:
        return "" if x is None else ("ok" if x else "fail")

    for n, rs in (result.get("configurations") or {}).items():
        for r in rs:
            th = r.get("mujoco_threshold_n")
            rows.append([f"{n}P", str(r["id"]), word(r["mujoco_holds"]), "never" if th is None else f"{th:.2f}",
                         f"{r['max_displacement_mm']:.3g}", f"{r['max_tilt_deg']:.3g}", word(r.get("compliance_holds")),
                         word(r.get("area_holds")), word(r.get("point_holds"))])
            classes.append(["", "", cls(r["mujoco_holds"]), "", "", "", cls(r.get("compliance_holds")), cls(r.get("area_holds")),
                            cls(r.get("point_holds"))])
    out = "<h2 id='mujoco'>MuJoCo check (simulation, not hardware)</h2>" + _table(
        ["config", "screw", "MuJoCo", "MuJoCo threshold N", "moved mm", "tilt °", "compliance", "LP bound", "point"], rows, classes, tid="mujoco-rows")
    agreement = result.get("agreement") or {}
    models = agreement.get("models") or {}
    if models:
        parts = []
        for m in ("compliance", "lp", "point"):
            a = models.get(m)
            if a and a.get("pairs"):
                parts.append(f"{MODEL_TITLES[m]} {a['agree']}/{a['pairs']}" + (f" ({a['percent']:g}%)" if a.get("percent") is not None else ""))
        out += "<p class='note'>Agreement with MuJoCo: " + "; ".join(parts) + ".</p>"
    false = result.get("model_holds_mujoco_fails") or []
    if false:
        frows = [[f"{r['n']}P", str(r["id"]), MODEL_TITLES.get(r["model"], r["model"]),
                  "never" if r.get("model_threshold_n") is None else f"{r['model_threshold_n']:.2f}",
                  "never" if r.get("mujoco_threshold_n") is None else f"{r['mujoco_threshold_n']:.2f}",
                  f"{r['max_displacement_mm']:.3g}", f"{r['max_tilt_deg']:.3g}", "yes" if r.get("seal_lost") else "no"] for r in false]
        out += ("<h3>Every row where a model says “holds” and MuJoCo fails</h3>"
                + _table(["config", "screw", "model", "model threshold N", "MuJoCo threshold N", "moved mm", "tilt °", "seal lost"], frows,
                         [["", "", "", "", "fail", "", "", ""]] * len(frows), tid="mujoco-false-holds"))
    else:
        out += "<p class='note'>No row where a model says “holds” and MuJoCo fails.</p>"
    mc = sim.get("monte_carlo")
    if isinstance(mc, dict) and mc.get("screws"):
        mrows = [[str(r["id"]), f"{r['holds']}/{mc['draws']}", f"{100 * r['fraction']:.1f}%", f"{100 * r['lower_95']:.1f}%",
                  "-" if r.get("worst_holds") is None else ("holds" if r["worst_holds"] else "FAILS")] for r in mc["screws"]]
        mcls = [["", "", "ok" if r["fraction"] >= 0.99 else "fail", "", "" if r.get("worst_holds") is None else ("ok" if r["worst_holds"] else "fail")]
                for r in mc["screws"]]
        out += (f"<h3 id='monte-carlo'>Monte-Carlo: {mc['draws']} draws of the uncertainty set ({html.escape(str(mc.get('uncertainty_text', '')))}), "
                f"the {mc.get('n')}-module plan</h3>"
                + _table(["screw", "draws holding", "fraction", "95% lower bound (Wilson)", "worst case over the set"], mrows, mcls, tid="mc-rows"))
    exp = sim.get("experiments")
    if exp:
        presses = exp["presses_n"]
        head = ["screw"] + [f"{k} {p:g} N" for p in presses for k in ("balloons", "clamp")]
        erows = [[str(r["id"])] + [f"{100 * r[f'{k}_{p:g}N']:.0f}%" for p in presses for k in ("balloons", "clamp")] for r in exp["rows"]]
        out += f"<h3>Simulated repeatability ({exp['cycles']} cycles; {html.escape(exp['note'])})</h3>" + _table(head, erows)
    return out


def _mc_rows(sim: dict[str, Any] | None, n: int | None) -> dict[str, dict[str, Any]]:
    """sim.json's Monte-Carlo rows of configuration n, by screw id (empty when there are none)."""
    mc = (sim or {}).get("monte_carlo")
    if not isinstance(mc, dict) or mc.get("n") != n:
        return {}
    return {str(r.get("id")): r for r in mc.get("screws", []) if isinstance(r, dict)}


def robustness_section(view: PlanView, images: dict[str, bytes], sim: dict[str, Any] | None = None) -> str:
    """The plan over the uncertainty set: the verdict, per screw nominal vs worst case and the driver, the COM margin,
    the other configurations, what to do, and the figure (COM region and polygons on the top view, the bars)."""
    from vacfix.report.summary import margin_line
    from vacfix.robust.worst import GROUP_NAMES

    rob = view.plan.robustness
    if rob is None:
        return ""
    a = rob.chosen
    cls = "ok" if rob.is_robust else ("mixed" if a is not None and a.holds_nominal else "fails")
    how = ("chosen by its worst case over the set (--robust: the robust search)" if rob.mode == "robust"
           else "the nominal plan, assessed over the set (vacfix plan --robust chooses by the worst case)")
    out = [f"<h2 id='robustness'>Robustness over the uncertainty set</h2><p id='robust-verdict' class='headline {cls}'>"
           f"<b>{html.escape(rob.verdict())}</b></p>",
           f"<p class='note'>The uncertainty set: {html.escape(rob.uncertainty.describe())}. The plan: {html.escape(how)}; "
           f"robust work {rob.time_s:.1f} s.</p>"]
    if a is not None:
        mc = _mc_rows(sim, rob.chosen_n)
        header = ["screw", "nominal N", "what gives (nominal)", "worst case N", "what gives (worst)", "worst found N", "driver", "over the set"]
        if mc:
            header += ["MuJoCo draws holding", "95% lower bound"]
        rows, classes = [], []
        for s in a.screws:
            row = [s.id, _n(s.nominal_n), s.nominal_limit or "-", _n(s.worst_n), s.worst_limit or "-", _n(s.upper_n),
                   GROUP_NAMES.get(s.driver, s.driver) or "-", "holds" if s.holds_worst else "FAILS"]
            cl = ["", "ok" if s.holds_nominal else "fail", "", "ok" if s.holds_worst else "fail", "", "", "", "ok" if s.holds_worst else "fail"]
            if mc:
                r = mc.get(s.id, {})
                frac, low = r.get("fraction"), r.get("lower_95")
                row += ["-" if frac is None else f"{100 * frac:.1f}% ({r.get('holds')}/{(sim or {}).get('monte_carlo', {}).get('draws')})",
                        "-" if low is None else f"{100 * low:.1f}%"]
                cl += ["", ""]
            rows.append(row)
            classes.append(cl)
        out.append(_table(header, rows, classes, tid="robust-screws"))
        margin = margin_line(a)
        if margin:
            out.append(f"<p class='note'>{html.escape(margin)}.</p>")
        if a.notes:
            out.append("<p class='note'>How: " + html.escape("; ".join(a.notes)) + ".</p>")
    others = [(n, o) for n, o in sorted(rob.assessments.items()) if n != rob.chosen_n and o is not None]
    if others:
        out.append("<ul>" + "".join(f"<li>{n}P over the set: {'holds' if o.holds_worst else 'fails'} (worst screw {_n(o.worst_n)} N; "
                                    f"nominal {'holds' if o.holds_nominal else 'fails'})</li>" for n, o in others) + "</ul>")
    if rob.messages:
        out.append("<ul id='robust-messages'>" + "".join(f"<li>{html.escape(m)}</li>" for m in rob.messages) + "</ul>")
    if rob.searches:
        srows = [[f"{n}", "proven" if s.get("proven") else "stopped", _n(_none_inf(s.get("key_n"))), _inf(_none_inf(s.get("bound_n"))),
                  f"{s.get('rounds', 0)} + {s.get('warm_rounds', 0)} on a lattice", f"{s.get('cases_used', 0):,} of {s.get('cases_total', 0):,}",
                  f"{float(s.get('time_s', 0.0)):.1f}"] for n, s in sorted(rob.searches.items())]
        out.append("<h3>Robust search</h3>" + _table(["modules", "search", "worst-case key N", "bound N", "rounds", "load cases used", "time s"],
                                                       srows, tid="robust-search"))
    if "fig_robust" in images:
        data = base64.b64encode(images["fig_robust"]).decode("ascii")
        out.append(f"<figure><img alt='fig_robust' src='data:image/png;base64,{data}'><figcaption class='note'>The plan over the "
                   "uncertainty set: the COM tolerance region (orange) and how far the COM may move before a screw fails, with the "
                   "other quantities nominal (green) and at their worst (red, dashed); per screw the nominal and worst-case first-limit "
                   "press, with the MuJoCo Monte-Carlo hold fraction above each screw once `vacfix simulate --samples N` has run. "
                   "Print version: fig_robust.png (300 dpi).</figcaption></figure>")
    return "".join(out)


def _none_inf(v: Any) -> float:
    return math.inf if v is None else float(v)


CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 auto;max-width:1200px;padding:16px;color:#222}
h1{font-size:22px}h2{font-size:17px;border-bottom:1px solid #ddd;padding-bottom:4px;margin-top:28px}
table{border-collapse:collapse;font-size:13px;margin:8px 0}th,td{border:1px solid #ddd;padding:3px 8px;text-align:right}
th{background:#f4f4f4}td:first-child{text-align:left}.fail{background:#fde0dd}.ok{background:#e5f5e0}.warn{color:#a50f15}
img{max-width:100%;border:1px solid #eee;margin:6px 0}.note{color:#555;font-size:13px}
.headline{font-size:17px;padding:8px 12px;border-left:6px solid #1a9850;background:#f3faf1}
.headline.fails{border-color:#d73027;background:#fdf0ee}.headline.mixed{border-color:#fdae61;background:#fff8ec}details{margin:8px 0}summary{cursor:pointer;font-weight:600}
"""

CAPTIONS = {
    "fig_step1-4": "Support point selection pipeline (Steps 1-4).",
    "fig_step2_problem": "Step-2 points kept and rejected by the continuity filter, top and side views.",
    "fig_convexhull": "Support configurations on the XY plane: contact disks, support region, COM.",
    "fig_ft": "Force per balloon under the increasing press: the point model's contact forces (solid, the paper's figure) and the "
              "compliance model's cup normal forces up to their first limit (dashed); the dotted line is the judge's first limit.",
    "fig_table1": "Table I: the point model's pull/push forces per balloon at the required press.",
    "cell_sheet": "Cell sheet: top view of the table with the part's footprint, the magnetic bases and the reference corner.",
}


def _params(view: PlanView) -> list[list[str]]:
    pf = view.plan
    rows = [[k, str(v)] for k, v in dataclasses.asdict(pf.config).items() if k != "extra"]
    rows += [[f"cup.{k}", str(v)] for k, v in dataclasses.asdict(pf.cup).items()]
    rows += [["mesh.source", pf.mesh.source], ["mesh.sha256", pf.mesh.sha256], ["mesh.units", pf.mesh.units], ["mesh.up", pf.mesh.up],
             ["mesh.faces", f"{pf.mesh.n_faces:,}"], ["mesh.watertight", str(pf.mesh.watertight)]]
    rows += [[f"software.{k}", v] for k, v in pf.software.items()]
    return rows


def write_report(view: PlanView, folder: Path, images: dict[str, bytes], vertices: NDArray[np.float64] | None,
                 faces: NDArray[np.int64] | None, sim: dict[str, Any] | None = None, plotly_js: str | None = None,
                 scene: Scene | None = None) -> Path:
    """Write report.html into folder.

    Args:
        images: per file stem (``fig_ft``, ``cell_sheet``, ...) the PNG to embed.
        vertices, faces: the posed mesh for the 3D view (None: points, cups and screws only).
        sim: the MuJoCo check (see :func:`vacfix.report.write_report_files`).
        plotly_js: :func:`plotly_js_deflated`'s text, when the caller computed it already.
        scene: :func:`build_scene_payload`'s result, when the caller computed it already.
    """
    pf = view.plan
    parts: list[str] = []
    title = f"vacfix plan: {html.escape(Path(pf.mesh.source).name)}"
    parts.append(f"<h1>{title}</h1>")
    text, _ = headline(view)
    parts.append(f"<p id='headline' class='headline {headline_class(view)}'><b>{html.escape(text)}</b></p>")
    c = view.chosen
    if c is not None:
        items = [_model_summary(m, c, view.judge) for m in model_order(view.judge)]
        parts.append("<ul id='models'>" + "".join(f"<li>{html.escape(t)}</li>" for t in items) + "</ul>")
    parts.append(f"<p class='note'>Part mass {pf.mass_kg:.3f} kg ({html.escape(pf.mass_source)}), COM "
                 f"({', '.join(f'{x:.1f}' for x in pf.com)}) mm ({html.escape(pf.com_source)}); required press {view.press:g} N; "
                 f"cup {html.escape(pf.cup.name)}: r = {pf.cup.radius_mm:g} mm, f_max = {pf.cup.f_max_n:g} N.</p>")
    if pf.warnings:
        parts.append("<h2 id='warnings'>Warnings</h2><ul>" + "".join(f'<li class="warn">{html.escape(w)}</li>' for w in pf.warnings) + "</ul>")
    if c is not None:
        parts.append(f"<h2 id='verdicts'>Per-screw verdicts: the plan, {c.n} modules</h2>" + verdict_table(view, c))
        parts.append("<p class='note'>“At most X N with any distribution”: the LP bound, the largest press for which any admissible "
                     "distribution of ring forces (friction, vacuum preload) holds; an upper bound on any fixture with these contacts. "
                     "The point model is the paper's: minimum-norm least-squares contact forces; “not an equilibrium” means they leave "
                     "force or moment unbalanced beyond the tolerance, so its “holds” is not physically checked there.</p>")
        parts.append(f"<h2 id='placement'>Placement ({c.n} modules)</h2>" + placement_table(view, c))
    for n, other in view.configs.items():
        if other is c:
            continue
        verdict = "holds every screw" if other.holds_all else f"fails screw(s) {_ids(other.failing)}"
        parts.append(f"<details><summary>Best {n}P: {html.escape(MODEL_TITLES[view.judge])} {verdict}</summary>"
                     + verdict_table(view, other) + placement_table(view, other) + "</details>")
    parts.append(robustness_section(view, images, sim))
    parts.append("<h2 id='search'>Search</h2>" + search_table(view))
    parts.append("<h2>3D view</h2>" + scene_html(scene if scene is not None else build_scene_payload(view, vertices, faces),
                                                 plotly_js if plotly_js is not None else plotly_js_deflated()))
    parts.append("<h2>Figures</h2>")
    for stem, cap in CAPTIONS.items():
        if stem in images:
            data = base64.b64encode(images[stem]).decode("ascii")
            parts.append(f"<figure><img alt='{html.escape(stem)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption class='note'>{html.escape(cap)} Print version: {html.escape(stem)}.png (300 dpi).</figcaption></figure>")
    if sim:
        parts.append(_sim_section(sim))
    parts.append("<h2>Stage counts</h2>" + _table(["set", "points", "removed", "stage"],
                                                   [[str(r["set"]), f"{r['count']:,}", f"{r['removed']:,}" if r["removed"] else "", str(r["by"])]
                                                    for r in pf.count_table]))
    parts.append("<h2>Parameters</h2>" + _table(["parameter", "value"], _params(view)))
    page = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>{title}</title><style>{CSS}</style></head>"
        "<body>" + "\n".join(parts)
        + f"<p class='note'>Written by vacfix {html.escape(pf.software.get('vacfix', '?'))} from a plan made at "
        f"{html.escape(pf.created_utc)}; works offline (no network requests).</p></body></html>\n"
    )
    path = folder / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
