"""The access pictures: which solids are drawn, and which red."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from vacfix.access import SGB10_MODULE, Table, ToolSpec, check_configuration  # noqa: E402
from vacfix.access.draw import RED, draw_cell_sheet_overlay, fig_access_3d, plotly_traces, scene_solids  # noqa: E402
from vacfix.inputs.screws import Screw  # noqa: E402


def test_colliding_pieces_and_blocked_tools_are_red() -> None:
    plate = trimesh.creation.box(extents=[100, 60, 6], transform=trimesh.transformations.translation_matrix([0, 0, 23]))
    rib = trimesh.creation.box(extents=[2, 60, 20], transform=trimesh.transformations.translation_matrix([-26, 0, 10]))
    part = trimesh.util.concatenate([plate, rib])
    screws = [Screw("top", np.array([0.0, 0.0, 26.0]), np.array([0, 0, -1.0])), Screw("under", np.array([30.0, 0.0, 20.0]), np.array([0, 0, 1.0]))]
    pts = np.array([[-38.0, 0.0, 20.0], [30.0, 0.0, 20.0]])  # the rib: beyond module 1's cup, inside its column; module 2 under a screw
    check = check_configuration(pts, 20.0 - 105.0, part, screws, SGB10_MODULE, Table(-70, -40, 70, 40), ToolSpec())
    solids = scene_solids(check, SGB10_MODULE, screws, ToolSpec())
    colour = {s.name: s.colour for s in solids}
    assert colour["module 1 column"] == RED and colour["module 1 cup"] != RED and colour["module 1 base"] != RED
    assert all(colour[f"module 2 {k}"] == RED for k in ("cup", "column", "base"))  # it blocks a tool
    assert colour["tool, screw top"] != RED and colour["tool, screw under (blocked)"] == RED
    # the same from plan.json's dict
    assert [s.colour for s in scene_solids(check.to_dict(), SGB10_MODULE, screws, ToolSpec())] == [s.colour for s in solids]
    assert len(plotly_traces(solids)) == len(solids) == 2 * 3 + 2
    fig, ax = plt.subplots()
    ax.set_xlim(-100, 100)
    ax.set_ylim(-80, 80)
    draw_cell_sheet_overlay(ax, check, SGB10_MODULE, Table(-70, -40, 70, 40))
    assert len(ax.patches) == 3  # two bases and the table
    plt.close(fig)
    plt.close(fig_access_3d(part.vertices, part.faces, solids, "test"))


def test_the_plan_json_fields_are_strict_json() -> None:
    """No NaN or infinity reaches plan.json: 'nothing there' is null."""
    import json

    from vacfix.access import AccessSettings, candidate_filters

    part = trimesh.creation.box(extents=[100, 60, 6], transform=trimesh.transformations.translation_matrix([0, 0, 23]))
    screws = [Screw("top", np.array([0.0, 0.0, 26.0]), np.array([0, 0, -1.0])), Screw("in", np.array([0.0, 0.0, 23.0]), np.array([0, 0, -1.0]))]
    check = check_configuration(np.array([[-30.0, 0.0, 20.0], [30.0, 0.0, 20.0]]), -85.0, part, screws, SGB10_MODULE)
    acc = candidate_filters(np.array([[-30.0, 0.0, 20.0]]), part, screws, SGB10_MODULE)
    text = json.dumps({"check": check.to_dict(), "access": acc.to_dict(), "inputs": AccessSettings().to_dict()}, allow_nan=False)
    back = json.loads(text)
    assert back["check"]["tool_access"][0]["clearance_mm"] is None  # nothing within the tool's length
    assert back["check"]["tool_access"][1]["reachable"] is False
    assert back["inputs"]["table"] == {"x0": None, "y0": None, "x1": None, "y1": None}
