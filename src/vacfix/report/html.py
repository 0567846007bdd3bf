"""report.html: one self-contained page (plotly.js inline, figures as data URIs).

It works offline: nothing is fetched from a network. The 3D view shows the
mesh (decimated when large), one toggleable layer of points per stage, the
cups at their contacts, the screws with their axes and the COM.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vacfix.candidates.record import STAGE_TITLES, STAGES
from vacfix.report.data import PlanView

MAX_DISPLAY_FACES = 40_000


def decimate(vertices: NDArray[np.float64], faces: NDArray[np.int64], max_faces: int = MAX_DISPLAY_FACES) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertex-clustering decimation for display: snap to a grid, merge, drop collapsed faces."""
    if len(faces) <= max_faces:
        return vertices, faces
    ext = float(np.max(np.ptp(vertices, axis=0)))
    cell = ext / 400.0
    for _ in range(12):
        key = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.reshape(-1)
        f = inverse[faces]
        ok = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
        f = f[ok]
        if len(f) <= max_faces:
            break
        cell *= 1.4
    n = int(inverse.max()) + 1
    sums = np.zeros((n, 3))
    np.add.at(sums, inverse, vertices)
    counts = np.bincount(inverse, minlength=n)[:, None]
    return sums / np.maximum(counts, 1), f


def _cup_mesh(center: NDArray[np.float64], normal: NDArray[np.float64], radius: float, height: float = 6.0, k: int = 24) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed cylinder below the contact, its top disk in the local tangent plane."""
    n = normal / np.linalg.norm(normal)
    a = np.cross(n, [1.0, 0, 0]) if abs(n[0]) < 0.9 else np.cross(n, [0, 1.0, 0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    t = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring = radius * (np.cos(t)[:, None] * a + np.sin(t)[:, None] * b)
    top = center + ring
    bottom = top - np.array([0, 0, height])
    v = np.vstack([top, bottom, center, center - [0, 0, height]])
    faces = []
    for i in range(k):
        j = (i + 1) % k
        faces += [[i, j, k + i], [j, k + j, k + i], [2 * k, i, j], [2 * k + 1, k + j, k + i]]
    return v, np.array(faces)


def build_3d_figure(view: PlanView, vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None) -> Any:
    import plotly.graph_objects as go

    fig = go.Figure()
    if vertices is not None and faces is not None:
        v, f = decimate(vertices, faces)
        fig.add_trace(go.Mesh3d(x=np.round(v[:, 0], 2), y=np.round(v[:, 1], 2), z=np.round(v[:, 2], 2), i=f[:, 0], j=f[:, 1], k=f[:, 2],
                                color="#cccccc", opacity=0.35, name=f"mesh ({len(f):,} faces shown)", showlegend=True,
                                flatshading=True, hoverinfo="skip"))
    colours = ["#fdae61", "#abd9e9", "#bababa", "#d73027", "#f46d43", "#1a9850"]
    for k, stage in enumerate(list(STAGES) + ["kept"]):
        mask = view.dropped_at == k
        if not mask.any():
            continue
        p = view.points[mask]
        name = f"P4 candidates ({mask.sum():,})" if stage == "kept" else f"dropped: {STAGE_TITLES[stage]} ({mask.sum():,})"
        fig.add_trace(go.Scatter3d(x=np.round(p[:, 0], 2), y=np.round(p[:, 1], 2), z=np.round(p[:, 2], 2), mode="markers",
                                   marker=dict(size=1.6, color=colours[k]), name=name,
                                   visible=True if stage in ("kept", "continuity", "seal") else "legendonly"))
    for n, c in view.configs.items():
        chosen = n == view.chosen_n
        for j in range(c.n):
            v, f = _cup_mesh(c.points[j], c.normals[j], view.radius)
            fig.add_trace(go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2], i=f[:, 0], j=f[:, 1], k=f[:, 2], color="#2166ac" if chosen else "#92c5de",
                                    opacity=0.9, name=f"{n}P cups" + (" (plan)" if chosen else ""), legendgroup=f"cups{n}",
                                    showlegend=j == 0, visible=True if chosen else "legendonly", hovertext=f"{n}P balloon {j + 1}"))
    s = view.screw_positions
    fig.add_trace(go.Scatter3d(x=s[:, 0], y=s[:, 1], z=s[:, 2], mode="markers+text", text=view.screw_ids, marker=dict(size=4, color="black"),
                               name="screws", textposition="top center"))
    tail = s - 25 * view.screw_axes
    xs, ys, zs = [], [], []
    for a, b in zip(tail, s):
        xs += [a[0], b[0], None]
        ys += [a[1], b[1], None]
        zs += [a[2], b[2], None]
    fig.add_trace(go.Scatter3d(x=xs, y=ys, z=zs, mode="lines", line=dict(color="black", width=4), name="screw axes (tool push)"))
    fig.add_trace(go.Scatter3d(x=[view.com[0]], y=[view.com[1]], z=[view.com[2]], mode="markers", marker=dict(size=6, color="red", symbol="diamond"),
                               name="COM"))
    fig.update_layout(scene=dict(aspectmode="data", xaxis_title="x [mm]", yaxis_title="y [mm]", zaxis_title="z [mm]"),
                      margin=dict(l=0, r=0, t=30, b=0), height=640, legend=dict(itemsizing="constant"),
                      title="3D view (click legend entries to toggle layers)")
    return fig


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def _table(header: list[str], rows: list[list[str]], classes: list[list[str]] | None = None) -> str:
    out = ["<table><thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr></thead><tbody>"]
    for k, r in enumerate(rows):
        cls = classes[k] if classes else [""] * len(r)
        out.append("<tr>" + "".join(f'<td class="{c}">{html.escape(v)}</td>' for v, c in zip(r, cls)) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _thr(v: float | None) -> str:
    return "never" if v is None else f"{v:.2f}"


CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 auto;max-width:1200px;padding:16px;color:#222}
h1{font-size:22px}h2{font-size:17px;border-bottom:1px solid #ddd;padding-bottom:4px;margin-top:28px}
table{border-collapse:collapse;font-size:13px;margin:8px 0}th,td{border:1px solid #ddd;padding:3px 8px;text-align:right}
th{background:#f4f4f4}td:first-child{text-align:left}.fail{background:#fde0dd}.ok{background:#e5f5e0}.warn{color:#a50f15}
img{max-width:100%;border:1px solid #eee;margin:6px 0}.note{color:#555;font-size:13px}
"""


