"""The animation: which samples become frames, and a GIF with exactly that many frames."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from PIL import Image

from amsv_blocks.app.animation import animate_run, frame_indices, save_animation
from amsv_blocks.avoidance import CircleObstacle, ObstacleSet


@given(n=st.integers(1, 5000), frames=st.integers(1, 400))
def test_frames_spread_over_the_run(n, frames):
    idx = frame_indices(n, frames=frames)
    assert len(idx) == min(n, frames)
    assert idx[-1] == n - 1 and (len(idx) == 1 or idx[0] == 0)
    assert np.all(np.diff(idx) > 0)


@given(n=st.integers(1, 5000), stride=st.integers(1, 500))
def test_stride_takes_every_kth_sample_and_the_last(n, stride):
    idx = frame_indices(n, stride=stride)
    assert len(idx) == -(-(n - 1) // stride) + 1 if n > 1 else len(idx) == 1
    assert np.all(idx[:-1] % stride == 0) and idx[-1] == n - 1


@pytest.mark.parametrize("bad", [dict(frames=0), dict(stride=0), dict(frames=2, stride=2), dict(frames=2.5)])
def test_bad_frame_options(bad):
    with pytest.raises(ValueError):
        frame_indices(100, **bad)


def test_gif_of_a_short_run_has_the_expected_frames(tmp_path):
    from amsv_blocks.systems.run import run_scenario
    from amsv_blocks.systems.scenario import quick_scenario

    sc = quick_scenario(6.0, dt_s=0.05)
    res = run_scenario("ft-eso-los", sc)  # 121 samples
    field = ObstacleSet([CircleObstacle(20.0, -60.0, 10.0)])
    anim = animate_run(res, sc.path(), field, d_safe=10.0, stride=20, fps=10)
    assert list(anim.indices) == [0, 20, 40, 60, 80, 100, 120]
    out = save_animation(anim, tmp_path / "run.gif")
    with Image.open(out) as im:
        assert im.n_frames == 7
    # an .mp4 without ffmpeg falls back to a GIF beside it
    from matplotlib import animation as mpl_animation

    anim = animate_run(res, sc.path(), frames=3)
    out = save_animation(anim, tmp_path / "run.mp4")
    expected = ".mp4" if mpl_animation.writers.is_available("ffmpeg") else ".gif"
    assert out.suffix == expected and out.exists()
    with pytest.raises(ValueError, match=".gif or .mp4"):
        save_animation(anim, tmp_path / "run.avi")
