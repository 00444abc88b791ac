"""The documentation's figures, computed from the package when the site is built.

Each function of ``FIGURES`` returns ``(figure, caption)``: a
matplotlib figure made by the library's own functions (short runs on the
compiled backend, the shipped tuning data, closed-form results) and a
caption that says what to see, with its numbers taken from the same
computation. The mkdocs hook ``docs/hooks/figures.py`` runs ``main`` in a
process of its own while the site builds (``python -m
amsv_blocks.app.docs_figures --out DIR [NAME ...]`` writes
``NAME.png`` and ``captions.json``) and puts each figure where a page asks
for it with ``<!-- figure: NAME -->``. ``render`` returns one figure's PNG
bytes without writing anything.

Runs are short (minutes of simulated time at most) and share a handful of
loop structures, so the whole set takes about a minute with an empty
kernel cache on a 2-core machine and a few seconds after.
"""

from __future__ import annotations

import argparse
import functools
import io
import json
import math
import pathlib
import sys
import time
from typing import Callable

import numpy as np

__all__ = ["FIGURES", "figure_names", "make_figure", "render", "main"]

LAW_COLOURS = {"ft-eso-los": "C0", "alos": "C1", "ilos": "C2", "eso-los": "C3", "los-true-beta": "C7"}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _finish(fig, ax, xlabel: str, ylabel: str, which: str = "major"):
    """Label, grid and legend one axes, and lay the figure out."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which=which)
    ax.legend(fontsize=8)
    fig.tight_layout()


@functools.lru_cache(maxsize=None)
def _run(law: str = "ft-eso-los", t_final: float = 300.0, seed: int = 1, dt: float | None = None, **changes):
    """One run of the quick scenario (cached within the process: several figures share it)."""
    from amsv_blocks.systems import RunSpec, quick_scenario
    from amsv_blocks.systems.run import run

    sc = quick_scenario(t_final_s=t_final, seed=seed, **changes)
    return run(RunSpec(law, sc, step=dt, backend="numba"))


def planning():
    """The paper's path through its five poses (Algorithm 1) and its curvature."""
    from amsv_blocks.planning import PAPER_POSES, plan_path

    plt = _plt()
    path = plan_path(PAPER_POSES)
    s, x, y = path.sample(2.0)[:3]
    kappa = np.array([path.evaluate(si)[3] for si in s])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    a1.plot(x, y, "C0-", lw=1.5, label="planned path")
    poses = np.asarray(PAPER_POSES, dtype=float)
    a1.plot(poses[:, 0], poses[:, 1], "ko", ms=5, label="poses")
    a1.set_xlabel("x (m)")
    a1.set_ylabel("y (m)")
    a1.set_aspect("equal")
    a1.legend(fontsize=8)
    a2.plot(s, 1e3 * kappa, "C0-")
    a2.set_xlabel("arc length s (m)")
    a2.set_ylabel("curvature (1/km)")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    kmax = float(np.max(np.abs(kappa)))
    caption = (f"The paper's five poses joined by Algorithm 1 ({path.length:.0f} m). Right: the curvature "
               f"is continuous along the whole path (G2): it ramps linearly in and out of every turn and "
               f"peaks at {1e3 * kmax:.2f} 1/km (a {1 / kmax:.0f} m radius).")
    return fig, caption


def avoidance():
    """A built-in map planned around: the global path and the avoided route."""
    from amsv_blocks.avoidance import DEFAULT_PARAMS, load_map, plan_on_map
    from amsv_blocks.planning import plan_path
    from amsv_blocks.app.plotting import plot_obstacles

    plt = _plt()
    scenario = load_map("island")
    route, results = plan_on_map(scenario, speed=3.0)
    glob = plan_path(scenario.poses)
    fig, ax = plt.subplots(figsize=(7, 6))
    d_safe = float(DEFAULT_PARAMS["D_safe"])
    plot_obstacles(ax, scenario.map, d_safe=d_safe)
    for p, style, label in ((glob, "C7--", "global path"), (route, "C0-", "avoided route")):
        _, x, y = p.sample(2.0)[:3]
        ax.plot(x, y, style, lw=1.5, label=label)
    poses = np.asarray(scenario.poses, dtype=float)
    ax.plot(poses[:, 0], poses[:, 1], "ko", ms=5, label="poses")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    clear = float(np.min(scenario.map.clearance(*route.sample(2.0)[1:3])))
    clear_glob = float(np.min(scenario.map.clearance(*glob.sample(2.0)[1:3])))
    caption = (f"The built-in `island` map: the spiral path through the poses (dashed) comes within "
               f"{clear_glob:.0f} m of land (a negative value: it crosses it); {len(results)} avoidance "
               f"window(s) of lattice A*, OSQP smoother and G2 refit give the route drawn solid, "
               f"{route.length:.0f} m long, never nearer than {clear:.0f} m to land (D_safe = {d_safe:g} m, "
               "the dashed contour).")
    return fig, caption


