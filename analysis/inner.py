"""The inner surge / heading loop: vessel + FGO + surge + heading controllers, closed.

The guidance is left out: ``psi_d`` and its derivatives, ``beta_hat`` and
``u_ref`` are inputs, so the controllers' own margins and step responses
can be read (``analysis.frequency``, ``analysis.lyapunov``) apart from the
guidance around them.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import control as ct
import numpy as np

from .smoothing import DEFAULT_SMOOTHING, smoothing_params

__all__ = ["INNER_INPUTS", "INNER_OUTPUTS", "inner_loop", "trim_inner", "sgn_contribution"]

#: External inputs of the inner loop and the block inputs they feed.
INNER_INPUTS = [
    ("psi_d", ["heading.psi_d"]),
    ("psi_d_dot", ["heading.psi_d_dot"]),
    ("psi_d_ddot", ["heading.psi_d_ddot"]),
    ("beta_hat", ["fgo.beta_hat", "surge.beta_hat", "heading.beta_hat"]),
    ("u_ref", ["surge.u_ref"]),
    ("u_ref_dot", ["surge.u_ref_dot"]),
    ("tau_d[0]", ["vessel.tau_d[0]"]),
    ("tau_d[1]", ["vessel.tau_d[1]"]),
    ("tau_d[2]", ["vessel.tau_d[2]"]),
]
#: Outputs of the inner loop and their sources.
INNER_OUTPUTS = {
    "psi": "vessel.psi", "u": "vessel.u", "v": "vessel.v", "r": "vessel.r", "U": "vessel.U",
    "beta": "vessel.beta", "tau_u": "surge.tau_u", "tau_r": "heading.tau_r", "s_psi": "heading.s_psi",
    "tau1_hat": "fgo.tau1_hat", "tau3_hat": "fgo.tau3_hat",
}  # fmt: skip


def inner_loop(params: Mapping | None = None):
    """Vessel + FGO + surge + heading controllers, closed, as one system.

    ::

        psi_d, psi_d', psi_d'' --> heading --tau_r--+--> vessel --psi, r, U--+
        u_ref, u_ref'  --------> surge ---tau_u--+--|-->                      |
                                  ^  ^            v  v                         |
        beta_hat ---------------> fgo (tau1_hat, tau3_hat) <----- U, r -------+

    Parameters
    ----------
    params : Mapping, optional
        Overrides, dispatched to the blocks whose ``DEFAULT_PARAMS`` have the key.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``INNER_INPUTS``, outputs ``INNER_OUTPUTS``.

    Raises
    ------
    ValueError
        A key no block of the loop knows, or a bad value (from the block).
    """
    from amsv_blocks import fgo, heading, surge, vessel

    mods = {"vessel": vessel, "fgo": fgo, "surge": surge, "heading": heading}
    params = dict(params or {})
    known = set().union(*(set(m.DEFAULT_PARAMS) for m in mods.values()))
    bad = sorted(set(params) - known)
    if bad:
        raise ValueError(f"inner_loop: unknown parameter(s) {bad}; known: {sorted(known)}")
    blocks = []
    for name, m in mods.items():
        own = {k: v for k, v in params.items() if k in m.DEFAULT_PARAMS} or None
        blocks.append(getattr(m, f"{name}_block")(params=own, name=name))
    conns = [
        ["fgo.U", "vessel.U"], ["fgo.r", "vessel.r"], ["fgo.tau_u", "surge.tau_u"], ["fgo.tau_r", "heading.tau_r"],
        ["surge.U", "vessel.U"], ["surge.r", "vessel.r"], ["surge.tau1_hat", "fgo.tau1_hat"],
        ["heading.psi", "vessel.psi"], ["heading.r", "vessel.r"], ["heading.U", "vessel.U"],
        ["heading.tau3_hat", "fgo.tau3_hat"],
        ["vessel.tau_u", "surge.tau_u"], ["vessel.tau_r", "heading.tau_r"],
    ]  # fmt: skip
    return ct.interconnect(
        blocks,
        connections=conns,
        inplist=[dest for _n, dest in INNER_INPUTS],
        inputs=[n for n, _d in INNER_INPUTS],
        outlist=list(INNER_OUTPUTS.values()),
        outputs=list(INNER_OUTPUTS),
        check_unused=False,  # the vessel's pose outputs x, y feed nothing here
        name="inner",
    )


def trim_inner(
    sys, u_cruise: float = 3.0, psi_d: float = 0.0, beta_hat: float | None = None, drift: bool = True,
    smoothing: float | Mapping = DEFAULT_SMOOTHING,
) -> dict:  # fmt: skip
    """Straight-line operating point of ``inner_loop`` (``r = 0``).

    With ``drift`` the wave block's mean drift loads are applied
    (``tau_d``) and ``beta_hat`` defaults to the resulting crab angle;
    without, ``tau_d = 0`` and ``beta_hat = 0`` (``v = 0``). The position
    is fixed and its derivative left free (the ship moves on).

    Parameters
    ----------
    sys : control.InterconnectedSystem
        ``inner_loop``.
    u_cruise, psi_d : float
        Surge speed reference (m/s) and heading command (rad).
    beta_hat : float, optional
        Sideslip estimate input (rad).
    drift : bool
        Apply the mean drift loads.
    smoothing : float or Mapping
        Factor on the declared smoothing widths, or ``{key: width}``.

    Returns
    -------
    dict
        ``x``, ``u``, ``dx``, ``residual``, ``outputs`` by name, ``params``.
    """
    from amsv_blocks.waves import DEFAULT_PARAMS as W

    vessel = next(s for s in sys.syslist if s.name == "vessel")
    fgo = next(s for s in sys.syslist if s.name == "fgo")
    t = (W["drift_mean_surge"], W["drift_mean_sway"], W["drift_mean_yaw"]) if drift else (0.0, 0.0, 0.0)
    m11, m33 = vessel.params["m11"], vessel.params["m33"]
    v = t[1] / vessel.params["d22"]
    if beta_hat is None:
        beta_hat = math.atan2(v, u_cruise) if drift else 0.0
    u = dict.fromkeys(sys.input_labels, 0.0)
    u.update({"psi_d": psi_d, "beta_hat": beta_hat, "u_ref": u_cruise, "tau_d[0]": t[0], "tau_d[1]": t[1], "tau_d[2]": t[2]})
    u0 = np.array([u[k] for k in sys.input_labels])
    guess = {"vessel_x": 0.0, "vessel_y": 0.0, "vessel_psi": psi_d, "vessel_u": u_cruise, "vessel_v": v,
             "fgo_uh": u_cruise, "fgo_I1": t[0] / m11 / fgo.params["lambda4"],
             "fgo_I3": t[2] / m33 / fgo.params["lambda6"]}  # fmt: skip
    x0 = np.array([guess.get(k, 0.0) for k in sys.state_labels])
    labels = list(sys.state_labels)
    fixed = [labels.index("vessel_x"), labels.index("vessel_y")]
    idx = [i for i in range(sys.nstates) if i not in fixed]
    params = dict(smoothing) if isinstance(smoothing, Mapping) else smoothing_params(sys, smoothing)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "number of constraints")
        op = ct.find_operating_point(sys, x0, u0, iu=list(range(sys.ninputs)), ix=fixed, idx=idx, params=params)
    xop = np.asarray(op.states, dtype=float)
    dx = np.asarray(sys.dynamics(0.0, xop, u0, params), dtype=float)
    y = np.asarray(sys.output(0.0, xop, u0, params), dtype=float)
    return {"x": xop, "u": u0, "dx": dx, "residual": float(np.max(np.abs(dx[idx]))),
            "outputs": dict(zip(sys.output_labels, y.tolist())), "params": params}  # fmt: skip


def sgn_contribution(u_cruise: float = 3.0, eps: float = 1e-6, smoothing: float = DEFAULT_SMOOTHING) -> float:
    """Jacobian change of the inner loop when the switching gains ``k3, k5`` are removed.

    Parameters
    ----------
    u_cruise : float
        Surge speed (m/s).
    eps : float
        Forward-difference step.
    smoothing : float
        Factor on the smoothing widths.

    Returns
    -------
    float
        Largest relative change of ``A`` (a forward difference across
        ``sgn`` at 0 gives ``2 k / eps`` or 0, depending on the side).
    """
    on = inner_loop()
    off = inner_loop({"k3": 1e-30, "k5": 1e-30})
    ops = trim_inner(on, u_cruise, smoothing=smoothing)
    A_on = np.asarray(ct.linearize(on, ops["x"], ops["u"], params=ops["params"], eps=eps).A)
    A_off = np.asarray(ct.linearize(off, ops["x"], ops["u"], params=ops["params"], eps=eps).A)
    return float(np.max(np.abs(A_on - A_off)) / np.max(np.abs(A_off)))
