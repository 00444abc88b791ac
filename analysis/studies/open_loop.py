"""The open-loop supply vessel in Pierson-Moskowitz waves.

The vessel runs with a constant surge force (the one that holds the cruise
speed in calm water, ``d11 u_c``) and no yaw moment, through the wave block
(H1/3 = 3.8 m) driven by seeded white noise. It shows that the sea really
moves the ship: the drift loads give a sideslip of a few degrees and the
heading wanders without control. Also measured here: the vessel's surge and
yaw time constants from free-decay runs, against ``m11/d11`` and ``m33/d33``.

Run ``python -m amsv_blocks.analysis.studies.open_loop --out results/``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

from amsv_blocks.analysis.open_loop import measured_time_constants, run_open_loop
from amsv_blocks.waves import fit_wave_filter, pm_peak_frequency, pm_spectral_moment0

__all__ = ["make_open_loop", "main"]


def make_open_loop(out_dir, quick=False):
    """Write ``open_loop.png`` and ``open_loop.json``; return the summary.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Output folder (created).
    quick : bool
        Shortened runs (CI).

    Returns
    -------
    dict
        ``files`` (paths written), ``data`` (the summary numbers) and
        ``markdown`` (a report section).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_final = 300.0 if quick else 1200.0
    t0 = time.perf_counter()
    res = run_open_loop(t_final=t_final)
    wall = time.perf_counter() - t0
    t = res.time
    beta = np.degrees(res.outputs["beta"])
    steady = t > 0.25 * t_final
    omega0, lam, K_w, sigma = fit_wave_filter(3.8)
    data = {
        "t_final_s": t_final,
        "wall_s": wall,
        "real_time_factor": t_final / wall,
        "sideslip_mean_deg": float(np.mean(beta[steady])),
        "sideslip_max_abs_deg": float(np.max(np.abs(beta[steady]))),
        "heading_change_deg": float(np.degrees(res.outputs["psi"][-1] - res.outputs["psi"][0])),
        "surge_speed_mean_mps": float(np.mean(res.outputs["u"][steady])),
        "tau_w_rms": [float(np.std(res.outputs[f"tau_w[{i}]"][steady])) for i in range(3)],
        "wave_filter": {"omega0": omega0, "lambda": lam, "K_w": K_w, "sigma": sigma},
        "pm_peak_rad_s": pm_peak_frequency(3.8),
        "pm_m0_m2": pm_spectral_moment0(3.8),
        "time_constants": measured_time_constants(),
    }
    fig, ax = plt.subplots(2, 2, figsize=(10, 7))
    ax[0, 0].plot(res.outputs["y"], res.outputs["x"])
    ax[0, 0].set(xlabel="y east (m)", ylabel="x north (m)", title="track")
    ax[0, 0].set_aspect("equal", adjustable="datalim")
    ax[0, 1].plot(t, beta)
    ax[0, 1].set(xlabel="t (s)", ylabel="sideslip beta (deg)", title="sideslip")
    ax[1, 0].plot(t, res.outputs["u"], label="u")
    ax[1, 0].plot(t, res.outputs["v"], label="v")
    ax[1, 0].set(xlabel="t (s)", ylabel="m/s", title="body velocities")
    ax[1, 0].legend()
    for i, lab in enumerate(("surge (N)", "sway (N)", "yaw (N m)")):
        sig = res.outputs[f"tau_w[{i}]"]
        ax[1, 1].plot(t, sig / np.max(np.abs(sig)), label=f"{lab} / {np.max(np.abs(sig)):.3g}")
    ax[1, 1].set(xlabel="t (s)", ylabel="normalised", title="wave + drift loads")
    ax[1, 1].legend(fontsize=7)
    fig.tight_layout()
    png = out / "open_loop.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    js = out / "open_loop.json"
    js.write_text(json.dumps(data, indent=2))
    tc = data["time_constants"]
    md = "\n".join(
        [
            "Constant thrust `d11 * 2.5 m/s`, no yaw moment, H1/3 = 3.8 m, seed 0.",
            "",
            "| quantity | value |",
            "|---|---|",
            f"| mean sideslip (deg) | {data['sideslip_mean_deg']:.2f} |",
            f"| max abs sideslip (deg) | {data['sideslip_max_abs_deg']:.2f} |",
            f"| heading change without control (deg) | {data['heading_change_deg']:.1f} |",
            f"| mean surge speed (m/s) | {data['surge_speed_mean_mps']:.3f} |",
            f"| surge time constant measured / m11/d11 (s) | {tc['u']['measured_s']:.2f} / {tc['u']['model_s']:.2f} |",
            f"| yaw time constant measured / m33/d33 (s) | {tc['r']['measured_s']:.2f} / {tc['r']['model_s']:.2f} |",
            f"| wave filter omega0 (rad/s), lambda, K_w | {omega0:.4f}, {lam:.4f}, {K_w:.4f} |",
            f"| real-time factor of the run | {data['real_time_factor']:.0f} |",
            "",
            "![open loop](open_loop.png)",
        ]
    )
    return {"files": [str(png), str(js)], "data": data, "markdown": md}


def main(argv=None):
    """Command line of the study (``--help`` lists the options).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default: the command line's).
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results", help="output folder (default results/)")
    ap.add_argument("--quick", action="store_true", help="a shorter run")
    args = ap.parse_args(argv)
    res = make_open_loop(args.out, quick=args.quick)
    print(json.dumps(res["data"], indent=2))


if __name__ == "__main__":
    main()
