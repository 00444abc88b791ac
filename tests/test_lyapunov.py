"""The Lyapunov-function checks read the gains of the loop that ran, not their own defaults."""

import math

import numpy as np
import pytest

from amsv_blocks.analysis.lyapunov import eso_transient, step_convergence
from amsv_blocks.systems import PAPER_SCENARIO


@pytest.fixture(scope="module")
def transient():
    sc = PAPER_SCENARIO.with_params(lambda1=30.0, lambda2=900.0)
    return eso_transient(sc, t_final=1.0, dt=0.01)


def test_eso_transient_uses_the_scenarios_gains(transient):
    assert transient["gains"] == {"lambda1": 30.0, "lambda2": 900.0, "rho1": 0.9}
    # (18) at mu1 = 1/rho1, written out by hand for these gains: A0 = [[-lambda1, mu2], [-lambda2, 0]].
    mu2 = transient["mu2"]
    A0 = np.array([[-30.0, mu2], [-900.0, 0.0]])
    E0 = transient["E0"]
    np.testing.assert_allclose(A0.T @ E0 + E0 @ A0, -np.eye(2), atol=1e-10)
    default = np.array([[-20.0, mu2], [-400.0, 0.0]])
    assert np.max(np.abs(default.T @ E0 + E0 @ default + np.eye(2))) > 1e-2  # not the default gains' E0


def test_eso_transient_converges_and_starts_off_by_the_given_error(transient):
    assert transient["e2_0_deg"] == pytest.approx(2.0, abs=0.05)
    assert transient["t_1pct"] < 1.0 and transient["t_10pct"] <= transient["t_1pct"]


def test_surge_step_bound_follows_the_blocks_gain():
    a = step_convergence("surge", 0.5, t_final=2.0, dt=2e-3)
    b = step_convergence("surge", 0.5, t_final=2.0, dt=2e-3, params={"k2": 40.0})
    # Theorem 4: |u0|^(1 - rho5) / (k2 (1 - rho5)), rho5 = 0.9.
    assert a["bound"] == pytest.approx(abs(a["e0"]) ** 0.1 / (20.0 * 0.1), rel=1e-12)
    assert b["bound"] == pytest.approx(abs(b["e0"]) ** 0.1 / (40.0 * 0.1), rel=1e-12)
    assert b["t_1pct"] < a["t_1pct"]  # the faster law converges faster
    assert a["t_0.1pct"] <= a["bound"] * 1.5
    with pytest.raises(ValueError, match="kind"):
        step_convergence("sway", 0.1)


def test_heading_step_reaches_the_surface():
    h = step_convergence("heading", math.radians(10.0), t_final=3.0, dt=2e-3)
    assert h["t_reach_s"] <= h["bound_reach"] * 1.5
