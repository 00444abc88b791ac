"""Integral line-of-sight (ILOS) guidance, the second baseline.

Borhaug, Pavlov & Pettersen (2008), "Integral LOS control for path
following of underactuated marine surface vessels in the presence of
constant ocean currents", Proc. 47th IEEE CDC, 4984-4991::

    psi_los = gamma_p - atan((y_e + sigma y_int) / Delta)
    y_int'  = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)

The integral ``y_int`` (s) is scaled by ``Delta / (Delta^2 + (.)^2)`` so it
winds up slowly when the ship is far from the path (the paper's
anti-windup argument). MSS's ``ILOSpsi.m`` implements the same law in
discrete time (its ``kappa`` is ``sigma``).

For a uniform interface with the other guidance blocks the integral action
is also reported as the equivalent crab angle it compensates,

    beta_hat = atan((y_e + sigma y_int) / Delta) - atan(y_e / Delta),

so that ``psi_los = gamma_p - atan(y_e / Delta) - beta_hat`` exactly as in
(34) and ALOS; on the path (``y_e = 0``) it is ``atan(sigma y_int / Delta)``.
The input ``U`` is part of that uniform interface; the 2008 law does not
use it.

Sign conventions are those of (34): ``y_e > 0`` to the left of the path.

Defaults (not in the paper, which gives no ILOS gains):

* ``Delta_ilos = 381 m``: the FT-LOS look-ahead (5 L), so that the
  comparison changes only the guidance law.
* ``sigma_ilos = 1.5 m/s``: linearising about ``y_e = 0`` with a constant
  crab angle gives ``y_e'' + (U / Delta) y_e' + (U sigma / Delta^2) y_e = 0``,
  damping ``zeta = sqrt(U / sigma) / 2``; ``sigma = U / (4 zeta^2)`` with
  ``zeta = 1/sqrt(2)`` at a 3 m/s cruise speed gives 1.5 m/s. (The 2008
  paper requires ``sigma > 0`` and a look-ahead large enough against the
  current; 381 m is ample.)

Anti-windup. The ``Delta / (Delta^2 + (.)^2)`` scaling limits the
integration rate far from the path, but not while the heading loop is
saturated near it. ``SPEC_AW`` (``ilos_block(..., anti_windup=True)``,
what ``build_loop`` uses) adds the inputs ``tau_r_c`` (commanded yaw
moment) and ``tau_r`` (applied, from the actuator), read by the update
only, and runs conditional integration
(``amsv_blocks.actuator.aw_clamp_gate``)::

    y_int' = g * Delta y_e / (Delta^2 + (y_e + sigma y_int)^2),
    g = aw_clamp_gate(tau_r_c - tau_r, -y_int'_raw)

(``d psi_los / d y_int = -(sigma / Delta) / (1 + (.)^2) < 0`` and the
heading law's moment grows with ``psi_d``, so ``d tau_r_c / d y_int < 0``:
the drive is ``-y_int'``). With the limits off ``tau_r_c == tau_r``,
``g = 1`` and the update is the 2008 law bit for bit.

Capture option: the look-ahead ``Delta(y_e)`` of
``amsv_blocks.linear_los.capture_lookahead`` (``Delta_far_ilos``,
``k_ilos``; ``k_ilos = 0``, the default, is the constant ``Delta_ilos`` bit
for bit), used alike in the heading command, the integral's scaling and
the reported crab angle.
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
    "ILOS",
    "ilos_gains",
    "DEFAULT_PARAMS",
    "SPEC",
    "SPEC_AW",
    "ilos_block",
    "ilos_update",
    "ilos_aw_update",
    "ilos_output",
    "validate_params",
]

DEFAULT_PARAMS = {
    "Delta_ilos": 381.0,  # ILOS look-ahead distance (m)
    "sigma_ilos": 1.5,  # ILOS integral gain (m/s)
    "Delta_far_ilos": 381.0,  # capture option: look-ahead far from the path (m)
    "k_ilos": 0.0,  # capture option: inverse square width of the change (1/m^2); 0 = off
}


def validate_params(p: dict) -> dict:
    """Check the ILOS gains in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["Delta_ilos"] = check_positive("Delta_ilos", p["Delta_ilos"])
    p["sigma_ilos"] = check_positive("sigma_ilos", p["sigma_ilos"])
    check_capture(p, "Delta_far_ilos", "k_ilos")
    return p


@compilable
def ilos_update(t, x, u, Delta_ilos, sigma_ilos, Delta_far_ilos, k_ilos):
    """Right-hand side ``(y_int',)`` of the ILOS integral law.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[y_int]``.
    u : array_like
        ``[y_e, gamma_p, U]``.
    Delta_ilos, sigma_ilos : float
        Look-ahead on the path (m) and integral gain (m/s).
    Delta_far_ilos, k_ilos : float
        The capture option (far look-ahead, m; width parameter, 1/m^2).

    Returns
    -------
    tuple of float
    """
    y_e = u[0]
    delta = capture_lookahead(y_e, Delta_ilos, Delta_far_ilos, k_ilos)
    arg = y_e + sigma_ilos * x[0]
    return (delta * y_e / (delta * delta + arg * arg),)


