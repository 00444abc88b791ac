"""GNSS position receiver: sampled, delayed, noisy and quantised fixes, held between samples.

Not in the paper (its loops read the true position). A receiver gives a
fix every ``1 / gnss_rate_hz`` seconds; the fix taken at ``t_k`` reports
the position of ``t_k - gnss_latency_s`` and is held (zero-order hold)
until the next one. Its error is white per fix plus a slowly wandering
first-order Gauss-Markov part (multipath, atmosphere, satellite
geometry), the same model on both axes, independent between them::

    z_k = q( p(t_k - L) + e_k + g_k ),   e_k ~ N(0, gnss_sigma_m^2),
    g_k = phi g_(k-1) + sqrt(1 - phi^2) gnss_gm_sigma_m xi_k,   phi = exp(-T_s / gnss_gm_tau_s),

with ``q`` the rounding to ``gnss_quant_m`` (0 = off) and ``T_s = 1 /
gnss_rate_hz``.

The block and its inputs
------------------------
The simulator is continuous-time and nothing in a block may hold a value
or draw a random number, so the sampling enters as data:
``gnss_inputs`` draws the errors ``e_k + g_k`` at the fix instants from
a seed and holds them, together with the fix time ``t_fix = t_k``, onto the
simulation grid (inputs ``n_x``, ``n_y``, ``t_fix``). The block
(``gnss_block``) then reports the ship's position at ``t_fix - L``
extrapolated back from the present along the ship's velocity over ground::

    x_m = q( x - a (u cos psi - v sin psi) + n_x ),   a = t - t_fix + L,

(likewise ``y_m``). For the ship's accelerations (at most ``U r ~ 0.02
m/s^2`` in a 300 m turn at 2.25 m/s) the extrapolation error over ``a <
T_s + L = 1.2 s`` is ``a^2 |dU/dt| / 2 < 0.015 m``, far inside the
receiver's noise, and between fixes ``x_m`` is constant to that order: a
zero-order hold at the stated rate. ``gnss_ok`` is 1 with a fix and 0
during an outage (input ``gnss_out``; ``amsv_blocks.faults``); ``age`` is
``a``, what a navigation computer knows from the fix's time stamp.

Levels (``LEVELS``)
-----------------------
* ``"gnss"``: a standard single-frequency receiver with SBAS or code DGNSS:
  1.5 m white per fix and a 1.0 m Gauss-Markov wander with a 100 s
  correlation time (1.8 m total per axis: the 1-3 m of marine DGNSS and
  SBAS receivers, well inside the 10 m at 95 % that IMO asks of a ship's
  position fixing), 1 Hz (the minimum update rate of marine receivers),
  0.2 s latency, 1 cm quantisation (NMEA ``ddmm.mmmmm``).
* ``"rtk"``: carrier-phase RTK: 2 cm white, 1 cm wander over 60 s, 10 Hz,
  0.1 s latency, 1 mm quantisation.

The ``"ideal"`` level is no receiver: the loop reads the true position.
"""

from __future__ import annotations

import math

import numpy as np

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_positive, merge_params

__all__ = ["DEFAULT_PARAMS", "LEVELS", "NOISE_KEYS", "SPEC", "gnss_block", "gnss_output", "gnss_inputs",
           "level_params", "validate_params"]

#: Receiver figures per level (the block's keys); ``"ideal"`` has none.
LEVELS = {
    "gnss": {
        "gnss_rate_hz": 1.0,  # fix rate (Hz)
        "gnss_sigma_m": 1.5,  # white error per fix and axis (m)
        "gnss_gm_sigma_m": 1.0,  # Gauss-Markov wander, stationary std per axis (m)
        "gnss_gm_tau_s": 100.0,  # its correlation time (s)
        "gnss_latency_s": 0.2,  # age of a fix when it is reported (s)
        "gnss_quant_m": 0.01,  # output resolution (m), 0 = none
    },
    "rtk": {
        "gnss_rate_hz": 10.0,
        "gnss_sigma_m": 0.02,
        "gnss_gm_sigma_m": 0.01,
        "gnss_gm_tau_s": 60.0,
        "gnss_latency_s": 0.1,
        "gnss_quant_m": 0.001,
    },
}

#: The block's defaults: the standard receiver.
DEFAULT_PARAMS = dict(LEVELS["gnss"])

#: Keys that shape the drawn errors (``gnss_inputs``), not the block's functions.
NOISE_KEYS = ("gnss_rate_hz", "gnss_sigma_m", "gnss_gm_sigma_m", "gnss_gm_tau_s")


def validate_params(p: dict) -> dict:
    """Check the receiver's figures in place; ``ValueError`` names a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p`` with float values.
    """
    p["gnss_rate_hz"] = check_positive("gnss_rate_hz", p["gnss_rate_hz"])
    p["gnss_gm_tau_s"] = check_positive("gnss_gm_tau_s", p["gnss_gm_tau_s"])
    for key in ("gnss_sigma_m", "gnss_gm_sigma_m", "gnss_latency_s", "gnss_quant_m"):
        p[key] = check_positive(key, p[key], allow_zero=True)
    return p


def level_params(level: str, **overrides) -> dict:
    """The receiver keys of a level, with overrides (``gnss_sigma_m=...``).

    Parameters
    ----------
    level : {"gnss", "rtk"}
        The receiver.
    **overrides
        Keys of ``DEFAULT_PARAMS``; ``None`` values are ignored.

    Returns
    -------
    dict
        Validated receiver keys.

    Raises
    ------
    ValueError
        An unknown level or key, or a bad value (named).
    """
    if level not in LEVELS:
        raise ValueError(f"GNSS level must be one of {sorted(LEVELS)} (or 'ideal': no receiver), got {level!r}")
    given = {k: v for k, v in overrides.items() if v is not None}
    return validate_params(merge_params(LEVELS[level], given, "gnss"))


