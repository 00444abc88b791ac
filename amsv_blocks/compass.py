"""Gyro compass: the heading with its noise and bias, and a frozen output as a fault.

Not in the paper. The compass reports ``psi_m = psi + compass_bias + n_psi``
with the white noise ``n_psi`` an input (drawn from a seed by
``amsv_blocks.navigation.sensor_noise``, density ``nav_sigma_psi``: 0.1 deg
sqrt(s), 0.32 deg RMS per 0.1 s sample, inside the 0.1-0.5 deg RMS of marine
gyro compasses).
``compass_bias`` is a constant mounting / settle-point error.

A frozen compass (input ``compass_frz = 1``, ``amsv_blocks.faults``) repeats
the last heading it read. Nothing in a block may keep a value, so the block
has one state ``h``, the heading it last read: ``h' = r`` while it works
(with ``h(0) = psi(0)``, set by ``systems.start.initial_state``, it equals
``psi`` to the integrator's rounding: both integrate the same ``r`` at
the same stages) and ``h' = 0`` while frozen::

    psi_m = psi + compass_bias + n_psi      (compass_frz = 0)
    psi_m = h + compass_bias                (compass_frz = 1)

Output ``frozen`` logs the fault.
"""

from __future__ import annotations

from ._factory import Block, BlockSpec, make_block
from .utils import check_finite

__all__ = ["DEFAULT_PARAMS", "SPEC", "compass_block", "compass_update", "compass_output", "validate_params"]

DEFAULT_PARAMS = {
    "compass_bias": 0.0,  # constant heading error (rad)
}


def validate_params(p: dict) -> dict:
    """Check ``compass_bias``; ``ValueError`` names it.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["compass_bias"] = check_finite("compass_bias", p["compass_bias"])
    return p


def compass_update(t, x, u):
    """``h' = r`` while working, 0 while frozen.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[h]``, the heading last read (rad).
    u : array_like
        ``[psi, r, n_psi, compass_frz]``.

    Returns
    -------
    tuple of float
    """
    if u[3] > 0.5:
        return (0.0,)
    return (u[1],)


def compass_output(t, x, u, compass_bias):
    """``(psi_m, frozen)``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[h]``.
    u : array_like
        ``[psi, r, n_psi, compass_frz]``.
    compass_bias : float
        Constant heading error (rad).

    Returns
    -------
    tuple of float
    """
    if u[3] > 0.5:
        return (x[0] + compass_bias, 1.0)
    return (u[0] + compass_bias + u[2], 0.0)


SPEC = BlockSpec(
    name="compass",
    states=("h",),
    inputs=("psi", "r", "n_psi", "compass_frz"),
    outputs=("psi_m", "frozen"),
    defaults=DEFAULT_PARAMS,
    update=compass_update,
    output=compass_output,
    feedthrough={"psi_m": ("psi", "n_psi", "compass_frz"), "frozen": ("compass_frz",)},
    validate=validate_params,
)


def compass_block(params: dict | None = None, name: str = "compass") -> Block:
    """Gyro compass as a ``control.NonlinearIOSystem`` (module docstring for the model).

    States
    ------
    h : the heading the compass last read (rad); start it at ``psi(0)``

    Inputs
    ------
    psi : true heading (rad)
    r : true yaw rate (rad/s)
    n_psi : compass noise (rad), held
    compass_frz : 1 while the compass is frozen, else 0

    Outputs
    -------
    psi_m : compass reading (rad)
    frozen : 1 while frozen (the fault's log)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``compass_bias``, rad).
    name : str
        System name.

    Returns
    -------
    Block
    """
    return make_block(SPEC, params, name)
