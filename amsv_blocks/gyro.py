"""Rate gyro: the yaw rate with white noise, a constant bias and a drifting bias.

Not in the paper. ``r_m = r + gyro_bias + b_r + n_r``: ``n_r`` is the white
noise (``amsv_blocks.navigation.sensor_noise``, density ``nav_sigma_r`` =
0.01 deg/s sqrt(s), an angle random walk of 0.6 deg/sqrt(h), a mid-grade
MEMS gyro), ``b_r`` the drifting bias, a random walk of intensity
``gyro_bias_rw`` drawn by ``gyro_drift`` from a seed (default 1e-5
rad/s/sqrt(s) = 0.034 deg/s after an hour, the rate the navigation filter's
bias model ``nav_q_b = 1e-10 rad^2/s^3`` assumes), plus any bias step a
fault adds (``amsv_blocks.faults``). Both arrive as inputs: the block draws
nothing.
"""

from __future__ import annotations

import numpy as np

from ._factory import Block, BlockSpec, make_block
from .utils import check_finite, check_positive, merge_params

__all__ = ["DEFAULT_PARAMS", "SPEC", "gyro_block", "gyro_output", "gyro_drift", "validate_params"]

DEFAULT_PARAMS = {
    "gyro_bias": 0.0,  # constant bias (rad/s)
    "gyro_bias_rw": 1.0e-5,  # bias random-walk intensity (rad/s/sqrt(s)), read by gyro_drift
}


def validate_params(p: dict) -> dict:
    """Check the gyro keys; ``ValueError`` names a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["gyro_bias"] = check_finite("gyro_bias", p["gyro_bias"])
    p["gyro_bias_rw"] = check_positive("gyro_bias_rw", p["gyro_bias_rw"], allow_zero=True)
    return p


def gyro_output(t, x, u, gyro_bias):
    """``(r_m,)`` ``= r + gyro_bias + b_r + n_r``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[r, n_r, b_r]``.
    gyro_bias : float
        Constant bias (rad/s).

    Returns
    -------
    tuple of float
    """
    return (u[0] + gyro_bias + u[2] + u[1],)


SPEC = BlockSpec(
    name="gyro",
    states=(),
    inputs=("r", "n_r", "b_r"),
    outputs=("r_m",),
    defaults=DEFAULT_PARAMS,
    output=gyro_output,
    feedthrough={"r_m": ("r", "n_r", "b_r")},
    validate=validate_params,
)


def gyro_block(params: dict | None = None, name: str = "gyro") -> Block:
    """Rate gyro as a ``control.NonlinearIOSystem`` (module docstring for the model).

    Inputs
    ------
    r : true yaw rate (rad/s)
    n_r : white noise (rad/s), held
    b_r : drifting bias and fault steps (rad/s), held

    Outputs
    -------
    r_m : gyro reading (rad/s)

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


def gyro_drift(T, seed, params: dict | None = None) -> np.ndarray:
    """A seeded bias random walk ``b' = gyro_bias_rw w`` on the grid ``T``, from 0.

    Parameters
    ----------
    T : array_like
        Uniform time grid (s).
    seed : int or numpy.random.SeedSequence
        Seed; required.
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS``.

    Returns
    -------
    ndarray
        ``b_r`` over ``T`` (rad/s); variance ``gyro_bias_rw^2 t``.
    """
    if seed is None:
        raise ValueError("gyro_drift: a seed is required (every random signal has one)")
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "gyro"))
    T = np.asarray(T, dtype=float)
    steps = np.diff(T, prepend=T[0])
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.standard_normal(T.size) * np.sqrt(steps)) * p["gyro_bias_rw"]
