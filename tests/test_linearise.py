"""Operating points on the user's path, linearisation with block smoothing widths, loop opening."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hst

from amsv_blocks.alos import DEFAULT_PARAMS as ALOS
from amsv_blocks.alos import alos_block
from amsv_blocks.analysis import (
    arc_path,
    linearize_loop,
    loop_eigenvalues,
    loop_transfer,
    operating_point,
    path_point,
    smoothing_params,
    straight_path,
    wiring,
)
from amsv_blocks.los import los_block
from amsv_blocks.planning import plan_path
from amsv_blocks.planning.path import ReferencePath
from amsv_blocks.planning.segment import Segment, straight_segment
from amsv_blocks.systems import PAPER_SCENARIO, build_loop
from amsv_blocks.vessel import DEFAULT_PARAMS as VESSEL
from amsv_blocks.vessel import vessel_block
from amsv_blocks.waves import DEFAULT_PARAMS as WAVES


def _scaled_close(num, ana, rel=1e-6):
    """|num - ana| <= rel * (|ana| + row scale): relative, with each row's largest entry as the floor."""
    num, ana = np.asarray(num), np.asarray(ana)
    scale = np.abs(ana).max(axis=1, keepdims=True)
    scale = np.where(scale > 0, scale, 1.0)
    assert np.all(np.abs(num - ana) <= rel * (np.abs(ana) + scale)), np.max(np.abs(num - ana) / (np.abs(ana) + scale))


def _loop(guidance, path, **extra):
    return build_loop(guidance, path, {**PAPER_SCENARIO.block_params(guidance), **extra})


def test_vessel_jacobian_at_straight_line_equilibrium():
    V = VESSEL
    m11, m22, m33, d11, d22, d33 = (V[k] for k in ("m11", "m22", "m33", "d11", "d22", "d33"))
    u0, psi0, t2 = 3.0, 0.4, 3.3e4
    v0 = t2 / d22  # sway balance with a constant drift force
    tau_u = d11 * u0
    tau_r = -(m11 - m22) * u0 * v0
    x0 = [120.0, -40.0, psi0, u0, v0, 0.0]
    u_in = [tau_u, tau_r, 0.0, t2, 0.0]
    sys = vessel_block()
    assert np.allclose(sys.dynamics(0, x0, u_in)[3:], 0.0, atol=1e-12)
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
    lin_x = ct.linearize(sys, x0, u_in, eps=1e-7)
    lin_u = ct.linearize(sys, x0, u_in, eps=1.0)  # forces of 1e5-1e7 N: a 1 N step keeps every digit
    _scaled_close(lin_x.A, A)
    np.testing.assert_allclose(lin_u.B, B, rtol=1e-6, atol=1e-6 * np.abs(B).max())


def test_alos_jacobian():
    delta, gam = ALOS["Delta_alos"], ALOS["gamma_alos"]
    y, gp, U, bh = 12.0, 0.3, 3.0, 0.04
    lin = ct.linearize(alos_block(), [bh], [y, gp, U], eps=1e-7)
    h = math.hypot(delta, y)
    B = np.array([[gam * U * delta * delta**2 / h**3, 0.0, gam * delta * y / h]])
    D = np.array([[-delta / (delta**2 + y**2), 1.0, 0.0], [0.0, 0.0, 0.0]])
    assert abs(lin.A[0, 0]) < 1e-12
    _scaled_close(lin.B, B)
    _scaled_close(lin.D, D)


def test_forward_difference_across_the_kink_scales_with_eps_and_smoothing_fixes_it():
    # sig^0.45 at 0: the forward-difference slope is eps^(rho - 1), not a derivative.
    los = los_block({"Delta": 15.0})
    d = [ct.linearize(los, [], [0.0, 0.0, 0.0], eps=eps).D[0, 0] for eps in (1e-4, 1e-8)]
    assert d[1] / d[0] == pytest.approx((1e-8 / 1e-4) ** (0.45 - 1), rel=1e-3)
    # The block's own width parameter (no module patched): slope w^(rho - 1) / Delta, step-independent.
    d = [ct.linearize(los, [], [0.0, 0.0, 0.0], params={"eps_los": 0.05}, eps=eps).D[0, 0] for eps in (1e-6, 1e-8)]
    assert d[0] == pytest.approx(d[1], rel=1e-6)
    assert d[1] == pytest.approx(-(0.05 ** (0.45 - 1)) / 15.0, rel=1e-6)
    assert los.params["eps_los"] == 0.0  # the block itself stays exact