@compilable
def ilos_aw_update(t, x, u, Delta_ilos, sigma_ilos, Delta_far_ilos, k_ilos):
    """Right-hand side ``(y_int',)`` with conditional-integration anti-windup.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[y_int]``.
    u : array_like
        ``[y_e, gamma_p, U, tau_r_c, tau_r]``: the plain law's inputs, the
        commanded and the applied yaw moment (N m).
    Delta_ilos, sigma_ilos : float
        Look-ahead on the path (m) and integral gain (m/s).
    Delta_far_ilos, k_ilos : float
        The capture option (far look-ahead, m; width parameter, 1/m^2).

    Returns
    -------
    tuple of float
        ``(g * y_int'_raw,)``, ``g = aw_clamp_gate(tau_r_c - tau_r, -y_int'_raw)``.
    """
    y_e = u[0]
    delta = capture_lookahead(y_e, Delta_ilos, Delta_far_ilos, k_ilos)
    arg = y_e + sigma_ilos * x[0]
    rate = delta * y_e / (delta * delta + arg * arg)
    # a larger y_int lowers psi_los and tau_r_c: the drive is -rate
    return (aw_clamp_gate(u[3] - u[4], -rate) * rate,)


@compilable
def ilos_output(t, x, u, Delta_ilos, sigma_ilos, Delta_far_ilos, k_ilos):
    """Outputs ``(psi_los, beta_hat)``, ``beta_hat`` the integral action's crab angle.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[y_int]``.
    u : array_like
        ``[y_e, gamma_p, U]``.
    Delta_ilos, sigma_ilos : float
        Look-ahead on the path (m) and integral gain (m/s).
    Delta_far_ilos, k_ilos : float
        The capture option (far look-ahead, m; width parameter, 1/m^2).

    Returns
    -------
    tuple of float
    """
    y_e = u[0]
    delta = capture_lookahead(y_e, Delta_ilos, Delta_far_ilos, k_ilos)
    full = math.atan((y_e + sigma_ilos * x[0]) / delta)
    return (wrap_s(u[1] - full), full - math.atan(y_e / delta))


SPEC = BlockSpec(
    name="ilos",
    states=("y_int",),
    inputs=("y_e", "gamma_p", "U"),
    outputs=("psi_los", "beta_hat"),
    defaults=DEFAULT_PARAMS,
    update=ilos_update,
    output=ilos_output,
    feedthrough={"psi_los": ("y_e", "gamma_p"), "beta_hat": ("y_e",)},
    validate=validate_params,
)

#: ILOS with anti-windup: two more inputs, read by the update only.
SPEC_AW = dataclasses.replace(SPEC, inputs=SPEC.inputs + ("tau_r_c", "tau_r"), update=ilos_aw_update)


def ilos_block(params: dict | None = None, name: str = "ilos", anti_windup: bool = False) -> Block:
    """ILOS guidance as a ``control.NonlinearIOSystem``.

    States
    ------
    y_int : integral state (s)

    Inputs
    ------
    y_e : cross-track error (m)
    gamma_p : path tangent angle (rad)
    U : speed over ground (m/s), unused by the law
    tau_r_c, tau_r : commanded and applied yaw moment (N m), with
        ``anti_windup`` only

    Outputs
    -------
    psi_los : heading command (rad), wrapped to ``(-pi, pi]``
    beta_hat : equivalent crab angle of the integral action (rad)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``Delta_ilos``, ``sigma_ilos``;
        the capture option ``Delta_far_ilos``, ``k_ilos``).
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


def ilos_gains(z, speed: float, length: float) -> dict:
    """ILOS's gains at a point of its dimensionless gain space.

    ``Delta_ilos = delta L`` and, linearised about the path, the integral's
    damping ratio ``zeta``: ``sigma_ilos = U / (4 zeta^2)``.

    Parameters
    ----------
    z : Mapping
        ``delta`` (-) and ``zeta`` (-).
    speed : float
        Cruise speed ``U`` (m/s).
    length : float
        Ship length ``L`` (m).

    Returns
    -------
    dict
        ``Delta_ilos`` (m), ``sigma_ilos`` (m/s).
    """
    return {"Delta_ilos": float(z["delta"]) * length, "sigma_ilos": speed / (4.0 * float(z["zeta"]) ** 2)}


#: The paper's baseline: integral LOS (Borhaug, Pavlov & Pettersen 2008), anti-windup on; its crab estimate is the loop's
#: ``beta_hat``. The anti-windup reads the commanded yaw moment and its saturation (not the lagged
#: applied moment: the lag's tracking error is no saturation).
ILOS = GuidanceLaw(
    name="ilos",
    blocks={"ilos": GuidanceBlock(ilos_block, DEFAULT_PARAMS, {"anti_windup": True})},
    connections=(
        ("ilos.y_e", "reference.y_e"),
        ("ilos.gamma_p", "reference.gamma_p"),
        ("ilos.U", "vessel.U"),
        ("ilos.tau_r_c", "heading.tau_r"),
        ("ilos.tau_r", "actuator.tau_r_sat"),
    ),
    psi_los="ilos.psi_los",
    beta_hat="ilos.beta_hat",
    gains=(LOOKAHEAD, DAMPING),
    block_gains=ilos_gains,
    capture=Capture("Delta_ilos", "Delta_far_ilos", "k_ilos"),
    kind="baseline",
    doc="integral LOS (Borhaug, Pavlov & Pettersen 2008), anti-windup on",
)