@compilable
def _quantise(v, q):
    """Round ``v`` to a multiple of ``q`` (``q = 0``: unchanged)."""
    if q > 0.0:
        return q * math.floor(v / q + 0.5)
    return v


def gnss_output(t, x, u, gnss_latency_s, gnss_quant_m):
    """Held, delayed, quantised fix; ``age`` and ``gnss_ok``.

    Parameters
    ----------
    t : float
        Time (s).
    x : array_like
        No states.
    u : array_like
        ``[x, y, psi, u, v, t_fix, n_x, n_y, gnss_out]``.
    gnss_latency_s, gnss_quant_m : float
        Latency (s) and resolution (m).

    Returns
    -------
    tuple of float
        ``(x_m, y_m, age, gnss_ok)``.
    """
    c = math.cos(u[2])
    s = math.sin(u[2])
    a = t - u[5] + gnss_latency_s
    xm = u[0] - a * (u[3] * c - u[4] * s) + u[6]
    ym = u[1] - a * (u[3] * s + u[4] * c) + u[7]
    ok = 0.0 if u[8] > 0.5 else 1.0
    return (_quantise(xm, gnss_quant_m), _quantise(ym, gnss_quant_m), a, ok)


SPEC = BlockSpec(
    name="gnss",
    states=(),
    inputs=("x", "y", "psi", "u", "v", "t_fix", "n_x", "n_y", "gnss_out"),
    outputs=("x_m", "y_m", "age", "gnss_ok"),
    defaults=DEFAULT_PARAMS,
    output=gnss_output,
    feedthrough={
        "x_m": ("x", "psi", "u", "v", "t_fix", "n_x"),
        "y_m": ("y", "psi", "u", "v", "t_fix", "n_y"),
        "age": ("t_fix",),
        "gnss_ok": ("gnss_out",),
    },
    validate=validate_params,
)


def gnss_block(params: dict | None = None, name: str = "gnss") -> Block:
    """GNSS receiver as a ``control.NonlinearIOSystem`` (module docstring for the model).

    Inputs
    ------
    x, y : true position (m)
    psi : true heading (rad)
    u, v : true body-axis velocities over ground (m/s)
    t_fix : time of the latest fix (s), held (``gnss_inputs``)
    n_x, n_y : the latest fix's error (m), held (``gnss_inputs``)
    gnss_out : 1 during an outage, else 0

    Outputs
    -------
    x_m, y_m : reported position (m): the position at ``t_fix - gnss_latency_s`` plus the error, quantised
    age : ``t - t_fix + gnss_latency_s``, the age of the reported position (s)
    gnss_ok : 1 with a fix, 0 in an outage

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (the ``"gnss"`` level); the
        noise keys ``NOISE_KEYS`` are read by ``gnss_inputs``.
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A bad or unknown key (named).
    """
    return make_block(SPEC, params, name)


def gnss_inputs(T, seed, params: dict | None = None) -> dict:
    """Seeded fix times and fix errors held onto the simulation grid ``T``.

    Fixes at ``t_k = k / gnss_rate_hz``; the error per fix and axis is
    white ``N(0, gnss_sigma_m^2)`` plus the Gauss-Markov wander, sampled
    exactly (an AR(1) at the fix rate, started stationary). A grid point
    holds the latest fix at or before it.

    Parameters
    ----------
    T : array_like
        Simulation grid (s), increasing, from 0.
    seed : int or numpy.random.SeedSequence
        Seed of ``numpy.random.default_rng``; required.
    params : dict, optional
        Receiver keys (default the ``"gnss"`` level).

    Returns
    -------
    dict
        ``t_fix``, ``n_x``, ``n_y`` (arrays over ``T``) and the fix-rate
        series ``fix_t``, ``fix_e`` (``(2, n_fix)`` errors) they hold.

    Raises
    ------
    ValueError
        A missing seed, a bad grid or receiver key.
    """
    if seed is None:
        raise ValueError("gnss_inputs: a seed is required (every random signal has one)")
    p = validate_params(merge_params(DEFAULT_PARAMS, params, "gnss"))
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 1 or not np.all(np.isfinite(T)) or T[0] < 0:
        raise ValueError("gnss_inputs: T must be a finite 1-D grid starting at or after 0")
    rate = p["gnss_rate_hz"]
    k = np.floor(T * rate + 1e-9).astype(np.int64)
    n_fix = int(k[-1]) + 1
    rng = np.random.default_rng(seed)
    white = rng.standard_normal((2, n_fix)) * p["gnss_sigma_m"]
    xi = rng.standard_normal((2, n_fix))
    phi = math.exp(-1.0 / (rate * p["gnss_gm_tau_s"]))
    g = np.empty((2, n_fix))
    g[:, 0] = xi[:, 0] * p["gnss_gm_sigma_m"]
    drive = math.sqrt(1.0 - phi * phi) * p["gnss_gm_sigma_m"]
    for i in range(1, n_fix):
        g[:, i] = phi * g[:, i - 1] + drive * xi[:, i]
    err = white + g
    return {"t_fix": k / rate, "n_x": err[0, k], "n_y": err[1, k], "fix_t": np.arange(n_fix) / rate, "fix_e": err}
