"""The wave interference (the paper's Figure 3) and the wave block's numbers.

Writes ``wave_figure.png`` (the Pierson-Moskowitz spectrum at H1/3 = 3.8 m
against the fitted shaping filter ``|H(j omega)|^2``; a wave elevation
record; the wave + drift loads of ``wave_block`` on the three axes; Welch's
estimate of the simulated sway load against the filter) and
``wave_figure.json`` (the spectrum checks, the fit, RMS loads and the
resulting motion of the supply vessel).

Run ``python -m amsv_blocks.analysis.studies.wave_figure --out results/``.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import control as ct
import numpy as np
from scipy import signal

from amsv_blocks.simulate import simulate
from amsv_blocks.vessel import DEFAULT_PARAMS as VESSEL
from amsv_blocks.waves import (
    AXES,
    DEFAULT_PARAMS,
    G,
    fit_wave_filter,
    pierson_moskowitz_spectrum,
    pm_peak_frequency,
    wave_block,
    wave_elevation,
    wave_filter_response,
    white_noise,
)
from amsv_blocks.analysis.open_loop import open_loop_system

__all__ = ["spectrum_checks", "decoupled_motion_rms", "vessel_at_rest_rms", "make_wave_figure"]

_MASS_DAMPING = (("m11", "d11"), ("m22", "d22"), ("m33", "d33"))


def spectrum_checks(hs):
    """``m0`` by quadrature against ``Hs^2/16``, numerical peak against ``0.4 sqrt(g/Hs)``.

    Parameters
    ----------
    hs : float
        Significant wave height (m).

    Returns
    -------
    dict
        Spectral moments and peak checks.
    """
    omega0 = pm_peak_frequency(hs)
    w = np.linspace(0.0, 60.0 * omega0, 400_001)
    S = pierson_moskowitz_spectrum(w, hs)
    m0 = float(np.trapezoid(S, w))
    wf = np.linspace(0.2 * omega0, 3.0 * omega0, 2_000_001)
    w_peak = float(wf[np.argmax(pierson_moskowitz_spectrum(wf, hs))])
    return {
        "m0_quadrature_m2": m0,
        "m0_hs2_over_16_m2": hs**2 / 16.0,
        "m0_rel_error": m0 / (hs**2 / 16.0) - 1.0,
        "peak_numeric_rad_s": w_peak,
        "peak_fossen_rad_s": 0.4 * math.sqrt(G / hs),
        "peak_rel_error": w_peak / (0.4 * math.sqrt(G / hs)) - 1.0,
    }


def decoupled_motion_rms(params=None):
    """Stationary RMS wave-frequency motion per axis, vessel at rest (u = 0).

    At ``u = 0`` the model (5) decouples into ``m_ii nu' = -d_ii nu + tau_i``.
    Per axis the state ``[xw1, xw2, nu, q]`` with ``m q' = -d q + g xw1``
    (``q`` is the displacement: the filter output is ``xw1'``) is a linear
    system driven by unit-intensity noise; its stationary covariance solves
    ``A P + P A^T + B B^T = 0`` (``control.lyap``). Drift loads excluded.

    Parameters
    ----------
    params : dict, optional
        Wave-block overrides.

    Returns
    -------
    dict
        Per axis: RMS load, RMS velocity (m/s or rad/s), RMS displacement
        (m or rad).
    """
    p = dict(DEFAULT_PARAMS, **(params or {}))
    omega0, lam, K_w, _ = fit_wave_filter(p["hs"])
    out = {}
    for ax, (mk, dk) in zip(AXES, _MASS_DAMPING):
        m, d, g = VESSEL[mk], VESSEL[dk], p[f"wave_gain_{ax}"]
        A = np.array(
            [[0.0, 1.0, 0.0, 0.0], [-omega0**2, -2 * lam * omega0, 0.0, 0.0], [0.0, g / m, -d / m, 0.0], [g / m, 0.0, 0.0, -d / m]]
        )
        B = np.array([[0.0], [K_w], [0.0], [0.0]])
        P = ct.lyap(A, B @ B.T)
        out[ax] = {
            "load_rms": g * math.sqrt(P[1, 1]),
            "velocity_rms": math.sqrt(P[2, 2]),
            "displacement_rms": math.sqrt(P[3, 3]),
        }
    return out


def vessel_at_rest_rms(t_final=2400.0, dt=0.1, seed=0):
    """The same numbers measured: the vessel block at rest in the wave block.

    Drift loads off (means and sigmas 0), no thrust; RMS after the first
    600 s (the sway transient ``m22/d22 = 45 s``), velocities with their
    mean removed, displacements detrended by a straight line (the slow
    drift from the filter's low-frequency tail is kept).

    Parameters
    ----------
    t_final : float
        Run length (s).
    dt : float
        Step (s).
    seed : int
        Noise seed.

    Returns
    -------
    dict
        RMS of the motions.
    """
    wave_params = {f"drift_{k}_{ax}": 0.0 for k in ("mean", "sigma") for ax in AXES}
    sys = open_loop_system(wave_params)
    from amsv_blocks.systems.spec import time_grid

    T = time_grid(t_final, dt)
    U = np.vstack([np.zeros((2, T.size)), white_noise(T, 6, seed)])
    res = simulate(sys, T, U, 0.0)
    keep = T >= 600.0
    tk = T[keep]

    def rms(sig, detrend=False):
        s = sig[keep]
        s = s - (np.polyval(np.polyfit(tk, s, 1), tk) if detrend else np.mean(s))
        return float(np.sqrt(np.mean(s**2)))

    o = res.outputs
    return {
        "surge": {"load_rms": rms(o["tau_w[0]"]), "velocity_rms": rms(o["u"]), "displacement_rms": rms(o["x"], True)},
        "sway": {"load_rms": rms(o["tau_w[1]"]), "velocity_rms": rms(o["v"]), "displacement_rms": rms(o["y"], True)},
        "yaw": {"load_rms": rms(o["tau_w[2]"]), "velocity_rms": rms(o["r"]), "displacement_rms": rms(o["psi"], True)},
        "t_final_s": t_final,
        "seed": seed,
    }


def make_wave_figure(out_dir, t_final=1200.0, seed=0, quick=False):
    """Write ``wave_figure.png`` and ``wave_figure.json`` into ``out_dir``.

    Parameters
    ----------
    out_dir : str or path
        Output folder (created).
    t_final : float
        Duration of the simulated load record (s).
    seed : int
        Noise seed.
    quick : bool
        Shorter vessel run (1200 s instead of 2400 s) for CI.

    Returns
    -------
    dict
        ``files`` (paths written), ``markdown`` (a report section) and the
        numbers: ``spectrum`` (m0 and peak checks), ``filter`` (omega0,
        lambda, K_w, sigma), ``loads`` (RMS of the wave part, analytic and
        simulated, and the drift per axis), ``motion_at_rest_analytic`` and
        ``motion_at_rest_simulated`` (RMS motion of the vessel at rest),
        ``sideslip_deg``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = DEFAULT_PARAMS
    hs = p["hs"]
    omega0, lam, K_w, sigma = fit_wave_filter(hs)
    var_y = K_w**2 / (4.0 * lam * omega0)  # filter output variance, unit-intensity noise

    dt = 0.1
    from amsv_blocks.systems.spec import time_grid

    T = time_grid(t_final, dt)
    res = simulate(wave_block(), T, white_noise(T, 6, seed), 0.0)
    loads = {}
    for i, ax in enumerate(AXES):
        tau = res.outputs[f"tau_w[{i}]"]
        wave_part = p[f"wave_gain_{ax}"] * res.states[f"xw2[{i}]"]
        loads[ax] = {
            "wave_rms_analytic": p[f"wave_gain_{ax}"] * math.sqrt(var_y),
            "wave_rms_simulated": float(np.std(wave_part)),
            "drift_mean": p[f"drift_mean_{ax}"],
            "drift_std_stationary": p[f"drift_sigma_{ax}"] * math.sqrt(p["drift_T"] / 2.0),
            "total_mean_simulated": float(np.mean(tau)),
            "total_max_abs_simulated": float(np.max(np.abs(tau))),
        }
    beta = {
        f"u_{u}": math.degrees(math.atan(p["drift_mean_sway"] / VESSEL["d22"] / u)) for u in (2.0, 2.5, 3.0)
    }
    motion_analytic = decoupled_motion_rms()
    motion_sim = vessel_at_rest_rms(t_final=1200.0 if quick else 2400.0, seed=seed)
    beta["wave_sideslip_rms_deg_at_2.5"] = math.degrees(motion_analytic["sway"]["velocity_rms"] / 2.5)

    fig, axs = plt.subplots(2, 2, figsize=(11, 7.5))
    w = np.linspace(0.01, 3.0, 1000)
    ax = axs[0, 0]
    ax.plot(w, pierson_moskowitz_spectrum(w, hs), label="Pierson-Moskowitz S")
    ax.plot(w, wave_filter_response(w, omega0, lam, K_w), "--", label=f"|H|^2, lambda = {lam:.3f}")
    ax.axvline(omega0, color="0.6", lw=0.8)
    ax.set(xlabel="omega (rad/s)", ylabel="S (m^2 s)", title=f"spectrum, H1/3 = {hs} m")
    ax.legend()
    ax = axs[0, 1]
    tz = T[T <= 300.0]
    ax.plot(tz, wave_elevation(tz, hs, seed=seed))
    ax.set(xlabel="t (s)", ylabel="elevation (m)", title="wave elevation (harmonic sum of S)")
    ax = axs[1, 0]
    units = ("N", "N", "N m")
    for i, axis in enumerate(AXES):
        tau = res.outputs[f"tau_w[{i}]"]
        drift = p[f"drift_mean_{axis}"] + res.states[f"b[{i}]"]
        scale = np.max(np.abs(tau))
        line = ax.plot(T, tau / scale + 2.5 * (1 - i), lw=0.5, label=f"{axis} / {scale:.3g} {units[i]}")
        ax.plot(T, drift / scale + 2.5 * (1 - i), color="k", lw=1.2)
        ax.axhline(2.5 * (1 - i), color=line[0].get_color(), lw=0.5, ls=":")
    ax.set(xlabel="t (s)", ylabel="normalised (offset)", title="wave + drift loads tau_w (black: drift part)")
    ax.legend(fontsize=7, loc="upper right")
    ax = axs[1, 1]
    g = p["wave_gain_sway"]
    f, P = signal.welch(g * res.states["xw2[1]"], fs=1.0 / dt, nperseg=2048)
    # Welch gives a one-sided PSD in Hz: P(f) = 2 g^2 |H(j 2 pi f)|^2.
    ax.semilogy(2 * np.pi * f, P, label="Welch, simulated sway load")
    ax.semilogy(w, 2 * g**2 * wave_filter_response(w, omega0, lam, K_w), "--", label="2 g^2 |H|^2")
    ax.set(xlim=(0, 3), ylim=(1e5, None), xlabel="omega (rad/s)", ylabel="N^2/Hz", title="sway load spectrum")
    ax.legend()
    fig.tight_layout()
    png = out / "wave_figure.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)

    data = {
        "hs_m": hs,
        "spectrum": spectrum_checks(hs),
        "filter": {
            "omega0_rad_s": omega0,
            "lambda": lam,
            "K_w": K_w,
            "sigma": sigma,
            "output_variance_m2": var_y,
            "int_H2_over_m0": math.pi * var_y / (hs**2 / 16.0),
        },
        "loads": loads,
        "motion_at_rest_analytic": motion_analytic,
        "motion_at_rest_simulated": motion_sim,
        "sideslip_deg": beta,
        "seed": seed,
    }
    js = out / "wave_figure.json"
    js.write_text(json.dumps(data, indent=2))
    data["markdown"] = _markdown(data)
    data["files"] = [str(png), str(js)]
    return data


def _markdown(d):
    """The report section: the checks, the fit and the RMS numbers."""
    sp, fl, la, ma, ms = d["spectrum"], d["filter"], d["loads"], d["motion_at_rest_analytic"], d["motion_at_rest_simulated"]
    units = {"surge": ("N", "m/s", "m"), "sway": ("N", "m/s", "m"), "yaw": ("N m", "rad/s", "rad")}
    lines = [
        f"H1/3 = {d['hs_m']} m, seed {d['seed']}.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| m0 by quadrature / Hs^2/16 (m^2) | {sp['m0_quadrature_m2']:.5f} / {sp['m0_hs2_over_16_m2']:.5f} ({100 * sp['m0_rel_error']:+.2f} %) |",
        f"| peak numeric / 0.4 sqrt(g/Hs) (rad/s) | {sp['peak_numeric_rad_s']:.5f} / {sp['peak_fossen_rad_s']:.5f} ({100 * sp['peak_rel_error']:+.2f} %) |",
        f"| filter omega0 (rad/s), lambda, K_w, sigma | {fl['omega0_rad_s']:.5f}, {fl['lambda']:.4f}, {fl['K_w']:.5f}, {fl['sigma']:.5f} |",
        f"| steady sideslip from the mean sway drift at 2.0 / 2.5 / 3.0 m/s (deg) | "
        f"{d['sideslip_deg']['u_2.0']:.2f} / {d['sideslip_deg']['u_2.5']:.2f} / {d['sideslip_deg']['u_3.0']:.2f} |",
        "",
        "| axis | wave load RMS analytic / simulated | drift mean | vessel at rest: velocity RMS analytic / simulated | displacement RMS analytic / simulated |",
        "|---|---|---|---|---|",
    ]
    for ax, (uf, uv, ux) in units.items():
        lines.append(
            f"| {ax} | {la[ax]['wave_rms_analytic']:.4g} / {la[ax]['wave_rms_simulated']:.4g} {uf} | {la[ax]['drift_mean']:.4g} {uf} | "
            f"{ma[ax]['velocity_rms']:.4g} / {ms[ax]['velocity_rms']:.4g} {uv} | {ma[ax]['displacement_rms']:.4g} / {ms[ax]['displacement_rms']:.4g} {ux} |"
        )
    lines += ["", "![wave figure](wave_figure.png)"]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default results/)")
    ap.add_argument("--seed", type=int, default=0, help="noise seed")
    args = ap.parse_args(argv)
    res = make_wave_figure(args.out, seed=args.seed)
    res.pop("markdown")
    print(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