def _sim_section(sim: dict[str, Any]) -> str:
    result = sim.get("simulation") or {}
    rows = []
    for n, rs in result.get("configurations", {}).items():
        for r in rs:
            rows.append([f"{n}P", r["id"], "holds" if r["mujoco_holds"] else "FAILS", f"{r['max_displacement_mm']:.3g}", f"{r['max_tilt_deg']:.3g}",
                         _thr(r["mujoco_threshold_n"]), "holds" if r["point_holds"] else "fails", "holds" if r["area_holds"] else "fails"])
    a = result.get("agreement", {"pairs": 0})
    out = "<h2>MuJoCo check (simulation, not hardware)</h2>" + _table(
        ["config", "screw", "MuJoCo", "moved mm", "tilt deg", "MuJoCo threshold N", "point", "area"], rows)
    if a.get("pairs"):
        out += f"<p class='note'>Agreement with MuJoCo: point model {a['point']}/{a['pairs']}, area model {a['area']}/{a['pairs']}.</p>"
    exp = sim.get("experiments")
    if exp:
        presses = exp["presses_n"]
        head = ["screw"] + [f"{k} {p:g} N" for p in presses for k in ("balloons", "clamp")]
        rows = [[r["id"]] + [f"{100 * r[f'{k}_{p:g}N']:.0f}%" for p in presses for k in ("balloons", "clamp")] for r in exp["rows"]]
        out += f"<h3>Simulated repeatability ({exp['cycles']} cycles; {html.escape(exp['note'])})</h3>" + _table(head, rows)
    return out


