"""The FT loop's linearisation against the smoothing width, and the limit cycle of the exact loop.

Near ``y_e = 0`` the FT-LOS gain ``U rho2 |y_e|^(rho2 - 1) / Delta`` grows
without bound: the smoothed loop is linearly stable only above a critical
smoothing factor (``critical_width``), and the exact loop settles into
a limit cycle whose size the describing function predicts
(``limit_cycle``). ``simulated_ye_std`` checks the linear wave
prediction of ``analysis.frequency`` against a run of the same smoothed loop.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .linearize import linearize_loop, loop_eigenvalues
from .smoothing import op_params
from .trim import operating_point

__all__ = ["critical_width", "limit_cycle", "simulated_ye_std"]


def critical_width(loop, path, s: float, U: float, lo: float = 1e-3, hi: float = 1.0, iters: int = 12) -> tuple:
    """Smoothing factor at which a loop's linearisation at ``s`` loses stability (bisection).

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    path : ReferencePath
        Its path.
    s, U : float
        Path point (m) and speed (m/s) of the operating point.
    lo, hi : float
        Bracket of the factor.
    iters : int
        Bisection steps (geometric).

    Returns
    -------
    tuple
        ``(factor, max_real_eig at lo, at hi)``; ``factor`` is ``None`` when
        the sign does not change on ``[lo, hi]``.
    """

    def mre(fac):
        op = operating_point(loop, path, s, U, smoothing=fac)
        return loop_eigenvalues(linearize_loop(loop, op), op)["max_real_eig"]

    a, b = mre(lo), mre(hi)
    if a * b > 0:
        return None, a, b
    x0, x1 = lo, hi
    for _ in range(iters):
        mid = math.sqrt(x0 * x1)
        if (mre(mid) > 0) == (a > 0):
            x0 = mid
        else:
            x1 = mid
    return math.sqrt(x0 * x1), a, b


def limit_cycle(loop, path, s: float, U: float, t_final: float = 600.0, dt: float = 0.05) -> dict:
    """The exact loop (no smoothing) without waves, from its trim point: the oscillation it settles into.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    path : ReferencePath
        Its path.
    s, U : float
        Path point (m) and speed (m/s) of the trim.
    t_final, dt : float
        Run length and RK4 step (s).

    Returns
    -------
    dict
        ``y_e`` and heading half-amplitudes over the second half of the run,
        the period (mean spacing of upward zero crossings), the trim residual.
    """
    from amsv_blocks.simulate import simulate

    op = operating_point(loop, path, s, U, smoothing=0.0)
    from amsv_blocks.systems.spec import time_grid

    T = time_grid(t_final, dt)
    Uin = np.repeat(op["u"][:, None], T.size, axis=1)
    resp = simulate(loop, T, Uin, op["x"])
    late = T > 0.5 * t_final
    ye = np.asarray(resp.outputs["y_e"])[late]
    psi = np.asarray(resp.outputs["psi"])[late]
    y = ye - ye.mean()
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    period = float(np.diff(T[late][up]).mean()) if up.size > 2 else math.inf
    return {"lc_ye_amplitude_m": float(0.5 * np.ptp(ye)), "lc_psi_amplitude_deg": float(np.degrees(0.5 * np.ptp(psi))),
            "lc_period_s": period, "lc_trim_residual": op["residual"]}  # fmt: skip


def simulated_ye_std(sys, op: Mapping, t_final: float, seed: int = 3, dt: float = 0.05) -> float:
    """Std of ``y_e`` over the second half of a run from the trim point in first-order waves.

    The same (smoothed) loop as the linear prediction: simulated with
    ``op["params"]``.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The loop.
    op : Mapping
        Its operating point.
    t_final : float
        Run length (s).
    seed : int
        White-noise seed.
    dt : float
        RK4 step (s).

    Returns
    -------
    float
        (m).
    """
    from amsv_blocks.simulate import simulate
    from amsv_blocks.waves import white_noise

    from amsv_blocks.systems.spec import time_grid

    T = time_grid(t_final, dt)
    U = np.zeros((sys.ninputs, T.size))
    U[sys.input_labels.index("u_ref")] = op["u"][sys.input_labels.index("u_ref")]
    w = white_noise(T, 6, seed)
    w[3:] = 0.0  # first-order waves only, as in the prediction
    for i in range(6):
        U[sys.input_labels.index(f"w[{i}]")] = w[i]
    resp = simulate(sys, T, U, op["x"], params=op_params(sys, op))
    ye = np.asarray(resp.outputs["y_e"])
    return float(np.std(ye[T > 0.5 * t_final]))
