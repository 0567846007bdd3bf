"""The exact footprint and tube tests against oracles on another code path (clipping, sampling, rays)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from vacfix.access import _kernels as k
from vacfix.access.solids import TriangleSoup
from vacfix.candidates.raycast import GridSpec, VerticalRayCaster

# --- oracles: Sutherland-Hodgman clipping in plain Python ---------------------------------


def clip(poly: list[np.ndarray], inside, cross) -> list[np.ndarray]:
    """Clip a polygon (list of 3D points) by a half-space: inside(p) -> bool, cross(p, q) -> point."""
    out: list[np.ndarray] = []
    for i, p in enumerate(poly):
        q = poly[(i + 1) % len(poly)]
        if inside(p):
            out.append(p)
            if not inside(q):
                out.append(cross(p, q))
        elif inside(q):
            out.append(cross(p, q))
    return out


def clip_xy(tri: np.ndarray, outline: np.ndarray) -> list[np.ndarray]:
    """A non-vertical triangle (3, 3) clipped to a convex CCW XY outline (m, 2), in 3D (z on its plane)."""
    poly = [t.copy() for t in tri]
    m = len(outline)
    for e in range(m):
        a, b = outline[e], outline[(e + 1) % m]

        def side(p, a=a, b=b):
            return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])

        def cross(p, q, side=side):
            sp, sq = side(p), side(q)
            return p + (q - p) * (sp / (sp - sq))

        poly = clip(poly, lambda p, side=side: side(p) >= 0, cross)
        if not poly:
            return []
    return poly


def oracle_lowest(tris: np.ndarray, outline: np.ndarray) -> float:
    best = math.inf
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    for t in tris:
        if np.any(t[:, :2].max(axis=0) < lo) or np.any(t[:, :2].min(axis=0) > hi):
            continue
        for p in clip_xy(t, outline):
            best = min(best, float(p[2]))
    return best


def disk_outline(cx: float, cy: float, r: float, sides: int = 360) -> np.ndarray:
    a = 2 * np.pi * np.arange(sides) / sides
    return np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)])


def random_soup(rng: np.random.Generator, n: int, spread: float = 30.0, size: float = 12.0, slope: float = 0.8) -> np.ndarray:
    """n random non-vertical triangles with bounded slope."""
    c = rng.uniform(-spread, spread, (n, 1, 2))
    xy = c + rng.uniform(-size, size, (n, 3, 2))
    plane = rng.uniform(-slope, slope, (n, 1, 2))
    z0 = rng.uniform(-10, 10, (n, 1))
    z = z0 + np.einsum("nkd,nd->nk", xy - c, plane[:, 0])
    return np.concatenate([xy, z[..., None]], axis=2)


# --- footprints -----------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_lowest_over_rectangles_equals_clipping(seed: int) -> None:
    rng = np.random.default_rng(seed)
    tris = random_soup(rng, 60)
    soup = TriangleSoup(tris.reshape(-1, 3), np.arange(tris.shape[0] * 3).reshape(-1, 3), cell=7.0)
    centres = rng.uniform(-35, 35, (25, 2))
    hx, hy = 9.0, 5.5
    got = soup.lowest_over(centres, "rect", hx, hy)
    for (cx, cy), g in zip(centres, got):
        outline = np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])
        want = oracle_lowest(tris, outline)
        assert (math.isinf(want) and math.isinf(g)) or abs(g - want) < 1e-9


@pytest.mark.parametrize("seed", range(4))
def test_lowest_over_disks_equals_clipping(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    tris = random_soup(rng, 60)
    soup = TriangleSoup(tris.reshape(-1, 3), np.arange(tris.shape[0] * 3).reshape(-1, 3), cell=5.0)
    centres = rng.uniform(-35, 35, (12, 2))
    r = 7.5
    got = soup.lowest_over(centres, "disk", r)
    for (cx, cy), g in zip(centres, got):
        want = oracle_lowest(tris, disk_outline(cx, cy, r))  # inscribed 360-gon: at most 4e-5 r short
        if math.isinf(want):
            # the 360-gon misses by a sliver only where the triangle grazes the circle
            assert math.isinf(g) or oracle_lowest(tris, disk_outline(cx, cy, r * 1.001)) <= g + 1e-6
            continue
        assert g <= want + 1e-9  # the exact disk contains the polygon
        assert g >= want - 1e-4 * r


def test_vertical_triangles_count_by_their_edges() -> None:
    """A vertical wall (zero XY area) dipping into a footprint: its lowest point there lies on its edges."""
    wall = np.array([[[-20.0, 0.0, 0.0], [20.0, 0.0, -10.0], [20.0, 0.0, 5.0]]])
    soup = TriangleSoup(wall.reshape(-1, 3), np.arange(3).reshape(1, 3))
    # along the bottom edge z = -x/4 - 5 ... at x in [-3, 3]: lowest at x = 3
    assert soup.lowest_over(np.array([[0.0, 0.0]]), "disk", 3.0)[0] == pytest.approx(-10 * (3 + 20) / 40)
    assert soup.lowest_over(np.array([[0.0, 0.0]]), "rect", 3.0, 1.0)[0] == pytest.approx(-10 * (3 + 20) / 40)
    assert math.isinf(soup.lowest_over(np.array([[0.0, 5.0]]), "disk", 3.0)[0])


def test_a_thin_rib_between_grid_rays_is_seen() -> None:
    """A 1 mm rib hanging 10 mm below a plate, between two rays of the 2 mm grid: the rays miss it, the
    exact footprint test does not (why the column check does not use the ray grid)."""
    plate = trimesh.creation.box(extents=[60, 60, 4], transform=trimesh.transformations.translation_matrix([0, 0, 2]))
    rib = trimesh.creation.box(extents=[0.8, 60, 10], transform=trimesh.transformations.translation_matrix([1.0, 0, -5]))
    mesh = trimesh.util.concatenate([plate, rib])
    grid = GridSpec(-30.0, -30.0, 2.0, 31, 31)  # rays at even x: the rib spans x in [0.6, 1.4]
    hits = VerticalRayCaster(mesh.vertices, mesh.faces).cast_grid(grid)
    xy = grid.ray_xy(hits.ray)
    near = np.hypot(xy[:, 0] - 4.0, xy[:, 1]) <= 12.5
    assert hits.z[near].min() == pytest.approx(0.0)  # the grid sees only the plate's underside
    assert TriangleSoup.of(mesh).lowest_over(np.array([[4.0, 0.0]]), "disk", 12.5)[0] == pytest.approx(-10.0)


def test_the_bin_grid_does_not_change_answers() -> None:
    rng = np.random.default_rng(7)
    tris = random_soup(rng, 200, spread=60.0)
    v, f = tris.reshape(-1, 3), np.arange(600).reshape(-1, 3)
    centres = rng.uniform(-60, 60, (50, 2))
    a = TriangleSoup(v, f, cell=1.0).lowest_over(centres, "rect", 12.0, 4.0)
    b = TriangleSoup(v, f, cell=500.0).lowest_over(centres, "rect", 12.0, 4.0)
    assert np.array_equal(a, b)


# --- the tube ----------------------------------------------------------------------------------


def oracle_radial(tri: np.ndarray, t0: float, t1: float) -> float:
    """Distance from the z axis of the triangle's part in the slab: clip to the slab, then 2D distance."""
    poly = [p.copy() for p in tri]
    for zs, keep_above in ((t0, True), (t1, False)):

        def inside(p, zs=zs, up=keep_above):
            return p[2] >= zs if up else p[2] <= zs

        def cross(p, q, zs=zs):
            return p + (q - p) * ((zs - p[2]) / (q[2] - p[2]))

        poly = clip(poly, inside, cross)
        if not poly:
            return math.inf
    pts = np.array([p[:2] for p in poly])
    # inside the projected convex polygon?
    edges = [pts[(i + 1) % len(pts)] - pts[i] for i in range(len(pts))]
    signs = [e[0] * -p[1] - e[1] * -p[0] for e, p in zip(edges, pts)]
    if len(pts) >= 3 and (all(s >= -1e-12 for s in signs) or all(s <= 1e-12 for s in signs)):
        return 0.0
    best = math.inf
    for i in range(len(pts)):
        a, b = pts[i], pts[(i + 1) % len(pts)]
        d = b - a
        s = 0.0 if not d.any() else float(np.clip(-(a @ d) / (d @ d), 0, 1))
        best = min(best, float(np.hypot(*(a + s * d))))
    return best


