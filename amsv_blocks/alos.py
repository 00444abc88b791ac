"""Adaptive line-of-sight (ALOS) guidance, the first baseline.

Fossen, Pettersen & Galeazzi (2015), "Line-of-sight path following for
Dubins paths with adaptive sideslip compensation of drift forces", IEEE
Trans. Control Systems Technology 23(2), 820-827::

    psi_los   = gamma_p - beta_hat - atan(y_e / Delta)
    beta_hat' = gamma U Delta y_e / sqrt(Delta^2 + y_e^2)

``beta_hat`` estimates the (slowly varying) crab angle from the cross-track
error alone; the update law is the one that cancels the cross term of
``V = y_e^2 / 2 + (beta - beta_hat)^2 / (2 gamma)`` along
``y_e' = U sin(psi - gamma_p + beta)`` (the factor
``Delta / sqrt(Delta^2 + y_e^2)`` is ``cos(atan(y_e / Delta))``). MSS's
``ALOSpsi.m`` implements the later form of Fossen (2023) in discrete time,
in which the speed is absorbed in the gain (``gamma_h = gamma U``,
"typically 0.001", for look-ahead distances of 5-20 m of small craft); the
2015 form with ``U`` is used here because its damping does not depend on the
speed (below).

Sign conventions are those of (34): ``y_e > 0`` to the left of the path,
``psi_los = gamma_p - atan(...) - beta_hat``.

Defaults (not in the paper, which gives no ALOS gains):

* ``Delta_alos = 381 m``: the FT-LOS look-ahead (5 L), so that the
  comparison changes only the guidance law.
* ``gamma_alos = 3.5e-6 rad/m^2``: linearising about ``y_e = 0`` with a
  constant crab angle gives ``y_e'' + (U / Delta) y_e' + gamma U^2 y_e = 0``,
  damping ``zeta = 1 / (2 Delta sqrt(gamma))`` independent of ``U``;
  ``gamma = 1 / (2 Delta^2)`` gives ``zeta = 0.70`` (natural frequency
  ``U / (Delta sqrt(2))``, 5.6e-3 rad/s at 3 m/s). MSS's 0.001 at 3 m/s
  (``gamma = 3.3e-4``) would give ``zeta = 0.07`` with this look-ahead.

Anti-windup (not in the 2015 paper). In a loop with thruster limits the
adaptation must not integrate while the yaw moment it asks for cannot be
given. ``SPEC_AW`` (``alos_block(..., anti_windup=True)``, what
``build_loop`` uses) adds the inputs ``tau_r_c`` (commanded yaw moment) and
``tau_r`` (applied, from the actuator), read by the update only, and runs
conditional integration (``amsv_blocks.actuator.aw_clamp_gate``)::

    beta_hat' = g * gamma U Delta y_e / sqrt(Delta^2 + y_e^2),
    g = aw_clamp_gate(tau_r_c - tau_r, -beta_hat'_raw)

(``d psi_los / d beta_hat = -1`` and the heading law's moment grows with
``psi_d``, so ``d tau_r_c / d beta_hat < 0``: the drive is ``-beta_hat'``).
With the limits off ``tau_r_c == tau_r``, ``g = 1`` and the update is the
plain law bit for bit. Under a thruster lag the excess is also non-zero
while the thrust is still rising: the adaptation then waits for it.

Capture option: the look-ahead ``Delta(y_e)`` of
``amsv_blocks.linear_los.capture_lookahead`` (``Delta_far_alos``,
``k_alos``; ``k_alos = 0``, the default, is the constant ``Delta_alos`` bit
for bit), used alike in the heading command and the update law, as in
Fossen (2023).
"""

from __future__ import annotations

import dataclasses

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .guidance import DAMPING, LOOKAHEAD, Capture, GuidanceBlock, GuidanceLaw
from .actuator import aw_clamp_gate
from .linear_los import capture_lookahead, check_capture
from .utils import check_positive, wrap_s

__all__ = [
    "ALOS",
    "alos_gains",
    "DEFAULT_PARAMS",
    "SPEC",
    "SPEC_AW",
    "alos_block",
    "alos_update",
    "alos_aw_update",
    "alos_output",
    "validate_params",
]

DEFAULT_PARAMS = {
    "Delta_alos": 381.0,  # ALOS look-ahead distance (m)
    "gamma_alos": 3.5e-6,  # ALOS adaptation gain (rad/m^2)
    "Delta_far_alos": 381.0,  # capture option: look-ahead far from the path (m)
    "k_alos": 0.0,  # capture option: inverse square width of the change (1/m^2); 0 = off
}


