"""What a run starts from: its input signals and its initial state.

``input_signals`` draws a scenario's inputs on a time grid (the cruise-speed
reference, the seeded white noise of the wave block, the sensor and fault
inputs); ``initial_state`` places a loop's states consistently at a start on
its path (every observer at what it measures). ``systems.run`` calls both
for every run.

The noise is drawn on the scenario's own grid (``noise_dt_s``) and held
between its samples, so a run at half the step sees the same sea
(``analysis.step_check``). With ``scenario.navigation`` or
``scenario.sensor_noise`` the compass and rate-gyro noise ``n_psi``,
``n_r`` come from ``amsv_blocks.navigation.sensor_noise`` on the same grid,
seeded from a child stream of the seed (independent of the sea).
"""

from __future__ import annotations

import math

import numpy as np

from amsv_blocks.navigation import sensor_noise
from amsv_blocks.waves import white_noise

from .scenario import PAPER_SCENARIO, Scenario

__all__ = ["initial_state", "scenario_initial_state", "input_signals", "sensor_inputs", "sensing_params",
           "governed_speed", "sensed_observer_gains"]


def input_signals(scenario: Scenario, T: np.ndarray, seed: int, nav_params: dict | None = None) -> dict:
    """Inputs of a loop on the grid ``T``: ``u_ref``, ``u_ref_dot``, ``w[0..5]``.

    The white noise is drawn on the grid ``k * noise_dt_s`` covering ``T``
    and held (zero-order) onto ``T``; ``u_ref`` is the constant cruise speed.
    With sensor noise in the scenario, also ``n_psi``, ``n_r`` (densities of
    ``nav_params``, the ``nav_*`` keys of ``amsv_blocks.navigation``; ``n_r``
    plus the scenario's constant ``gyro_bias_degps``).

    Parameters
    ----------
    scenario : Scenario
        Its ``u_cruise``, ``noise_dt_s``, sensor options and gyro bias.
    T : ndarray
        Time grid (s), starting at 0.
    seed : int
        Seed of the sea (the sensor noise uses a child stream of it).
    nav_params : dict, optional
        ``nav_*`` noise densities (default: the navigation block's).

    Returns
    -------
    dict
        Input name -> value (scalar) or array over ``T``.
    """
    nd = scenario.noise_dt_s
    n_noise = int(math.floor(T[-1] / nd + 1e-9)) + 2
    W = white_noise(np.arange(n_noise) * nd, n_channels=6, seed=seed)
    idx = np.minimum(np.floor(T / nd + 1e-9).astype(int), n_noise - 1)
    inputs = {"u_ref": scenario.u_cruise, "u_ref_dot": 0.0}
    for i in range(6):
        inputs[f"w[{i}]"] = W[i, idx]
    sensing = scenario.sensing_options()
    if scenario.navigation or scenario.sensor_noise or sensing["navigation"]:
        # A child stream of the seed: the sea stays that of the noise-free run.
        noise = sensor_noise(np.arange(n_noise) * nd, np.random.SeedSequence(seed, spawn_key=(1,)), nav_params)
        inputs["n_psi"] = noise["psi"][idx]
        inputs["n_r"] = noise["r"][idx] + math.radians(scenario.gyro_bias_degps)
    inputs.update(sensor_inputs(scenario, T, seed, sensing))
    return inputs