def test_smoothing_params_come_from_the_blocks_declarations():
    loop = _loop("ft-eso-los", straight_path())
    declared = {}
    for sub in loop.syslist:
        declared.update(sub.spec.smoothing)
    assert smoothing_params(loop, 2.0) == {k: 2.0 * w for k, w in declared.items()}
    assert set(declared) >= {"eps_eso", "eps_los"}
    assert all(v == 0.0 for v in smoothing_params(loop, 0.0).values())
    with pytest.raises(ValueError, match="smoothing"):
        smoothing_params(loop, -1.0)


def test_linear_loop_with_closed_form_transfer_function():
    # P = 1/(s + 1), controller u = -2 y: L = 2 / (s + 1); closed loop pole at -3.
    P = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], inputs="u", outputs="y", states="xp", name="P")
    K = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[-2.0, 1.0]], inputs=["e", "r"], outputs="v",
              name="K")  # fmt: skip
    sys = ct.interconnect([P, K], connections=[["P.u", "K.v"], ["K.e", "P.y"]], inplist=[["K.r"]],
                          outlist=["P.y", "K.v"], inputs=["r"], outputs=["y", "v"], name="fb")  # fmt: skip
    conns, inplist, outlist = wiring(sys)
    assert sorted(map(tuple, conns)) == [("K.e", "P.y"), ("P.u", "K.v")]
    assert inplist == [["K.r"]] and outlist == ["P.y", "K.v"]
    op = {"x": np.zeros(1), "u": np.zeros(1), "outputs": {"y": 0.0, "v": 0.0}}
    L = loop_transfer(sys, op, "P.u", "v", scale=10.0)
    w = np.logspace(-2, 2, 9)
    np.testing.assert_allclose(L(1j * w).ravel(), 2.0 / (1j * w + 1.0), rtol=1e-7)
    lin = linearize_loop(sys, op, smoothing=0.0)
    np.testing.assert_allclose(lin.A, [[-3.0]], rtol=1e-7)
    assert lin.state_labels == ["P_xp"]


def _rotated_straight(theta, x0=300.0, y0=-200.0, length=4000.0):
    return ReferencePath.from_segments([straight_segment(x0, y0, theta, length)])


def test_trim_straight_line_alos_loop_against_the_sway_balance():
    path = straight_path()
    loop = _loop("alos", path)
    op = operating_point(loop, path, 1000.0, 3.0)
    y = op["outputs"]
    assert op["success"] and op["residual"] < 1e-8
    assert abs(y["y_e"]) < 1e-6 and abs(y["x_e"]) < 1e-9
    # Steady crab angle of the drift load (sway balance d22 v = tau_2); the adaptive estimate equals it.
    assert y["beta_hat"] == pytest.approx(y["beta"], abs=1e-7)
    assert math.tan(y["beta"]) == pytest.approx(WAVES["drift_mean_sway"] / VESSEL["d22"] / 3.0, rel=1e-2)
    assert y["U"] * math.cos(y["psi"] + y["beta"]) == pytest.approx(op["dx"][loop.state_labels.index("reference_s")])
    ev = loop_eigenvalues(linearize_loop(loop, op), op)
    assert abs(ev["symmetry_eig"]) < 1e-6 and ev["symmetry_residual"] < 1e-6
    assert ev["max_real_eig"] < 0
    assert len(ev["exogenous_eigs"]) == sum(n.startswith("waves_") for n in loop.state_labels)


