"""Linear LOS with a sideslip correction: the formula, its closed-form kinematic response,
the two ablation loops (ESO + linear LOS, the true-sideslip oracle)."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.linear_los import DEFAULT_PARAMS, SPEC, linear_los_block
from amsv_blocks.simulate import simulate

SPEED, BETA = 3.0, 0.07  # m/s, rad: a ship crabbing by 4 deg


def test_signals_defaults_and_feedthrough():
    blk = linear_los_block()
    assert blk.nstates == 0 and blk.input_labels == ["y_e", "gamma_p", "beta_hat"]
    assert blk.output_labels == ["psi_los"]
    assert DEFAULT_PARAMS == {"Delta_lin": 381.0, "Delta_far_lin": 381.0, "k_lin": 0.0}  # 5 L; capture off
    assert SPEC.feedthrough_matrix().tolist() == [[True, True, True]]


@settings(max_examples=200, deadline=None)
@given(
    st.floats(-500.0, 500.0), st.floats(-math.pi, math.pi), st.floats(-0.5, 0.5), st.floats(1.0, 2000.0)
)
def test_heading_points_at_the_look_ahead_point_less_the_sideslip(y_e, gamma_p, beta_hat, delta):
    """Independent form: the course to the point ``Delta`` ahead on the path is
    ``gamma_p + atan2(-y_e, Delta)`` (the ship is ``y_e`` to the left); the
    heading is that course less the sideslip, wrapped."""
    (psi,) = linear_los_block({"Delta_lin": delta}).output(0.0, [], [y_e, gamma_p, beta_hat])
    course = gamma_p + math.atan2(-y_e, delta)
    assert math.remainder(psi - (course - beta_hat), 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    assert -math.pi < psi <= math.pi


def test_hand_value():
    # y_e = 30, gamma_p = 0.5, beta_hat = 0.01, Delta 381: 0.5 - 0.0785780 - 0.01
    (psi,) = linear_los_block().output(0.0, [], [30.0, 0.5, 0.01])
    assert psi == pytest.approx(0.4114220, abs=1e-7)


def _crabbing_ship():
    """Straight path, heading = psi_los exactly, the ship crabs by BETA: ``y_e' = U sin(psi + BETA)``."""
    ship = ct.nlsys(lambda t, x, u, p: [SPEED * math.sin(u[0] + BETA)], lambda t, x, u, p: [x[0]],
                    inputs=["psi"], outputs=["y_e"], states=["y_e"], name="ship")  # fmt: skip
    return ct.interconnect(
        [ship, linear_los_block()],
        connections=[["ship.psi", "linear_los.psi_los"], ["linear_los.y_e", "ship.y_e"]],
        inplist=["linear_los.gamma_p", "linear_los.beta_hat"], inputs=["gamma_p", "beta_hat"],
        outlist=["ship.y_e"], outputs=["y_e"],
    )


def test_true_sideslip_gives_the_closed_form_approach():
    """With ``beta_hat = beta``, ``y_e' = -U y_e / sqrt(Delta^2 + y_e^2)``, whose solution is
    ``F(y) = F(y0) - U t``, ``F(y) = s - Delta ln((Delta + s) / |y|)``, ``s = sqrt(Delta^2 + y^2)``."""
    delta, y0 = DEFAULT_PARAMS["Delta_lin"], 200.0
    T = np.arange(0.0, 400.0 + 1e-9, 0.1)
    y = simulate(_crabbing_ship(), T, U={"gamma_p": 0.0, "beta_hat": BETA}, X0=[y0]).outputs["y_e"]

    def F(v):
        s = np.sqrt(delta**2 + v**2)
        return s - delta * np.log((delta + s) / np.abs(v))

    np.testing.assert_allclose(F(y), F(y0) - SPEED * T, rtol=1e-7)
    # without the correction the same law leaves the crab's offset: y_e = Delta tan(BETA)
    y_off = simulate(_crabbing_ship(), np.arange(0.0, 3000.0, 0.5), U={"gamma_p": 0.0, "beta_hat": 0.0},
                     X0=[y0]).outputs["y_e"]  # fmt: skip
    assert y_off[-1] == pytest.approx(delta * math.tan(BETA), rel=1e-4)