def sensing_params(scenario: Scenario) -> dict:
    """The receiver's and the position filter's keys of a scenario's position level.

    The level's figures (``amsv_blocks.gnss.LEVELS``) with the scenario's
    ``gnss_*`` overrides; the filter assumes the receiver's white error and
    rate (``pf_sigma_m``, ``pf_rate_hz``) unless the scenario sets them.
    With a thruster fault or a current step, the fault block's keys from
    its magnitudes (``thr_arm_m``, ``cur_speed``...); with a thruster fault
    and ``speed_governor``, the governor's ``gov_u_fault``
    (``governed_speed``) unless ``params`` give it.

    Parameters
    ----------
    scenario : Scenario
        Its ``position``, ``faults`` and ``params``.

    Returns
    -------
    dict
        Block-parameter overrides (empty for the ideal position without faults).
    """
    from amsv_blocks.faults import TUNNEL_ARMS_M
    from amsv_blocks.gnss import DEFAULT_PARAMS as GNSS_KEYS
    from amsv_blocks.gnss import level_params

    own = dict(scenario.params)
    out = {}
    if scenario.sensing_options()["position_filter"]:
        level = "gnss" if scenario.position == "ideal" else scenario.position
        rx = level_params(level, **{k: own.get(k) for k in GNSS_KEYS})
        out.update(rx)
        out["pf_sigma_m"] = own.get("pf_sigma_m", max(rx["gnss_sigma_m"], 1e-3))
        out["pf_rate_hz"] = own.get("pf_rate_hz", rx["gnss_rate_hz"])
    for f in scenario.faults:
        if f.kind in ("thruster_lost", "thruster_stuck"):
            out["thr_arm_m"] = f["arm_m"]
            out["thr_other_arm_m"] = next(a for a in TUNNEL_ARMS_M if a != f["arm_m"])
            if scenario.speed_governor and "gov_u_fault" not in own:
                out["gov_u_fault"] = governed_speed(scenario, f["arm_m"])
        elif f.kind == "current_step":
            out["cur_speed"] = f["speed_mps"]
            out["cur_dir"] = math.radians(f["dir_deg"])
    return out


def governed_speed(scenario: Scenario, arm_lost: float) -> float:
    """The speed governor's reduced speed of a scenario with the tunnel thruster at ``arm_lost`` failing (m/s).

    ``amsv_blocks.speed_governor.fault_speed`` for the path's sharpest turn
    (``peak_abs_kappa``), the other thruster's moment
    (``faults.remaining_yaw_moment``, the worst case of a stuck one too),
    the sea margin of the scenario's ``hs_m`` and at most ``u_cruise``; the
    nominal vessel model.

    Parameters
    ----------
    scenario : Scenario
        Its path, ``u_cruise`` and ``hs_m``.
    arm_lost : float
        Arm of the failing thruster (m), one of ``faults.TUNNEL_ARMS_M``.

    Returns
    -------
    float
        ``gov_u_fault`` (m/s).
    """
    from amsv_blocks.faults import remaining_yaw_moment
    from amsv_blocks.speed_governor import U_FLOOR, fault_speed

    return fault_speed(scenario.path().peak_abs_kappa(), remaining_yaw_moment(arm_lost), u_max=scenario.u_cruise,
                       u_min=min(U_FLOOR, scenario.u_cruise), wave_params={"hs": scenario.hs_m})


def sensed_observer_gains(loop) -> dict:
    """The sideslip observer's gains limited to the measured position's error, for a loop with a receiver.

    With the position filter in the loop the ESO reads the estimate's
    ``y_e``; its gains are slowed (``amsv_blocks.eso.noise_limited_gains``)
    so that the receiver's error per axis (white and wander, ``hypot``)
    moves ``beta_hat`` by at most ``eso.NOISE_BETA_TOL``. The standard
    receiver slows ESO-LOS's tuned observer 322 times (``docs/faults.md``);
    RTK 4 times; a loop without a receiver or an ESO is left alone.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop of ``build_loop``.

    Returns
    -------
    dict
        ``{"lambda1": ..., "lambda2": ...}`` to build the loop with, or ``{}``.
    """
    from amsv_blocks.eso import noise_limited_gains

    subs = {sub.name: sub for sub in loop.syslist}
    if "eso" not in subs or "gnss" not in subs:
        return {}
    eso, rx = subs["eso"].params, subs["gnss"].params
    gains = noise_limited_gains(eso["lambda1"], eso["lambda2"], math.hypot(rx["gnss_sigma_m"], rx["gnss_gm_sigma_m"]))
    return {} if gains == (eso["lambda1"], eso["lambda2"]) else {"lambda1": gains[0], "lambda2": gains[1]}


