"""Wave-band transfer functions of a toy yaw loop whose closed loop is known in closed form."""

import math

import control as ct
import numpy as np
import pytest

from amsv_blocks import wave_band as wb
from amsv_blocks.waves import fit_wave_filter, pierson_moskowitz_spectrum, pm_peak_frequency

M33, D33, KP, KD = 4.45e9, 3.85e8, 2.0e9, 6.0e9  # a yaw loop with a PD law
GAIN_YAW = 2.8e6  # N m per metre of the shaping filter (waves.DEFAULT_PARAMS)
HS = 3.8


def _toy_loop():
    """w[2] -> shaping filter -> tau_w[2] -> ship <- tau_r = -(KP psi + KD r); also d, a direct load input."""
    w0, lam, K_w, _ = fit_wave_filter(HS)
    shaping = ct.ss(
        [[0.0, 1.0], [-w0 * w0, -2 * lam * w0]], [[0.0], [K_w]], [[0.0, GAIN_YAW]], 0.0,
        inputs=["w"], outputs=["tau_w"], name="waves",
    )
    ship = ct.ss(
        [[0.0, 1.0], [0.0, -D33 / M33]], [[0.0, 0.0], [1.0 / M33, 1.0 / M33]], np.eye(2), 0.0,
        inputs=["tau_r", "tau_d"], outputs=["psi", "r"], name="ship",
    )
    law = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[-KP, -KD]], inputs=["psi", "r"], outputs=["tau_r"], name="law")
    add = ct.summing_junction(inputs=["a", "b"], output="tau_d", name="sum")
    return ct.interconnect(
        [shaping, ship, law, add],
        connections=[
            ["ship.tau_r", "law.tau_r"],
            ["law.psi", "ship.psi"],
            ["law.r", "ship.r"],
            ["sum.a", "waves.tau_w"],
            ["ship.tau_d", "sum.tau_d"],
        ],
        inplist=["waves.w", "sum.b"],
        inputs=["w[2]", "d[2]"],
        outlist=["law.tau_r", "waves.tau_w", "ship.psi"],
        outputs=["tau_r", "tau_w[2]", "psi"],
    )


def _analytic(omega):
    s = 1j * np.asarray(omega)
    return -(KP + KD * s) / (M33 * s * s + (D33 + KD) * s + KP)


def test_direct_input_and_ratio_give_the_closed_loop_transfer():
    lin = _toy_loop()
    omega = np.geomspace(0.01, 10.0, 50)
    direct = wb.disturbance_response(lin, omega, "tau_r", "d[2]", None)
    ratio = wb.disturbance_response(lin, omega, "tau_r", "tau_w[2]", "w[2]")
    np.testing.assert_allclose(direct, _analytic(omega), rtol=1e-9)
    np.testing.assert_allclose(ratio, _analytic(omega), rtol=1e-7)


def test_wave_band_gains_at_the_peak_and_weighted_by_the_spectrum():
    lin = _toy_loop()
    g = wb.wave_band_gains(lin, hs=HS, channels={"yaw": ("tau_w[2]", "w[2]")})
    w0 = pm_peak_frequency(HS)
    assert g["omega0_rad_s"] == pytest.approx(w0)
    assert g["yaw"]["gain_at_peak"] == pytest.approx(abs(_analytic(w0)), rel=1e-7)
    # an independent quadrature on a finer grid
    w = np.linspace(2 * math.pi * 0.05, 2 * math.pi * 0.3, 20001)
    T2, S = np.abs(_analytic(w)) ** 2, pierson_moskowitz_spectrum(w, HS)
    assert g["yaw"]["gain_pm_rms"] == pytest.approx(math.sqrt(np.sum(T2 * S) / np.sum(S)), rel=1e-4)
    assert g["yaw"]["gain_max_band"] == pytest.approx(np.max(np.abs(_analytic(w))), rel=1e-3)
    assert g["yaw"]["units"] == "tau_r per N m"


def test_noise_variance_matches_the_lyapunov_equation():
    # var(psi) for unit white noise at w[2]: C P C^T with A P + P A^T + B B^T = 0, 2x the
    # one-sided integral convention (two-sided PSD 1 -> var = (1/pi) int_0^inf |G|^2).
    lin = _toy_loop()
    sub = ct.ss(lin.A, lin.B[:, [lin.input_labels.index("w[2]")]], lin.C[[lin.output_labels.index("psi")], :], 0.0)
    P = ct.lyap(sub.A, sub.B @ sub.B.T)
    want = float((sub.C @ P @ sub.C.T)[0, 0])
    got = wb.noise_output_variance(lin, "psi", ["w[2]"], omega=np.geomspace(1e-4, 1e2, 40000))
    assert got == pytest.approx(want, rel=1e-3)
    whole = wb.noise_output_variance(lin, "tau_r", ["w[2]"])
    in_band = wb.noise_output_variance(lin, "tau_r", ["w[2]"], band=(0.3, 1.9))
    assert 0.0 < in_band < whole


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda lin: wb.disturbance_response(lin, [1.0], "tau_x", "d[2]", None), "tau_x"),
        (lambda lin: wb.disturbance_response(lin, [1.0], "tau_r", "tau_w[1]", None), "tau_w"),
        (lambda lin: wb.disturbance_response(lin, [0.0], "tau_r", "d[2]", None), "omega"),
        (lambda lin: wb.wave_band_gains(lin, hs=0.0), "hs"),
        (lambda lin: wb.wave_band_gains(lin, band_hz=(0.3, 0.05)), "band"),
        (lambda lin: wb.noise_output_variance(lin, "tau_r", ["w[2]"], band=(1.0, 0.5)), "band"),
    ],
)
def test_bad_arguments_raise_naming_them(call, match):
    with pytest.raises(ValueError, match=match):
        call(_toy_loop())
