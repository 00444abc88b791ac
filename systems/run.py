"""Simulate a closed path-following loop over a :class:`~systems.scenario.Scenario`.

:func:`run_scenario` builds the loop (``systems.loops.build_loop``), sets
its initial state from the scenario, builds the inputs (the cruise-speed
reference and the seeded white noise of the wave block), simulates with the
fixed-step RK4 engine ``amsv_blocks.simulate.simulate`` and returns a
:class:`RunResult` whose signals are read by name (``res["y_e"]``).

Divergence: a non-finite state or output, or ``|y_e|`` beyond the scenario's
``ye_guard_m``, stops the run with ``amsv_blocks.simulate.SimulationDiverged``
whose message names the time, the signal, the loop and the mass scale.

The noise is drawn on the scenario's own grid (``noise_dt_s``) and held
between its samples, so a run at half the step sees the same sea
(``analysis.step_check``). With ``scenario.navigation`` or
``scenario.sensor_noise`` the compass and rate-gyro noise ``n_psi``,
``n_r`` come from ``amsv_blocks.navigation.sensor_noise`` on the same grid,
seeded from a child stream of the seed (independent of the sea).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from amsv_blocks.navigation import sensor_noise
from amsv_blocks.simulate import SimulationDiverged, simulate
from amsv_blocks.waves import white_noise

from .loops import build_loop
from .scenario import PAPER_SCENARIO, Scenario

__all__ = ["RunResult", "run_scenario", "initial_state", "input_signals", "SimulationDiverged"]


@dataclasses.dataclass
class RunResult:
    """One simulated run, its signals by name.

    Attributes
    ----------
    guidance : str
        The guidance law.
    scenario : Scenario
        The scenario run.
    mass_scale : float
        Plant inertia factor.
    dt : float
        RK4 step (s).
    t : ndarray
        Time grid (s).
    signals : dict
        Output name -> array over ``t`` (the loop's outputs), plus every
        state as ``<block>_<state>``.
    wall_s : float
        Wall time of the simulation (s), building the loop included.
    """

    guidance: str
    scenario: Scenario
    mass_scale: float
    dt: float
    t: np.ndarray
    signals: dict
    wall_s: float

    @property
    def rtf(self) -> float:
        """Real-time factor: simulated seconds per wall second."""
        return float(self.t[-1] - self.t[0]) / self.wall_s if self.wall_s > 0 else math.inf

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r}; signals are {sorted(self.signals)}") from None


def _time_grid(t_final: float, step: float) -> np.ndarray:
    n = int(round(t_final / step))
    if n < 1 or abs(n * step - t_final) > 1e-9 * max(1.0, t_final):
        raise ValueError(f"t_final ({t_final}) must be a positive whole multiple of the step ({step})")
    return np.arange(n + 1) * step


def input_signals(scenario: Scenario, T: np.ndarray, seed: int, nav_params: dict | None = None) -> dict:
    """Inputs of a loop on the grid ``T``: ``u_ref``, ``u_ref_dot``, ``w[0..5]``.

    The white noise is drawn on the grid ``k * noise_dt_s`` covering ``T``
    and held (zero-order) onto ``T``; ``u_ref`` is the constant cruise speed.
    With sensor noise in the scenario, also ``n_psi``, ``n_r`` (densities of
    ``nav_params``, the ``nav_*`` keys of ``amsv_blocks.navigation``; ``n_r``
    plus the scenario's constant ``gyro_bias_degps``).
    """
    nd = scenario.noise_dt_s
    n_noise = int(math.floor(T[-1] / nd + 1e-9)) + 2
    W = white_noise(np.arange(n_noise) * nd, n_channels=6, seed=seed)
    idx = np.minimum(np.floor(T / nd + 1e-9).astype(int), n_noise - 1)
    inputs = {"u_ref": scenario.u_cruise, "u_ref_dot": 0.0}
    for i in range(6):
        inputs[f"w[{i}]"] = W[i, idx]
    if scenario.navigation or scenario.sensor_noise:
        # A child stream of the seed: the sea stays that of the noise-free run.
        noise = sensor_noise(np.arange(n_noise) * nd, np.random.SeedSequence(seed, spawn_key=(1,)), nav_params)
        inputs["n_psi"] = noise["psi"][idx]
        inputs["n_r"] = noise["r"][idx] + math.radians(scenario.gyro_bias_degps)
    return inputs


def initial_state(loop, guidance: str, scenario: Scenario) -> dict:
    """Initial state of a loop by state name (the rest zero).

    The ship: ``y_e0_m`` off the path point ``s0_m``, on the path heading,
    surging at the cruise speed with the scenario's initial sway. Observers
    start from the measurements (ESO ``z1 = y_e``; FGO ``uh = U cos(0)``,
    ``rh = r = 0``); the sideslip
    estimate, the disturbance integrals and the ALOS/ILOS states start at 0;
    the heading command filter starts at the ship's heading, at rest; the
    navigation filter (if any) at the ship's heading, zero rate and bias.
    """
    x0, y0, psi0 = scenario.initial_pose()
    u0, v0 = scenario.u_cruise, scenario.initial_sway()
    X0 = {
        "vessel.x": x0,
        "vessel.y": y0,
        "vessel.psi": psi0,
        "vessel.u": u0,
        "vessel.v": v0,
        "reference.s": scenario.s0_m,
        "psi_filter.psi_d": psi0,
        # The FGO sees u = U cos(beta_hat) with beta_hat(0) = 0.
        "fgo.uh": math.hypot(u0, v0),
    }
    if guidance == "ft-eso-los":
        X0["eso.z1"] = scenario.y_e0_m
    if scenario.navigation:
        X0["nav.psi_hat"] = psi0
    labels = set(loop.state_labels)
    missing = [k for k in X0 if k.replace(".", "_") not in labels]
    if missing:
        raise ValueError(f"{guidance} loop has no state(s) {missing}; states are {loop.state_labels}")
    return X0


def run_scenario(
    guidance: str,
    scenario: Scenario | None = None,
    *,
    mass_scale: float = 1.0,
    dt: float | None = None,
    t_final: float | None = None,
    seed: int | None = None,
    params: dict | None = None,
) -> RunResult:
    """Simulate one loop over a scenario.

    Parameters
    ----------
    guidance : {"ft-eso-los", "alos", "ilos"}
        The loop.
    scenario : Scenario, optional
        Default :data:`~systems.scenario.PAPER_SCENARIO`.
    mass_scale : float
        Plant inertia factor (Table 3: 5/6, 1, 7/6); the controllers keep
        the nominal model.
    dt : float, optional
        RK4 step (s); default the scenario's ``dt_s``. Must divide the
        noise sample time ``noise_dt_s``.
    t_final : float, optional
        Simulated time (s); default ``scenario.t_final()``.
    seed : int, optional
        Noise seed; default the scenario's.
    params : dict, optional
        Extra block-parameter overrides (applied after the scenario's).

    Returns
    -------
    RunResult

    Raises
    ------
    SimulationDiverged
        The run went non-finite or ``|y_e|`` passed ``scenario.ye_guard_m``.
    ValueError
        Bad scenario, step or parameter.
    """
    sc = PAPER_SCENARIO if scenario is None else scenario
    step = sc.dt_s if dt is None else float(dt)
    if not (math.isfinite(step) and step > 0):
        raise ValueError(f"dt must be positive, got {dt!r}")
    ratio = sc.noise_dt_s / step
    if abs(ratio - round(ratio)) > 1e-9:
        raise ValueError(f"dt ({step}) must divide the noise sample time noise_dt_s ({sc.noise_dt_s})")
    t_end = sc.t_final() if t_final is None else float(t_final)
    seed = sc.seed if seed is None else int(seed)

    t0 = time.perf_counter()
    block_params = {**sc.block_params(guidance), "mass_scale": float(mass_scale), **(params or {})}
    loop = build_loop(guidance, sc.path(), block_params, **sc.loop_options())
    T = _time_grid(t_end, step)
    nav_params = {k: v for k, v in block_params.items() if k.startswith("nav_")}
    U = input_signals(sc, T, seed, nav_params or None)
    X0 = initial_state(loop, guidance, sc)
    try:
        resp = simulate(loop, T, U=U, X0=X0, divergence={"y_e": sc.ye_guard_m})
    except SimulationDiverged as exc:
        exc.add_note(f"loop {guidance!r}, mass_scale {mass_scale}, dt {step} s, seed {seed}")
        raise
    wall = time.perf_counter() - t0

    signals = {name: np.asarray(resp.outputs[name], dtype=float) for name in loop.output_labels}
    for name in loop.state_labels:
        signals.setdefault(name, np.asarray(resp.states[name], dtype=float))
    return RunResult(guidance, sc, float(mass_scale), step, np.asarray(resp.time, dtype=float), signals, wall)
