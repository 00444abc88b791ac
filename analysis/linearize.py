"""Linearisation of a closed loop at an operating point, and its eigenvalues.

``linearize_loop`` is ``control.linearize`` of the loop at an
``operating_point`` with the non-smooth terms smoothed by the
blocks' own width parameters (``analysis.smoothing``: a forward-difference
Jacobian at the kink of ``sig^a`` is a property of the step, not of the
loop); the states keep their names (``vessel_psi``, ``eso_z2``, ...).

``loop_eigenvalues`` reads the modes. On a straight line the loop is
invariant under a shift along the path, in a turn under a rotation about
its centre: the linearisation then has one eigenvalue at 0 whose
eigenvector is that symmetry's direction (``op["generator"]``); it is
reported apart (``symmetry_eig``). The wave block is an exogenous signal
generator (nothing feeds back into it): its modes are reported apart too
(``exogenous_eigs``). ``eigs`` are the feedback modes; ``max_real_eig`` is
over them, the symmetry mode excluded.

The switching terms ``k3 sgn(u_tilde)``, ``k5 sgn(s_psi)`` have no slope;
their describing function ``4 k / (pi A)`` stays below the linear gains
``m11 k2``, ``m33 k4`` for every amplitude above ``4 k3 / (pi m11 k2)``
(2e-9 m/s for the paper's ``k3 = 0.2`` N), so they do not shape the loop;
``analysis.inner.sgn_contribution`` measures what a forward difference
across them adds.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from .smoothing import op_params, smoothing_params

__all__ = ["linearize_loop", "loop_eigenvalues", "width_sweep", "eps_sweep"]


def _resolve_params(loop, op: Mapping, smoothing) -> dict:
    if smoothing is None:
        return op_params(loop, op)
    if isinstance(smoothing, Mapping):
        return {k: float(v) for k, v in smoothing.items()}
    params = smoothing_params(loop, smoothing)
    if "params" in op and dict(op["params"]) != params:
        warnings.warn(
            f"linearize_loop: the operating point was trimmed with smoothing {op.get('smoothing')!r}, "
            f"the loop is linearised with {smoothing!r}: not an equilibrium of that system",
            stacklevel=3,
        )
    return params


def linearize_loop(
    loop, op: Mapping, smoothing: float | Mapping | None = None, eps: float = 1e-6, name: str | None = None
) -> ct.StateSpace:
    """``control.linearize`` of a loop at an operating point, the names kept.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    op : Mapping
        Its operating point (``x``, ``u``; from ``operating_point``).
    smoothing : float or Mapping, optional
        Factor on the blocks' declared smoothing widths (0 = exact terms),
        or ``{width key: width}``; default: the smoothing ``op`` was trimmed
        with (``op["params"]``; 1 for ``operating_point``'s
        default), so that the Jacobian is taken at an equilibrium of the
        same system; factor 1 for an ``op`` without ``params``.
    eps : float
        Forward-difference step of ``control.linearize``.
    name : str, optional
        Name of the linear system (default ``<loop>_lin``).

    Returns
    -------
    control.StateSpace
        States, inputs and outputs named as the loop's.

    Raises
    ------
    ValueError
        A negative or non-finite ``smoothing``.
    """
    params = _resolve_params(loop, op, smoothing)
    lin = ct.linearize(loop, op["x"], op["u"], params=params, eps=eps, copy_names=True, name=name or f"{loop.name}_lin")
    return lin


def loop_eigenvalues(lin: ct.StateSpace, op: Mapping, exogenous: Sequence[str] = ("waves_",)) -> dict:
    """Eigenvalues of a linearised loop: feedback modes, the symmetry mode and the exogenous modes apart.

    Parameters
    ----------
    lin : control.StateSpace
        ``linearize_loop`` of the loop at ``op``.
    op : Mapping
        The operating point (``operating_point``): its ``kind``,
        ``omega``, ``position`` and ``generator`` say how the loop moves.
    exogenous : sequence of str
        State-name prefixes of exogenous signal generators (the wave
        block: its shaping filters and drift processes are the same modes
        in every loop).

    Returns
    -------
    dict
        ``eigs`` (feedback modes, complex, the symmetry mode included),
        ``symmetry_eig`` (the mode nearest 0) and ``symmetry_residual``
        (``|A g| / |A|`` for the symmetry direction ``g``: ~0 when ``g`` is
        a null vector), ``max_real_eig`` (the others), ``max_real_mode``
        and its main state ``max_real_mode_state``, ``slowest`` and
        ``fastest`` (by magnitude), ``exogenous_eigs``.
    """
    labels = list(lin.state_labels)
    keep = [i for i, n in enumerate(labels) if not n.startswith(tuple(exogenous))]
    drop = [i for i in range(len(labels)) if i not in keep]
    A_full = np.asarray(lin.A, dtype=float).copy()
    f = np.asarray(op.get("generator", op["dx"]), dtype=float).copy()
    if op.get("kind") == "turn":
        # A steady turn is an equilibrium only in the frame turning with the
        # path point (rate omega): there x' = A x - omega J x on the position,
        # J = [[0, -1], [1, 0]], and the ship's velocity is constant.
        ix, iy = (labels.index(n) for n in op.get("position", ("vessel_x", "vessel_y")))
        omega = float(op["omega"])
        A_full[ix, iy] += omega
        A_full[iy, ix] -= omega
    A = A_full[np.ix_(keep, keep)]
    ev, V = np.linalg.eig(A)
    f = f[keep]
    f = f / np.linalg.norm(f)
    Vn = V / np.linalg.norm(V, axis=0)
    # The symmetry makes g a null vector of A: its eigenvalue is the one
    # nearest 0 (eigenvector overlaps depend on the units).
    sym_residual = float(np.linalg.norm(A @ f) / np.linalg.norm(A, 2))
    k_sym = int(np.argmin(np.abs(ev)))
    others = np.delete(ev, k_sym)
    k_max = int(np.argmax(others.real))
    vm = np.abs(np.delete(Vn, k_sym, axis=1)[:, k_max])
    return {
        "eigs": ev,
        "symmetry_eig": complex(ev[k_sym]),
        "symmetry_residual": sym_residual,
        "max_real_eig": float(others.real.max()),
        "max_real_mode": complex(others[k_max]),
        "max_real_mode_state": labels[keep[int(np.argmax(vm))]],
        "slowest": complex(others[np.argmin(np.abs(others))]),
        "fastest": complex(others[np.argmax(np.abs(others))]),
        "exogenous_eigs": np.linalg.eigvals(A_full[np.ix_(drop, drop)]) if drop else np.zeros(0),
    }


def width_sweep(loop, path, s: float, U: float, factors: Sequence[float] = (1e-3, 1e-2, 1e-1, 1.0, 10.0)) -> list[dict]:
    """Eigen-summary of a loop against the common factor on its smoothing widths.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop, built on ``path``.
    path : ReferencePath
        Its path.
    s, U : float
        Path point (m) and speed reference (m/s) of ``operating_point``.
    factors : sequence of float
        Smoothing factors (each trims and linearises anew).

    Returns
    -------
    list of dict
        Per factor: ``factor``, ``max_real_eig``, ``fastest``, ``slowest``,
        ``symmetry_eig``, ``trim_residual``.
    """
    from .trim import operating_point

    rows = []
    for fac in factors:
        op = operating_point(loop, path, s, U, smoothing=fac)
        ev = loop_eigenvalues(linearize_loop(loop, op), op)
        rows.append({"factor": fac, "max_real_eig": ev["max_real_eig"], "fastest": ev["fastest"],
                     "slowest": ev["slowest"], "symmetry_eig": ev["symmetry_eig"], "trim_residual": op["residual"]})  # fmt: skip
    return rows


def eps_sweep(loop, op: Mapping, eps_values: Sequence[float] = (1e-4, 1e-6, 1e-8)) -> list[dict]:
    """Eigen-summary of a loop linearised at ``op`` against the forward-difference step.

    With the exact terms (``op`` trimmed with ``smoothing=0``) the result
    moves with ``eps``: the demonstration that the Jacobian at the kink is
    meaningless.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    op : Mapping
        Its operating point.
    eps_values : sequence of float
        Steps of ``control.linearize``.

    Returns
    -------
    list of dict
        Per step: ``eps``, ``max_real_eig``, ``fastest``, ``symmetry_eig``,
        ``trim_residual``.
    """
    rows = []
    for eps in eps_values:
        ev = loop_eigenvalues(linearize_loop(loop, op, eps=eps), op)
        rows.append({"eps": eps, "max_real_eig": ev["max_real_eig"], "fastest": ev["fastest"],
                     "symmetry_eig": ev["symmetry_eig"], "trim_residual": op["residual"]})  # fmt: skip
    return rows