def validate_params(p: dict) -> dict:
    """Check the ALOS gains in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["Delta_alos"] = check_positive("Delta_alos", p["Delta_alos"])
    p["gamma_alos"] = check_positive("gamma_alos", p["gamma_alos"])
    check_capture(p, "Delta_far_alos", "k_alos")
    return p


@compilable
def alos_update(t, x, u, Delta_alos, gamma_alos, Delta_far_alos, k_alos):
    """Right-hand side ``(beta_hat',)`` of the ALOS update law.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[beta_hat_alos]``.
    u : array_like
        ``[y_e, gamma_p, U]``.
    Delta_alos, gamma_alos : float
        Look-ahead on the path (m) and adaptation gain (rad/m^2).
    Delta_far_alos, k_alos : float
        The capture option (far look-ahead, m; width parameter, 1/m^2).

    Returns
    -------
    tuple of float
    """
    y_e = u[0]
    delta = capture_lookahead(y_e, Delta_alos, Delta_far_alos, k_alos)
    return (gamma_alos * u[2] * delta * y_e / math.hypot(delta, y_e),)


@compilable
def alos_aw_update(t, x, u, Delta_alos, gamma_alos, Delta_far_alos, k_alos):
    """Right-hand side ``(beta_hat',)`` with conditional-integration anti-windup.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[beta_hat_alos]``.
    u : array_like
        ``[y_e, gamma_p, U, tau_r_c, tau_r]``: the plain law's inputs, the
        commanded and the applied yaw moment (N m).
    Delta_alos, gamma_alos : float
        Look-ahead on the path (m) and adaptation gain (rad/m^2).
    Delta_far_alos, k_alos : float
        The capture option (far look-ahead, m; width parameter, 1/m^2).

    Returns
    -------
    tuple of float
        ``(g * beta_hat'_raw,)``, ``g = aw_clamp_gate(tau_r_c - tau_r, -beta_hat'_raw)``.
    """
    y_e = u[0]
    delta = capture_lookahead(y_e, Delta_alos, Delta_far_alos, k_alos)
    rate = gamma_alos * u[2] * delta * y_e / math.hypot(delta, y_e)
    # a larger beta_hat lowers psi_los and tau_r_c: the drive is -rate
    return (aw_clamp_gate(u[3] - u[4], -rate) * rate,)


@compilable
def alos_output(t, x, u, Delta_alos, Delta_far_alos, k_alos):
    """Outputs ``(psi_los, beta_hat)``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[beta_hat_alos]``.
    u : array_like
        ``[y_e, gamma_p, U]``.
    Delta_alos, Delta_far_alos, k_alos : float
        Look-ahead on the path (m) and the capture option.

    Returns
    -------
    tuple of float
    """
    beta_hat = x[0]
    delta = capture_lookahead(u[0], Delta_alos, Delta_far_alos, k_alos)
    return (wrap_s(u[1] - beta_hat - math.atan(u[0] / delta)), beta_hat)


SPEC = BlockSpec(
    name="alos",
    states=("beta_hat_alos",),
    inputs=("y_e", "gamma_p", "U"),
    outputs=("psi_los", "beta_hat"),
    defaults=DEFAULT_PARAMS,
    update=alos_update,
    output=alos_output,
    feedthrough={"psi_los": ("y_e", "gamma_p")},
    validate=validate_params,
)

#: ALOS with anti-windup: two more inputs, read by the update only.
SPEC_AW = dataclasses.replace(SPEC, inputs=SPEC.inputs + ("tau_r_c", "tau_r"), update=alos_aw_update)


def alos_block(params: dict | None = None, name: str = "alos", anti_windup: bool = False) -> Block:
    """ALOS guidance as a ``control.NonlinearIOSystem``.

    States
    ------
    beta_hat_alos : crab-angle estimate (rad)

    Inputs
    ------
    y_e : cross-track error (m)
    gamma_p : path tangent angle (rad)
    U : speed over ground (m/s)
    tau_r_c, tau_r : commanded and applied yaw moment (N m), with
        ``anti_windup`` only

    Outputs
    -------
    psi_los : heading command (rad), wrapped to ``(-pi, pi]``
    beta_hat : crab-angle estimate (rad)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``Delta_alos``, ``gamma_alos``;
        the capture option ``Delta_far_alos``, ``k_alos``).
    name : str
        System name.
    anti_windup : bool
        Build ``SPEC_AW`` (conditional integration while the actuator
        saturates; module docstring) instead of the plain law ``SPEC``.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A non-positive look-ahead or gain, or an unknown key.
    """
    return make_block(SPEC_AW if anti_windup else SPEC, params, name)


def alos_gains(z, speed: float, length: float) -> dict:
    """ALOS's gains at a point of its dimensionless gain space.

    ``Delta_alos = delta L`` and, linearised about the path, the crab
    estimate's damping ratio ``zeta``: ``gamma_alos = 1 / (4 zeta^2
    Delta^2)`` (the update carries ``U``: MSS's ``gamma_h = gamma U``).

    Parameters
    ----------
    z : Mapping
        ``delta`` (-) and ``zeta`` (-).
    speed : float
        Cruise speed (m/s), unused (the update carries ``U``).
    length : float
        Ship length ``L`` (m).

    Returns
    -------
    dict
        ``Delta_alos`` (m), ``gamma_alos`` (rad/m^2).
    """
    delta = float(z["delta"]) * length
    return {"Delta_alos": delta, "gamma_alos": 1.0 / (4.0 * float(z["zeta"]) ** 2 * delta**2)}


#: The paper's baseline: adaptive LOS (Fossen, Pettersen & Galeazzi 2015), anti-windup on; its crab estimate is the loop's
#: ``beta_hat``. The anti-windup reads the commanded yaw moment and its saturation (not the lagged
#: applied moment: the lag's tracking error is no saturation).
ALOS = GuidanceLaw(
    name="alos",
    blocks={"alos": GuidanceBlock(alos_block, DEFAULT_PARAMS, {"anti_windup": True})},
    connections=(
        ("alos.y_e", "reference.y_e"),
        ("alos.gamma_p", "reference.gamma_p"),
        ("alos.U", "vessel.U"),
        ("alos.tau_r_c", "heading.tau_r"),
        ("alos.tau_r", "actuator.tau_r_sat"),
    ),
    psi_los="alos.psi_los",
    beta_hat="alos.beta_hat",
    gains=(LOOKAHEAD, DAMPING),
    block_gains=alos_gains,
    capture=Capture("Delta_alos", "Delta_far_alos", "k_alos"),
    kind="baseline",
    doc="adaptive LOS (Fossen, Pettersen & Galeazzi 2015), anti-windup on",
)
