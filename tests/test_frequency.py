"""Margins of the linearised interconnection against hand-built control.ss loops; DF and RMS helpers."""

import math

import control as ct
import numpy as np
import pytest
from scipy.special import gamma as Gamma

from amsv_blocks.utils import sig
from amsv_blocks.analysis import frequency as fq

# Switching terms off (no slope) and wide surrogates, so the forward
# difference of linearize is exact to ~1e-9: the comparison then tests the
# wiring, the loop opening and the hand derivation, not the step size.
PARAMS = {"k3": 1e-30, "k5": 1e-30, "eps_tsm": 0.1}
WIDTHS = {"eps_fgo": 0.1, "eps_surge": 0.1, "eps_heading": 0.1}


@pytest.fixture(scope="module")
def inner():
    return fq.inner_margins(drift=False, params=PARAMS, smoothing=WIDTHS)


@pytest.mark.parametrize("axis", ["heading", "surge"])
def test_linearised_loop_matches_hand_built_ss(inner, axis):
    build = fq.hand_built_yaw_loop if axis == "heading" else fq.hand_built_surge_loop
    L_hand = build(u0=3.0, params=PARAMS, smoothing=WIDTHS)
    L_lin = inner[f"L_{axis}"]
    w = np.logspace(-3, 2.5, 23)
    np.testing.assert_allclose(L_lin(1j * w).ravel(), L_hand(1j * w).ravel(), rtol=1e-5)
    m_lin, m_hand = fq.margins(L_lin), fq.margins(L_hand)
    for key in ("gm_db", "pm_deg", "wg", "wc"):
        assert m_lin[key] == pytest.approx(m_hand[key], rel=1e-6)
    gm, pm, wg, wc = ct.margin(L_hand)
    assert 20 * math.log10(gm) == pytest.approx(m_hand["gm_db"], rel=1e-4)
    assert pm == pytest.approx(m_hand["pm_deg"], rel=1e-4)


def test_inner_loop_closed_is_stable(inner):
    for axis in ("heading", "surge"):
        L = inner[f"L_{axis}"]
        cl = ct.feedback(L, 1)
        assert np.max(np.real(cl.poles())) < 1e-6  # x, y and psi-free states give 0s at most


def test_margins_of_a_known_loop():
    # L = 2 / (s (s + 1)): |L| = 1 at w^2 (w^2 + 1) = 4, PM = 180 - 90 - atan(w).
    L = ct.tf([2.0], [1.0, 1.0, 0.0])
    m = fq.margins(L)
    wc = math.sqrt((-1 + math.sqrt(17)) / 2)
    assert m["wc"] == pytest.approx(wc, rel=1e-4)
    assert m["pm_deg"] == pytest.approx(90 - math.degrees(math.atan(wc)), rel=1e-4)
    assert m["gm_db"] == math.inf


@pytest.mark.parametrize("a", [0.45, 0.9])
def test_describing_function_of_sig_matches_closed_form(a):
    # N(A) = (4 / pi) A^(a-1) int_0^{pi/2} sin^(a+1) = (2 / sqrt(pi)) A^(a-1) Gamma(a/2 + 1) / Gamma(a/2 + 3/2)
    for A in (1e-3, 0.3, 5.0):
        ref = 2 / math.sqrt(math.pi) * A ** (a - 1) * Gamma(a / 2 + 1) / Gamma(a / 2 + 1.5)
        df = complex(np.ravel(ct.describing_function(lambda x: sig(x, a), A))[0])
        assert df.real == pytest.approx(ref, rel=1e-3) and abs(df.imag) < 1e-6 * abs(df)
    bw, g, _T = fq.eso_bandwidth(1.0, 3.0, 20.0, 400.0, 0.9)
    assert g == pytest.approx(2 / math.sqrt(math.pi) * Gamma(0.9 / 2 + 1) / Gamma(0.9 / 2 + 1.5), rel=1e-3)
    assert bw > 10 * 1.5  # far above the wave band


def test_predicted_rms_of_a_first_order_filter():
    # var = (1/pi) int_0^inf 1/(1 + w^2) dw = 1/2 for unit two-sided PSD.
    G = ct.ss([[-1.0]], [[1.0]], [[1.0]], 0.0)
    assert fq.predicted_ye_rms([G], channels=(0,), omega=np.logspace(-5, 5, 200001)) == pytest.approx(math.sqrt(0.5), rel=1e-3)


def test_margins_agree_with_stability_margins_of_a_transfer_function():
    # L = 10 / ((s + 1)(s + 2)(s + 3)): finite gain margin (6 at w = sqrt(11)) and phase margin.
    L = ct.tf([10.0], np.polymul([1.0, 1.0], np.polymul([1.0, 2.0], [1.0, 3.0])))
    gm, pm, _sm, wpc, wgc, _ = ct.stability_margins(L)
    m = fq.margins(L)
    assert gm == pytest.approx(6.0, rel=1e-9) and wpc == pytest.approx(math.sqrt(11.0), rel=1e-9)
    assert m["gm_db"] == pytest.approx(20 * math.log10(gm), rel=1e-4)
    assert m["pm_deg"] == pytest.approx(pm, rel=1e-4)
    assert m["wg"] == pytest.approx(wpc, rel=1e-4) and m["wc"] == pytest.approx(wgc, rel=1e-4)
    assert m["delay_margin_s"] == pytest.approx(math.radians(pm) / wgc, rel=1e-4)
