"""linearize of blocks with known Jacobians, the surrogate, loop opening, trimming on the path."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks import alos as alos_mod
from amsv_blocks import eso as eso_mod
from amsv_blocks.alos import alos_block
from amsv_blocks.utils import sig
from amsv_blocks.vessel import SUPPLY_VESSEL, vessel_block
from amsv_blocks.analysis import linearise as lz


def _scaled_close(num, ana, rel=1e-6):
    """|num - ana| <= rel * (|ana| + row scale): relative, with each row's largest entry as the floor."""
    num, ana = np.asarray(num), np.asarray(ana)
    scale = np.abs(ana).max(axis=1, keepdims=True)
    scale = np.where(scale > 0, scale, 1.0)
    assert np.all(np.abs(num - ana) <= rel * (np.abs(ana) + scale)), np.max(np.abs(num - ana) / (np.abs(ana) + scale))


def test_vessel_jacobian_at_straight_line_equilibrium():
    V = SUPPLY_VESSEL
    m11, m22, m33, d11, d22, d33 = (V[k] for k in ("m11", "m22", "m33", "d11", "d22", "d33"))
    u0, psi0, t2 = 3.0, 0.4, 3.3e4
    v0 = t2 / d22  # sway balance with a constant drift force
    # Straight line: r = 0, u' = v' = r' = 0 with the steady forces below.
    tau_u = d11 * u0
    tau_r = -(m11 - m22) * u0 * v0
    x0 = [120.0, -40.0, psi0, u0, v0, 0.0]
    u_in = [tau_u, tau_r, 0.0, t2, 0.0]
    sys = vessel_block()
    assert np.allclose(sys._rhs(0, np.array(x0), np.array(u_in))[3:], 0.0, atol=1e-12)
    c, s = math.cos(psi0), math.sin(psi0)
    A = np.zeros((6, 6))
    A[0, 2], A[0, 3], A[0, 4] = -u0 * s - v0 * c, c, -s
    A[1, 2], A[1, 3], A[1, 4] = u0 * c - v0 * s, s, c
    A[2, 5] = 1.0
    A[3, 3], A[3, 5] = -d11 / m11, m22 * v0 / m11
    A[4, 4], A[4, 5] = -d22 / m22, -m11 * u0 / m22
    A[5, 3], A[5, 4], A[5, 5] = (m11 - m22) * v0 / m33, (m11 - m22) * u0 / m33, -d33 / m33
    B = np.zeros((6, 5))
    B[3, 0] = B[3, 2] = 1 / m11
    B[4, 3] = 1 / m22
    B[5, 1] = B[5, 4] = 1 / m33
    U = math.hypot(u0, v0)
    C = np.zeros((8, 6))
    C[:6, :6] = np.eye(6)
    C[6, 3], C[6, 4] = u0 / U, v0 / U
    C[7, 3], C[7, 4] = -v0 / U**2, u0 / U**2
    # States are in m, rad, m/s: a small step; inputs are forces of 1e5-1e7 N,
    # where the dynamics are linear: a 1 N step keeps every digit.
    lin_x = ct.linearize(sys, x0, u_in, eps=1e-7)
    lin_u = ct.linearize(sys, x0, u_in, eps=1.0)
    _scaled_close(lin_x.A, A)
    _scaled_close(lin_x.C, C)
    np.testing.assert_allclose(lin_u.B, B, rtol=1e-6, atol=1e-6 * np.abs(B).max())
    assert np.all(lin_u.D == 0)


def test_alos_jacobian():
    p = alos_mod.DEFAULT_PARAMS
    delta, gam = p["Delta_alos"], p["gamma_alos"]
    y, gp, U, bh = 12.0, 0.3, 3.0, 0.04
    lin = ct.linearize(alos_block(), [bh], [y, gp, U], eps=1e-7)
    h = math.hypot(delta, y)
    B = np.array([[gam * U * delta * delta**2 / h**3, 0.0, gam * delta * y / h]])
    D = np.array([[-delta / (delta**2 + y**2), 1.0, 0.0], [0.0, 0.0, 0.0]])
    C = np.array([[-1.0], [1.0]])
    assert abs(lin.A[0, 0]) < 1e-12
    _scaled_close(lin.B, B)
    _scaled_close(lin.C, C)
    _scaled_close(lin.D, D)


