"""render_mode="rgb_array": the frame and its use by recording wrappers."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.wrappers import RenderCollection

import hopper_env
from conftest import SHORT, make
from hopper_env import render as r


def _count(frame: np.ndarray, color) -> int:
    return int(np.all(frame == np.array(color, dtype=np.uint8), axis=-1).sum())


def test_frame_shape_and_content() -> None:
    env = make(render_mode="rgb_array")
    assert env.metadata["render_fps"] > 0
    env.reset(seed=0)
    frame0 = env.render()
    assert frame0.shape == (480, 640, 3) and frame0.dtype == np.uint8
    for _ in range(3):
        env.step(np.array([0.25], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.dtype == np.uint8
    assert frame.std() > 10 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 20
    # Each element is there in its colour: ground, target line, body, path.
    assert _count(frame, r.GROUND) > 640 * 20
    assert _count(frame, r.TARGET) > 200
    assert _count(frame, r.BODY) > 500
    assert _count(frame, r.PATH_FLIGHT) > 50 and _count(frame, r.PATH_STANCE) > 10
    below_legend = slice(60, None)
    assert _count(frame0[below_legend], r.PATH_FLIGHT) == 0  # no path after reset
    assert _count(frame[below_legend], r.PATH_FLIGHT) > 50
    assert not np.array_equal(frame0, frame)


def test_render_size_and_lateral_scene() -> None:
    env = make(scenario="lateral_050", render_mode="rgb_array", render_size=(120, 160))
    env.reset(seed=0)
    for _ in range(4):
        env.step(np.array([0.255], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.std() > 10


def test_render_without_mode_warns_and_returns_none() -> None:
    env = make().unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert env.render() is None


def test_recording_wrapper_collects_a_frame_per_step() -> None:
    """What RecordVideo does (it needs moviepy): collect rgb frames of an episode."""
    env = RenderCollection(make(render_mode="rgb_array"), pop_frames=True, reset_clean=True)
    env.reset(seed=0)
    steps = 0
    while True:
        _, _, term, trunc, _ = env.step(np.array([0.27], dtype=np.float32))
        steps += 1
        if term or trunc:
            break
    frames = env.render()
    assert len(frames) == steps + 1
    assert all(f.shape == (480, 640, 3) and f.dtype == np.uint8 for f in frames)
    assert len({f.tobytes() for f in frames}) > steps // 2
    video = np.stack(frames)  # what a video writer receives
    assert video.shape == (steps + 1, 480, 640, 3)


def test_vector_render_returns_one_frame_per_env() -> None:
    venv = hopper_env.VectorPneumaticHopperEnv(2, scenario=SHORT, render_mode="rgb_array")
    venv.reset(seed=0)
    venv.step(np.full(2, 0.25))
    frames = venv.render()
    assert len(frames) == 2 and all(f.shape == (480, 640, 3) for f in frames)
    assert _count(frames[0], r.PATH_FLIGHT) > 50


def test_failure_frame_is_drawn() -> None:
    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    while True:
        _, _, term, trunc, info = env.step(np.array([0.15], dtype=np.float32))
        if term or trunc:
            break
    assert term and info["failure"]
    frame = env.render()
    assert frame.shape == (480, 640, 3) and frame.std() > 10


@pytest.mark.parametrize(
    "label",
    ["side view", "top view", "hop 150/150", "apex 0.512 m", "target 0.550 m", "flight", "stance"]
    + [f"failed: {r.replace('_', ' ')}" for r in hopper_env.FAILURE_REASONS],
)
def test_every_label_has_its_glyphs(label: str) -> None:
    # A character without a glyph is drawn as a space ("side  ie" for "side view").
    assert set(label.lower()) <= set(r._GLYPHS), sorted(set(label.lower()) - set(r._GLYPHS))
