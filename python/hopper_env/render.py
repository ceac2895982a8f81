"""A numpy-only rasteriser for ``render_mode="rgb_array"``.

The frame shows the hopper at the current apex (body with its pitch, leg from hip to
foot, foot), the ground, the path of the body c.m. over the last hop (blue in flight,
orange in stance), the path of the foot (grey), the target apex height of the coming
hop (a dashed red line) and a short legend. Shapes are drawn with anti-aliased
coverage masks; nothing beyond numpy is needed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core

Color = tuple[int, int, int]
#: A point in pixel coordinates (x right, y down).
Point = tuple[Any, Any]

SKY: Color = (246, 248, 251)
GRID: Color = (224, 229, 236)
GROUND: Color = (139, 119, 101)
GROUND_TOP: Color = (92, 76, 62)
TARGET: Color = (214, 39, 40)
PATH_FLIGHT: Color = (31, 119, 180)
PATH_STANCE: Color = (255, 127, 14)
FOOT_PATH: Color = (170, 170, 170)
BODY: Color = (70, 90, 110)
BODY_EDGE: Color = (30, 40, 50)
CYLINDER: Color = (120, 130, 140)
ROD: Color = (35, 35, 35)
FOOT: Color = (20, 20, 20)
TEXT: Color = (30, 30, 30)

#: Drawn body size (m): the body is a rectangle centred on the c.m.
BODY_WIDTH = 0.26
BODY_HEIGHT = 0.10
#: Length of the pneumatic cylinder drawn from the hip along the leg (m).
CYLINDER_LENGTH = 0.13
FOOT_RADIUS = 0.017
#: The window starts this far below the ground (m).
Y_BOTTOM = -0.07


@dataclass
class View:
    """World window: y from Y_BOTTOM to y_top, x centred on x_centre; pixels per metre."""

    y_top: float
    x_centre: float
    height: int
    width: int

    @property
    def scale(self) -> float:
        return self.height / (self.y_top - Y_BOTTOM)

    def px(self, x: Any, y: Any) -> Point:
        s = self.scale
        return ((np.asarray(x) - self.x_centre) * s + self.width / 2, (self.y_top - np.asarray(y)) * s)


def _blend(img: NDArray[np.uint8], x0: int, y0: int, cov: NDArray[np.float64], color: Color) -> None:
    h, w = cov.shape
    if h == 0 or w == 0:
        return
    region = img[y0 : y0 + h, x0 : x0 + w].astype(np.float64)
    a = cov[..., None]
    region = region * (1.0 - a) + np.asarray(color, dtype=np.float64) * a
    img[y0 : y0 + h, x0 : x0 + w] = np.rint(region).astype(np.uint8)


def _box(
    img: NDArray[np.uint8], xs: list[Any], ys: list[Any], pad: float
) -> tuple[int, int, NDArray[np.float64], NDArray[np.float64]] | None:
    """Integer bounding box (clipped to the image) and the pixel-centre grids in it."""
    h, w = img.shape[:2]
    x0 = max(int(np.floor(min(xs) - pad)), 0)
    x1 = min(int(np.ceil(max(xs) + pad)) + 1, w)
    y0 = max(int(np.floor(min(ys) - pad)), 0)
    y1 = min(int(np.ceil(max(ys) + pad)) + 1, h)
    if x1 <= x0 or y1 <= y0:
        return None
    gy, gx = np.mgrid[y0:y1, x0:x1].astype(np.float64)
    return x0, y0, gx + 0.5, gy + 0.5


def segment(img: NDArray[np.uint8], p: Point, q: Point, width: float, color: Color) -> None:
    """A line from p to q (pixel coordinates) of the given width with round caps."""
    (px, py), (qx, qy) = p, q
    if not all(np.isfinite([px, py, qx, qy])):
        return
    b = _box(img, [px, qx], [py, qy], width / 2 + 1)
    if b is None:
        return
    x0, y0, gx, gy = b
    dx, dy = qx - px, qy - py
    ll = dx * dx + dy * dy
    t = np.zeros_like(gx) if ll == 0 else np.clip(((gx - px) * dx + (gy - py) * dy) / ll, 0.0, 1.0)
    d = np.hypot(gx - (px + t * dx), gy - (py + t * dy))
    _blend(img, x0, y0, np.clip(width / 2 - d + 0.5, 0.0, 1.0), color)


def disc(img: NDArray[np.uint8], c: Point, r: float, color: Color) -> None:
    cx, cy = c
    if not (np.isfinite(cx) and np.isfinite(cy)):
        return
    b = _box(img, [cx], [cy], r + 1)
    if b is None:
        return
    x0, y0, gx, gy = b
    d = np.hypot(gx - cx, gy - cy)
    _blend(img, x0, y0, np.clip(r - d + 0.5, 0.0, 1.0), color)


def convex_polygon(img: NDArray[np.uint8], pts: list[Point], color: Color) -> None:
    xs = [p[0] for p in pts]
    ys = [p[1] for p in pts]
    if not all(np.isfinite(xs + ys)):
        return
    b = _box(img, xs, ys, 1)
    if b is None:
        return
    x0, y0, gx, gy = b
    n = len(pts)
    area = sum(xs[i] * ys[(i + 1) % n] - xs[(i + 1) % n] * ys[i] for i in range(n))
    sign = 1.0 if area > 0 else -1.0
    inside = np.full(gx.shape, np.inf)
    for i in range(n):
        ax, ay = pts[i]
        bx, by = pts[(i + 1) % n]
        ex, ey = bx - ax, by - ay
        norm = np.hypot(ex, ey)
        if norm == 0:
            continue
        # Signed distance to the edge, positive inside.
        dist = sign * (ex * (gy - ay) - ey * (gx - ax)) / norm
        inside = np.minimum(inside, dist)
    _blend(img, x0, y0, np.clip(inside + 0.5, 0.0, 1.0), color)


# A 5x7 bitmap font for the labels (only the characters they use, tests/env/test_render.py
# checks that every label has its glyphs), row by row.
_GLYPHS = {
    "0": ".###. #...# #..## #.#.# ##..# #...# .###.",
    "1": "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###.",
    "2": ".###. #...# ....# ...#. ..#.. .#... #####",
    "3": "##### ...#. ..#.. ...#. ....# #...# .###.",
    "4": "...#. ..##. .#.#. #..#. ##### ...#. ...#.",
    "5": "##### #.... ####. ....# ....# #...# .###.",
    "6": "..##. .#... #.... ####. #...# #...# .###.",
    "7": "##### ....# ...#. ..#.. .#... .#... .#...",
    "8": ".###. #...# #...# .###. #...# #...# .###.",
    "9": ".###. #...# #...# .#### ....# ...#. .##..",
    ".": "..... ..... ..... ..... ..... .##.. .##..",
    "/": "..... ....# ...#. ..#.. .#... #.... .....",
    ":": "..... .##.. .##.. ..... .##.. .##.. .....",
    "-": "..... ..... ..... ##### ..... ..... .....",
    " ": "..... ..... ..... ..... ..... ..... .....",
    "a": "..... ..... .###. ....# .#### #...# .####",
    "b": "#.... #.... #.##. ##..# #...# #...# ####.",
    "c": "..... ..... .###. #.... #.... #...# .###.",
    "d": "....# ....# .##.# #..## #...# #...# .####",
    "e": "..... ..... .###. #...# ##### #.... .###.",
    "f": "..##. .#..# .#... ###.. .#... .#... .#...",
    "g": "..... .#### #...# #...# .#### ....# .###.",
    "h": "#.... #.... #.##. ##..# #...# #...# #...#",
    "i": "..#.. ..... .##.. ..#.. ..#.. ..#.. .###.",
    "k": "#.... #.... #..#. #.#.. ##... #.#.. #..#.",
    "l": ".##.. ..#.. ..#.. ..#.. ..#.. ..#.. .###.",
    "m": "..... ..... ##.#. #.#.# #.#.# #...# #...#",
    "n": "..... ..... #.##. ##..# #...# #...# #...#",
    "o": "..... ..... .###. #...# #...# #...# .###.",
    "p": "..... ####. #...# #...# ####. #.... #....",
    "r": "..... ..... #.##. ##..# #.... #.... #....",
    "s": "..... ..... .#### #.... .###. ....# ####.",
    "t": ".#... .#... ###.. .#... .#... .#..# ..##.",
    "u": "..... ..... #...# #...# #...# #..## .##.#",
    "v": "..... ..... #...# #...# #...# .#.#. ..#..",
    "w": "..... ..... #...# #...# #.#.# #.#.# .#.#.",
    "x": "..... ..... #...# .#.#. ..#.. .#.#. #...#",
    "y": "..... #...# #...# #...# .#### ....# .###.",
}


def _glyph(ch: str) -> NDArray[np.bool_]:
    rows = _GLYPHS.get(ch, _GLYPHS[" "]).split()
    return np.array([[c == "#" for c in r] for r in rows], dtype=bool)


def text(img: NDArray[np.uint8], x: int, y: int, s: str, color: Color = TEXT, scale: int = 2) -> None:
    """Draws s with its top-left corner at pixel (x, y)."""
    h, w = img.shape[:2]
    for i, ch in enumerate(s.lower()):
        g = np.kron(_glyph(ch), np.ones((scale, scale), dtype=bool))
        gx = x + i * 6 * scale
        gh, gw = g.shape
        if gx + gw > w or y + gh > h or gx < 0 or y < 0:
            continue
        img[y : y + gh, gx : gx + gw][g] = color


def _dashed_hline(img: NDArray[np.uint8], y: float, width: float, color: Color, dash: int = 14, gap: int = 8) -> None:
    w = img.shape[1]
    x = 0.0
    while x < w:
        segment(img, (x, y), (min(x + dash, w), y), width, color)
        x += dash + gap


#: Column index of each quantity in a recorded path (rows ``[t, *state, phase]``).
_COL = {name: i for i, name in enumerate(_core.PATH_COLUMNS)}
#: The phase code of stance in a path's ``phase`` column.
_STANCE = float(_core.PHASE_NAMES.index("stance"))


def render_frame(
    *,
    state: NDArray[np.float64],
    path: NDArray[np.float64],
    target_height: float,
    l_max: float,
    d_hip: float,
    y_top: float,
    size: tuple[int, int] = (480, 640),
    hop: int | None = None,
    max_hops: int | None = None,
    apex_height: float | None = None,
    failure: str | None = None,
) -> NDArray[np.uint8]:
    """One RGB frame (uint8, shape (height, width, 3)) of the hopper.

    Args:
        state: ``[x, y, phi, x_f, y_f, xdot, ydot, phidot, xdot_f, ydot_f]``.
        path: the last hop's path, columns ``_core.PATH_COLUMNS`` (``t``, the state,
            ``phase`` coded as in ``_core.PHASE_NAMES``).
        target_height: the target apex height drawn as a dashed line, m.
        l_max, d_hip: leg stop length and c.m.-to-hip distance, m.
        y_top: world height at the top of the frame, m (raised when the body is higher).
    """
    height, width = size
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = SKY
    x, y, phi, xf, yf = (float(v) for v in state[:5])
    view = _frame_view(x, y, path, y_top, height, width)
    _draw_grid(img, view)
    _draw_ground(img, view)
    if np.isfinite(target_height):
        _, ty = view.px(0.0, target_height)
        _dashed_hline(img, float(ty), 2.5, TARGET)
    _draw_hopper(img, view, x, y, phi, (xf, yf), d_hip)
    # The paths go over the hopper, the c.m. marker over the paths.
    if path is not None and len(path) > 1:
        _draw_paths(img, view, path)
    s = view.scale
    disc(img, view.px(x, y), max(0.014 * s, 3.0), (255, 255, 255))
    disc(img, view.px(x, y), max(0.007 * s, 1.5), BODY_EDGE)
    sc = 2 if height >= 240 else 1
    _draw_legend(img, sc, hop, max_hops, apex_height, target_height, failure)
    _draw_key(img, sc)
    return img


def _frame_view(x: float, y: float, path: NDArray[np.float64] | None, y_top: float, height: int, width: int) -> View:
    """The window on the hopper, raised so that the body and its last path stay in it."""
    if np.isfinite(y):
        # Keep the body in the frame when it overshoots the planned window.
        y_top = max(y_top, y + BODY_HEIGHT + 0.06)
    if path is not None and len(path) > 0:
        path_y = path[:, _COL["y"]]
        if np.all(np.isfinite(path_y)):
            y_top = max(y_top, float(path_y.max()) + 0.05)
    return View(y_top=y_top, x_centre=x if np.isfinite(x) else 0.0, height=height, width=width)


def _draw_grid(img: NDArray[np.uint8], view: View) -> None:
    """Height grid every 0.1 m."""
    for k in range(1, int(view.y_top / 0.1) + 1):
        _, gy = view.px(0.0, k * 0.1)
        segment(img, (0, gy), (view.width, gy), 1.0, GRID)


def _draw_ground(img: NDArray[np.uint8], view: View) -> None:
    """The ground, with tick marks every 0.1 m that move with the hopper."""
    s, width = view.scale, view.width
    _, g0 = view.px(0.0, 0.0)
    gi = int(round(float(g0)))
    img[max(gi, 0) :, :] = GROUND
    segment(img, (0, g0), (width, g0), 3.0, GROUND_TOP)
    half = width / 2 / s
    for k in range(int(np.floor((view.x_centre - half) / 0.1)), int(np.ceil((view.x_centre + half) / 0.1)) + 1):
        tx, _ = view.px(k * 0.1, 0.0)
        segment(img, (tx, g0 + 2), (tx - 0.04 * s, g0 + 0.04 * s), 1.5, GROUND_TOP)


def _body_corners(view: View, x: float, y: float, c: float, sn: float, inset: float) -> list[Point]:
    """Pixel corners of the body rectangle pitched by (cos, sin), shrunk by `inset` m."""
    corners = []
    for bxo, byo in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        ox, oy = bxo * (BODY_WIDTH / 2 - inset), byo * (BODY_HEIGHT / 2 - inset)
        corners.append(view.px(x + c * ox - sn * oy, y + sn * ox + c * oy))
    return corners


def _draw_hopper(
    img: NDArray[np.uint8],
    view: View,
    x: float,
    y: float,
    phi: float,
    foot: tuple[float, float],
    d_hip: float,
) -> None:
    """Leg (cylinder from the hip, then the rod to the foot), foot and body."""
    s = view.scale
    c, sn = np.cos(phi), np.sin(phi)
    hip = (x + d_hip * sn, y - d_hip * c)
    lx, ly = hip[0] - foot[0], hip[1] - foot[1]
    leg_len = float(np.hypot(lx, ly))
    if leg_len > 0 and np.isfinite(leg_len):
        ux, uy = lx / leg_len, ly / leg_len
        cyl = min(CYLINDER_LENGTH, leg_len)
        cyl_end = (hip[0] - ux * cyl, hip[1] - uy * cyl)
        segment(img, view.px(*hip), view.px(*foot), max(0.012 * s, 2.0), ROD)
        segment(img, view.px(*hip), view.px(*cyl_end), max(0.032 * s, 4.0), CYLINDER)
    disc(img, view.px(*foot), max(FOOT_RADIUS * s, 2.5), FOOT)
    convex_polygon(img, _body_corners(view, x, y, c, sn, 0.0), BODY_EDGE)
    convex_polygon(img, _body_corners(view, x, y, c, sn, 2.5 / s), BODY)
    disc(img, view.px(*hip), max(0.012 * s, 2.0), BODY_EDGE)


def _draw_paths(img: NDArray[np.uint8], view: View, path: NDArray[np.float64]) -> None:
    """The last hop's paths: foot (grey), then body c.m. (blue in flight, orange in stance)."""
    bx, by = view.px(path[:, _COL["x"]], path[:, _COL["y"]])
    fx, fy = view.px(path[:, _COL["x_f"]], path[:, _COL["y_f"]])
    stance = path[:, _COL["phase"]] == _STANCE
    for i in range(len(path) - 1):
        segment(img, (fx[i], fy[i]), (fx[i + 1], fy[i + 1]), 1.5, FOOT_PATH)
    for i in range(len(path) - 1):
        color = PATH_STANCE if stance[i] and stance[i + 1] else PATH_FLIGHT
        segment(img, (bx[i], by[i]), (bx[i + 1], by[i + 1]), 2.5, color)


