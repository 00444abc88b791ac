"""Pictures: the hull outline's geometry, and what the track and time-series figures draw."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from amsv_blocks.avoidance import CircleObstacle, ObstacleSet, PolygonObstacle
from amsv_blocks.app.plotting import SHIP_BEAM_M, SHIP_LENGTH_M, hull_polygon, plot_time_series, plot_track
from amsv_blocks.app.results import RunData

matplotlib.use("Agg")


def _area(P):
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@given(x=st.floats(-1e4, 1e4), y=st.floats(-1e4, 1e4), psi=st.floats(-10.0, 10.0))
def test_hull_is_the_ship_rotated(x, y, psi):
    P = hull_polygon(x, y, psi)
    # bow ahead by L/2 along the heading, the stern edge L/2 behind
    assert P[0] == pytest.approx([x + 0.5 * SHIP_LENGTH_M * math.cos(psi), y + 0.5 * SHIP_LENGTH_M * math.sin(psi)])
    stern = 0.5 * (P[2] + P[3])
    assert stern == pytest.approx([x - 0.5 * SHIP_LENGTH_M * math.cos(psi), y - 0.5 * SHIP_LENGTH_M * math.sin(psi)],
                                  abs=1e-6)
    assert np.hypot(*(P[2] - P[3])) == pytest.approx(SHIP_BEAM_M)
    # a rectangle 0.82 L by B plus a bow triangle 0.18 L by B: 0.91 L B, whatever the pose
    assert _area(P) == pytest.approx(0.91 * SHIP_LENGTH_M * SHIP_BEAM_M, rel=1e-9)


def _run(n=601):
    t = np.linspace(0.0, 300.0, n)
    x, y = 3.0 * t, 40.0 * np.sin(t / 60.0)
    psi = np.arctan2(np.gradient(y, t), np.gradient(x, t))
    sig = {"x": x, "y": y, "psi": psi, "psi_d": psi, "y_e": 10 * np.exp(-t / 20), "x_e": 0 * t, "U": 3 + 0 * t,
           "tau_u": 1e5 * np.sin(t), "tau_r": 1e6 * np.cos(t), "beta": 0 * t, "beta_hat": 0 * t}
    sig["tau_r"][0] = 1e9  # a start-up peak
    return RunData(t, sig, {}, {})


def test_track_draws_obstacles_ships_and_closest_approach():
    import matplotlib.patches as mpatches
    import matplotlib.pyplot as plt

    run = _run()
    field = ObstacleSet([CircleObstacle(450.0, 120.0, 30.0), PolygonObstacle([[600, -200], [700, -200], [650, -120]])])
    fig = plot_track(run, field=field, d_safe=20.0, ship_every_s=50.0, waypoints=[[0, 0], [900, 0]], title="t")
    ax = fig.axes[0]
    hulls = [p for p in ax.patches if isinstance(p, mpatches.Polygon) and len(p.get_xy()) in (5, 6)]
    assert len(hulls) == 7 + 1  # t = 0, 50, ..., 300 and the ship at the closest approach
    circles = [p for p in ax.patches if isinstance(p, mpatches.Circle)]
    c = np.asarray(field.clearance(run["x"], run["y"]))
    k = int(np.argmin(c))
    closest = [p for p in circles if p.center == pytest.approx((run["x"][k], run["y"][k]))]
    assert len(closest) == 1 and closest[0].radius == pytest.approx(c[k])
    assert {p.radius for p in circles} >= {30.0, 50.0}  # the obstacle and its D_safe zone
    assert any("least clearance" in t.get_text() for t in ax.get_legend().get_texts())
    plt.close(fig)


def test_time_series_limits_and_off_scale_peak():
    import matplotlib.pyplot as plt

    fig = plot_time_series(_run(), tau_u_max=2e5, tau_r_max=7.8e6)
    ax_u, ax_r = fig.axes[2], fig.axes[3]
    assert [line.get_ydata()[0] for line in ax_u.lines[1:3]] == pytest.approx([200.0, -200.0])  # kN
    top = ax_r.get_ylim()[1]
    assert top == pytest.approx(1.25 * 7.8) and any("off scale" in t.get_text() for t in ax_r.texts)
    plt.close(fig)