@pytest.mark.parametrize("bad", [0.0, -10.0, float("nan"), float("inf")])
def test_bad_look_ahead_raises_naming_it(bad):
    with pytest.raises(ValueError, match="Delta_lin"):
        linear_los_block({"Delta_lin": bad})


def test_unknown_key_raises():
    with pytest.raises(ValueError, match="unknown"):
        linear_los_block({"Delta": 15.0})


# --- the two loops ------------------------------------------------------------


def test_eso_los_converges_on_the_quick_scenario():
    from amsv_blocks.systems import quick_scenario, run_scenario

    r = run_scenario("eso-los", quick_scenario(120.0))
    ye = r["y_e"]
    assert ye[0] == pytest.approx(30.0)
    assert np.all(np.isfinite(ye)) and np.abs(ye).max() < 30.5
    # a first-order approach, time constant ~ Delta_lin / U = 127 s, inside the first turn
    assert abs(ye[-1]) < 0.3 * 30.0
    assert np.all(np.diff(ye[r.t > 5.0][::200]) < 0.0)  # decreasing every 10 s
    # the ESO estimates the cross-track error it is fed
    assert np.abs(r["ye_hat"] - ye)[r.t > 20.0].max() < 0.05


def test_the_oracle_reads_the_true_sideslip_everywhere():
    from amsv_blocks.systems import quick_scenario, run_scenario

    r = run_scenario("los-true-beta", quick_scenario(60.0))
    assert np.array_equal(r["beta_hat"], r["beta"])
    assert not any(name.startswith(("eso_", "alos_", "ilos_")) for name in r.signals)
    assert abs(r["y_e"][-1]) < abs(r["y_e"][0])


def test_eso_los_and_ft_eso_los_share_the_observer_not_the_law():
    from amsv_blocks.systems import GUIDANCE_LAWS, build_loop, quick_scenario

    sc = quick_scenario(60.0)
    assert {"eso-los", "los-true-beta"} <= set(GUIDANCE_LAWS)
    ft = build_loop("ft-eso-los", sc.path(), sc.block_params("ft-eso-los"))
    lin = build_loop("eso-los", sc.path(), {**sc.block_params("eso-los"), "Delta_lin": 15.0})
    assert [n for n in ft.state_labels if n.startswith("eso_")] == [n for n in lin.state_labels if n.startswith("eso_")]
    assert "Delta" not in sc.block_params("eso-los")  # the FT law's look-ahead is not this law's
    with pytest.raises(ValueError, match="Delta_lin"):
        build_loop("ft-eso-los", sc.path(), {"Delta_lin": 15.0})


# ---- the capture option: Fossen's cross-track-dependent look-ahead, in every linear law ----

CAPTURE_KEYS = {"linear_los": ("Delta_lin", "Delta_far_lin", "k_lin"),
                "alos": ("Delta_alos", "Delta_far_alos", "k_alos"),
                "ilos": ("Delta_ilos", "Delta_far_ilos", "k_ilos")}


def _capture_block(law, delta, far, k):
    from amsv_blocks.alos import alos_block
    from amsv_blocks.ilos import ilos_block

    make = {"linear_los": linear_los_block, "alos": alos_block, "ilos": ilos_block}[law]
    names = CAPTURE_KEYS[law]
    return make(dict(zip(names, (delta, far, k))))


