"""Report section: margins, Bode plots, wave sensitivity and the ESO's bandwidth.

Computed by ``amsv_blocks.analysis.frequency`` (margins of the inner and
full loops opened at the actuators, the hand-built loops, the wave
sensitivity of ``y_e`` and its linear RMS, the ESO bandwidth, the critical
smoothing width and the limit cycle of the exact loop); this module writes
the figures and the section. Gains are the scenario's.

``python -m amsv_blocks.analysis.studies.frequency --out results/ [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import control as ct
import numpy as np

from amsv_blocks.analysis.limit_cycle import critical_width, limit_cycle, simulated_ye_std
from amsv_blocks.analysis.frequency import (
    OMEGA,
    eso_bandwidth,
    hand_built_surge_loop,
    hand_built_yaw_loop,
    inner_margins,
    loop_margins,
    margins,
    predicted_ye_rms,
    wave_sensitivity,
)
from amsv_blocks.analysis.linearize import linearize_loop, loop_eigenvalues
from amsv_blocks.analysis.smoothing import smoothing_widths
from amsv_blocks.analysis.trim import operating_point, straight_path
from amsv_blocks.systems.batch import scenario_gains
from amsv_blocks.systems.loops import build_loop
from amsv_blocks.systems.scenario import PAPER_SCENARIO
from amsv_blocks.utils import sig
from amsv_blocks.waves import pierson_moskowitz_spectrum, pm_peak_frequency

__all__ = ["run_frequency", "main"]

#: Path point of the straight-line operating point (m), as in the linearisation section.
STRAIGHT_S_M = 1000.0


def _slope(width, a):
    return width ** (a - 1.0)


def run_frequency(out_dir, loops, quick=False, scenario=None):
    """Margins, Bode plots, wave sensitivity and ESO bandwidth; writes the figures.

    Parameters
    ----------
    out_dir : path
    loops : dict
        ``guidance -> {"straight": (sys, op, lin), ...}`` from
        ``linearise.run_linearise``.
    quick : bool
        Shorter verification runs.
    scenario : Scenario, optional
        The scenario (default ``PAPER_SCENARIO``).

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown`` (the report section) and, where measured, ``timings``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sc = PAPER_SCENARIO if scenario is None else scenario
    gains = scenario_gains(sc)
    u_c = sc.u_cruise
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

    wp = pm_peak_frequency(sc.hs_m)
    band = np.linspace(0.05, 4.0, 4000)
    S = pierson_moskowitz_spectrum(band, sc.hs_m)
    inband = band[S > 0.05 * S.max()]
    w_lo, w_hi = float(inband.min()), float(inband.max())
    data["pm"] = {"peak": wp, "band_5pct": [w_lo, w_hi]}

    # Table 3's plant inertia change, controllers on the nominal model.
    data["mass_scale"] = {}
    for ms in (5.0 / 6.0, 1.0, 7.0 / 6.0):
        mi = inner_margins(params={"mass_scale": ms})
        line = straight_path()
        sysm = build_loop("ft-eso-los", line, {**sc.block_params("ft-eso-los"), "mass_scale": ms})
        opm = operating_point(sysm, line, STRAIGHT_S_M, u_c)
        mre = loop_eigenvalues(linearize_loop(sysm, opm), opm)["max_real_eig"]
        data["mass_scale"][f"{ms:.4f}"] = {"heading": mi["heading"], "surge": mi["surge"], "ft_max_real_eig": mre}
    Ls = {"inner": (inner["L_heading"], inner["L_surge"])}
    sens = {}
    if True:  # the loops' operating points carry their smoothing parameters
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
    # The linear prediction against a run of the same (smoothed) loop in waves.
    t_run = 300.0 if quick else 1200.0
    for g, kinds in loops.items():
        sys, op, _lin = kinds["straight"]
        data[g]["ye_std_first_order_waves_simulated"] = simulated_ye_std(sys, op, t_run)
        data[g]["ye_std_run_s"] = t_run

    amps = np.logspace(-6, 0, 13)
    bws = [eso_bandwidth(a, u_c, gains["lambda1"], gains["lambda2"], gains["rho1"]) for a in amps]
    data["eso_bandwidth"] = {"amplitude_m": amps.tolist(), "df_gain": [b[1] for b in bws], "bandwidth": [b[0] for b in bws]}
    line = straight_path()
    ft = build_loop("ft-eso-los", line, sc.block_params("ft-eso-los"))
    fac, lo_eig, hi_eig = critical_width(ft, line, STRAIGHT_S_M, u_c) if not quick else (None, None, None)
    if fac is not None:
        w_los = smoothing_widths(ft)["eps_los"] * fac
        rho2 = gains["rho2"]
        # Describing-function amplitude with the same gain as the smoothed slope at 0.
        target = _slope(w_los, rho2)
        amp = np.logspace(-6, 1, 400)
        dfg = np.real(ct.describing_function(lambda x: sig(x, rho2), amp))
        a_star = float(np.interp(-target, -dfg, amp))
        data["ft_critical"] = {"width_factor": fac, "los_width_m": w_los, "df_amplitude_m": a_star,
                               **limit_cycle(ft, line, STRAIGHT_S_M, u_c, t_final=600.0)}  # fmt: skip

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
    Sn = pierson_moskowitz_spectrum(OMEGA[(OMEGA > 0.05) & (OMEGA < 4)], sc.hs_m)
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
        "Margins (straight line, smoothed terms; loop opened at the actuator, the FGO on the controller side):",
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
        "ESO bandwidth (beta_hat / beta, -3 dB) against the error amplitude |e1| (describing-function gain of sig^" + f"{gains['rho1']:g}): "
        + ", ".join(f"{a:.0e} m: {b:.0f} rad/s" for a, b in zip(amps[::3], data["eso_bandwidth"]["bandwidth"][::3]))
        + f"; the wave band ends at {w_hi:.2f} rad/s, so the ESO passes the wave-frequency sideslip into beta_hat "
        f"(the command filter, omega_f = {gains['omega_f']:g} rad/s, is what attenuates it).",
    ]
    if "ft_critical" in data:
        c = data["ft_critical"]
        md += ["", f"FT-ESO-LOS straight line: the linearisation loses stability below a smoothing-width factor of "
               f"{c['width_factor']:.3g} (LOS width {c['los_width_m']:.2g} m); the describing function of sig^{gains['rho2']:g} has "
               f"that gain at a y_e amplitude of {c['df_amplitude_m']:.2g} m: the predicted size of the limit cycle "
               "the exact loop settles into without waves. Simulated (exact loop, no waves, from the trim point): "
               f"y_e oscillates with a half-amplitude of {c['lc_ye_amplitude_m']:.2g} m and a period of "
               f"{c['lc_period_s']:.3g} s ({2 * math.pi / c['lc_period_s']:.2f} rad/s, inside the wave band), "
               f"heading +-{c['lc_psi_amplitude_deg']:.2f} deg."]  # fmt: skip
    md += ["", f"![Bode]({p1.name})", "", f"![wave sensitivity and ESO band]({p2.name})"]
    return {"files": files, "data": data, "markdown": "\n".join(md)}


def main(argv=None):
    """Command line: ``--out DIR [--quick]`` (the linearisation section's loops first).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.studies.frequency", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    from amsv_blocks.systems.loops import GUIDANCE_LAWS

    line, loops = straight_path(), {}
    for g in GUIDANCE_LAWS:
        sys = build_loop(g, line, PAPER_SCENARIO.block_params(g))
        op = operating_point(sys, line, STRAIGHT_S_M, PAPER_SCENARIO.u_cruise)
        loops[g] = {"straight": (sys, op, linearize_loop(sys, op))}
    print(run_frequency(args.out, loops, quick=args.quick)["markdown"])


if __name__ == "__main__":
    main()