@settings(max_examples=4, deadline=None)
@given(theta=hst.floats(-math.pi, math.pi))
def test_trim_is_invariant_under_a_rotation_of_the_path(theta):
    """A straight line in any direction: the same eigenvalues and the same body-frame state as along +x."""
    ref_path = straight_path()
    ref_loop = _loop("ft-eso-los", ref_path)
    ref = operating_point(ref_loop, ref_path, 1000.0, 3.0)
    path = _rotated_straight(theta)
    loop = _loop("ft-eso-los", path)
    op = operating_point(loop, path, 1000.0, 3.0)
    labels = list(loop.state_labels)
    for n in ("vessel_u", "vessel_v", "vessel_r", "eso_z2", "fgo_I1"):
        assert op["x"][labels.index(n)] == pytest.approx(ref["x"][labels.index(n)], rel=1e-6, abs=1e-9)
    psi_rel = op["x"][labels.index("vessel_psi")] - op["point"]["theta"]
    assert psi_rel == pytest.approx(ref["x"][labels.index("vessel_psi")], abs=1e-9)
    e_ref = loop_eigenvalues(linearize_loop(ref_loop, ref), ref)
    e = loop_eigenvalues(linearize_loop(loop, op), op)
    assert e["max_real_eig"] == pytest.approx(e_ref["max_real_eig"], rel=1e-4)


def test_steady_turn_rotation_frame_and_symmetry_mode():
    kappa = 1.0 / 400.0
    path = arc_path(kappa)
    loop = _loop("ft-eso-los", path)
    s = 0.5 * math.pi / kappa
    op = operating_point(loop, path, s, 3.0)
    labels = list(loop.state_labels)
    assert op["kind"] == "turn" and op["residual"] < 1e-6
    s_dot = op["dx"][labels.index("reference_s")]
    # The heading turns with the path point: psi' = kappa s'; the ship stays on the normal.
    assert op["dx"][labels.index("vessel_psi")] == pytest.approx(kappa * s_dot, rel=1e-8)
    assert op["dx"][labels.index("vessel_x")] == pytest.approx(0.0, abs=1e-7)  # normal at (R, R) is -x
    assert abs(op["outputs"]["x_e"]) < 1e-6
    ev = loop_eigenvalues(linearize_loop(loop, op), op)
    assert abs(ev["symmetry_eig"]) < 1e-5 and ev["max_real_eig"] < 0


def _feedback_eigs(lin):
    keep = [i for i, n in enumerate(lin.state_labels) if not n.startswith("waves_")]
    return np.sort_complex(np.linalg.eigvals(np.asarray(lin.A)[np.ix_(keep, keep)]))


def test_feedback_eigenvalues_converge_as_smoothing_goes_to_zero_away_from_the_kinks():
    """Linearised where every sig / sgn argument is well away from 0, the smoothed Jacobian tends to the
    exact one as the width goes to 0 (``sig_s - sig = O(w^2)`` there): the eigenvalues converge to those
    of the exact terms, and the error falls with the width."""
    path = straight_path()
    loop = _loop("ft-eso-los", path)
    op = operating_point(loop, path, 1000.0, 3.0, smoothing=0.0)
    labels = list(loop.state_labels)
    x = op["x"].copy()
    # Errors of a few widths to a few hundred: y_e, y_e - z1, x_e, u - uh, r - rh, u_tilde, s_psi.
    for name, dx in (("vessel_y", 2.0), ("eso_z1", 1.0), ("vessel_x", 0.5), ("fgo_uh", -0.05), ("fgo_rh", 0.004),
                     ("vessel_u", 0.1), ("psi_filter_psi_d", 0.02)):  # fmt: skip
        x[labels.index(name)] += dx
    point = {"x": x, "u": op["u"]}
    exact = _feedback_eigs(linearize_loop(loop, point, smoothing=0.0))
    errs = []
    for k in (1e-1, 1e-2, 1e-3, 1e-4):
        e = _feedback_eigs(linearize_loop(loop, point, smoothing=k))
        errs.append(np.max(np.abs(e - exact)) / np.max(np.abs(exact)))
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    assert errs[-1] < 1e-6