@settings(max_examples=150, deadline=None)
@given(st.floats(-400.0, 400.0), st.floats(5.0, 800.0), st.floats(5.0, 800.0), st.floats(1e-6, 1e-1))
def test_capture_lookahead_is_the_analytic_form(y_e, delta, far, k):
    """Fossen's form ``(Delta_max - Delta_min) exp(-k y_e^2) + Delta_min`` with Delta_max = Delta on the
    path: Delta on the path, Delta_far far off, in between a convex combination of the two."""
    from amsv_blocks.linear_los import capture_lookahead

    got = capture_lookahead(y_e, delta, far, k)
    w = math.exp(-k * y_e**2)
    assert got == pytest.approx(w * delta + (1.0 - w) * far, rel=1e-12)
    assert min(delta, far) * (1 - 1e-12) <= got <= max(delta, far) * (1 + 1e-12)
    assert capture_lookahead(0.0, delta, far, k) == delta
    assert capture_lookahead(y_e, delta, far, 0.0) == delta  # off


@pytest.mark.parametrize("law", list(CAPTURE_KEYS))
def test_every_linear_law_steers_with_the_capture_lookahead(law):
    """Each law's heading command with the option equals the constant-look-ahead law at Delta(y_e);
    k = 0 (the default) is today's law bit for bit."""
    from amsv_blocks.linear_los import capture_lookahead

    y_e, gamma_p, delta, far, k = 60.0, 0.4, 20.0, 381.0, 1.0 / 400.0
    d_eff = capture_lookahead(y_e, delta, far, k)
    assert 300.0 < d_eff < 381.0  # three widths off: nearly the far look-ahead
    blk = _capture_block(law, delta, far, k)
    ref = _capture_block(law, d_eff, far, 0.0)
    if law == "linear_los":
        u, x = [y_e, gamma_p, 0.01], []
    else:
        u, x = [y_e, gamma_p, 2.25], [0.02]
    assert blk.output(0.0, x, u)[0] == pytest.approx(ref.output(0.0, x, u)[0], abs=1e-14)
    if law != "linear_los":  # the update law reads the same look-ahead
        assert blk.dynamics(0.0, x, u)[0] == pytest.approx(ref.dynamics(0.0, x, u)[0], rel=1e-13)
    off = _capture_block(law, delta, far, 0.0)
    plain = _capture_block(law, delta, 381.0, 0.0)
    assert off.output(0.0, x, u)[0] == plain.output(0.0, x, u)[0]
    # far off the path, the capture look-ahead asks a gentler approach angle than the stiff one
    assert abs(blk.output(0.0, x, u)[0] - gamma_p) < abs(off.output(0.0, x, u)[0] - gamma_p)


@pytest.mark.parametrize("law", list(CAPTURE_KEYS))
@pytest.mark.parametrize("which, bad", [(1, 0.0), (1, -5.0), (2, -1e-3), (2, math.nan)])
def test_bad_capture_values_raise_naming_the_key(law, which, bad):
    key = CAPTURE_KEYS[law][which]
    with pytest.raises(ValueError, match=key):
        _capture_block(law, 20.0, *((bad, 0.0) if which == 1 else (381.0, bad)))


def test_capture_option_compiles_and_matches_python():
    """The option runs on the compiled backend as on the Python one (a straight path, ALOS with capture)."""
    from amsv_blocks.systems.run import run_scenario
    from amsv_blocks.systems.scenario import PAPER_SCENARIO
    import dataclasses

    sc = dataclasses.replace(PAPER_SCENARIO, hs_m=0.5, y_e0_m=60.0)
    p = {"Delta_alos": 40.0, "Delta_far_alos": 381.0, "k_alos": 1.0 / 1600.0}
    a = run_scenario("alos", sc, t_final=5.0, params=p, backend="numba")
    b = run_scenario("alos", sc, t_final=5.0, params=p, backend="python")
    np.testing.assert_allclose(a["psi_d"], b["psi_d"], rtol=0, atol=1e-9)
    plain = run_scenario("alos", sc, t_final=5.0, params={"Delta_alos": 40.0}, backend="numba")
    assert not np.allclose(a["psi_d"], plain["psi_d"])  # the option changes the command