def write_report(view: PlanView, folder: Path, figure_paths: list[Path], vertices: NDArray[np.float64] | None, faces: NDArray[np.int64] | None,
                 sim: dict[str, Any] | None = None) -> Path:
    """Write report.html into folder."""
    import plotly.io as pio

    data = view.data
    inputs = data["inputs"]
    fig3d = build_3d_figure(view, vertices, faces)
    div3d = pio.to_html(fig3d, include_plotlyjs=True, full_html=False, div_id="view3d", config={"displaylogo": False})
    parts: list[str] = []
    n = view.chosen_n
    plan = data["plan"]
    title = f"vacfix plan: {html.escape(Path(inputs['mesh']['source']).name)}"
    parts.append(f"<h1>{title}</h1>")
    if n is not None:
        verdict = "holds every screw" if plan["holds_all"] else "does NOT hold every screw"
        parts.append(f"<p><b>{n} balloon hands ({html.escape(inputs['cup']['name'])})</b>, chosen by the {plan['model']} model: "
                     f"{verdict} at {view.press:g} N. Part mass {inputs['part']['mass_kg']:.3f} kg ({inputs['part']['mass_source']}), "
                     f"COM ({', '.join(f'{v:.1f}' for v in view.com)}) mm ({inputs['part']['com_source']}).</p>")
    if data["warnings"]:
        parts.append("<h2>Warnings</h2><ul>" + "".join(f'<li class="warn">{html.escape(w)}</li>' for w in data["warnings"]) + "</ul>")
    parts.append("<h2>3D view</h2>" + div3d)
    if n is not None:
        c = view.configs[n]
        rows = [[str(m["id"]), f"{m['x_mm']:.1f}", f"{m['y_mm']:.1f}", f"{m['contact_z_mm']:.2f}", f"{m['extension_mm']:.1f}",
                 "yes" if m["in_stroke"] else "NO"] for m in c.modules]
        parts.append("<h2>Placement</h2>" + _table(["module", "x mm", "y mm", "contact z mm", "extension mm", "in stroke"], rows)
                     + f"<p class='note'>Table plane at z = {data['table_z_mm']:.1f} mm. See the cell sheet for coordinates from the reference corner.</p>")
    for key in sorted(view.configs):
        c = view.configs[key]
        rows, cls = [], []
        area = {a["id"]: a for a in c.raw.get("area", [])}
        for s in c.raw["screws"]:
            a = area.get(s["id"], {})
            lp = "holds" if a.get("lp_holds") else ("FAILS" if a else "")
            comp = ("ok" if a.get("compliance_holds") else "NO") + (f" ({a['compliance_first_limit']} at {_thr(a['compliance_threshold_n'])} N)" if a.get("compliance_first_limit") else "") if a else ""
            rows.append([s["id"], "holds" if s["holds"] else "FAILS", f"{s['worst_force_n']:.2f}", _thr(s["threshold_n"]),
                         "yes" if s["in_equilibrium"] else f"no ({s['residual_moment_nmm']:.0f} N·mm, {s['residual_force_n']:.2f} N)",
                         lp, _thr(a.get("lp_capacity_n")) if a else "", comp]
                        + [f"{f:.2f}" for f in s["forces_n"]])
            cls.append(["", "ok" if s["holds"] else "fail", "", "", "", "ok" if a.get("lp_holds") else "fail", "", "ok" if a.get("compliance_holds") else "fail"]
                       + ["fail" if f < -view.f_max else "" for f in s["forces_n"]])
        parts.append(f"<h2>Best {key}P: per-screw verdicts{' — the plan' if key == n else ''}</h2>"
                     + _table(["screw", "point model", "worst force N", "threshold N", "equilibrium", "area LP", "LP capacity N", "compliance"]
                              + [f"B{j + 1} N (point)" for j in range(c.n)], rows, cls)
                     + f"<p class='note'>COM margin {c.margin:.1f} mm. Point-model forces at {view.press:g} N press; negative = suction, limit -{view.f_max:g} N. "
                     "Area LP: whether any admissible ring-force distribution (friction, vacuum preload) holds, and up to which press; "
                     "compliance: what spring balloons actually do, and the first limit they reach.</p>")
    names = {p.stem: p for p in figure_paths if p.suffix == ".png"}
    captions = {
        "fig_step1-4": "Support point selection pipeline (Steps 1-4).",
        "fig_step2_problem": "Step-2 points kept and rejected by the continuity filter, top and side views.",
        "fig_convexhull": "Support configurations on the XY plane: contact disks, support region, COM.",
        "fig_ft": "Force per balloon under the increasing press force, per screw.",
        "fig_table1": "Table I: pull/push forces per balloon.",
        "cell_sheet": "Cell sheet: top view of the table.",
    }
    parts.append("<h2>Figures</h2>")
    for stem, cap in captions.items():
        if stem in names:
            parts.append(f"<figure>{_img(names[stem])}<figcaption class='note'>{html.escape(cap)}</figcaption></figure>")
    if sim:
        parts.append(_sim_section(sim))
    counts = data["stages"]["table"]
    parts.append("<h2>Stage counts</h2>" + _table(["set", "points", "removed", "stage"],
                                                   [[r["set"], f"{r['count']:,}", f"{r['removed']:,}" if r["removed"] else "", r["by"]] for r in counts]))
    params = [[k, html.escape(str(v))] for k, v in inputs["config"].items()]
    params += [[f"cup.{k}", str(v)] for k, v in inputs["cup"].items()]
    params += [["mesh.sha256", inputs["mesh"]["sha256"]], ["mesh.units", inputs["mesh"]["units"]], ["mesh.up", inputs["mesh"]["up"]]]
    params += [[f"software.{k}", v] for k, v in data["software"].items()]
    parts.append("<h2>Parameters</h2>" + _table(["parameter", "value"], params))
    page = (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<meta name='viewport' content='width=device-width, initial-scale=1'><title>{title}</title><style>{CSS}</style></head>"
        "<body>" + "\n".join(parts) + f"<p class='note'>Written by vacfix {html.escape(data['software']['vacfix'])} at {html.escape(data['created_utc'])}; "
        "works offline (no network requests).</p></body></html>\n"
    )
    path = folder / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