def path_following():
    """FT-ESO-LOS and ALOS from a 30 m start on the paper's path: cross-track error."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 3.8))
    rms, entry = {}, {}
    for law in ("alos", "ft-eso-los"):
        res = _run(law)
        ax.plot(res.t, res["y_e"], color=LAW_COLOURS[law], lw=1.2, label=law)
        tail = res.t >= 0.5 * res.t[-1]
        rms[law] = float(np.sqrt(np.mean(res["y_e"][tail] ** 2)))
        inside = np.abs(res["y_e"]) <= 0.05 * abs(res["y_e"][0])
        entry[law] = float(res.t[np.argmax(inside)]) if inside.any() else None
    _finish(fig, ax, "t (s)", "cross-track error y_e (m)")
    caption = ("The first 300 s of the paper's scenario (H1/3 = 3.8 m, seed 1, 30 m start, the paper's gains, "
               "ideal thrusters). First time within 5 % of the start offset: "
               + ", ".join(f"{k} " + (f"{v:.0f} s" if v is not None else "not in 300 s") for k, v in entry.items())
               + ". RMS y_e over the second half: " + ", ".join(f"{k} {v:.1f} m" for k, v in rms.items())
               + ". ILOS, in the tables, is left out of the figure to keep the build short.")
    return fig, caption


def monte_carlo():
    """Steady-state RMS cross-track error over several wave seeds, per law."""
    plt = _plt()
    seeds = (1, 2, 3, 4, 5)
    laws = ("ft-eso-los", "alos")
    data = {law: [] for law in laws}
    for law in laws[::-1]:
        for seed in seeds:
            res = _run(law, 240.0, seed, y_e0_m=1.0)
            tail = res.t >= 120.0
            data[law].append(float(np.sqrt(np.mean(res["y_e"][tail] ** 2))))
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.boxplot([data[law] for law in laws])
    ax.set_xticks(range(1, len(laws) + 1), laws)
    for i, law in enumerate(laws, start=1):
        ax.plot(np.full(len(seeds), i) + np.linspace(-0.08, 0.08, len(seeds)), data[law], ".", color=LAW_COLOURS[law])
    ax.set_yscale("log")
    ax.set_ylabel("RMS y_e, 120-240 s (m)")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    med = {law: float(np.median(v)) for law, v in data.items()}
    caption = (f"Wave seeds {seeds[0]}-{seeds[-1]}, the first 240 s of the paper's scenario started 1 m off the "
               "path (tracking, not capture), the paper's gains, log scale: "
               + ("every sea ranks the laws the same way (no overlap). "
                  if max(data[laws[0]]) < min(data[laws[1]]) or max(data[laws[1]]) < min(data[laws[0]])
                  else "the seas' ranges overlap. ")
               + "Medians: "
               + ", ".join(f"{k} {v:.2f} m" for k, v in med.items())
               + ". The full study (`amsv report`) runs the whole path, ILOS too, on more seeds.")
    return fig, caption


def actuators():
    """The FT loop with the supply vessel's thrusters: commanded against applied yaw moment."""
    from amsv_blocks.actuator import SUPPLY_LIMITS

    plt = _plt()
    res = _run("ft-eso-los", 200.0, actuator_limits=True, u_cruise=2.25)
    tau_max = float(SUPPLY_LIMITS["tau_r_max"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    a1.plot(res.t, res["tau_r_c"] / 1e6, "C7-", lw=0.6, label="commanded tau_r_c")
    a1.plot(res.t, res["tau_r"] / 1e6, "C0-", lw=1.0, label="applied tau_r")
    for sign in (1, -1):
        a1.axhline(sign * tau_max / 1e6, color="k", ls="--", lw=0.8)
    a1.set_ylim(-3.0 * tau_max / 1e6, 3.0 * tau_max / 1e6)  # the command runs far off this scale
    a1.set_ylabel("yaw moment (MN m)")
    a1.legend(fontsize=8, loc="upper right")
    a2.plot(res.t, res["y_e"], "C0-")
    a2.set_ylabel("y_e (m)")
    a2.set_xlabel("t (s)")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    share = float(np.mean(np.abs(res["tau_r"]) >= 0.99 * tau_max))
    peak_c = float(np.max(np.abs(res["tau_r_c"])))
    sc = res.scenario
    heading = getattr(sc, "heading", None) or ("actuator" if sc.actuator_limits else "paper")
    caption = (f"The FT loop (heading controller `{heading}`, the default with the limits on) at "
               f"{sc.u_cruise} m/s, 30 m off the path, with the supply vessel's "
               f"tunnel thrusters (|tau_r| <= {tau_max / 1e6:.1f} MN m, dashed, and the 1 s lag): the "
               "commanded moment (grey" + ("; it leaves the axes, which span three times the limit"
                                           if peak_c > 3.0 * tau_max else "")
               + f") peaks at {peak_c:.1e} N m, the applied one (blue) is at the "
               f"limit {100 * share:.0f} % of the time; below, the cross-track error: "
               + (f"the loop loses the path ({res['y_e'][-1]:.0f} m at {res.t[-1]:.0f} s). A heading law "
                  "designed for an ideal actuator does not survive the real one."
                  if abs(res["y_e"][-1]) > 20.0 else
                  f"the loop holds the path ({res['y_e'][-1]:.1f} m at {res.t[-1]:.0f} s)."))
    return fig, caption


def _reversals_per_min(t, tau):
    from amsv_blocks.metrics import sign_changes_per_minute

    return sign_changes_per_minute(t, tau)


def wear():
    """The yaw moment at two RK4 steps: chattering at 0.05 s, a smooth command at the default."""
    from amsv_blocks.systems import PAPER_SCENARIO

    plt = _plt()
    dts = (0.05, PAPER_SCENARIO.dt_s)
    fig, ax = plt.subplots(figsize=(9, 3.8))
    rev = {}
    for dt, colour in zip(dts, ("C3", "C0")):
        res = _run("ft-eso-los", 120.0, dt=dt)
        keep = res.t >= 60.0
        ax.plot(res.t[keep], res["tau_r"][keep] / 1e6, color=colour, lw=0.8, label=f"dt = {dt} s")
        rev[dt] = _reversals_per_min(res.t[keep], res["tau_r"][keep])
    _finish(fig, ax, "t (s)", "tau_r (MN m)")
    caption = (f"The FT loop's yaw moment over 60-120 s of the paper's scenario at two RK4 steps: at 0.05 s "
               f"it reverses about {rev[dts[0]]:.0f} times a minute (numerical chattering of the sign terms), "
               f"at the default {dts[1]} s about {rev[dts[1]]:.0f} times: what wears a thruster depends on the "
               "step, which is why the step is chosen by the step check.")
    return fig, caption


def step_check():
    """The cross-track error at three steps: the tables' metric does not move."""
    plt = _plt()
    dts = (0.05, 0.025, 0.0125)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    ref = _run("ft-eso-los", 120.0, dt=dts[-1])
    rev = []
    for dt, colour in zip(dts, ("C3", "C1", "C0")):
        res = _run("ft-eso-los", 120.0, dt=dt)
        a1.plot(res.t, res["y_e"], color=colour, lw=1.0, label=f"dt = {dt} s")
        keep = res.t >= 60.0
        rev.append(_reversals_per_min(res.t[keep], res["tau_r"][keep]))
    a1.set_xlabel("t (s)")
    a1.set_ylabel("y_e (m)")
    a1.legend(fontsize=8)
    a2.bar([str(d) for d in dts], rev, color=["C3", "C1", "C0"])
    a2.set_xlabel("RK4 step (s)")
    a2.set_ylabel("tau_r reversals per minute")
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    coarse = _run("ft-eso-los", 120.0, dt=dts[0])
    diff = float(np.max(np.abs(np.interp(ref.t, coarse.t, coarse["y_e"]) - ref["y_e"])))
    caption = (f"The FT loop over the first 120 s at three steps. Left: the cross-track errors lie on top of "
               f"each other (largest difference between the {dts[0]} s and the {dts[-1]} s runs: {diff:.2g} m). "
               f"Right: the yaw moment's sign changes per minute over 60-120 s fall from {rev[0]:.0f} to "
               f"{rev[-1]:.0f} as the step shrinks: the step check covers the actuators, not only the track.")
    return fig, caption


def waves():
    """The Pierson-Moskowitz spectrum and Fossen's linear shaping filter fitted to it."""
    from amsv_blocks.waves import fit_wave_filter, pierson_moskowitz_spectrum, wave_filter_response

    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    for hs, colour in ((2.0, "C1"), (3.8, "C0")):
        omega0, lam, K_w, _ = fit_wave_filter(hs)
        w = np.linspace(0.01, 3.0, 600)
        ax.plot(w, pierson_moskowitz_spectrum(w, hs), color=colour, lw=1.5, label=f"PM, H1/3 = {hs} m")
        ax.plot(w, wave_filter_response(w, omega0, lam, K_w), color=colour, ls="--", lw=1.2,
                label=f"filter, omega0 = {omega0:.2f} rad/s, lambda = {lam:.3f}")
    _finish(fig, ax, "omega (rad/s)", "S(omega) (m^2 s)")
    _, lam, _, _ = fit_wave_filter(3.8)
    caption = (f"The Pierson-Moskowitz spectrum (solid) and the second-order shaping filter fitted to it "
               f"(dashed): the filter matches the peak exactly and its damping lambda = {lam:.4f} is the same "
               "for every sea state; it puts too much energy in the low-frequency tail, the price of a "
               "two-state model.")
    return fig, caption


def wave_filter():
    """The heading wave filter's frequency response from the compass to the low-frequency heading."""
    import control as ct

    from amsv_blocks.wave_filter import wave_filter_block

    plt = _plt()
    block = wave_filter_block()
    lin = ct.linearize(block, np.zeros(block.nstates), np.array([0.0, 0.0, 3.0, 0.0]))
    sys = ct.ss(lin.A, lin.B[:, [0]], lin.C[[0], :], lin.D[[0], [0]])
    w = np.logspace(-3, 1, 500)
    mag = np.abs(sys(1j * w)).ravel()
    hs = float(block.params.get("wf_hs", 3.8)) if "wf_hs" in block.params else 3.8
    from amsv_blocks.waves import pm_peak_frequency

    w0 = pm_peak_frequency(hs)
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    ax.loglog(w, mag, "C0-")
    ax.axvline(w0, color="C3", ls="--", lw=1, label=f"PM peak, {w0:.2f} rad/s")
    _finish(fig, ax, "omega (rad/s)", "|psi_hat / psi_m|", which="both")
    notch = float(np.interp(w0, w, mag))
    caption = (f"The heading wave filter's gain from the compass `psi_m` to the low-frequency heading "
               f"`psi_hat` (linearised at 3 m/s): 1 at low frequency, a notch of {notch:.2g} at the wave "
               "peak (dashed), so the autopilot stops answering first-order wave motion.")
    return fig, caption


def analysis():
    """Bode plot of the hand-built yaw loop, the heading loop opened at the yaw moment."""
    from amsv_blocks.analysis import hand_built_yaw_loop, margins

    plt = _plt()
    L = hand_built_yaw_loop()
    w = np.logspace(-3, 2, 600)
    resp = L(1j * w).ravel()
    m = margins(L)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    a1.loglog(w, np.abs(resp), "C0-")
    a1.axhline(1.0, color="k", lw=0.7)
    a1.set_ylabel("|L(j omega)|")
    a2.semilogx(w, np.degrees(np.unwrap(np.angle(resp))), "C0-")
    a2.axhline(-180.0, color="k", lw=0.7)
    a2.set_ylabel("phase (deg)")
    a2.set_xlabel("omega (rad/s)")
    for ax in (a1, a2):
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    pm, wc = m["pm_deg"], m["wc"]
    caption = (f"The yaw loop's loop transfer L(s), opened at the yaw moment and built by hand from the "
               f"blocks' smoothed laws at 3 m/s: phase margin {pm:.0f} deg at the crossover "
               f"{wc:.2g} rad/s. The same numbers come from opening the simulated loop "
               "(`loop_transfer`), which the tests check.")
    return fig, caption


def steady_turn():
    """The feasible (speed, curvature) region of steady turns under the supply vessel's thrusters."""
    from amsv_blocks.steady_turn import plot_feasible_region

    fig = plot_feasible_region(points={"paper (3 m/s, 213 m)": (3.0, 1.0 / 213.0),
                                       "feasible (2.25 m/s, 300 m)": (2.25, 1.0 / 300.0)})
    fig.set_size_inches(7.5, 5)
    caption = ("Which steady turns the ship can hold: colour is the yaw moment a steady turn needs over what "
               "the tunnel thrusters leave after the sea margin; outlined, the region where it fits; dashed, "
               "5 deg of sideslip. The paper's 3 m/s and 213 m turn lies outside; 2.25 m/s and 300 m inside.")
    return fig, caption


def low_sideslip():
    """Steady-turn sideslip of the diagonal model against turn radius, per speed."""
    from amsv_blocks.steady_turn import steady_turn_diagonal

    plt = _plt()
    radius = np.linspace(150.0, 1500.0, 200)
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    at_paper = None
    for U, colour in ((2.0, "C2"), (2.5, "C1"), (3.0, "C0")):
        beta = np.array([abs(steady_turn_diagonal(U, 1.0 / R)["beta"]) for R in radius])
        ax.plot(radius, np.degrees(beta), color=colour, label=f"U = {U} m/s")
        if U == 3.0:
            at_paper = math.degrees(abs(steady_turn_diagonal(U, 1.0 / 213.0)["beta"]))
    ax.axhline(5.0, color="k", ls="--", lw=0.8, label="5 deg")
    ax.axvline(213.0, color="C3", ls=":", lw=1, label="paper's turns, 213 m")
    _finish(fig, ax, "turn radius (m)", "steady sideslip |beta| (deg)")
    caption = (f"The sideslip a steady turn takes on the diagonal low-speed model: {at_paper:.0f} deg in the "
               "paper's 213 m turns at 3 m/s, against the paper's claim of under 5 deg (dashed). Slower or "
               "wider turns bring it under 5 deg; that is the low-sideslip variant of Tables 1-2.")
    return fig, caption


def navigation():
    """The navigation filter in the loop: heading estimate error against the compass noise."""
    plt = _plt()
    res = _run("ft-eso-los", 120.0, navigation=True)
    err = np.degrees(res["psi_hat"] - res["psi"])
    from amsv_blocks.navigation import DEFAULT_PARAMS as NAV

    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(res.t, err, "C0-", lw=0.8, label="psi_hat - psi (filter)")
    _finish(fig, ax, "t (s)", "heading error (deg)")
    rms = float(np.sqrt(np.mean(err[res.t >= 20.0] ** 2)))
    caption = (f"The FT loop with a noisy compass and rate gyro through the navigation filter (first 120 s "
               f"of the paper's scenario): the filter's heading error stays at {rms:.2f} deg RMS, the "
               "loop reading `psi_hat` and `r_hat` in place of the true heading and rate "
               f"(compass noise `nav_sigma_psi` = {math.degrees(NAV['nav_sigma_psi']):.2g} deg s^1/2, rate gyro "
               f"`nav_sigma_r` = {math.degrees(NAV['nav_sigma_r']):.2g} deg s^-1/2).")
    return fig, caption


def simulation():
    """The two backends on the same loop: the same signals, bit for bit."""
    plt = _plt()
    from amsv_blocks.systems import RunSpec, quick_scenario
    from amsv_blocks.systems.run import run

    spec = RunSpec("ft-eso-los", quick_scenario(t_final_s=30.0))
    fast = run(spec.replace(backend="numba"))
    slow = run(spec.replace(backend="python"))
    diff = float(np.max(np.abs(fast["y_e"] - slow["y_e"])))
    fig, ax = plt.subplots(figsize=(8, 3.4))
    ax.plot(slow.t, slow["y_e"], "C1-", lw=3, alpha=0.6, label=f"python backend ({slow.rtf:.0f}x real time)")
    ax.plot(fast.t, fast["y_e"], "C0--", lw=1.2, label=f"numba backend ({fast.rtf:.0f}x real time)")
    _finish(fig, ax, "t (s)", "y_e (m)")
    caption = (f"The first 30 s of the paper's scenario on both backends, the same loop object: the curves "
               f"coincide (largest difference {diff:.1e} m). Speeds measured during this build, on whatever "
               "machine built the site.")
    return fig, caption


def fair_comparison():
    """Pareto fronts of the shipped tuning histories: tracking against thruster effort and wear."""
    from amsv_blocks.analysis import tuning
    from amsv_blocks.analysis.studies.fair_protocol import FEASIBLE, load_gains

    plt = _plt()
    gains = load_gains()
    regime = "feasible"
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for law, entry in gains["regimes"].get(regime, {}).items():
        hist = [h for h in entry.get("history", []) if h.get("n_diverged", 0) == 0]
        if not entry.get("available") or not hist:
            continue
        ye = np.array([h["ye_rms_m"] for h in hist])
        for ax, key in ((a1, "effort"), (a2, "rate_r")):
            x = np.array([h[key] for h in hist])
            idx = tuning.pareto_front(ye, x)
            (line,) = ax.plot(x[idx], ye[idx], "-o", ms=3, color=LAW_COLOURS.get(law), label=law)
            ax.plot(x, ye, ".", color=line.get_color(), alpha=0.3)
    a1.set_xlabel("RMS tau_r / tau_r_max (-)")
    a2.set_xlabel("mean |d tau_r / dt| / tau_r_max (1/s)")
    a1.set_ylabel("RMS y_e, training seeds (m)")
    for ax in (a1, a2):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    a1.legend(fontsize=8)
    fig.tight_layout()
    caption = (f"Every gain the tuner tried in the `{regime}` regime (thrusters limited, {FEASIBLE.u_cruise} m/s), "
               "from the "
               "shipped tuning record (`amsv_blocks/data/fair_gains.json`): dots are candidates, lines their "
               "Pareto fronts. Lower-left is better; a law whose front lies below another's tracks better "
               "for the same thruster effort (left) or wear (right).")
    return fig, caption


#: Name -> figure function, in the order they are made (see the comments).
FIGURES: dict[str, Callable] = {
    # closed-form, shipped data, planning: no simulation
    "planning": planning,
    "avoidance": avoidance,
    "low_sideslip": low_sideslip,
    "steady_turn": steady_turn,
    "waves": waves,
    "wave_filter": wave_filter,
    "analysis": analysis,
    "fair_comparison": fair_comparison,
    # loop structures of their own (thruster limits, navigation filter, ALOS)
    "actuators": actuators,
    "navigation": navigation,
    "path_following": path_following,
    "monte_carlo": monte_carlo,
    # the FT loop the notebooks compile too
    "wear": wear,
    "step_check": step_check,
    "simulation": simulation,
}


def figure_names() -> list[str]:
    """The names of ``FIGURES``, in the order they are made.

    Returns
    -------
    list of str
    """
    return list(FIGURES)


def make_figure(name: str):
    """``(figure, caption)`` of one figure.

    Parameters
    ----------
    name : str
        A key of ``FIGURES``.

    Returns
    -------
    figure : matplotlib.figure.Figure
    caption : str

    Raises
    ------
    KeyError
        An unknown name (the message lists the known ones).
    """
    if name not in FIGURES:
        raise KeyError(f"unknown figure {name!r}; known: {', '.join(FIGURES)}")
    return FIGURES[name]()


def render(name: str, dpi: int = 90) -> tuple[bytes, str]:
    """PNG bytes and caption of one figure (the figure is closed).

    Parameters
    ----------
    name : str
        A key of ``FIGURES``.
    dpi : int
        Resolution of the PNG.

    Returns
    -------
    png : bytes
    caption : str
    """
    plt = _plt()
    fig, caption = make_figure(name)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue(), caption



def main(argv=None) -> int:
    """Write ``NAME.png`` for each figure named (default: all) and ``captions.json`` to ``--out``.

    Parameters
    ----------
    argv : list of str, optional
        ``--out DIR [NAME ...]``; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 on success.
    """
    parser = argparse.ArgumentParser(prog="docs_figures", description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for the PNG files and captions.json")
    parser.add_argument("names", nargs="*", help="figures to make (default: all)")
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = args.names or figure_names()
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        parser.error(f"unknown figure(s) {unknown}; known: {', '.join(FIGURES)}")
    captions, seconds = {}, {}
    for name in names:
        t0 = time.perf_counter()
        png, captions[name] = render(name)
        tmp = out / f".{name}.png.tmp"
        tmp.write_bytes(png)
        tmp.replace(out / f"{name}.png")
        seconds[name] = round(time.perf_counter() - t0, 2)
        print(f"figure {name}: {seconds[name]:.1f} s", file=sys.stderr, flush=True)
    (out / "captions.json").write_text(json.dumps({"captions": captions, "seconds": seconds}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
