"""Operating points of a closed loop on the user's own path.

A ship on a path has no equilibrium: its position and the path parameter
``s`` keep moving. ``operating_point`` trims a loop *on the path*
(DESIGN.md): at the path point ``s`` the ship sits on the path normal (the
along-track error ``x_e`` is 0), and

* on a **straight** part every derivative is zero except those of the
  along-path states (the ship's position and ``s``), whose motion is along
  the tangent: the velocity normal to the path is zero;
* on a **constant-curvature** part (an arc of curvature ``kappa``) the same
  holds in the frame turning with the path point: the heading-like states
  (``vessel_psi``, ``psi_filter_psi_d``, ``nav_psi_hat``) turn at
  ``kappa s'``, every other derivative is zero.

The unknowns are the ship's offset along the normal and every state but
the position and ``s``; the constraints are the normal velocity and the
derivatives above: a square system, solved by ``control.find_operating_point``
on a small wrapper system whose "derivative" is that residual. The inputs
are held: ``u_ref = U``, every other input (the wave and sensor noise) 0,
so the wave block's drift loads sit at their means and the ship crabs at a
constant sideslip.

A point where the curvature changes (a spiral, or within ``junction_m`` of
a junction between parts) has no such operating point:
``operating_point`` raises a ``ValueError`` that says so.

The non-smooth terms are smoothed the same way ``linearize_loop``
does (``smoothing``, block parameters; see that module): the loop is
trimmed and linearised with the same parameters.
"""

from __future__ import annotations

import bisect
import math
import warnings
from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from amsv_blocks.planning.path import ReferencePath
from amsv_blocks.planning.segment import Segment, straight_segment

from .smoothing import DEFAULT_SMOOTHING, smoothing_params

__all__ = [
    "POSITION_STATES",
    "PATH_STATE",
    "ROTATING_STATES",
    "straight_path",
    "arc_path",
    "path_point",
    "loop_block_params",
    "state_guess",
    "operating_point",
]

#: The ship's position states (east-north frame of the path).
POSITION_STATES = ("vessel_x", "vessel_y")
#: The path parameter state of the reference block.
PATH_STATE = "reference_s"
#: States that are headings: they turn with the path tangent in a steady turn.
ROTATING_STATES = ("vessel_psi", "psi_filter_psi_d", "nav_psi_hat")


def straight_path(length: float = 50000.0) -> ReferencePath:
    """A straight path from the origin along +x.

    Parameters
    ----------
    length : float
        Arc length (m).

    Returns
    -------
    ReferencePath
        The line.
    """
    return ReferencePath.from_segments([straight_segment(0.0, 0.0, 0.0, length)])


def arc_path(kappa: float, length: float | None = None) -> ReferencePath:
    """A constant-curvature arc from the origin, heading +x (a left turn).

    Parameters
    ----------
    kappa : float
        Curvature (1/m), > 0.
    length : float, optional
        Arc length (m); default three quarters of the circle.

    Returns
    -------
    ReferencePath
        The arc.

    Raises
    ------
    ValueError
        ``kappa`` not positive.
    """
    kappa = float(kappa)
    if not kappa > 0:
        raise ValueError(f"kappa must be > 0, got {kappa!r}")
    length = 1.5 * math.pi / kappa if length is None else float(length)
    return ReferencePath.from_segments([Segment(0.0, 0.0, 0.0, (kappa,), length, "spiral")])


def path_point(path: ReferencePath, s: float, junction_m: float = 1.0, tol: float = 1e-9) -> dict:
    """The path point ``s`` and whether it lies on a straight or constant-curvature part.

    Parameters
    ----------
    path : ReferencePath
        Any path.
    s : float
        Arc length (m), inside ``[0, path.length]``.
    junction_m : float
        A point closer than this to a junction between parts whose
        curvatures differ is refused (m).
    tol : float
        Curvature changes below ``tol * (1/m + |kappa|)`` count as constant.

    Returns
    -------
    dict
        ``s``, ``x``, ``y``, ``theta`` (tangent, rad), ``kappa`` (1/m) and
        ``kind`` (``"straight"`` or ``"turn"``).

    Raises
    ------
    ValueError
        ``s`` not finite or off the path, or the curvature changes there
        (a spiral, or a junction): the message says which.
    """
    s = float(s)
    if not (math.isfinite(s) and 0.0 <= s <= path.length):
        raise ValueError(f"s must lie in [0, path length {path.length:.6g}] m, got {s!r}")
    starts = np.concatenate(([0.0], np.cumsum([sg.length for sg in path.segments])))
    i = min(max(bisect.bisect_right(starts.tolist(), s) - 1, 0), len(path.segments) - 1)
    seg = path.segments[i]
    x, y, theta, kappa = (float(v) for v in path.evaluate(s))
    scale = tol * (1.0 + abs(kappa))
    # kappa(u) = a0 + a1 u + ...: constant when every higher coefficient is ~0 over the segment.
    drift = sum(abs(c) * seg.length**k for k, c in enumerate(seg.a) if k >= 1)
    if drift > scale:
        raise ValueError(
            f"path point s = {s:.6g} m lies on a spiral (curvature changing from {seg.a[0]:.4g} to "
            f"{float(path.evaluate(starts[i] + seg.length)[3]):.4g} 1/m over that part): a moving ship has a "
            "steady operating point only on a straight or constant-curvature part"
        )
    for j in (i - 1, i + 1):
        if 0 <= j < len(path.segments):
            edge = starts[i] if j < i else starts[i + 1]
            other = float(path.evaluate(np.clip(edge + (0.5 if j > i else -0.5) * junction_m, 0, path.length))[3])
            if abs(s - edge) < junction_m and abs(other - kappa) > scale:
                raise ValueError(
                    f"path point s = {s:.6g} m is {abs(s - edge):.3g} m from a junction at s = {edge:.6g} m where "
                    f"the curvature changes ({kappa:.4g} -> {other:.4g} 1/m): choose a point at least "
                    f"{junction_m:g} m inside a straight or constant-curvature part"
                )
    kind = "straight" if abs(kappa) <= tol else "turn"
    return {"s": s, "x": x, "y": y, "theta": theta, "kappa": kappa if kind == "turn" else 0.0, "kind": kind}


