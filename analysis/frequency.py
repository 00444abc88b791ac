"""Frequency response of the linearised loops: margins, wave sensitivity, ESO band.

* Heading and surge loops: each closed loop is opened at the yaw moment
  (``vessel.tau_r``) or the surge force (``vessel.tau_u``) with
  :func:`analysis.linearise.open_at`; the FGO keeps seeing the commanded
  force (it belongs to the controller side). ``L(s) = -G_{d -> tau_c}`` in
  the negative-feedback convention. The inner loop alone (vessel + FGO +
  surge + heading, ``psi_d`` held) gives the controller's own margins; the
  full loops add the guidance around it.
* A hand-built ``control.ss`` of the inner yaw and surge loops
  (:func:`hand_built_yaw_loop`, :func:`hand_built_surge_loop`), from the
  equations of (5), (45)-(46), (48)-(50) with the local slopes of the
  surrogate, cross-checks the margins of the linearised interconnection.
* Sensitivity of the cross-track error to the wave loads: the loops with a
  disturbance added at ``vessel.tau_d[1]`` (sway force) and
  ``vessel.tau_d[2]`` (yaw moment), ``|y_e / tau|`` over the
  Pierson-Moskowitz band (peak ``pm_peak_frequency(3.8) = 0.64 rad/s``),
  and the variance of ``y_e`` the linear model predicts from the
  first-order wave filters against a simulated run.
* The ESO's bandwidth: ``beta_hat / beta = U lambda2 g / (s^2 + lambda1 g s
  + U lambda2 g)`` with ``g`` the describing-function gain of
  ``sig^rho1`` at the error amplitude (``control.describing_function``).

Margins are read from the frequency response on a dense logarithmic grid
(``control.stability_margins`` of an FRD); the hand-built systems are small
enough for ``control.margin`` on their transfer functions too.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import control as ct
import numpy as np

from amsv_blocks.utils import sig
from amsv_blocks.vessel import SUPPLY_VESSEL
from amsv_blocks.waves import pierson_moskowitz_spectrum, pm_peak_frequency

from . import linearise as lz

__all__ = [
    "OMEGA",
    "margins",
    "inner_margins",
    "loop_margins",
    "hand_built_yaw_loop",
    "hand_built_surge_loop",
    "wave_sensitivity",
    "predicted_ye_rms",
    "eso_bandwidth",
    "critical_width",
    "limit_cycle",
    "run_frequency",
]

#: Frequency grid of the margins and plots (rad/s).
OMEGA = np.logspace(-5, 3, 4000)

#: Scales of the loop-opening inputs (see ``linearise.open_at``).
SCALE = {"vessel.tau_r": 1e6, "vessel.tau_u": 1e4, "vessel.tau_d[1]": 1e4, "vessel.tau_d[2]": 1e6}


def margins(L, omega=OMEGA):
    """Gain margin (dB), phase margin (deg) and their frequencies from ``L(j omega)``.

    Returns
    -------
    dict
        ``gm_db`` (``inf`` without a phase crossover; negative when the
        loop is conditionally stable and the margin is a gain *reduction*),
        ``pm_deg``, ``wg`` (phase-crossover), ``wc`` (gain-crossover), in
        rad/s, and ``delay_margin_s = PM / wc``, the pure delay the loop
        tolerates at the actuator.
    """
    frd = ct.frd(L, omega)
    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(frd)
    gm_db = 20.0 * math.log10(gm) if np.isfinite(gm) and gm > 0 else math.inf
    dm = math.radians(pm) / wgc if np.isfinite(pm) and wgc > 0 else math.inf
    return {"gm_db": float(gm_db), "pm_deg": float(pm), "wg": float(wpc), "wc": float(wgc), "delay_margin_s": float(dm)}


def _slope(width, a):
    """Slope at 0 of the surrogate ``x (x^2 + w^2)^((a-1)/2)``: ``w^(a - 1)``."""
    return width ** (a - 1.0)


def inner_margins(drift=True, params=None, widths=None):
    """Margins of the inner heading and surge loops (straight line, surrogate on)."""
    with lz.surrogate(widths):
        sys = lz.inner_loop(params)
        op = lz.trim_inner(sys, drift=drift, params=params)
        Lr = lz.loop_transfer(sys, op, "vessel.tau_r", "tau_r", SCALE["vessel.tau_r"])
        Lu = lz.loop_transfer(sys, op, "vessel.tau_u", "tau_u", SCALE["vessel.tau_u"])
    return {"heading": margins(Lr), "surge": margins(Lu), "L_heading": Lr, "L_surge": Lu, "op": op}


def loop_margins(sys, op):
    """Heading and surge margins of a full closed loop at its operating point."""
    Lr = lz.loop_transfer(sys, op, "vessel.tau_r", "tau_r", SCALE["vessel.tau_r"])
    Lu = lz.loop_transfer(sys, op, "vessel.tau_u", "tau_u", SCALE["vessel.tau_u"])
    return {"heading": margins(Lr), "surge": margins(Lu), "L_heading": Lr, "L_surge": Lu}


def _inner_defaults(params=None):
    from amsv_blocks import fgo, heading, surge

    p = {**fgo.DEFAULT_PARAMS, **surge.DEFAULT_PARAMS, **heading.DEFAULT_PARAMS}
    if params:
        p.update(params)
    return p


def hand_built_yaw_loop(u0=3.0, params=None, widths=None):
    """The inner yaw loop as ``control.ss`` from the equations (no drift, ``beta_hat = 0``).

    States ``psi, v, r, rh, I3``; input the applied yaw moment ``tau`` (N m);
    output the commanded moment ``tau_c``; returns ``L = -tau_c / tau``.
    With ``v = r = 0``, ``beta_hat = 0`` and the nominal model equal to the
    plant, linearising (5), (45)-(46) and (49)-(50) gives::

        psi' = r
        v'   = -(m11 u0 / m22) r - (d22 / m22) v
        r'   = ((m11 - m22) u0 v - d33 r + tau) / m33
        rh'  = -c1 r - k4 g6 (r + c1 psi)            (tau_c substituted)
        I3'  = g4 (r - rh)
        tau_c = d33 r - m33 c1 r - m33 k4 g6 (r + c1 psi) - m33 (lambda5 g4 (r - rh) + lambda6 I3)

    with ``c1 = a + b l1`` (``l1`` the slope of the bounded TSM term at 0),
    ``g4``, ``g6`` the surrogate slopes of ``sig^rho4``, ``sig^rho6``; the
    switching term ``k5 sgn`` has no slope (see ``linearise``).
    """
    p = _inner_defaults(params)
    w = dict(lz.DEFAULT_WIDTHS if widths is None else widths)
    V = SUPPLY_VESSEL
    m11, m22, m33, d22, d33 = V["m11"], V["m22"], V["m33"], V["d22"], V["d33"]
    alpha = p["p1"] / p["q1"]
    l1 = (2.0 - alpha) * p["eps_tsm"] ** (alpha - 1.0)
    c1 = p["a_tsm"] + p["b_tsm"] * l1
    g4, g6 = _slope(w["fgo"], p["rho4"]), _slope(w["heading"], p["rho6"])
    k4, l5, l6 = p["k4"], p["lambda5"], p["lambda6"]
    A = np.array([
        [0.0, 0.0, 1.0, 0.0, 0.0],
        [0.0, -d22 / m22, -m11 * u0 / m22, 0.0, 0.0],
        [0.0, (m11 - m22) * u0 / m33, -d33 / m33, 0.0, 0.0],
        [-k4 * g6 * c1, 0.0, -c1 - k4 * g6, 0.0, 0.0],
        [0.0, 0.0, g4, -g4, 0.0],
    ])  # fmt: skip
    B = np.array([[0.0], [0.0], [1.0 / m33], [0.0], [0.0]])
    C = np.array([[-m33 * k4 * g6 * c1, 0.0, d33 - m33 * c1 - m33 * k4 * g6 - m33 * l5 * g4, m33 * l5 * g4, -m33 * l6]])
    G = ct.ss(A, B, C, [[0.0]], states=["psi", "v", "r", "rh", "I3"], inputs=["tau"], outputs=["tau_c"])
    return -G


def hand_built_surge_loop(u0=3.0, params=None, widths=None):
    """The inner surge loop as ``control.ss`` (no drift, ``beta_hat = 0``, ``r = 0``).

    States ``u, uh, I1``; ``L = -tau_c / tau``::

        u'   = (-d11 u + tau) / m11
        uh'  = -k2 g5 u                                (tau_c substituted)
        I1'  = g3 (u - uh)
        tau_c = d11 u - m11 k2 g5 u - m11 (lambda3 g3 (u - uh) + lambda4 I1)
    """
    p = _inner_defaults(params)
    w = dict(lz.DEFAULT_WIDTHS if widths is None else widths)
    m11, d11 = SUPPLY_VESSEL["m11"], SUPPLY_VESSEL["d11"]
    g3, g5 = _slope(w["fgo"], p["rho3"]), _slope(w["surge"], p["rho5"])
    k2, l3, l4 = p["k2"], p["lambda3"], p["lambda4"]
    A = np.array([[-d11 / m11, 0.0, 0.0], [-k2 * g5, 0.0, 0.0], [g3, -g3, 0.0]])
    B = np.array([[1.0 / m11], [0.0], [0.0]])
    C = np.array([[d11 - m11 * k2 * g5 - m11 * l3 * g3, m11 * l3 * g3, -m11 * l4]])
    G = ct.ss(A, B, C, [[0.0]], states=["u", "uh", "I1"], inputs=["tau"], outputs=["tau_c"])
    return -G


def wave_sensitivity(sys, op, omega=OMEGA):
    """``|y_e / tau_d[1]|`` (m/N) and ``|y_e / tau_d[2]|`` (m/(N m)) of a closed loop, and ``y_e`` per unit noise.

    Returns
    -------
    dict
        ``sway`` and ``yaw``: magnitude arrays over ``omega``; ``noise``:
        the linearised ``w[i] -> y_e`` systems (``i = 0..5``).
    """
    out = {}
    for key, dest in (("sway", "vessel.tau_d[1]"), ("yaw", "vessel.tau_d[2]")):
        opened = lz.open_at(sys, dest, scale=SCALE[dest], cut=False)
        oop = lz.opened_op(opened, op)
        lin = ct.linearize(opened, oop["x"], oop["u"], copy_names=True)
        k_in, k_out = lin.input_labels.index("brk_d"), lin.output_labels.index("y_e")
        G = ct.ss(lin.A, lin.B[:, [k_in]], lin.C[[k_out], :], lin.D[[k_out]][:, [k_in]]) * (1.0 / SCALE[dest])
        out[key] = np.abs(G(1j * omega)).ravel()
    lin = ct.linearize(sys, op["x"], op["u"], copy_names=True)
    k_out = lin.output_labels.index("y_e")
    out["noise"] = [ct.ss(lin.A, lin.B[:, [lin.input_labels.index(f"w[{i}]")]], lin.C[[k_out], :], 0.0) for i in range(6)]
    return out


def predicted_ye_rms(noise_systems, channels=(0, 1, 2), omega=None):
    """RMS of ``y_e`` the linear loop predicts for unit-intensity white noise (m).

    ``var = (1/pi) int_0^inf sum_i |G_i(j omega)|^2 d omega`` (two-sided
    PSD 1, ``amsv_blocks.waves.white_noise``); the first-order wave
    channels by default (the drift channels 3..5 are slow and their
    variance needs a run much longer than their 200 s correlation time).
    """
    omega = np.logspace(-4, 2, 20000) if omega is None else omega
    S = sum(np.abs(noise_systems[i](1j * omega)).ravel() ** 2 for i in channels)
    return float(math.sqrt(np.trapezoid(S, omega) / math.pi))


def eso_bandwidth(amplitude, speed=3.0, lambda1=20.0, lambda2=400.0, rho1=0.9):
    """-3 dB bandwidth (rad/s) of ``beta_hat / beta`` at an error amplitude (m).

    The gain of ``sig^rho1`` is its describing function at ``amplitude``
    (``control.describing_function``).
    """
    g = float(np.real(np.ravel(ct.describing_function(lambda x: sig(x, rho1), amplitude))[0]))
    T = ct.tf([speed * lambda2 * g], [1.0, lambda1 * g, speed * lambda2 * g])
    return float(ct.bandwidth(T)), g, T


def critical_width(guidance="ft-eso-los", lo=1e-3, hi=1.0, iters=12):
    """Surrogate-width factor at which the straight-line loop loses stability (bisection).

    Returns ``(factor, max_real_eig at lo, at hi)``; ``None`` when the sign
    does not change on ``[lo, hi]``.
    """

    def mre(fac):
        with lz.surrogate(scale=fac):
            sys = lz.build_analysis_loop(guidance, lz.straight_path())
            op = lz.trim_loop(sys, guidance, "straight")
            return lz.loop_eigenvalues(lz.linearise_loop(sys, op), op)["max_real_eig"]

    a, b = mre(lo), mre(hi)
    if a * b > 0:
        return None, a, b
    x0, x1 = lo, hi
    for _ in range(iters):
        mid = math.sqrt(x0 * x1)
        if (mre(mid) > 0) == (a > 0):
            x0 = mid
        else:
            x1 = mid
    return math.sqrt(x0 * x1), a, b


def limit_cycle(guidance="ft-eso-los", t_final=600.0, dt=0.05):
    """The exact loop (no surrogate) without waves, from its trim point: the oscillation it settles into.

    Returns the ``y_e`` and heading half-amplitudes over the second half
    of the run and the period (mean spacing of upward zero crossings).
    """
    from amsv_blocks.simulate import simulate

    sys = lz.build_analysis_loop(guidance, lz.straight_path())
    op = lz.trim_loop(sys, guidance, "straight")
    T = np.arange(0.0, t_final + 0.5 * dt, dt)
    U = np.repeat(op["u"][:, None], T.size, axis=1)
    resp = simulate(sys, T, U, op["x"])
    late = T > 0.5 * t_final
    ye = np.asarray(resp.outputs["y_e"])[late]
    psi = np.asarray(resp.outputs["psi"])[late]
    y = ye - ye.mean()
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    period = float(np.diff(T[late][up]).mean()) if up.size > 2 else math.inf
    return {"lc_ye_amplitude_m": float(0.5 * np.ptp(ye)), "lc_psi_amplitude_deg": float(np.degrees(0.5 * np.ptp(psi))),
            "lc_period_s": period, "lc_trim_residual": op["residual"]}  # fmt: skip


def _simulated_ye_std(sys, op, t_final, seed=3, dt=0.05):
    """Std of ``y_e`` over the second half of a run from the trim point in waves."""
    from amsv_blocks.simulate import simulate
    from amsv_blocks.waves import white_noise

    T = np.arange(0.0, t_final + 0.5 * dt, dt)
    U = np.zeros((sys.ninputs, T.size))
    U[sys.input_labels.index("u_ref")] = op["u"][sys.input_labels.index("u_ref")]
    w = white_noise(T, 6, seed)
    w[3:] = 0.0  # first-order waves only, as in the prediction
    for i in range(6):
        U[sys.input_labels.index(f"w[{i}]")] = w[i]
    resp = simulate(sys, T, U, op["x"])
    ye = np.asarray(resp.outputs["y_e"])
    return float(np.std(ye[T > 0.5 * t_final]))


def run_frequency(out_dir, loops, quick=False):
    """Margins, Bode plots, wave sensitivity and ESO bandwidth; writes the figures.

    Parameters
    ----------
    out_dir : path
    loops : dict
        ``guidance -> {"straight": (sys, op, lin), ...}`` from
        ``linearise.run_linearise``.
    quick : bool
        Shorter verification runs.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files, data = [], {}
    inner = inner_margins()
    inner0 = inner_margins(drift=False)
    hb_r, hb_u = hand_built_yaw_loop(), hand_built_surge_loop()
    data["inner"] = {"heading": inner["heading"], "surge": inner["surge"]}
    data["inner_no_drift"] = {"heading": inner0["heading"], "surge": inner0["surge"]}
    data["hand_built"] = {"heading": margins(hb_r), "surge": margins(hb_u)}
    gm, pm, *_ = ct.margin(hb_r)
    data["hand_built"]["heading_ct_margin"] = {"gm": float(gm), "pm_deg": float(pm)}

    wp = pm_peak_frequency(3.8)
    band = np.linspace(0.05, 4.0, 4000)
    S = pierson_moskowitz_spectrum(band, 3.8)
    inband = band[S > 0.05 * S.max()]
    w_lo, w_hi = float(inband.min()), float(inband.max())
    data["pm"] = {"peak": wp, "band_5pct": [w_lo, w_hi]}

    # Table 3's plant inertia change, controllers on the nominal model.
    data["mass_scale"] = {}
    for ms in (5.0 / 6.0, 1.0, 7.0 / 6.0):
        mi = inner_margins(params={"mass_scale": ms})
        with lz.surrogate():
            sysm = lz.build_analysis_loop("ft-eso-los", lz.straight_path(), {"mass_scale": ms})
            opm = lz.trim_loop(sysm, "ft-eso-los", "straight")
            mre = lz.loop_eigenvalues(lz.linearise_loop(sysm, opm), opm)["max_real_eig"]
        data["mass_scale"][f"{ms:.4f}"] = {"heading": mi["heading"], "surge": mi["surge"], "ft_max_real_eig": mre}
    Ls = {"inner": (inner["L_heading"], inner["L_surge"])}
    sens = {}
    with lz.surrogate():
        for g, kinds in loops.items():
            sys, op, _lin = kinds["straight"]
            m = loop_margins(sys, op)
            Ls[g] = (m["L_heading"], m["L_surge"])
            ws = wave_sensitivity(sys, op)
            at = lambda arr, w0: float(np.interp(w0, OMEGA, arr))  # noqa: E731
            pred = predicted_ye_rms(ws["noise"])
            sens[g] = ws
            data[g] = {
                "heading_gm_db": m["heading"]["gm_db"], "heading_pm_deg": m["heading"]["pm_deg"],
                "heading_wc": m["heading"]["wc"], "heading_delay_margin_s": m["heading"]["delay_margin_s"],
                "surge_delay_margin_s": m["surge"]["delay_margin_s"], "surge_gm_db": m["surge"]["gm_db"],
                "surge_pm_deg": m["surge"]["pm_deg"], "surge_wc": m["surge"]["wc"],
                "ye_per_sway_force_at_peak": at(ws["sway"], wp), "ye_per_yaw_moment_at_peak": at(ws["yaw"], wp),
                "ye_per_sway_force_max_in_band": float(np.max(ws["sway"][(OMEGA >= w_lo) & (OMEGA <= w_hi)])),
                "ye_rms_first_order_waves_linear": pred,
            }  # fmt: skip
    # The linear prediction against a run of the same (surrogate) loop in waves.
    t_run = 300.0 if quick else 1200.0
    with lz.surrogate():
        for g, kinds in loops.items():
            sys, op, _lin = kinds["straight"]
            data[g]["ye_std_first_order_waves_simulated"] = _simulated_ye_std(sys, op, t_run)
            data[g]["ye_std_run_s"] = t_run

    amps = np.logspace(-6, 0, 13)
    bws = [eso_bandwidth(a) for a in amps]
    data["eso_bandwidth"] = {"amplitude_m": amps.tolist(), "df_gain": [b[1] for b in bws], "bandwidth": [b[0] for b in bws]}
    fac, lo_eig, hi_eig = critical_width() if not quick else (None, None, None)
    if fac is not None:
        w_los = lz.DEFAULT_WIDTHS["los"] * fac
        # Describing-function amplitude with the same gain as the surrogate slope at 0.
        target = _slope(w_los, 0.45)
        amp = np.logspace(-6, 1, 400)
        dfg = np.real(ct.describing_function(lambda x: sig(x, 0.45), amp))
        a_star = float(np.interp(-target, -dfg, amp))
        data["ft_critical"] = {"width_factor": fac, "los_width_m": w_los, "df_amplitude_m": a_star,
                               **limit_cycle("ft-eso-los", t_final=600.0)}  # fmt: skip

    # --- figures ------------------------------------------------------------
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True, constrained_layout=True)
    for name, (Lr, Lu) in Ls.items():
        for col, L in enumerate((Lr, Lu)):
            H = L(1j * OMEGA).ravel()
            axes[0, col].semilogx(OMEGA, 20 * np.log10(np.abs(H)), label=name)
            ph = np.degrees(np.unwrap(np.angle(H)))
            ph -= 360.0 * np.round((ph[-1] + 90.0) / 360.0)  # strictly proper: -90 deg at high frequency
            axes[1, col].semilogx(OMEGA, ph, label=name)
    for col, title in enumerate(("heading loop, opened at the yaw moment", "surge loop, opened at the surge force")):
        axes[0, col].set_title(title)
        axes[0, col].axhline(0, color="k", lw=0.6)
        axes[1, col].axhline(-180, color="k", lw=0.6)
        for r in (0, 1):
            axes[r, col].axvspan(w_lo, w_hi, color="tab:blue", alpha=0.08)
            axes[r, col].grid(True, which="both", alpha=0.3)
        axes[1, col].set_xlabel("omega (rad/s)")
    axes[0, 0].set_ylabel("|L| (dB)")
    axes[1, 0].set_ylabel("arg L (deg)")
    axes[0, 0].legend(fontsize=8)
    p1 = out / "bode_heading_surge.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)
    files.append(str(p1))

    fig, axes = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
    Sn = pierson_moskowitz_spectrum(OMEGA[(OMEGA > 0.05) & (OMEGA < 4)], 3.8)
    for g, ws in sens.items():
        axes[0].loglog(OMEGA, ws["sway"], label=g)
        axes[1].loglog(OMEGA, ws["yaw"], label=g)
    for ax, lab in zip(axes[:2], ("|y_e / tau_sway| (m/N)", "|y_e / tau_yaw| (m/(N m))")):
        ax.axvspan(w_lo, w_hi, color="tab:blue", alpha=0.1, label="PM band (5 % of peak)")
        ax.axvline(wp, color="tab:blue", lw=0.8)
        ax.set_xlabel("omega (rad/s)")
        ax.set_ylabel(lab)
        ax.set_xlim(1e-4, 1e2)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    for a, (bw, gdf, T) in zip(amps[::3], bws[::3]):
        axes[2].loglog(OMEGA, np.abs(T(1j * OMEGA)).ravel(), label=f"|e1| = {a:.0e} m: bw {bw:.0f} rad/s")
    ax2 = axes[2].twinx()
    ax2.plot(OMEGA[(OMEGA > 0.05) & (OMEGA < 4)], Sn / Sn.max(), color="tab:blue", lw=2, alpha=0.5)
    ax2.set_ylabel("PM spectrum / peak")
    axes[2].set_xlabel("omega (rad/s)")
    axes[2].set_ylabel("|beta_hat / beta|")
    axes[2].set_title("ESO (14), describing-function gain")
    axes[2].set_xlim(1e-2, 1e3)
    axes[2].legend(fontsize=7, loc="lower left")
    p2 = out / "wave_sensitivity_eso_band.png"
    fig.savefig(p2, dpi=110)
    plt.close(fig)
    files.append(str(p2))

    md = [
        "Margins (straight line, surrogate on; loop opened at the actuator, the FGO on the controller side):",
        "",
        "| loop | heading GM (dB) | heading PM (deg) | crossover (rad/s) | surge GM (dB) | surge PM (deg) | crossover (rad/s) |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = [("inner (controllers only)", data["inner"]["heading"], data["inner"]["surge"]),
            ("hand-built ss (no drift)", data["hand_built"]["heading"], data["hand_built"]["surge"]),
            ("inner, no drift", data["inner_no_drift"]["heading"], data["inner_no_drift"]["surge"])]  # fmt: skip
    for name, h, s in rows:
        md.append(f"| {name} | {h['gm_db']:.3g} | {h['pm_deg']:.4g} | {h['wc']:.3g} | {s['gm_db']:.3g} | {s['pm_deg']:.4g} | {s['wc']:.3g} |")
    for g in loops:
        d = data[g]
        md.append(f"| {g} | {d['heading_gm_db']:.3g} | {d['heading_pm_deg']:.4g} | {d['heading_wc']:.3g} | "
                  f"{d['surge_gm_db']:.3g} | {d['surge_pm_deg']:.4g} | {d['surge_wc']:.3g} |")  # fmt: skip
    md += ["", "Plant inertia x 5/6, 1, 7/6 (Table 3), controllers nominal: heading PM "
           + ", ".join(f"{v['heading']['pm_deg']:.1f}" for v in data["mass_scale"].values()) + " deg, GM "
           + ", ".join(f"{v['heading']['gm_db']:.1f}" for v in data["mass_scale"].values()) + " dB; surge PM "
           + ", ".join(f"{v['surge']['pm_deg']:.1f}" for v in data["mass_scale"].values()) + " deg; FT loop max Re eig "
           + ", ".join(f"{v['ft_max_real_eig']:.4f}" for v in data["mass_scale"].values()) + " 1/s."]  # fmt: skip
    md += ["", "Delay margins PM / wc (s): " + ", ".join(
        f"{g} heading {data[g]['heading_delay_margin_s']:.3g}, surge {data[g]['surge_delay_margin_s']:.3g}" for g in loops)
        + ": the controllers cancel the hull's inertia and close the loops at tens of rad/s, so a few tens of "
        "milliseconds of actuator lag use up the phase margin."]  # fmt: skip
    md += [
        "",
        f"Wave band: Pierson-Moskowitz peak {wp:.3f} rad/s, 5 % band [{w_lo:.2f}, {w_hi:.2f}] rad/s.",
        "",
        "| loop | y_e/tau_sway at peak (m/N) | y_e/tau_yaw at peak (m/N m) | y_e RMS, linear (m) | y_e std, simulated (m) |",
        "|---|---|---|---|---|",
    ]
    for g in loops:
        d = data[g]
        md.append(f"| {g} | {d['ye_per_sway_force_at_peak']:.3g} | {d['ye_per_yaw_moment_at_peak']:.3g} | "
                  f"{d['ye_rms_first_order_waves_linear']:.3g} | {d['ye_std_first_order_waves_simulated']:.3g} |")  # fmt: skip
    md += [
        "",
        "ESO bandwidth (beta_hat / beta, -3 dB) against the error amplitude |e1| (describing-function gain of sig^0.9): "
        + ", ".join(f"{a:.0e} m: {b:.0f} rad/s" for a, b in zip(amps[::3], data["eso_bandwidth"]["bandwidth"][::3]))
        + f"; the wave band ends at {w_hi:.2f} rad/s, so the ESO passes the wave-frequency sideslip into beta_hat "
        "(the command filter, omega_f = 0.5 rad/s, is what attenuates it).",
    ]
    if "ft_critical" in data:
        c = data["ft_critical"]
        md += ["", f"FT-ESO-LOS straight line: the linearisation loses stability below a surrogate-width factor of "
               f"{c['width_factor']:.3g} (LOS width {c['los_width_m']:.2g} m); the describing function of sig^0.45 has "
               f"that gain at a y_e amplitude of {c['df_amplitude_m']:.2g} m: the predicted size of the limit cycle "
               "the exact loop settles into without waves. Simulated (exact loop, no waves, from the trim point): "
               f"y_e oscillates with a half-amplitude of {c['lc_ye_amplitude_m']:.2g} m and a period of "
               f"{c['lc_period_s']:.3g} s ({2 * math.pi / c['lc_period_s']:.2f} rad/s, inside the wave band), "
               f"heading +-{c['lc_psi_amplitude_deg']:.2f} deg."]  # fmt: skip
    md += ["", f"![Bode]({p1.name})", "", f"![wave sensitivity and ESO band]({p2.name})"]
    return {"files": files, "data": data, "markdown": "\n".join(md)}


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.frequency", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    lin = lz.run_linearise(args.out, quick=True)
    print(run_frequency(args.out, lin["loops"], quick=args.quick)["markdown"])


if __name__ == "__main__":
    main()