def _draw_legend(
    img: NDArray[np.uint8],
    sc: int,
    hop: int | None,
    max_hops: int | None,
    apex_height: float | None,
    target_height: float,
    failure: str | None,
) -> None:
    """Hop count, apex and target heights and the failure, top left, one a line."""
    line = 10 * sc
    row = 6
    if hop is not None:
        text(img, 8, row, f"hop {hop}" + (f"/{max_hops}" if max_hops is not None else ""), TEXT, sc)
        row += line
    if apex_height is not None and np.isfinite(apex_height):
        text(img, 8, row, f"apex {apex_height:.3f} m", PATH_FLIGHT, sc)
        row += line
    if np.isfinite(target_height):
        text(img, 8, row, f"target {target_height:.3f} m", TARGET, sc)
        row += line
    if failure:
        text(img, 8, row, f"failed: {failure.replace('_', ' ')}", TARGET, sc)


def _draw_key(img: NDArray[np.uint8], sc: int) -> None:
    """Key of the line colours, top right."""
    line = 10 * sc
    key_x = img.shape[1] - (6 * 6 + 30) * sc - 8
    for i, (label, color) in enumerate((("flight", PATH_FLIGHT), ("stance", PATH_STANCE), ("target", TARGET))):
        ky = 6 + i * line + 3.5 * sc
        if label == "target":
            segment(img, (key_x, ky), (key_x + 9 * sc, ky), 2.5, color)
            segment(img, (key_x + 13 * sc, ky), (key_x + 22 * sc, ky), 2.5, color)
        else:
            segment(img, (key_x, ky), (key_x + 22 * sc, ky), 2.5, color)
        text(img, int(key_x + 28 * sc), 6 + i * line, label, TEXT, sc)