def sensor_inputs(scenario: Scenario, T: np.ndarray, seed: int, sensing: dict | None = None) -> dict:
    """The sensor blocks' and fault blocks' inputs of a scenario on the grid ``T``.

    ``b_r`` (the gyro's bias random walk, ``amsv_blocks.gyro.gyro_drift``,
    child stream 3 of the seed), ``compass_frz``; with the position filter
    ``t_fix``, ``n_x``, ``n_y`` (``amsv_blocks.gnss.gnss_inputs``, child
    stream 2), ``gnss_out``; with the fault blocks ``thr_lost``,
    ``thr_stuck``, ``cur_on``; then the scenario's faults written in
    (``amsv_blocks.faults.apply_faults``).

    Parameters
    ----------
    scenario : Scenario
        Its position level, faults and ``gnss_*`` / ``gyro_*`` keys.
    T : ndarray
        Simulation grid (s).
    seed : int
        The run's seed.
    sensing : dict, optional
        ``scenario.sensing_options()``.

    Returns
    -------
    dict
        Input name -> array over ``T`` (empty without sensor or fault blocks).
    """
    from amsv_blocks.faults import apply_faults
    from amsv_blocks.gnss import gnss_inputs
    from amsv_blocks.gyro import DEFAULT_PARAMS as GYRO_KEYS
    from amsv_blocks.gyro import gyro_drift

    sensing = scenario.sensing_options() if sensing is None else sensing
    own = dict(scenario.params)
    out = {}
    zeros = np.zeros_like(T, dtype=float)
    if sensing["sensors"]:
        gyro = {k: own[k] for k in GYRO_KEYS if k in own}
        out["b_r"] = gyro_drift(T, np.random.SeedSequence(seed, spawn_key=(3,)), gyro)
        out["compass_frz"] = zeros
    if sensing["position_filter"]:
        rx = {k: v for k, v in sensing_params(scenario).items() if k.startswith("gnss_")}
        g = gnss_inputs(T, np.random.SeedSequence(seed, spawn_key=(2,)), rx)
        out.update(t_fix=g["t_fix"], n_x=g["n_x"], n_y=g["n_y"], gnss_out=zeros)
    if sensing["faults"]:
        out.update(thr_lost=zeros, thr_stuck=zeros, cur_on=zeros)
    return apply_faults(scenario.faults, T, out) if scenario.faults else out


def _block_states(loop) -> dict[str, list[str]]:
    """Block name -> its state names, from the loop's subsystems."""
    return {sub.name: list(sub.state_labels) for sub in loop.syslist}


