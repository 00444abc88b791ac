"""Heading controller designed for the thrusters as they are: a lag-aware PD with a wave-free disturbance estimate.

The paper's heading law (49)-(50) is a terminal sliding mode with a reaching
gain ``m33 k4`` of about 1e10 N m per rad/s: a loop some 5 rad/s wide, fed
the FGO's estimate ``tau3_hat`` of the *whole* yaw disturbance, the sea's
first-order (wave-frequency) moment included. With an ideal actuator it
cancels the waves one for one; behind the supply vessel's 1 s thrust lag and
its 7.8e6 N m (``amsv_blocks.actuator``) it bangs between the limits every
5-10 s (``docs/actuators.md``). This block is the loops' heading controller
with ``build_loop(..., heading="actuator")``, the default with the thruster
limits on. Same inputs and outputs as (49)-(50), so it is a drop-in.

Design model: the nominal yaw dynamics behind a first-order thrust lag
``T_h`` (the actuator's ``T_r_act``, 1 s for the supply vessel)::

    psi' = r,   m33 r' = -d33 r + tau + tau_3,   T_h tau' = tau_c - tau

Control law, with ``psi_t = wrap(psi - psi_d)``, ``r_t = r - psi_d'``,
``u = U cos(beta_hat)``, ``v = U sin(beta_hat)``::

    s_psi = r_t + sat((k_p / k_d) psi_t, r_h_max)
    tau_c = tau_ref - (m11 - m22) u v - tau3_lp - k_d s_psi

    tau_ref'' = omega_ff^2 (m33 psi_d'' + d33 psi_d' - tau_ref) - 2 omega_ff tau_ref'
    tau3_lp'  = omega_d (tau3_hat - tau3_lp)

* **Bandwidth from the actuator.** For small errors the law is a PD,
  ``-k_p psi_t - k_d r_t``, whose gains place the three poles of the error
  dynamics (heading, yaw rate and the thrust lag) at
  ``(s + p)(s^2 + 2 zeta_h omega_h s + omega_h^2)``. Without a feedback of
  the actuator state the third pole is fixed by the sum of the poles,
  ``p = 1/T_h + d33/m33 - 2 zeta_h omega_h``, and (``pd_gains``)::

      k_d = m33 T_h (omega_h^2 + 2 zeta_h omega_h p) - d33
      k_p = m33 T_h p omega_h^2

  (``T_h -> 0``: the plain PD ``k_d = 2 zeta_h omega_h m33 - d33``,
  ``k_p = m33 omega_h^2``). ``omega_h = 0.1 rad/s`` is ten times below the
  lag's 1 rad/s (6 deg of phase) and three times below the wave band
  (0.05-0.3 Hz = 0.31-1.9 rad/s), so the loop rides the waves' first-order
  yaw motion instead of fighting it; it holds the directionally unstable
  ship at 2-3 m/s (``docs/actuators.md``). ``zeta_h = 0.8``.
* **Wave-free feed-forward.** The reference moment
  ``m33 psi_d'' + d33 psi_d'`` goes through a critically damped low-pass at
  ``omega_ff = 0.1 rad/s`` (-32 dB at the Pierson-Moskowitz peak of
  H1/3 = 3.8 m, 0.64 rad/s): the guidance's wave-frequency content
  (``psi_d''`` of the command filter is 90 % wave band, 8e6 N m RMS in the
  paper sea) is not passed to the thrusters. The FGO's estimate ``tau3_hat``
  goes through a first-order low-pass at ``omega_d = 0.05 rad/s``
  (-22 dB at 0.64 rad/s): the sea's first-order yaw moment is ridden, its
  slowly varying part (drift, model error) cancelled. The nominal Munk
  moment ``(m11 - m22) u v`` is fed forward unfiltered: it is a feedback of
  the sway the ship's directional instability comes from, and delaying its
  cancellation through the low-pass lost the path in the full loops
  (measured, ``docs/actuators.md``).
* **Anti-windup consistent with the saturation.** The block integrates
  nothing of the heading error; its states filter a command and the FGO's
  estimate, and the FGO is fed the *applied* moment (the actuator's
  output), so neither winds up behind a saturated or lagging thruster. A
  large heading error commands a yaw-rate error of at most
  ``r_h_max = 0.005 rad/s`` (``k_d r_h_max = 1.6e6 N m``, a fifth of the
  7.8e6 N m): the ship slews at a rate the thrusters hold instead of
  banging between the limits, and the PD takes over inside
  ``|psi_t| < r_h_max k_d / k_p`` (2.2 deg).

``s_psi`` is the counterpart of the surface (49): 0 on the commanded
heading. The baselines' anti-windup reads the command ``tau_r`` as before.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .actuator import SUPPLY_T_THRUSTER, saturate
from .utils import check_positive, wrap_s
from .vessel import nominal_params

__all__ = [
    "DEFAULT_PARAMS",
    "SPEC",
    "heading_lag_block",
    "heading_lag_update",
    "reference_moment",
    "heading_lag_output",
    "pd_gains",
    "validate_params",
]

_NOMINAL = nominal_params()

DEFAULT_PARAMS = {
    "omega_h": 0.1,  # closed-loop heading bandwidth (rad/s): a decade below the thrust lag, below the wave band
    "zeta_h": 0.8,  # closed-loop heading damping ratio (-)
    "T_h": SUPPLY_T_THRUSTER,  # thrust lag the design assumes (s); 0 = an ideal actuator
    "r_h_max": 0.005,  # largest yaw-rate error the heading error may command (rad/s); inf = a plain PD
    "omega_ff": 0.1,  # corner of the reference-moment low-pass (rad/s), below the 0.31-1.9 rad/s wave band
    "omega_d": 0.05,  # corner of the low-pass of the FGO's yaw estimate (rad/s)
    "m11_nom": _NOMINAL["m11_nom"],  # nominal surge inertia (kg)
    "m22_nom": _NOMINAL["m22_nom"],  # nominal sway inertia (kg)
    "m33_nom": _NOMINAL["m33_nom"],  # nominal yaw inertia (kg m^2)
    "d33_nom": _NOMINAL["d33_nom"],  # nominal yaw damping (kg m^2/s)
}


def validate_params(p: dict) -> dict:
    """Check the design parameters in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.

    Raises
    ------
    ValueError
        A non-positive bandwidth, damping, inertia or low-pass frequency, a
        negative lag or damping coefficient, or a design whose third pole
        ``p = 1/T_h + d33/m33 - 2 zeta_h omega_h`` is not positive (a
        bandwidth the lag cannot give).
    """
    for key in ("omega_h", "zeta_h", "r_h_max", "omega_ff", "omega_d", "m11_nom", "m22_nom", "m33_nom"):
        p[key] = check_positive(key, p[key])
    p["T_h"] = check_positive("T_h", p["T_h"], allow_zero=True)
    p["d33_nom"] = check_positive("d33_nom", p["d33_nom"], allow_zero=True)
    if p["T_h"] > 0.0:
        pole = 1.0 / p["T_h"] + p["d33_nom"] / p["m33_nom"] - 2.0 * p["zeta_h"] * p["omega_h"]
        if not pole > 0.0:
            raise ValueError(
                f"heading_lag: omega_h = {p['omega_h']!r} rad/s with zeta_h = {p['zeta_h']!r} is too fast for the "
                f"thrust lag T_h = {p['T_h']!r} s (third pole {pole:.3g} rad/s must be > 0; "
                f"keep 2 zeta_h omega_h < 1/T_h)"
            )
    return p


@compilable
def pd_gains(omega_h, zeta_h, T_h, m33_nom, d33_nom):
    """The PD gains ``(k_p, k_d)`` that place the lagged yaw loop's poles (module docstring).

    Parameters
    ----------
    omega_h, zeta_h : float
        Bandwidth (rad/s) and damping (-) of the dominant pole pair.
    T_h : float
        Thrust lag of the design (s); 0: no lag (a plain PD).
    m33_nom, d33_nom : float
        Nominal yaw inertia and damping.

    Returns
    -------
    tuple of float
        ``(k_p, k_d)`` in N m/rad and N m s/rad.
    """
    if T_h <= 0.0:
        return m33_nom * omega_h * omega_h, m33_nom * 2.0 * zeta_h * omega_h - d33_nom
    pole = 1.0 / T_h + d33_nom / m33_nom - 2.0 * zeta_h * omega_h
    k_d = m33_nom * T_h * (omega_h * omega_h + 2.0 * zeta_h * omega_h * pole) - d33_nom
    k_p = m33_nom * T_h * pole * omega_h * omega_h
    return k_p, k_d


@compilable
def reference_moment(u, m33_nom, d33_nom):
    """The reference moment before its low-pass, ``m33 psi_d'' + d33 psi_d'``.

    Parameters
    ----------
    u : array_like
        ``[psi, r, U, beta_hat, psi_d, psi_d_dot, psi_d_ddot, tau3_hat]``.
    m33_nom, d33_nom : float
        The nominal yaw inertia and damping.

    Returns
    -------
    float
        N m.
    """
    return m33_nom * u[6] + d33_nom * u[5]


@compilable
def heading_lag_update(t, x, u, omega_ff, omega_d, m33_nom, d33_nom):
    """Right-hand side of the two low-passes, ``(tau_ref', tau_ref_dot', tau3_lp')``.

    ``tau_ref'' = omega_ff^2 (m33 psi_d'' + d33 psi_d' - tau_ref) - 2 omega_ff tau_ref'``
    (critically damped) and ``tau3_lp' = omega_d (tau3_hat - tau3_lp)``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[tau_ref, tau_ref_dot, tau3_lp]`` (N m, N m/s, N m).
    u : array_like
        ``[psi, r, U, beta_hat, psi_d, psi_d_dot, psi_d_ddot, tau3_hat]``.
    omega_ff, omega_d : float
        Corners of the reference and the disturbance low-passes (rad/s).
    m33_nom, d33_nom : float
        The nominal yaw inertia and damping.

    Returns
    -------
    tuple of float
    """
    m_ref = reference_moment(u, m33_nom, d33_nom)
    return (
        x[1],
        omega_ff * omega_ff * (m_ref - x[0]) - 2.0 * omega_ff * x[1],
        omega_d * (u[7] - x[2]),
    )


@compilable
def heading_lag_output(t, x, u, omega_h, zeta_h, T_h, r_h_max, m11_nom, m22_nom, m33_nom, d33_nom):
    """Outputs ``(tau_r, s_psi)``: the commanded yaw moment and the PD's error combination.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[tau_ref, tau_ref_dot, tau3_lp]``.
    u : array_like
        ``[psi, r, U, beta_hat, psi_d, psi_d_dot, psi_d_ddot, tau3_hat]``;
        ``psi_d''`` and ``tau3_hat`` are read by the update only.
    omega_h, zeta_h, T_h, r_h_max, m11_nom, m22_nom, m33_nom, d33_nom : float
        See ``DEFAULT_PARAMS``.

    Returns
    -------
    tuple of float
        ``(tau_r, s_psi)`` in N m and rad/s.
    """
    k_p, k_d = pd_gains(omega_h, zeta_h, T_h, m33_nom, d33_nom)
    psi_t = wrap_s(u[0] - u[4])
    s_psi = u[1] - u[5] + saturate((k_p / k_d) * psi_t, r_h_max)
    munk = (m11_nom - m22_nom) * u[2] * u[2] * math.cos(u[3]) * math.sin(u[3])
    return x[0] - munk - x[2] - k_d * s_psi, s_psi


SPEC = BlockSpec(
    name="heading",
    states=("tau_ref", "tau_ref_dot", "tau3_lp"),
    inputs=("psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot", "psi_d_ddot", "tau3_hat"),
    outputs=("tau_r", "s_psi"),
    defaults=DEFAULT_PARAMS,
    output=heading_lag_output,
    update=heading_lag_update,
    feedthrough={
        "tau_r": ("psi", "r", "U", "beta_hat", "psi_d", "psi_d_dot"),
        "s_psi": ("psi", "r", "psi_d", "psi_d_dot"),
    },
    validate=validate_params,
)


def heading_lag_block(params: dict | None = None, name: str = "heading") -> Block:
    """Lag-aware PD heading controller with a low-passed disturbance estimate (module docstring).

    States
    ------
    tau3_lp : the FGO's yaw estimate below the wave band (N m)

    Inputs
    ------
    psi : heading (rad)
    r : yaw rate (rad/s)
    U : speed over ground (m/s)
    beta_hat : sideslip estimate (rad)
    psi_d, psi_d_dot, psi_d_ddot : heading command and its derivatives
        (rad, rad/s, rad/s^2), from the command filter
    tau3_hat : yaw disturbance estimate of the FGO (N m), read through the
        low-pass only (no direct feedthrough)

    Outputs
    -------
    tau_r : yaw moment command (N m), the loop's ``tau_r_c`` (to the actuator)
    s_psi : ``r_t + (k_p / k_d) psi_t`` (rad/s)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``: ``omega_h``, ``zeta_h``, ``T_h``,
        ``omega_d`` and the nominal model.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A bad value or an unknown key (named); a bandwidth the lag cannot
        give (``2 zeta_h omega_h`` not below ``1/T_h + d33/m33``).
    """
    return make_block(SPEC, params, name)