def test_smooth_sig_surrogate_and_restore():
    f = lz.smooth_sig(0.05)
    for a in (0.45, 0.9):
        assert (f(1e-9, a) - f(-1e-9, a)) / 2e-9 == pytest.approx(0.05 ** (a - 1), rel=1e-9)
        assert f(30.0, a) == pytest.approx(sig(30.0, a), rel=2e-6)
        np.testing.assert_allclose(f(np.array([-2.0, 3.0]), a), [f(-2.0, a), f(3.0, a)])
    original = eso_mod.sig
    with lz.surrogate({"eso": 0.1}):
        assert eso_mod.sig is not original
        assert eso_mod.sig(0.0, 0.9) == 0.0
    assert eso_mod.sig is original
    with pytest.raises(ValueError, match="unknown block"):
        with lz.surrogate({"nope": 1.0}):
            pass
    with pytest.raises(ValueError, match="width"):
        lz.smooth_sig(0.0)


def test_open_at_gives_the_loop_transfer_function():
    # P = 1/(s + 1), controller u = -2 y: L = 2 / (s + 1).
    P = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y", states="xp", name="P")
    K = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[-2.0, 1.0]], inputs=["e", "r"], outputs="v",
              name="K")  # fmt: skip
    sys = ct.interconnect([P, K], connections=[["P.u", "K.v"], ["K.e", "P.y"]], inplist=[["K.r"]],
                          outlist=["P.y", "K.v"], inputs=["r"], outputs=["y", "v"], name="fb")  # fmt: skip
    conns, inplist, outlist = lz.wiring(sys)
    assert sorted(map(tuple, conns)) == [("K.e", "P.y"), ("P.u", "K.v")]
    assert inplist == [["K.r"]] and outlist == ["P.y", "K.v"]
    op = {"x": np.zeros(1), "u": np.zeros(1), "outputs": {"y": 0.0, "v": 0.0}}
    L = lz.loop_transfer(sys, op, "P.u", "v", scale=10.0)
    w = np.logspace(-2, 2, 9)
    np.testing.assert_allclose(L(1j * w).ravel(), 2.0 / (1j * w + 1.0), rtol=1e-7)


def test_trim_straight_line_alos_loop():
    with lz.surrogate():
        sys = lz.build_analysis_loop("alos", lz.straight_path())
        op = lz.trim_loop(sys, "alos", "straight", 3.0)
        ev = lz.loop_eigenvalues(lz.linearise_loop(sys, op), op)
    y = op["outputs"]
    assert op["residual"] < 1e-6
    assert abs(y["y_e"]) < 1e-6 and abs(y["x_e"]) < 1e-9
    # Steady crab angle of the drift load; the adaptive estimate equals it.
    assert y["beta_hat"] == pytest.approx(y["beta"], abs=1e-7)
    assert math.degrees(y["beta"]) == pytest.approx(math.degrees(math.atan(3.3e4 / SUPPLY_VESSEL["d22"] / 3.0)), rel=1e-2)
    assert y["U"] * math.cos(y["psi"] + y["beta"]) == pytest.approx(op["dx"][sys.state_labels.index("reference_s")])
    assert abs(ev["symmetry_eig"]) < 1e-6 and ev["symmetry_residual"] < 1e-6
    assert ev["max_real_eig"] < 0


def test_forward_difference_across_the_kink_scales_with_eps():
    # sig^0.45 at 0: the forward-difference slope is eps^(rho - 1), not a derivative.
    los = __import__("amsv_blocks.los", fromlist=["los_block"]).los_block({"Delta": 15.0})
    d = [ct.linearize(los, [], [0.0, 0.0, 0.0], eps=eps).D[0, 0] for eps in (1e-4, 1e-8)]
    assert d[1] / d[0] == pytest.approx((1e-8 / 1e-4) ** (0.45 - 1), rel=1e-3)
    with lz.surrogate({"los": 0.05}):
        d = [ct.linearize(los, [], [0.0, 0.0, 0.0], eps=eps).D[0, 0] for eps in (1e-6, 1e-8)]
    assert d[0] == pytest.approx(d[1], rel=1e-6)
    assert d[1] == pytest.approx(-(0.05 ** (0.45 - 1)) / 15.0, rel=1e-6)
