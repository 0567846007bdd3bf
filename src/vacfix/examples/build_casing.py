"""Generate the bundled example: a procedural appliance casing.

The casing is about 200 x 120 x 64 mm: a hollow shell whose underside is a
doubly curved bowl, with through-holes, a recessed slot, two ribs and an
embossed (recessed) pattern on the underside, screw bosses on top and an
internal block that moves the centre of mass off-centre, as an appliance's
motor or battery would.

Because the features are placed here, their positions are written next to
the mesh (``casing.features.json``) so tests can check that each feature is
rejected by the pipeline stage SPEC assigns to it.

The shipped files in this folder were produced by::

    python -m vacfix.examples.build_casing

which needs the optional ``manifold3d`` package (``pip install -e .[dev]``).
The generation is deterministic; a test regenerates and compares when
``manifold3d`` is installed.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).parent

LENGTH, WIDTH, HEIGHT = 200.0, 120.0, 60.0
BOTTOM_WALL, SIDE_WALL, TOP_WALL = 6.0, 3.0, 3.0
BOSS_HEIGHT, BOSS_RADIUS, SCREW_HOLE_RADIUS = 4.0, 5.0, 1.6

HOLES = [(-60.0, 30.0), (-60.0, -30.0), (70.0, 40.0), (-20.0, 40.0)]
HOLE_RADIUS = 3.5
SLOT: dict[str, Any] = {"x": (10.5, 60.5), "y": (15.5, 22.5), "depth": 3.5}
EMBOSS_ORIGIN, EMBOSS_PITCH, EMBOSS_SIZE, EMBOSS_DEPTH = (-50.5, -10.5), 8.0, 5.0, 3.5
EMBOSS_GRID = (3, 4)  # columns along x, rows along y
RIBS: list[dict[str, Any]] = [
    {"axis": "y", "at": -80.0, "from": -45.0, "to": 45.0},
    {"axis": "x", "at": -40.0, "from": -40.0, "to": 40.0},
]
RIB_HEIGHT, RIB_BASE, RIB_TIP = 3.5, 6.0, 3.0
BLOCK: dict[str, Any] = {"x": (30.0, 80.0), "y": (-40.0, 0.0), "z": (5.0, 35.0)}
SCREWS_XY = [
    (-85.0, 50.0),
    (-45.0, 20.0),
    (-45.0, -20.0),
    (0.0, 45.0),
    (85.0, -50.0),
    (0.0, 0.0),
    (45.0, 20.0),
    (45.0, -20.0),
    (0.0, -45.0),
]
MASS_KG = 1.19


def bowl(x: float, y: float) -> float:
    """Height of the outer underside above its lowest point (mm)."""
    return 8.0 * (x / 100.0) ** 2 + 5.0 * (y / 60.0) ** 2


def _build() -> Any:
    import manifold3d as m

    def follow_bowl(solid: Any, z_flat_top: float | None = None) -> Any:
        """Bend a solid so that its z=0 plane follows the bowl.

        With ``z_flat_top`` the bend fades out linearly so that plane stays flat.
        """

        def warp(p: tuple[float, float, float]) -> tuple[float, float, float]:
            x, y, z = p
            if z_flat_top is None:
                return (x, y, z + bowl(x, y))
            w = max(0.0, 1.0 - z / z_flat_top)
            return (x, y, z + w * bowl(x, y))

        return solid.refine_to_length(3.0).warp(warp)

    outer = m.Manifold.cube((LENGTH, WIDTH, HEIGHT)).translate((-LENGTH / 2, -WIDTH / 2, 0.0))
    outer = follow_bowl(outer, HEIGHT)
    inner_h = HEIGHT - BOTTOM_WALL - TOP_WALL
    inner = m.Manifold.cube((LENGTH - 2 * SIDE_WALL, WIDTH - 2 * SIDE_WALL, inner_h))
    inner = inner.translate((-(LENGTH / 2 - SIDE_WALL), -(WIDTH / 2 - SIDE_WALL), 0.0))
    # The cavity floor follows the bowl at BOTTOM_WALL above the outer skin.
    inner = follow_bowl(inner, inner_h).translate((0.0, 0.0, BOTTOM_WALL))
    body = outer - inner

    block = m.Manifold.cube(
        (BLOCK["x"][1] - BLOCK["x"][0], BLOCK["y"][1] - BLOCK["y"][0], BLOCK["z"][1] - BLOCK["z"][0])
    ).translate((BLOCK["x"][0], BLOCK["y"][0], BLOCK["z"][0]))
    body = body + block

    for x, y in SCREWS_XY:
        boss = m.Manifold.cylinder(BOSS_HEIGHT + 1.0, BOSS_RADIUS, BOSS_RADIUS, 32)
        body = body + boss.translate((x, y, HEIGHT - 1.0))
        hole = m.Manifold.cylinder(BOSS_HEIGHT + TOP_WALL + 2.0, SCREW_HOLE_RADIUS, SCREW_HOLE_RADIUS, 16)
        body = body - hole.translate((x, y, HEIGHT - TOP_WALL - 1.0))

    for x, y in HOLES:
        cyl = m.Manifold.cylinder(BOTTOM_WALL + 30.0, HOLE_RADIUS, HOLE_RADIUS, 32)
        body = body - cyl.translate((x, y, -10.0))

    (x0, x1), (y0, y1) = SLOT["x"], SLOT["y"]
    slot = m.Manifold.cube((x1 - x0, y1 - y0, 10.0 + SLOT["depth"])).translate((x0, y0, -10.0))
    body = body - follow_bowl(slot)

    ex, ey = EMBOSS_ORIGIN
    for i in range(EMBOSS_GRID[0]):
        for j in range(EMBOSS_GRID[1]):
            px, py = ex + i * EMBOSS_PITCH, ey + j * EMBOSS_PITCH
            pocket = m.Manifold.cube((EMBOSS_SIZE, EMBOSS_SIZE, 10.0 + EMBOSS_DEPTH))
            body = body - follow_bowl(pocket.translate((px, py, -10.0)))

    for rib in RIBS:
        half_base, half_tip = RIB_BASE / 2, RIB_TIP / 2
        # Cross-section in (across, z): the tip points down, 2 mm embedded in the wall.
        section = m.CrossSection(
            [[(-half_tip, -RIB_HEIGHT), (half_tip, -RIB_HEIGHT), (half_base, 0.0), (half_base, 2.0), (-half_base, 2.0), (-half_base, 0.0)]]
        )
        length = rib["to"] - rib["from"]
        prism = section.extrude(length)  # along +z in section space
        if rib["axis"] == "y":
            # section x -> world x, section y -> world z, extrusion -> world y
            prism = prism.transform(
                np.array([[1.0, 0, 0, rib["at"]], [0, 0, 1.0, rib["from"]], [0, 1.0, 0, 0.0]])
            )
        else:
            prism = prism.transform(
                np.array([[0, 0, 1.0, rib["from"]], [1.0, 0, 0, rib["at"]], [0, 1.0, 0, 0.0]])
            )
        if prism.volume() < 0:
            prism = prism.mirror((0.0, 0.0, 0.0))
        body = body + follow_bowl(prism)
    return body


def features() -> dict[str, Any]:
    """Where the casing's underside features are, in the mesh frame (mm)."""
    return {
        "holes": [{"center": [x, y], "radius": HOLE_RADIUS} for x, y in HOLES],
        "slot": {"x": list(SLOT["x"]), "y": list(SLOT["y"]), "depth": SLOT["depth"]},
        "emboss": [
            {
                "x": [EMBOSS_ORIGIN[0] + i * EMBOSS_PITCH, EMBOSS_ORIGIN[0] + i * EMBOSS_PITCH + EMBOSS_SIZE],
                "y": [EMBOSS_ORIGIN[1] + j * EMBOSS_PITCH, EMBOSS_ORIGIN[1] + j * EMBOSS_PITCH + EMBOSS_SIZE],
                "depth": EMBOSS_DEPTH,
            }
            for i in range(EMBOSS_GRID[0])
            for j in range(EMBOSS_GRID[1])
        ],
        "ribs": [
            {**rib, "base_width": RIB_BASE, "tip_width": RIB_TIP, "height": RIB_HEIGHT} for rib in RIBS
        ],
        "bottom_wall": BOTTOM_WALL,
        "outline": {"x": [-LENGTH / 2, LENGTH / 2], "y": [-WIDTH / 2, WIDTH / 2]},
    }


