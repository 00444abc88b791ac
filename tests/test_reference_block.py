"""The reference-generator block: update law (35), errors (3), wiring."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks.planning import PAPER_POSES, plan_path
from amsv_blocks.reference import DEFAULT_PARAMS, INPUTS, OUTPUTS, initial_s, reference_block
from amsv_blocks.utils import sig
from amsv_blocks.vessel import vessel_block



@pytest.fixture(scope="module")
def path():
    return plan_path(PAPER_POSES)


@pytest.fixture(scope="module")
def block(path):
    return reference_block(path)


def outputs(block, s, x, y, psi=0.0, U=0.0, beta_hat=0.0):
    y_out = block.output(0.0, np.array([s]), np.array([x, y, psi, U, beta_hat]))
    return dict(zip(OUTPUTS, y_out))


def test_signal_names(block):
    assert [block.input_labels[i] for i in range(block.ninputs)] == ["x", "y", "psi", "U", "beta_hat"]
    assert block.output_labels == ["s", "x_p", "y_p", "gamma_p", "kappa_p", "gamma_p_dot", "s_dot", "x_e", "y_e"]
    assert block.state_labels == ["s"]
    assert block.name == "reference"
    assert set(DEFAULT_PARAMS) == {"k1", "rho2", "eps_reference"}
    assert INPUTS == ["x", "y", "psi", "U", "beta_hat"]


@pytest.mark.parametrize("s_near,offset", [(350.0, 25.0), (350.0, -40.0), (1750.0, 12.0), (3600.0, -30.0)])
def test_errors_match_brute_force_nearest_point(path, block, s_near, offset):
    """On a curved part: at the projected s, x_e = 0 and |y_e| = the distance to the path."""
    assert abs(path.evaluate(s_near)[3]) > 1e-4  # really curved here
    x, y, th, _ = path.evaluate(s_near)
    qx, qy = x - offset * math.sin(th), y + offset * math.cos(th)
    # Brute force: 1 cm samples in a window.
    ss = np.arange(s_near - 200.0, s_near + 200.0, 0.01)
    px, py, pth, _ = path.evaluate(ss)
    d = np.hypot(px - qx, py - qy)
    k = int(np.argmin(d))
    out = outputs(block, initial_s(path, qx, qy), qx, qy)
    assert abs(out["x_e"]) < 1e-6
    assert abs(out["y_e"]) == pytest.approx(d[k], abs=1e-4)
    # Sign: left of the tangent is positive (3).
    cross = math.cos(pth[k]) * (qy - py[k]) - math.sin(pth[k]) * (qx - px[k])
    assert math.copysign(1.0, out["y_e"]) == math.copysign(1.0, cross)
    # At the brute-force s itself, (3) with the brute-force point and tangent.
    out_bf = outputs(block, ss[k], qx, qy)
    ex = (qx - px[k]) * math.cos(pth[k]) + (qy - py[k]) * math.sin(pth[k])
    ey = -(qx - px[k]) * math.sin(pth[k]) + (qy - py[k]) * math.cos(pth[k])
    assert (out_bf["x_e"], out_bf["y_e"]) == pytest.approx((ex, ey), abs=1e-9)


def test_update_law_35(path, block):
    s, x, y, psi, U, beta_hat = 1000.0, 700.0, 1000.0, 0.9, 3.0, 0.02
    out = outputs(block, s, x, y, psi, U, beta_hat)
    xp, yp, gp, kp = path.evaluate(s)
    x_e = (x - xp) * math.cos(gp) + (y - yp) * math.sin(gp)
    s_dot = U * math.cos(psi - gp + beta_hat) + 0.5 * sig(x_e, 0.45)
    assert out["s_dot"] == pytest.approx(s_dot, rel=1e-12)
    assert out["gamma_p_dot"] == pytest.approx(kp * s_dot, rel=1e-12)
    assert block.dynamics(0.0, np.array([s]), np.array([x, y, psi, U, beta_hat]))[0] == pytest.approx(s_dot)
    # Parameters reach the law.
    blk2 = reference_block(path, {"k1": 2.0, "rho2": 0.3})
    s_dot2 = blk2.dynamics(0.0, np.array([s]), np.array([x, y, psi, U, beta_hat]))[0]
    assert s_dot2 == pytest.approx(U * math.cos(psi - gp + beta_hat) + 2.0 * sig(x_e, 0.3))


def test_end_of_path_clamps(path, block):
    L = path.length
    xe, ye, the, _ = path.evaluate(L)
    # At the end, moving on: s' = 0, the point parks at the end.
    out = outputs(block, L, xe + 50.0, ye, the, 3.0)
    assert out["s_dot"] == 0.0 and out["gamma_p_dot"] == 0.0
    assert out["x_e"] == pytest.approx(50.0 * math.cos(the), abs=1e-9)
    # An integrator step past the end is read as the end.
    out_past = outputs(block, L + 3.0, xe, ye, the, 3.0)
    assert out_past["s"] == L and out_past["x_p"] == pytest.approx(xe)
    # At the end but sailing backwards: allowed to move back.
    assert outputs(block, L, xe, ye, the + math.pi, 3.0)["s_dot"] < 0
    # At the start, pushed backwards: held.
    assert outputs(block, 0.0, -30.0, 0.0, math.pi, 2.0)["s_dot"] == 0.0
    assert outputs(block, -1.0, 0.0, 0.0, 0.0, 2.0)["s"] == 0.0


def test_zero_inputs_are_finite(block):
    out = block.output(0.0, np.zeros(1), np.zeros(5))
    assert np.all(np.isfinite(out))


def test_tracks_a_vessel_moving_on_the_path(path, block):
    """Inputs from a point moving along the path at U: s follows U t, errors stay ~0.

    Started 20 m behind, the k1 sig^rho2(x_e) term of (35) closes the gap
    in finite time, ``t = 20^(1 - rho2) / ((1 - rho2) k1)`` = 19 s. Fixed-step
    RK4 on the update function (the fractional
    power makes adaptive solvers crawl near x_e = 0).
    """
    U, dt = 4.0, 0.5
    T = np.arange(0.0, 600.0 + dt / 2, dt)

    def inputs(t):
        x, y, th, _ = path.evaluate(20.0 + U * t)
        return np.array([x, y, th, U, 0.0])

    def f(t, s):
        return block.dynamics(t, np.array([s]), inputs(t))[0]

    s = 0.0
    s_hist = [s]
    for t in T[:-1]:
        k1 = f(t, s)
        k2 = f(t + dt / 2, s + dt / 2 * k1)
        k3 = f(t + dt / 2, s + dt / 2 * k2)
        k4 = f(t + dt, s + dt * k3)
        s += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        s_hist.append(s)
    s_hist = np.array(s_hist)
    gap = 20.0 + U * T - s_hist
    t_close = 20.0 ** 0.55 / (0.55 * 0.5)
    assert np.all(gap[T > t_close + 5.0] < 0.05)
    assert np.all(gap[T < t_close - 5.0] > 0.5)
    out = outputs(block, s_hist[-1], *inputs(T[-1]))
    assert abs(out["x_e"]) < 0.05 and abs(out["y_e"]) < 0.05


def test_wires_to_the_vessel_by_name(path):
    ves = vessel_block()
    ref = reference_block(path)
    names = ["x", "y", "psi", "U"]
    sys = ct.interconnect(
        [ves, ref],
        connections=[[f"reference.{n}", f"vessel.{n}"] for n in names],
        inplist=["vessel.tau_u", "vessel.tau_r", "reference.beta_hat"],
        inputs=["tau_u", "tau_r", "beta_hat"],
        outlist=["reference.y_e", "reference.x_e", "reference.s", "reference.gamma_p"],
        outputs=["y_e", "x_e", "s", "gamma_p"],
        check_unused=False,
    )
    assert sys.nstates == 7
    T = np.linspace(0.0, 60.0, 61)
    u_cruise = 3.0
    tau_u = ves.params["d11"] * u_cruise  # steady surge against linear damping
    U_in = np.vstack([np.full_like(T, tau_u), np.zeros_like(T), np.zeros_like(T)])
    x0 = [0.0, 30.0, 0.0, u_cruise, 0.0, 0.0, initial_s(path, 0.0, 30.0)]
    resp = ct.input_output_response(sys, T, U_in, x0)
    s = resp.outputs[2]
    assert np.all(np.isfinite(resp.outputs))
    assert np.all(np.diff(s) > 0) and s[-1] < 60 * u_cruise + 10


@pytest.mark.parametrize(
    "params,match",
    [({"k1": -1.0}, "k1"), ({"rho2": 0.0}, "rho2"), ({"rho2": 1.5}, "rho2"), ({"Delta": 3.0}, "unknown")],
)
def test_bad_params(path, params, match):
    with pytest.raises(ValueError, match=match):
        reference_block(path, params)


def test_needs_a_reference_path():
    with pytest.raises(ValueError, match="ReferencePath"):
        reference_block(np.zeros((3, 4)))


def test_block_pickles(path, block):
    """Process pools and Dask workers need to ship the block."""
    import pickle

    clone = pickle.loads(pickle.dumps(block))
    u = np.array([700.0, 1000.0, 0.9, 3.0, 0.02])
    np.testing.assert_array_equal(clone.output(0.0, np.array([1000.0]), u), block.output(0.0, np.array([1000.0]), u))