def loop_block_params(loop) -> dict[str, dict]:
    """Block name -> its parameter dict, read from an interconnected loop.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop (``amsv_blocks.systems.build_loop`` or the user's own).

    Returns
    -------
    dict
        ``{block name: params}``.
    """
    return {sub.name: dict(sub.params) for sub in loop.syslist}


def _get(bp: Mapping, block: str, key: str, default: float) -> float:
    return float(bp.get(block, {}).get(key, default))


def state_guess(loop, point: Mapping, U: float) -> np.ndarray:
    """A physically reasoned first guess of the trimmed state.

    Crab angle from the sway balance of (5) with the centripetal term
    (``d22 v = tau_2 - m11 u r``), FGO integrals from the drift loads, the
    guidance states holding that crab angle; states it does not know start
    at 0. Read from the loop's own block parameters.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    point : Mapping
        ``path_point``.
    U : float
        Surge speed reference (m/s).

    Returns
    -------
    ndarray
        One value per state of ``loop``.
    """
    bp = loop_block_params(loop)
    m11 = _get(bp, "vessel", "m11", 1.0)
    m33 = _get(bp, "vessel", "m33", 1.0)
    d22 = _get(bp, "vessel", "d22", 1.0)
    t1 = _get(bp, "waves", "drift_mean_surge", 0.0)
    t2 = _get(bp, "waves", "drift_mean_sway", 0.0)
    t3 = _get(bp, "waves", "drift_mean_yaw", 0.0)
    lam4 = _get(bp, "fgo", "lambda4", 1.0)
    lam6 = _get(bp, "fgo", "lambda6", 1.0)
    r = U * point["kappa"]
    v = (t2 - m11 * U * r) / d22
    beta = math.atan2(v, U)
    # The command filter lags a ramp by 2 zeta_f r / omega_f.
    lag = 2.0 * _get(bp, "psi_filter", "zeta_f", 1.0) * r / _get(bp, "psi_filter", "omega_f", 1.0)
    psi = point["theta"] - beta
    g = {
        "vessel_x": point["x"], "vessel_y": point["y"], "vessel_psi": psi, "vessel_u": U, "vessel_v": v,
        "vessel_r": r, "reference_s": point["s"], "psi_filter_psi_d": psi, "psi_filter_psi_d_dot": r,
        "fgo_uh": U, "fgo_rh": r, "fgo_I1": t1 / m11 / lam4, "fgo_I3": t3 / m33 / lam6,
        "eso_z1": 0.0, "eso_z2": math.tan(beta), "alos_beta_hat_alos": beta - lag, "nav_psi_hat": psi,
        "nav_r_hat": r,
    }  # fmt: skip
    if "ilos" in bp:
        p = bp["ilos"]
        g["ilos_y_int"] = p["Delta_ilos"] * math.tan(beta - lag) / p["sigma_ilos"]
    labels = list(loop.state_labels)
    return np.array([g.get(n, 0.0) for n in labels], dtype=float)


def _index(labels: Sequence[str], names: Sequence[str], what: str) -> list[int]:
    missing = [n for n in names if n not in labels]
    if missing:
        raise ValueError(f"operating_point: the loop has no {what} state(s) {missing}; states are {list(labels)}")
    return [labels.index(n) for n in names]


