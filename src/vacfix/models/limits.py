"""Exit points of affine limits: the largest press a limit allows, exactly.

Every model's limit is a function of the press f that is affine (a + b f <= 0)
or a second-order cone (|A + f B| <= c + f d, A and B 2-vectors). Both are
convex in f, so the presses a limit allows form one interval containing 0
(when it holds at f = 0), and its right end is found in closed form. The
same two functions serve the exact judges (coefficients known) and the
search's bounds (coefficients widened by their error bounds).
"""

from __future__ import annotations

import math

from vacfix._jit import jit, jit_inline

INF = math.inf


@jit
def linear_exit(a: float, b: float) -> float:
    """sup{f >= 0 : a + b f <= 0}; 0 if it fails at f = 0 (a > 0); inf if never."""
    if a > 0.0:
        return 0.0
    if b <= 0.0:
        return INF
    return -a / b


@jit
def cone_exit(ax: float, ay: float, bx: float, by: float, c: float, d: float) -> float:
    """sup{f >= 0 : |(ax, ay) + f (bx, by)| <= c + f d}; 0 if it fails at f = 0.

    g(f) = |A + f B| - (c + f d) is convex, so {g <= 0} is an interval; its
    right end is the smallest positive root of |A + f B|^2 = (c + f d)^2
    with c + f d >= 0, or where c + f d reaches 0.
    """
    na2 = ax * ax + ay * ay
    if c < 0.0 or na2 > c * c:
        return 0.0
    alpha = bx * bx + by * by - d * d
    beta = ax * bx + ay * by - c * d
    gamma = na2 - c * c  # <= 0
    if gamma >= 0.0:  # on the boundary at f = 0: leaves at once if g grows
        na = math.sqrt(na2)
        slope = (ax * bx + ay * by) / na - d if na > 0.0 else math.sqrt(bx * bx + by * by) - d
        if slope > 0.0:
            return 0.0
    t = INF
    if d < 0.0:
        t = -c / d
    scale = bx * bx + by * by + d * d
    if abs(alpha) <= 1e-13 * scale:
        if beta > 0.0:
            r = -gamma / (2.0 * beta)
            if 0.0 < r < t:
                t = r
        return t
    disc = beta * beta - alpha * gamma
    if disc < 0.0:
        return t
    sq = math.sqrt(disc)
    q = -(beta + sq) if beta >= 0.0 else -(beta - sq)
    r1 = q / alpha
    r2 = gamma / q if q != 0.0 else r1
    lin = t
    for r in (r1, r2):
        if 0.0 < r < t and c + r * d >= -1e-12 * (abs(c) + 1.0):
            t = r
    if t < lin:
        t = _polish(ax, ay, bx, by, c, d, t, lin)
    return t


@jit_inline
def _polish(ax: float, ay: float, bx: float, by: float, c: float, d: float, t: float, hi: float) -> float:
    """Newton steps on |A + f B| - (c + f d) itself: the squared form loses half the digits near a double root."""
    for _ in range(3):
        px, py = ax + t * bx, ay + t * by
        m = math.sqrt(px * px + py * py)
        g = m - (c + t * d)
        slope = ((px * bx + py * by) / m if m > 0.0 else math.sqrt(bx * bx + by * by)) - d
        if not slope > 0.0 or g == 0.0:
            break
        nxt = t - g / slope
        if not 0.0 <= nxt <= hi:
            break
        t = nxt
    return t