def initial_state(
    loop,
    path,
    *,
    s0: float = 0.0,
    y_e0: float = 0.0,
    psi_offset: float = 0.0,
    u0: float | None = None,
    v0: float = 0.0,
    r0: float = 0.0,
) -> dict:
    """A consistent initial state of any loop built by ``build_loop``, on any path.

    The ship is placed ``y_e0`` to the left of the path point ``s0`` (along
    the path normal, so the reference block's (3) gives ``x_e = 0``,
    ``y_e = y_e0``), heading along the path tangent plus ``psi_offset``, at
    surge ``u0``, sway ``v0`` and yaw rate ``r0``. Every observer starts from
    what it measures, found from the blocks present in the loop (by their
    names in ``loop.syslist``):

    * ``reference``: ``s = s0``;
    * ``eso`` (14): ``z1 = y_e0`` (it estimates ``y_e``), ``z2 = 0``: the
      true sideslip is then the initial estimate error;
    * ``fgo`` (45)-(46): ``uh = U cos(beta_hat(0))``, ``U = hypot(u0, v0)``,
      with the loop's own ``beta_hat`` output at the start (0 in every
      law with an estimate, since the estimators start at 0; the ship's
      true sideslip ``atan2(v0, u0)`` in the oracle ``los-true-beta``, so
      ``uh = u0``), ``rh = r0``, integrals 0;
    * ``psi_filter``: at the ship's heading, ``psi_d = psi0``,
      ``psi_d_dot = r0``;
    * ``nav``: at the measurement, ``psi_hat = psi0``, ``r_hat = r0``,
      bias 0;
    * ``wave_filter``: at the measurement, ``psi_hat = psi0``,
      ``r_hat = r0``, no wave motion, bias 0;
    * ``track_wave_filter``: ``ye_lf = y_e0`` (the measured ``y_e``), no
      wave motion, crab angle 0;
    * ``actuator`` with a thruster lag (states ``tau_u``, ``tau_r``): at its
      steady value, the forces that hold the ship's initial surge and yaw
      rate against its damping, Coriolis terms and the sea's mean drift
      load (the vessel block's own ``dynamics`` solved for ``u' = r' = 0``,
      so any vessel of the contract), saturated at the actuator's limits;
      without this the ship would lose speed in the first seconds while
      the thrust builds up;
    * ``alos``, ``ilos``: 0 (no crab estimate, no integral); the linear LOS
      laws (``eso-los``, ``los-true-beta``) have no states of their own;
    * any other block (a user's extra states): 0.

    Without this the loops can diverge from a plain start: with the ESO's
    ``z1`` left at 0 and a 29 m offset the FT loop's ``y_e - z1`` error
    drives ``z2`` through ``lambda2 sig^rho1`` to a sideslip estimate far
    beyond any heading the LOS law can use.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop of ``build_loop`` (any law,
        vessel, navigation on or off).
    path : ReferencePath
        The path the loop was built on.
    s0 : float
        Path parameter of the start point (m), in ``[0, path.length)``.
    y_e0 : float
        Cross-track offset, positive to the left of the path (m).
    psi_offset : float
        Heading relative to the path tangent (rad).
    u0 : float, optional
        Initial surge speed through the water (m/s). Default: the paper
        scenario's cruise speed ``PAPER_SCENARIO.u_cruise`` (3 m/s), the
        speed the loop's ``u_ref`` holds in the paper's runs; pass the
        ``u_ref`` you simulate with.
    v0, r0 : float
        Initial sway (m/s) and yaw rate (rad/s).

    Returns
    -------
    dict
        ``{"<block>.<state>": value}`` for the states set (the rest are 0),
        as ``amsv_blocks.simulate.simulate(..., X0=...)`` takes it.

    Raises
    ------
    ValueError
        A non-finite value, ``s0`` outside the path, or a loop without a
        ``vessel`` or ``reference`` block.
    """
    u0 = PAPER_SCENARIO.u_cruise if u0 is None else u0
    for key, value in (("s0", s0), ("y_e0", y_e0), ("psi_offset", psi_offset), ("u0", u0), ("v0", v0), ("r0", r0)):
        if not (isinstance(value, (int, float, np.floating, np.integer)) and math.isfinite(value)):
            raise ValueError(f"initial_state: {key} must be a finite number, got {value!r}")
    if not 0.0 <= s0 < path.length:
        raise ValueError(f"initial_state: s0 ({s0}) must lie in [0, path length {path.length:.1f})")
    states = _block_states(loop)
    for needed in ("vessel", "reference"):
        if needed not in states:
            raise ValueError(f"initial_state: the loop has no {needed!r} block; blocks are {sorted(states)}")
    xp, yp, theta, _kappa = (float(np.asarray(a).ravel()[0]) for a in path.evaluate(np.array([float(s0)])))
    # y_e = -(x - x_p) sin(theta) + (y - y_p) cos(theta): the left normal.
    x0, y0 = xp - y_e0 * math.sin(theta), yp + y_e0 * math.cos(theta)
    psi0 = theta + psi_offset
    speed = math.hypot(u0, v0)
    wanted = {
        "vessel": {"x": x0, "y": y0, "psi": psi0, "u": u0, "v": v0, "r": r0},
        "reference": {"s": s0},
        "eso": {"z1": y_e0},
        "fgo": {"uh": speed, "rh": r0},
        "psi_filter": {"psi_d": psi0, "psi_d_dot": r0},
        "nav": {"psi_hat": psi0, "r_hat": r0},
        "wave_filter": {"psi_hat": psi0, "r_hat": r0},
        "track_wave_filter": {"ye_lf": y_e0},
        "compass": {"h": psi0},
        "pf": {"x_hat": x0, "y_hat": y0, "u_hat": u0, "v_hat": v0, **_pf_covariance(loop)},
    }
    if states.get("actuator"):
        tau_u, tau_r = _steady_thrust(loop, wanted["vessel"])
        wanted["actuator"] = {"tau_u": tau_u, "tau_r": tau_r}
        wanted["thruster_fault"] = {"h": tau_r * _thruster_share(loop)}
    X0 = _set_states(wanted, states)
    if "fgo" in states and "beta_hat" in loop.output_labels:
        # The FGO forms u = U cos(beta_hat): start it at what it will read.
        x = np.zeros(loop.nstates)
        for key, value in X0.items():
            x[list(loop.state_labels).index(key.replace(".", "_"))] = value
        y = np.asarray(loop.output(0.0, x, np.zeros(loop.ninputs)), dtype=float)
        beta_hat0 = float(y[list(loop.output_labels).index("beta_hat")])
        wanted["fgo"]["uh"] = speed * math.cos(beta_hat0)
        X0 = _set_states(wanted, states)
    return X0