def operating_point(
    loop,
    path: ReferencePath,
    s: float,
    U: float,
    *,
    smoothing: float = DEFAULT_SMOOTHING,
    guess: np.ndarray | None = None,
    position: Sequence[str] = POSITION_STATES,
    path_state: str = PATH_STATE,
    rotating: Sequence[str] = ROTATING_STATES,
    junction_m: float = 1.0,
) -> dict:
    """Trim a loop at the path point ``s`` of a straight or constant-curvature part.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A closed loop on ``path`` with the input ``u_ref``
        (``amsv_blocks.systems.build_loop``).
    path : ReferencePath
        The path the loop's reference block follows.
    s : float
        Path point (m).
    U : float
        Surge speed reference ``u_ref`` (m/s), > 0.
    smoothing : float
        Factor on the blocks' declared smoothing widths (0 = exact terms),
        as in ``linearize_loop`` (default 1).
    guess : ndarray, optional
        First guess of the state (default ``state_guess``).
    position, path_state, rotating : names
        The ship's position states, the path-parameter state and the
        heading-like states (those of another loop's blocks).
    junction_m : float
        Distance to a curvature junction below which ``s`` is refused (m).

    Returns
    -------
    dict
        ``x`` (state), ``u`` (input), ``dx`` (derivative there), ``residual``
        (largest constrained residual), ``outputs`` (by name), ``kind``
        (``"straight"``/``"turn"``), ``kappa``, ``s``, ``point``
        (``path_point``), ``omega`` (turn rate ``kappa s'``, rad/s),
        ``generator`` (the direction of the loop's symmetry at the point:
        the motion along the line, or the rotation about the turn's
        centre), ``smoothing`` and ``params`` (the smoothing widths used),
        ``success`` (the root finder's).

    Raises
    ------
    ValueError
        ``U`` not positive, ``s`` off the path or on a part whose curvature
        changes (the message names the reason), or a state or input the
        loop lacks.
    """
    U = float(U)
    if not (math.isfinite(U) and U > 0):
        raise ValueError(f"U must be a positive speed (m/s), got {U!r}")
    point = path_point(path, s, junction_m=junction_m)
    labels = list(loop.state_labels)
    ipos = _index(labels, position, "position")
    (i_s,) = _index(labels, [path_state], "path-parameter")
    irot = [labels.index(n) for n in rotating if n in labels]
    if "u_ref" not in loop.input_labels:
        raise ValueError(f"operating_point: the loop has no input 'u_ref'; inputs are {list(loop.input_labels)}")
    u0 = np.zeros(loop.ninputs)
    u0[list(loop.input_labels).index("u_ref")] = U
    params = smoothing_params(loop, smoothing)
    x_full = state_guess(loop, point, U) if guess is None else np.asarray(guess, dtype=float).copy()
    if x_full.shape != (loop.nstates,):
        raise ValueError(f"guess must have {loop.nstates} values, got shape {x_full.shape}")
    normal = np.array([-math.sin(point["theta"]), math.cos(point["theta"])])
    base = np.array([point["x"], point["y"]])
    kappa = point["kappa"]
    free = [i for i in range(loop.nstates) if i not in ipos and i != i_s]

    def full_state(z):
        x = x_full.copy()
        x[ipos] = base + z[0] * normal
        x[i_s] = point["s"]
        x[free] = z[1:]
        return x

    def residual(t, z, u, _p):
        x = full_state(z)
        f = np.asarray(loop.dynamics(t, x, u, params), dtype=float)
        f_rot = f.copy()
        f_rot[irot] -= kappa * f[i_s]  # zero in the frame turning with the path point
        return np.concatenate(([normal @ f[ipos]], f_rot[free]))

    def outputs(t, z, u, _p):
        return np.asarray(loop.output(t, full_state(z), u, params), dtype=float)

    wrap = ct.nlsys(
        residual, outputs, states=1 + len(free), inputs=loop.ninputs, outputs=loop.noutputs, name=f"{loop.name}_trim"
    )
    z0 = np.concatenate(([normal @ (x_full[ipos] - base)], x_full[free]))
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "number of constraints")
        res = ct.find_operating_point(wrap, z0, u0, return_result=True)
    z = np.asarray(res.states, dtype=float)
    x = full_state(z)
    dx = np.asarray(loop.dynamics(0.0, x, u0, params), dtype=float)
    y = np.asarray(loop.output(0.0, x, u0, params), dtype=float)
    s_dot = float(dx[i_s])
    omega = kappa * s_dot
    if point["kind"] == "turn":
        # Rotation about the centre (x_p, y_p) + n / kappa: positions, headings, s.
        c = base + normal / kappa
        gen = np.zeros(loop.nstates)
        gen[ipos[0]], gen[ipos[1]] = -(x[ipos[1]] - c[1]), x[ipos[0]] - c[0]
        gen[irot] = 1.0
        gen[i_s] = 1.0 / kappa
    else:
        gen = dx.copy()
    return {
        "x": x,
        "u": u0,
        "dx": dx,
        "residual": float(np.max(np.abs(residual(0.0, z, u0, None)))),
        "outputs": dict(zip(loop.output_labels, y.tolist())),
        "kind": point["kind"],
        "kappa": kappa,
        "s": point["s"],
        "point": point,
        "omega": omega,
        "generator": gen,
        "position": tuple(position),
        "smoothing": float(smoothing),
        "params": params,
        "success": bool(res.result.success),
    }