def test_ft_loop_trim_is_stable_for_the_default_and_nearby_widths():
    """At the trim (the kinks) the default width gives a stable linearisation, as do its neighbours;
    the exact terms give a step-dependent result (see eps_sweep in the study)."""
    path = straight_path()
    loop = _loop("ft-eso-los", path)
    for k in (0.5, 1.0, 2.0):
        op = operating_point(loop, path, 1000.0, 3.0, smoothing=k)
        assert loop_eigenvalues(linearize_loop(loop, op), op)["max_real_eig"] < 0
    op = operating_point(loop, path, 1000.0, 3.0)
    with pytest.warns(UserWarning, match="not an equilibrium"):
        linearize_loop(loop, op, smoothing=0.5)
    # A bare operating point (no recorded smoothing) is linearised at the default widths.
    bare = {"x": op["x"], "u": op["u"]}
    np.testing.assert_array_equal(linearize_loop(loop, bare).A, linearize_loop(loop, op).A)


def test_operating_point_refuses_a_spiral_and_names_the_reason():
    path = plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [1000.0, 800.0, math.pi / 2, 0.0]]))
    loop = _loop("ft-eso-los", path)
    spiral = next(k for k, sg in enumerate(path.segments) if len(sg.a) > 1 and any(abs(c) > 1e-12 for c in sg.a[1:]))
    s_mid = sum(sg.length for sg in path.segments[:spiral]) + 0.5 * path.segments[spiral].length
    with pytest.raises(ValueError, match="spiral"):
        operating_point(loop, path, s_mid, 3.0)
    with pytest.raises(ValueError, match="s must lie"):
        operating_point(loop, path, -1.0, 3.0)
    with pytest.raises(ValueError, match="U must be"):
        operating_point(loop, path, 10.0, 0.0)


def test_path_point_near_a_curvature_junction_is_refused():
    path = plan_path(np.array([[0.0, 0.0, 0.0, 0.0], [1000.0, 800.0, math.pi / 2, 0.0]]))
    starts = np.concatenate(([0.0], np.cumsum([sg.length for sg in path.segments])))
    k = next(k for k, sg in enumerate(path.segments) if sg.kind == "straight" and k + 1 < len(path.segments))
    assert path_point(path, 0.5 * (starts[k] + starts[k + 1]))["kind"] == "straight"
    with pytest.raises(ValueError, match="junction"):
        path_point(path, starts[k + 1] - 0.3)
    turn = ReferencePath.from_segments([Segment(0.0, 0.0, 0.0, (2e-3,), 300.0, "spiral")])
    assert path_point(turn, 150.0)["kind"] == "turn"
    assert path_point(turn, 150.0)["kappa"] == pytest.approx(2e-3)


def test_user_path_straight_part_gives_stable_feedback_modes():
    """The issue's check: a path through one's own poses, trimmed on a straight part."""
    poses = np.array([[0.0, 0.0, 0.0, 0.0], [1500.0, 0.0, 0.0, 0.0], [2500.0, 900.0, math.pi / 2, 0.0]])
    path = plan_path(poses)
    straight = next(k for k, sg in enumerate(path.segments) if sg.kind == "straight" and sg.length > 100.0)
    s = sum(sg.length for sg in path.segments[:straight]) + 0.5 * path.segments[straight].length
    loop = _loop("ft-eso-los", path)
    op = operating_point(loop, path, s, 3.0)
    ev = loop_eigenvalues(linearize_loop(loop, op), op)
    assert op["kind"] == "straight" and ev["max_real_eig"] < 0


@pytest.mark.parametrize("opts", [{"navigation": True}, {"rate_feedforward": True}, {"vessel": "supply-full"}])
def test_operating_point_of_other_loop_variants(opts):
    """Any loop build_loop makes: the navigation filter's heading turns with the path, the full-matrix vessel."""
    kappa = 1.0 / 400.0
    path = arc_path(kappa)
    loop = build_loop("ft-eso-los", path, PAPER_SCENARIO.block_params("ft-eso-los"), **opts)
    op = operating_point(loop, path, 0.5 * math.pi / kappa, 3.0)
    assert op["success"] and op["residual"] < 1e-6
    ev = loop_eigenvalues(linearize_loop(loop, op), op)
    assert abs(ev["symmetry_eig"]) < 1e-5 and ev["max_real_eig"] < 0
    if opts.get("navigation"):
        labels = list(loop.state_labels)
        s_dot = op["dx"][labels.index("reference_s")]
        assert op["dx"][labels.index("nav_psi_hat")] == pytest.approx(kappa * s_dot, rel=1e-8)