def screws() -> list[dict[str, Any]]:
    """Nine screw annotations on the boss tops, pressing along -Z."""
    top = HEIGHT + BOSS_HEIGHT
    return [
        {"id": str(i), "position": [x, y, top], "axis": [0.0, 0.0, -1.0], "torque": 0.0}
        for i, (x, y) in enumerate(SCREWS_XY)
    ]


def build_mesh() -> Any:
    """Return the casing as a ``trimesh.Trimesh`` (requires manifold3d)."""
    import trimesh

    out = _build().to_mesh()
    mesh = trimesh.Trimesh(
        vertices=np.asarray(out.vert_properties, dtype=np.float64)[:, :3],
        faces=np.asarray(out.tri_verts, dtype=np.int64),
        process=True,
    )
    return mesh


def write(folder: Path = HERE) -> None:
    """Write casing.stl, casing.screws.yaml and casing.features.json into folder."""
    import yaml

    mesh = build_mesh()
    # Round to a micrometre so the file is byte-stable across platforms.
    mesh.vertices = np.round(mesh.vertices, 4)
    mesh.export(folder / "casing.stl")
    header = (
        "# Bundled example for vacfix: screws on the casing's boss tops, mesh frame, mm.\n"
        "# mass_kg is what the paper's Table I implies (every 3P row sums to m*g + 18 N).\n"
    )
    body = yaml.safe_dump({"mass_kg": MASS_KG, "screws": screws()}, sort_keys=False)
    (folder / "casing.screws.yaml").write_text(header + body)
    (folder / "casing.features.json").write_text(json.dumps(features(), indent=2) + "\n")


if __name__ == "__main__":
    write()