def _pf_covariance(loop) -> dict:
    """The position filter's start covariance (one fix's variance), if the loop has the filter."""
    from amsv_blocks.position_filter import initial_covariance

    sub = next((s for s in loop.syslist if s.name == "pf"), None)
    if sub is None:
        return {}
    return initial_covariance({k: sub.params[k] for k in ("pf_sigma_m", "pf_rate_hz")})


def _thruster_share(loop) -> float:
    """The failing tunnel thruster's share of the yaw moment (its arm over both)."""
    sub = next((s for s in loop.syslist if s.name == "thruster_fault"), None)
    if sub is None:
        return 0.0
    return sub.params["thr_arm_m"] / (sub.params["thr_arm_m"] + sub.params["thr_other_arm_m"])


def _set_states(wanted: dict, states: dict) -> dict:
    """``{"block.state": value}`` for the wanted states the loop's blocks have."""
    X0 = {}
    for block, values in wanted.items():
        for state, value in values.items():
            # Only states the block has; zeros are the default for the rest.
            if state in states.get(block, ()):
                X0[f"{block}.{state}"] = float(value)
    return X0


def _steady_thrust(loop, vessel_state: dict) -> tuple[float, float]:
    """Surge force and yaw moment that make ``u' = r' = 0`` at ``vessel_state``, saturated."""
    subs = {sub.name: sub for sub in loop.syslist}
    ves = subs["vessel"]
    xv = np.array([float(vessel_state.get(n, 0.0)) for n in ves.state_labels])
    uv = np.zeros(ves.ninputs)
    inputs = list(ves.input_labels)
    waves = subs.get("waves")
    if waves is not None:  # the sea's mean load: the wave block's output at its zero state
        yw = np.asarray(waves.output(0.0, np.zeros(waves.nstates), np.zeros(waves.ninputs)), dtype=float)
        for i in range(3):
            uv[inputs.index(f"tau_d[{i}]")] = yw[list(waves.output_labels).index(f"tau_w[{i}]")]
    rows = [list(ves.state_labels).index(n) for n in ("u", "r")]
    f0 = np.asarray(ves.dynamics(0.0, xv, uv), dtype=float)[rows]
    # The vessel is affine in the control forces: two unit columns give B exactly.
    unit = 1.0e6
    B = np.empty((2, 2))
    for j, name in enumerate(("tau_u", "tau_r")):
        u1 = uv.copy()
        u1[inputs.index(name)] += unit
        B[:, j] = (np.asarray(ves.dynamics(0.0, xv, u1), dtype=float)[rows] - f0) / unit
    try:
        tau = np.linalg.solve(B, -f0)
    except np.linalg.LinAlgError:
        raise ValueError("initial_state: the vessel's surge and yaw do not respond to tau_u, tau_r") from None
    act = subs["actuator"].params
    lim_u, lim_r = float(act["tau_u_max"]), float(act["tau_r_max"])
    return float(np.clip(tau[0], -lim_u, lim_u)), float(np.clip(tau[1], -lim_r, lim_r))


def scenario_initial_state(loop, scenario: Scenario, path=None) -> dict:
    """``initial_state`` of a loop with the scenario's start.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop of ``build_loop`` on ``path``.
    scenario : Scenario
        Its ``s0_m``, ``y_e0_m``, ``u_cruise`` and initial sway.
    path : ReferencePath, optional
        The loop's path; default ``scenario.path()``.

    Returns
    -------
    dict
        ``{"<block>.<state>": value}``.
    """
    path = scenario.path() if path is None else path
    return initial_state(loop, path, s0=scenario.s0_m, y_e0=scenario.y_e0_m,
                         u0=scenario.u_cruise, v0=scenario.initial_sway())  # fmt: skip
