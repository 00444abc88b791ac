"""The paper's path-following scenario (Section 6), documented in one place.

:class:`Scenario` is a frozen dataclass: every number of the test case is a
field with its unit, its source (the paper, EQUATIONS.md) or the reason it
was chosen where the paper is silent. Change a value with
``dataclasses.replace(PAPER_SCENARIO, Delta=20.0)``.

What the paper fixes
--------------------
* the five poses of 6.1, planned with Algorithm 1 (``plan_path``); the
  third pose's heading is -90 deg (the extracted text lost the minus sign);
* a ~30 m initial cross-track error;
* Pierson-Moskowitz waves with H_1/3 = 3.8 m;
* the gains of Section 6 (lambda1 = 20, lambda2 = 400, rho1 = 0.9,
  rho2 = 0.45, k1 = 0.5, lambda3 = lambda5 = 10, lambda4 = lambda6 = 25,
  rho3 = rho4 = 0.9, a = 5, b = 0.5, p1 = 7, q1 = 9, k2 = 20, k3 = 0.2,
  k4 = 2.5) and the look-ahead "5 L" = 381 m.

What it leaves out, and the choices made here
---------------------------------------------
cruise speed ``u_cruise = 3.0 m/s``
    The supply-vessel model is a low-speed one, stated valid to about
    3 m/s; 3 m/s is its upper end and runs the ~7.5 km path in ~2500 s.
    With it, the plain LOS part of the baselines (look-ahead 381 m) has the
    small-angle dynamics ``y_e' = -U y_e / Delta`` (time constant 127 s),
    which would enter the 5 % band after ``ln(20) Delta / U = 380 s`` (the
    paper's ALOS: 381 s). The full ALOS loop settles much later (1388 s on
    a straight path, with a 16 % overshoot, close to the paper's 15.8 %):
    its adaptive estimate starts at 0 and swings slowly.
FT-LOS look-ahead ``Delta = 15`` (unit m^rho2, the law uses ``sig^rho2(y_e)``)
    (34) with the paper's 381 m cannot give its 45 s settling time: for small
    angles it gives ``y_e' = -U sig^rho2(y_e) / Delta``, which from 30 m needs
    ``(30^0.55 - 1.5^0.55) Delta / (0.55 U) = 3.17 Delta`` s to reach the 5 %
    band (1200 s for 381). ``sig^rho2`` compresses 30 m to 4.6 m^0.45, so a
    look-ahead of 381 asks for an approach angle of 0.7 deg. 15 is the round
    value near the 14 that the same estimate gives for the paper's 45 s; the
    tables' script shows the sensitivity to it (``analysis.tables``).
ALOS / ILOS look-ahead 381 m (``Delta_alos``, ``Delta_ilos``)
    The paper's "5 L", kept for the two linear laws (the plain LOS part
    then has the 380 s time scale above; the ALOS and ILOS loops settle
    more slowly, see ``docs/path_following.md``).
ALOS / ILOS gains ``gamma_alos``, ``sigma_ilos``
    The blocks' documented defaults (MSS ``ALOSpsi.m`` / ``ILOSpsi.m``
    ranges), unless overridden here (``None`` = block default).
heading command filter ``omega_f = 1.0 rad/s``, ``zeta_f`` (block default, 1)
    The paper differentiates ``psi_d`` analytically and has no filter; here a
    second-order filter gives the bounded ``psi_d'``, ``psi_d''`` (50) needs.
    Its bandwidth is the main knob on Table 2: along the whole path the FT
    loop's steady ``y_e`` max / RMS are 2.2 / 0.48 m at 0.5 rad/s (the
    block default), 0.51 / 0.11 m at 1 rad/s and 0.16 / 0.046 m at 2 rad/s,
    and the yaw moment grows with it (no actuator limits, as in the paper;
    ``docs/path_following.md``). 1 rad/s is the compromise: five times
    slower than the TSM surface (a = 5 1/s), twice the default's bandwidth.
heading filter rate feed-forward ``rate_feedforward = False``
    The filter can take the path tangent rate ``gamma_p'`` (the known part of
    the paper's analytic ``psi_d'``) as a feed-forward, which removes its
    lag on turns: FT loop y_e max / RMS 0.21 / 0.077 m instead of
    0.51 / 0.11 m at the same ``omega_f`` (same peak yaw moment after the
    initial turn). Off here, so
    the tables show the plain filter; ``--sensitivity`` reports both.
sensors ``navigation = False``, ``sensor_noise = False``
    Beyond the paper, off here: ``sensor_noise`` adds seeded compass and
    rate-gyro noise (``amsv_blocks.navigation.sensor_noise``, its default
    densities, drawn on the ``noise_dt_s`` grid from a stream of the
    scenario seed apart from the sea's) to the ``psi`` and ``r`` the
    guidance and controllers read; ``navigation`` (which implies the
    noise) passes them through the Kalman-Bucy filter first
    (``docs/navigation.md``). ``gyro_bias_degps = 0`` adds a constant
    rate-gyro bias to that noise.
``k5``, ``rho5``, ``rho6``
    ``None`` = the blocks' documented defaults (heading, surge).
initial state
    The ship starts at the path point ``s0_m`` (the first pose: the start of
    the first leg), offset ``y_e0_m = +30 m`` along the path normal (to the
    left, ``y_e > 0``), heading along the path tangent, surging at the cruise
    speed with no yaw rate and the steady sway of the mean drift load
    (``v0 = drift_mean_sway / d22 = 0.13 m/s``, a 2.5 deg sideslip at
    3 m/s: a ship that has been sailing in this sea). Observers start from
    the measured values (ESO ``z1 = y_e``, FGO ``uh = U cos(0) = u``,
    ``rh = r``), with zero sideslip estimate and zero disturbance integrals:
    the true sideslip is then the initial estimate error (the paper's
    Figure 6 starts "almost 2 deg" off).
sea
    The wave block's defaults (H_1/3 from here), one noise seed for the
    three loops; the unit white noise is drawn on its own grid
    ``noise_dt_s = 0.1 s`` and held, so that changing the integration step
    does not change the sea (``analysis.step_check``).
planner ``planner = "algorithm1"``, drift loads ``drift_scale = 1``
    Beyond the paper, for ``analysis.low_sideslip``: ``planner = "direct"``
    plans one spiral per pose pair (``plan_path(..., method="direct")``,
    gentler turns), and ``drift_scale`` multiplies the wave block's mean and
    slowly varying drift loads (the block does not tie them to ``hs``).
time step ``dt_s = 0.05 s``
    RK4 over the whole loop state (``amsv_blocks.simulate``); the ESO pole
    pair (lambda1 = 20, U lambda2 = 1200 1/s^2) is the fastest dynamics.
metrics windows
    Settling band 5 % of the initial error (1.5 m), evaluated over the
    transient window ``[0, steady_start_s]``; steady-state max/RMS over
    ``[steady_start_s, t_final]``, ``steady_start_s = 600 s`` (after the
    slowest baseline has settled). The same windows for all loops.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

__all__ = ["PAPER_POSES", "Scenario", "PAPER_SCENARIO", "quick_scenario", "plan_scenario_path"]

#: The five poses of Section 6.1: ``(x m, y m, heading rad, curvature 1/m)``.
PAPER_POSES = (
    (0.0, 0.0, 0.0, 0.0),
    (1000.0, 1500.0, math.pi / 2, 0.0),
    (2500.0, 2500.0, 0.0, 0.0),
    (4000.0, 1500.0, -math.pi / 2, 0.0),
    (5000.0, 0.0, 0.0, 0.0),
)


#: Block parameters that belong to one guidance law only.
_GUIDANCE_KEYS = {
    "ft-eso-los": ("lambda1", "lambda2", "rho1", "Delta"),
    "alos": ("Delta_alos", "gamma_alos"),
    "ilos": ("Delta_ilos", "sigma_ilos"),
}
#: Block parameters every loop uses (reference, filter, FGO, surge, heading, vessel).
_COMMON_KEYS = (
    "rho2", "k1", "omega_f", "zeta_f",
    "lambda3", "lambda4", "lambda5", "lambda6", "rho3", "rho4",
    "k2", "k3", "rho5", "a_tsm", "b_tsm", "p1", "q1", "k4", "k5", "rho6",
    "current_speed", "current_dir",
)  # fmt: skip


#: Wave-block drift loads scaled by ``Scenario.drift_scale``.
_DRIFT_KEYS = tuple(f"drift_{kind}_{ax}" for kind in ("mean", "sigma") for ax in ("surge", "sway", "yaw"))


@functools.lru_cache(maxsize=8)
def plan_scenario_path(poses: tuple, method: str = "algorithm1"):
    """The path through ``poses`` planned with ``method`` (cached: planning is deterministic)."""
    from amsv_blocks.planning import plan_path

    return plan_path(np.asarray(poses, dtype=float), method=method)


@dataclasses.dataclass(frozen=True)
class Scenario:
    """The path-following test case; see the module docstring for each choice.

    ``None`` for a gain means "the block's documented default".
    """

    # --- path (6.1) ---------------------------------------------------------
    poses: tuple = PAPER_POSES  # (x m, y m, heading rad, curvature 1/m) per target
    planner: str = "algorithm1"  # plan_path method: "algorithm1" (the paper's) or "direct"
    # --- initial state --------------------------------------------------------
    s0_m: float = 0.0  # path parameter of the start point (m)
    y_e0_m: float = 30.0  # initial cross-track offset, left positive (m)
    u_cruise: float = 3.0  # cruise (surge) speed reference and initial surge speed (m/s)
    v0_mps: float | None = None  # initial sway (m/s); None: drift_mean_sway / d22
    # --- sea ------------------------------------------------------------------
    hs_m: float = 3.8  # significant wave height H_1/3 (m), paper Section 6
    seed: int = 1  # white-noise seed (same sea for every loop)
    noise_dt_s: float = 0.1  # sample time of the white-noise inputs (s)
    current_speed: float = 0.0  # constant current (m/s); the paper's drift comes from waves
    current_dir: float = 0.0  # direction the current flows towards (rad)
    drift_scale: float = 1.0  # factor on the wave block's drift loads, mean and varying (-)
    # --- simulation -----------------------------------------------------------
    dt_s: float = 0.05  # RK4 step (s)
    t_final_s: float | None = None  # None: until end_margin_m before the path end at u_cruise
    end_margin_m: float = 250.0  # stop this far before the path end at u_cruise (m)
    ye_guard_m: float = 300.0  # |y_e| beyond this stops the run as diverged (m)
    # --- FT-ESO (14), paper Section 6 --------------------------------------------
    lambda1: float = 20.0
    lambda2: float = 400.0
    rho1: float = 0.9
    # --- FT-LOS (34) and path law (35) ------------------------------------------
    Delta: float = 15.0  # FT-LOS look-ahead (m^rho2), chosen (see module docstring)
    rho2: float = 0.45
    k1: float = 0.5
    # --- baselines ---------------------------------------------------------------
    Delta_alos: float = 381.0  # ALOS look-ahead, the paper's 5 L (m)
    gamma_alos: float | None = None  # ALOS adaptation gain (block default)
    Delta_ilos: float = 381.0  # ILOS look-ahead, the paper's 5 L (m)
    sigma_ilos: float | None = None  # ILOS integral gain (block default)
    # --- heading command filter (chosen: block defaults) ----------------------------
    rate_feedforward: bool = False  # feed gamma_p' forward into the heading filter (see above)
    # --- sensors (beyond the paper; see above) ------------------------------------------
    navigation: bool = False  # noisy compass and rate gyro through the navigation filter
    sensor_noise: bool = False  # noisy compass and rate gyro (fed raw unless navigation)
    gyro_bias_degps: float = 0.0  # constant rate-gyro bias in that noise (deg/s)
    omega_f: float | None = 1.0  # filter natural frequency (rad/s), chosen (see above)
    zeta_f: float | None = None  # filter damping (block default)
    # --- FGO (45)-(46), paper Section 6 -------------------------------------------
    lambda3: float = 10.0
    lambda4: float = 25.0
    lambda5: float = 10.0
    lambda6: float = 25.0
    rho3: float = 0.9
    rho4: float = 0.9
    # --- surge (48) and heading (49)-(50), paper Section 6 --------------------------
    k2: float = 20.0
    k3: float = 0.2
    rho5: float | None = None  # not in the paper (block default)
    a_tsm: float = 5.0  # the paper's beta1
    b_tsm: float = 0.5  # the paper's beta2
    p1: int = 7
    q1: int = 9
    k4: float = 2.5
    k5: float | None = None  # not in the paper (block default)
    rho6: float | None = None  # not in the paper (block default)
    # --- metrics ------------------------------------------------------------------
    settle_fraction: float = 0.05  # settling band, fraction of |y_e(0)| (-)
    steady_start_s: float = 600.0  # start of the steady-state window (s)

    def __post_init__(self):
        for name in ("u_cruise", "dt_s", "noise_dt_s", "hs_m", "end_margin_m", "ye_guard_m",
                     "settle_fraction", "steady_start_s"):  # fmt: skip
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"Scenario.{name} must be a positive number, got {value!r}")
        ratio = self.noise_dt_s / self.dt_s
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"Scenario.noise_dt_s ({self.noise_dt_s}) must be a whole multiple of dt_s ({self.dt_s})"
            )
        if not (isinstance(self.gyro_bias_degps, (int, float)) and math.isfinite(self.gyro_bias_degps)):
            raise ValueError(f"Scenario.gyro_bias_degps must be finite, got {self.gyro_bias_degps!r}")
        if self.t_final_s is not None and not (math.isfinite(self.t_final_s) and self.t_final_s > 0):
            raise ValueError(f"Scenario.t_final_s must be positive, got {self.t_final_s!r}")
        if not math.isfinite(self.y_e0_m) or self.y_e0_m == 0.0:
            raise ValueError(f"Scenario.y_e0_m must be a finite non-zero offset, got {self.y_e0_m!r}")
        if self.planner not in ("algorithm1", "direct"):
            raise ValueError(f"Scenario.planner must be 'algorithm1' or 'direct', got {self.planner!r}")
        if not (isinstance(self.drift_scale, (int, float)) and math.isfinite(self.drift_scale) and self.drift_scale >= 0):
            raise ValueError(f"Scenario.drift_scale must be a finite number >= 0, got {self.drift_scale!r}")

    # -- derived quantities ---------------------------------------------------------
    def path(self):
        """The :class:`ReferencePath` through :attr:`poses`, planned with :attr:`planner`."""
        return plan_scenario_path(tuple(tuple(float(v) for v in p) for p in self.poses), self.planner)

    def initial_pose(self):
        """``(x0, y0, psi0)``: ``y_e0_m`` to the left of the path point ``s0_m``."""
        path = self.path()
        if not 0.0 <= self.s0_m < path.length:
            raise ValueError(f"Scenario.s0_m ({self.s0_m}) must lie in [0, path length {path.length:.1f})")
        xp, yp, theta, _kappa = (float(np.asarray(a).ravel()[0]) for a in path.evaluate(np.array([self.s0_m])))
        # y_e = -(x - x_p) sin(theta) + (y - y_p) cos(theta): the left normal.
        return xp - self.y_e0_m * math.sin(theta), yp + self.y_e0_m * math.cos(theta), theta

    def initial_sway(self) -> float:
        """Initial sway ``v0``: given, or the steady sway of the mean sway drift load."""
        if self.v0_mps is not None:
            return float(self.v0_mps)
        from amsv_blocks import vessel, waves

        return waves.DEFAULT_PARAMS["drift_mean_sway"] / vessel.DEFAULT_PARAMS["d22"]

    def loop_options(self) -> dict:
        """Keyword options of ``systems.loops.build_loop`` (beyond block parameters)."""
        opts = {"rate_feedforward": bool(self.rate_feedforward)}
        if self.navigation or self.sensor_noise:
            opts.update(navigation=bool(self.navigation), sensor_noise=True)
        return opts

    def t_final(self) -> float:
        """Simulated time: given, or the time to run to ``end_margin_m`` before the end."""
        if self.t_final_s is not None:
            return float(self.t_final_s)
        run = self.path().length - self.s0_m - self.end_margin_m
        if run <= 0:
            raise ValueError("Scenario: the path is shorter than s0_m + end_margin_m")
        return math.floor(run / self.u_cruise)

    def block_params(self, guidance: str) -> dict:
        """Block parameter overrides of one loop (``None`` fields left out)."""
        if guidance not in _GUIDANCE_KEYS:
            raise ValueError(f"guidance must be one of {tuple(_GUIDANCE_KEYS)}, got {guidance!r}")
        keys = _COMMON_KEYS + _GUIDANCE_KEYS[guidance]
        params = {k: getattr(self, k) for k in keys if getattr(self, k) is not None}
        params["hs"] = self.hs_m
        if self.drift_scale != 1.0:
            from amsv_blocks import waves

            for key in _DRIFT_KEYS:
                params[key] = self.drift_scale * waves.DEFAULT_PARAMS[key]
        return params


#: The paper's scenario with this project's documented choices.
PAPER_SCENARIO = Scenario()


def quick_scenario(t_final_s: float = 300.0, **changes) -> Scenario:
    """A shortened scenario (the first ``t_final_s`` seconds) for CI and tests.

    The steady-state window starts at half the run so every metric exists.
    """
    changes.setdefault("steady_start_s", 0.5 * t_final_s)
    return dataclasses.replace(PAPER_SCENARIO, t_final_s=t_final_s, **changes)