@pytest.mark.parametrize("seed", range(4))
def test_tube_radial_distance_equals_clipping(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    tris = np.concatenate([rng.uniform(-30, 30, (80, 3, 2)), rng.uniform(-20, 60, (80, 3, 1))], axis=2)
    for f in range(tris.shape[0]):
        got = k.tri_slab_radial(tris, f, 5.0, 40.0)
        want = oracle_radial(tris[f], 5.0, 40.0)
        assert (math.isinf(got) and math.isinf(want)) or abs(got - want) < 1e-9


def test_tube_first_hit_is_the_farthest_point_inside() -> None:
    """A tilted plane crossing the tube: the tool coming down meets it first at its highest point in the tube."""
    # plane z = 20 + 0.5 x over a big triangle; tube radius 4: the first contact is at x = 4, z = 22
    tri = np.array([[[-100.0, -100.0, -30.0], [100.0, -100.0, 70.0], [0.0, 150.0, 20.0]]])
    tri[0, :, 2] = 20 + 0.5 * tri[0, :, 0]
    rho, first, face = k.tube_query(np.ascontiguousarray(tri), 1.0, 150.0, 4.0)
    assert rho == 0.0 and face == 0
    assert first == pytest.approx(22.0)
    # sampled oracle: no point of the plane inside the tube lies higher
    a = np.linspace(0, 2 * np.pi, 721)
    rr = np.linspace(0, 4, 41)
    x = (rr[:, None] * np.cos(a)).ravel()
    assert (20 + 0.5 * x).max() <= first + 1e-9
