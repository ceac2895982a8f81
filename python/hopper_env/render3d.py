"""``render_mode="rgb_array"`` for the 3-D environment: two orthogonal views side by
side, drawn with the planar renderer's numpy-only primitives.

Left, the side view in the commanded frame (horizontal: along the heading e_f,
vertical: height), with the ground and the target apex height; right, the top view
(world x to the right, world z down the page) with the commanded velocity as an arrow.
Both show the body as its long axis through the c.m., the leg from hip to foot and the
foot.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .render import BODY, FOOT, GRID, GROUND, GROUND_TOP, ROD, SKY, TARGET, TEXT, disc, segment, text

#: Half the drawn body length along its forward axis, m.
BODY_HALF = 0.13
#: Metres shown across each view.
SPAN = 1.6


def _rotation(q: NDArray[np.float64]) -> NDArray[np.float64]:
    w, x, y, z = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def frame_at_apex(
    *,
    state: NDArray[np.float64],
    true_obs: NDArray[np.float64],
    targets: NDArray[np.float64],
    hop: int,
    max_hops: int,
    d_hip: float,
    size: tuple[int, int],
    failure: str | None,
) -> NDArray[np.uint8]:
    """The frame of one 3-D environment at its current apex, from its core's state,
    noise-free observation, targets (hops, 3) and hop index: drawn in the frame of the
    hop just flown (its heading), as the observation reads it."""
    return render_frame_3d(
        state=state,
        heading=float(targets[max(hop - 1, 0), 2]),
        target_height=float(true_obs[4]),
        commanded_velocity=(float(true_obs[21]), float(true_obs[22])),
        d_hip=d_hip,
        size=size,
        hop=hop,
        max_hops=max_hops,
        failure=failure,
    )


def render_frame_3d(
    *,
    state: NDArray[np.float64],
    heading: float,
    target_height: float,
    commanded_velocity: tuple[float, float],
    d_hip: float,
    size: tuple[int, int] = (480, 640),
    hop: int | None = None,
    max_hops: int | None = None,
    failure: str | None = None,
) -> NDArray[np.uint8]:
    """One RGB frame (uint8, shape (height, width, 3)).

    Args:
        state: the 3-D state, columns ``_core.STATE3D_NAMES`` (c.m. position and
            velocity, quaternion w, x, y, z, body rates, foot position and velocity).
        heading: the commanded frame's heading, rad (e_f = (cos, 0, -sin)).
        target_height: drawn as a dashed line in the side view, m.
        commanded_velocity: world (x, z) components, m/s, drawn in the top view.
        d_hip: c.m.-to-hip distance along the body axis, m.
    """
    height, width = size
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = SKY
    half = width // 2
    scale = half / SPAN
    c = np.asarray(state[0:3], dtype=np.float64)
    r = _rotation(state[6:10])
    foot = np.asarray(state[13:16], dtype=np.float64)
    hip = c - d_hip * r[:, 1]
    front, back = c + BODY_HALF * r[:, 0], c - BODY_HALF * r[:, 0]
    e_f = np.array([np.cos(heading), 0.0, -np.sin(heading)])
    sc = 2 if height >= 240 else 1

    # Side view: u along e_f relative to the c.m., v = height; ground 12 % up.
    ground = height * 0.88
    vscale = min(scale, ground / max(target_height + 0.35, 1.0))

    def side(p: NDArray[np.float64]) -> tuple[float, float]:
        return (half / 2 + float((p - c) @ e_f) * scale, ground - float(p[1]) * vscale)

    for g in np.arange(0.25, 2.0, 0.25):
        segment(img, (0, ground - g * vscale), (half, ground - g * vscale), 1.0, GRID)
    img[int(ground) :, :half] = GROUND
    segment(img, (0, ground), (half, ground), 2.0, GROUND_TOP)
    if np.isfinite(target_height):
        y = ground - target_height * vscale
        for x0 in range(0, half, 22):
            segment(img, (x0, y), (min(x0 + 14, half), y), 2.0, TARGET)
    segment(img, side(hip), side(foot), max(2.0, 0.012 * scale), ROD)
    segment(img, side(back), side(front), max(4.0, 0.05 * vscale), BODY)
    disc(img, side(foot), max(2.0, 0.017 * scale), FOOT)

    # Top view: world x right, z down, centred on the c.m.
    top_c = (half + half / 2, height / 2)

    def top(p: NDArray[np.float64]) -> tuple[float, float]:
        return (top_c[0] + float(p[0] - c[0]) * scale, top_c[1] + float(p[2] - c[2]) * scale)

    segment(img, (half, 0), (half, height), 2.0, GRID)
    segment(img, top(hip), top(foot), max(2.0, 0.012 * scale), ROD)
    segment(img, top(back), top(front), max(4.0, 0.05 * scale), BODY)
    disc(img, top(foot), max(2.0, 0.017 * scale), FOOT)
    vx, vz = commanded_velocity
    tip = (top_c[0] + vx * 0.5 * scale, top_c[1] + vz * 0.5 * scale)
    segment(img, top_c, tip, 2.0, TARGET)
    disc(img, tip, 3.0, TARGET)

    text(img, 6 * sc, 6 * sc, "side view", TEXT, sc)
    text(img, half + 6 * sc, 6 * sc, "top view", TEXT, sc)
    if hop is not None and max_hops is not None:
        text(img, 6 * sc, 16 * sc, f"hop {hop}/{max_hops}", TEXT, sc)
    if failure:
        text(img, 6 * sc, 26 * sc, f"failed: {failure.replace('_', ' ')}", TARGET, sc)
    return img
