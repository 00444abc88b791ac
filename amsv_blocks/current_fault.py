"""A current step as a force: the sea's loads plus the damping of a current, in a window.

With the supply vessel's linear damping a current of body-axis velocity
``(u_c, v_c)`` acts through the damping of the relative velocity, so it is
the body-axis force ``(d11 u_c, d22 v_c)`` on the ship; the added-mass
term of the turning frame is left out. The block sits between the wave
block and the vessel; ``cur_on`` (an input, ``amsv_blocks.faults``) opens
the window. ``d11``, ``d22`` are the vessel's own keys: the plant's values.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, make_block
from .utils import check_finite, check_positive
from .vessel import DEFAULT_PARAMS as _VESSEL

__all__ = ["DEFAULT_PARAMS", "SPEC", "current_fault_block", "current_fault_output"]

# ----------------------------------------------------------------------------------------------

#: Keys of the current block (with the plant's damping ``d11``, ``d22``: the vessel's values).
DEFAULT_PARAMS = {
    "cur_speed": 0.5,  # current speed in the window (m/s)
    "cur_dir": 0.5 * math.pi,  # direction it flows towards, world frame (rad)
    "d11": _VESSEL["d11"],  # the plant's surge damping (kg/s)
    "d22": _VESSEL["d22"],  # the plant's sway damping (kg/s)
}


def _validate(p: dict) -> dict:
    p["cur_speed"] = check_positive("cur_speed", p["cur_speed"], allow_zero=True)
    p["cur_dir"] = check_finite("cur_dir", p["cur_dir"])
    for key in ("d11", "d22"):
        p[key] = check_positive(key, p[key])
    return p


def current_fault_output(t, x, u, cur_speed, cur_dir, d11, d22):
    """The sea's loads plus the current's damping force in the window.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[tau_w[0], tau_w[1], tau_w[2], psi, cur_on]``.
    cur_speed, cur_dir : float
        Current speed (m/s) and direction (rad).
    d11, d22 : float
        The plant's linear damping (kg/s).

    Returns
    -------
    tuple of float
        ``(tau_d[0], tau_d[1], tau_d[2], on)``.
    """
    if u[4] > 0.5:
        ang = cur_dir - u[3]
        return (u[0] + d11 * cur_speed * math.cos(ang), u[1] + d22 * cur_speed * math.sin(ang), u[2], 1.0)
    return (u[0], u[1], u[2], 0.0)


SPEC = BlockSpec(
    name="current_fault",
    states=(),
    inputs=("tau_w[0]", "tau_w[1]", "tau_w[2]", "psi", "cur_on"),
    outputs=("tau_d[0]", "tau_d[1]", "tau_d[2]", "on"),
    defaults=DEFAULT_PARAMS,
    output=current_fault_output,
    feedthrough={"tau_d[0]": ("tau_w[0]", "psi", "cur_on"), "tau_d[1]": ("tau_w[1]", "psi", "cur_on"),
                 "tau_d[2]": ("tau_w[2]",), "on": ("cur_on",)},
    validate=_validate,
)


def current_fault_block(params: dict | None = None, name: str = "current_fault") -> Block:
    """The current step between the sea and the ship (module docstring).

    Inputs
    ------
    tau_w[0], tau_w[1], tau_w[2] : the sea's loads (N, N, N m)
    psi : heading (rad)
    cur_on : 1 while the current flows

    Outputs
    -------
    tau_d[0], tau_d[1], tau_d[2] : the loads on the ship (N, N, N m)
    on : 1 while the current flows (the fault's log)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.
    name : str
        System name.

    Returns
    -------
    Block
    """
    return make_block(SPEC, params, name)
