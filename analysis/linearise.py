"""Operating points and linearisations of the interconnected loops.

The closed loops of ``systems.loops`` (FT-ESO-LOS, ALOS, ILOS) and the inner
surge/heading loop (vessel + FGO + surge + heading controllers) are trimmed
with ``control.find_operating_point`` and linearised with
``control.linearize`` there; states keep their names (``vessel_psi``,
``eso_z2``, ...).

Operating points
----------------
A ship on a path has no equilibrium: ``x``, ``y`` and the path parameter
``s`` keep moving. The loops are trimmed *on the path* (DESIGN.md):

* straight line (``gamma_p = 0``, along +x): the along-path states
  ``vessel_x`` and ``reference_s`` are fixed at the same value
  (``x_e = 0``) and their derivatives left free; every other derivative is
  zero. That is a square system; the drift loads of the wave block sit at
  their means (noise inputs zero), so the ship crabs at a constant
  sideslip and the observers hold the matching estimates;
* steady turn (an arc of constant curvature ``kappa``): trimmed where the
  tangent points along +y; ``vessel_y`` and ``reference_s`` are fixed
  (``x_e = 0``), ``vessel_x'`` (the cross-track rate there) is zero, and
  ``psi'`` and ``psi_d'`` equal ``kappa s'`` (iterated: ``s'`` comes out of
  the trim); the remaining derivatives are zero.

On a straight line the loops are invariant under a shift along the path,
in the turn under a rotation about its centre: the linearisation then has
one eigenvalue at 0 whose eigenvector is the direction of motion
``f(x_op)``. :func:`loop_eigenvalues` identifies and reports it apart
(``symmetry_eig``); ``max_real_eig`` is over the other modes.

Non-smooth terms
----------------
``sig^a(x) = |x|^a sign(x)`` with ``a < 1`` has an infinite slope at 0, and
the operating points sit there (``y_e - z1 = 0``, ``u - uh = 0``,
``u_tilde = 0``, ``s_psi = 0``, ``x_e = 0``; the FT loop's ``y_e`` is
about 1e-5 m off 0 because the ESO settles at ``tan(beta)``, not ``beta``).
A forward difference of step ``eps`` then returns the slope
``eps^(a - 1)``: 2000 for ``rho2 = 0.45`` at the default ``eps = 1e-6``,
growing without bound as ``eps -> 0``. Treatments, in :func:`surrogate`:

* ``sig^a`` -> the smooth surrogate ``x (x^2 + w^2)^((a - 1)/2)``: equal to
  ``sig^a`` for ``|x| >> w``, slope ``w^(a - 1)`` at 0, analytic. Widths
  per block (:data:`DEFAULT_WIDTHS`, in the unit of each block's argument);
  :func:`width_sweep` shows the eigenvalues against a common factor on
  them. The equivalent describing-function view (``frequency.py``): the
  gain of ``sig^a`` for a sinusoid of amplitude ``A`` is
  ``N(A) ~ c(a) A^(a - 1)``, the same law as the surrogate's slope with
  ``w ~ A``, so a width is "the error amplitude at which the linear model
  is meant to hold".
* ``sgn`` (the switching terms ``k3 sgn(u_tilde)``, ``k5 sgn(s_psi)``):
  left as is. Their describing function ``4 k / (pi A)`` is below the
  linear gains ``m11 k2`` and ``m33 k4`` for every amplitude above
  ``4 k3 / (pi m11 k2) = 2e-9 m/s`` (the paper's ``k3 = k5 = 0.2`` N, N m
  are tiny for this ship), so they do not shape the loop; a forward
  difference across the switch contributes at most ``2 k / eps`` (4e5 N
  per m/s, 0.3 % of ``m11 k2``), which :func:`sgn_contribution` measures.

Run ``python -m amsv_blocks.analysis.linearise --out results/``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import math
import pathlib
import warnings

import control as ct
import numpy as np

from amsv_blocks.planning.path import ReferencePath
from amsv_blocks.planning.spiral import Segment, straight_segment

__all__ = [
    "SURROGATE_MODULES",
    "DEFAULT_WIDTHS",
    "smooth_sig",
    "surrogate",
    "straight_path",
    "arc_path",
    "loop_params",
    "build_analysis_loop",
    "state_guess",
    "trim_loop",
    "linearise_loop",
    "loop_eigenvalues",
    "inner_loop",
    "trim_inner",
    "wiring",
    "open_at",
    "width_sweep",
    "eps_sweep",
    "sgn_contribution",
    "run_linearise",
]

#: Block modules whose ``sig`` the surrogate replaces (each calls ``sig`` from its module namespace).
SURROGATE_MODULES = {
    "eso": "amsv_blocks.eso",
    "los": "amsv_blocks.los",
    "reference": "amsv_blocks.reference",
    "fgo": "amsv_blocks.fgo",
    "surge": "amsv_blocks.surge",
    "heading": "amsv_blocks.heading",
}

#: Surrogate widths, in the unit of each block's ``sig`` argument:
#: ``y_e - z1``, ``y_e``, ``x_e`` in m; FGO ``u - uh`` (m/s) and ``r - rh``
#: (rad/s); ``u_tilde`` (m/s); ``s_psi`` (rad/s) and the TSM ``psi_tilde``
#: outside its band (rad). 0.05 m is the boundary layer DESIGN.md names for
#: the position errors; 1e-3 for the velocity-level errors, which stay
#: below that in the steady runs (the slope ``w^(rho - 1)`` of the
#: ``rho = 0.9`` terms is 2.0 there and changes by 26 % per decade of ``w``).
DEFAULT_WIDTHS = {
    "eso": 0.05,
    "los": 0.05,
    "reference": 0.05,
    "fgo": 1e-3,
    "surge": 1e-3,
    "heading": 1e-3,
}


def smooth_sig(width):
    """The smooth surrogate of ``sig^a``: ``x (x^2 + w^2)^((a - 1)/2)``.

    Same call signature and scalar/array behaviour as
    ``amsv_blocks.utils.sig``; slope ``w^(a - 1)`` at 0.
    """
    w2 = float(width) ** 2
    if not w2 > 0:
        raise ValueError(f"surrogate width must be > 0, got {width!r}")

    def sig_w(x, a):
        if np.ndim(x) == 0:
            xf = float(x)
            return xf * (xf * xf + w2) ** (0.5 * (a - 1.0))
        x = np.asarray(x, dtype=float)
        return x * (x * x + w2) ** (0.5 * (a - 1.0))

    return sig_w


@contextlib.contextmanager
def surrogate(widths=None, scale=1.0):
    """Replace ``sig`` by :func:`smooth_sig` in the block modules, temporarily.

    Every block calls ``sig`` through its module's namespace at run time,
    so systems built before (or inside) the ``with`` use the surrogate
    while it is active, in ``linearize``, ``find_operating_point`` and
    ``simulate`` alike. Analysis only: the blocks themselves are unchanged.

    Parameters
    ----------
    widths : dict, optional
        Block key (of :data:`SURROGATE_MODULES`) -> width; default
        :data:`DEFAULT_WIDTHS`. A key mapped to ``None`` keeps the exact
        ``sig`` in that block.
    scale : float
        Common factor on every width (for sweeps).
    """
    widths = dict(DEFAULT_WIDTHS if widths is None else widths)
    unknown = sorted(set(widths) - set(SURROGATE_MODULES))
    if unknown:
        raise ValueError(f"surrogate: unknown block(s) {unknown}; known {sorted(SURROGATE_MODULES)}")
    saved = []
    try:
        for key, w in widths.items():
            if w is None:
                continue
            mod = importlib.import_module(SURROGATE_MODULES[key])
            saved.append((mod, mod.sig))
            mod.sig = smooth_sig(float(w) * float(scale))
        yield
    finally:
        for mod, fn in reversed(saved):
            mod.sig = fn


# ---------------------------------------------------------------------------
# Paths and loops
# ---------------------------------------------------------------------------


def straight_path(length=50000.0):
    """A straight path from the origin along +x."""
    return ReferencePath.from_segments([straight_segment(0.0, 0.0, 0.0, length)])


def arc_path(kappa, length=None):
    """A constant-curvature arc from the origin, heading +x (left turn for ``kappa > 0``)."""
    kappa = float(kappa)
    if not kappa > 0:
        raise ValueError(f"kappa must be > 0, got {kappa!r}")
    length = 1.5 * math.pi / kappa if length is None else float(length)
    return ReferencePath.from_segments([Segment(0.0, 0.0, 0.0, (kappa,), length, "spiral")])


def loop_params(guidance, extra=None):
    """The scenario's block parameters of a loop (``systems.scenario.PAPER_SCENARIO``)."""
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    p = PAPER_SCENARIO.block_params(guidance)
    if extra:
        p.update(extra)
    return p


def build_analysis_loop(guidance, path, params=None):
    """``systems.loops.build_loop`` with the scenario's parameters."""
    from amsv_blocks.systems.loops import build_loop

    return build_loop(guidance, path, loop_params(guidance, params))


def _idx(sys, names):
    labels = list(sys.state_labels)
    return [labels.index(n) for n in names]


def _drift(params=None):
    from amsv_blocks.waves import DEFAULT_PARAMS as W

    p = dict(W)
    if params:
        p.update({k: v for k, v in params.items() if k in W})
    return p["drift_mean_surge"], p["drift_mean_sway"], p["drift_mean_yaw"]


def state_guess(sys, guidance, kind, u_cruise, kappa=0.0, params=None):
    """A physically reasoned initial guess of the trimmed state (by name).

    Crab angle from the sway balance ``d22 v = tau_2``, FGO integrals from
    the drift loads, guidance states holding that crab angle.
    """
    from amsv_blocks.vessel import SUPPLY_VESSEL as V

    from amsv_blocks.command_filter import DEFAULT_PARAMS as CF

    t1, t2, t3 = _drift(params)
    r = u_cruise * kappa
    # Sway balance of (5) with the centripetal term: d22 v = tau_2 - m11 u r.
    v = (t2 - V["m11"] * u_cruise * r) / V["d22"]
    beta = math.atan2(v, u_cruise)
    # The command filter lags a ramp by 2 zeta_f r / omega_f.
    lag = 2.0 * CF["zeta_f"] * r / CF["omega_f"]
    if kind == "straight":
        gamma, x, y, s = 0.0, 1000.0, 0.0, 1000.0
    else:
        R = 1.0 / kappa
        gamma, x, y, s = 0.5 * math.pi, R, R, 0.5 * math.pi * R
    psi = gamma - beta
    # Yaw balance: m33 r' = (m11 - m22) u v - d33 r + tau_r + tau_3 = 0 (FGO sees tau_3 only).
    g = {
        "vessel_x": x, "vessel_y": y, "vessel_psi": psi, "vessel_u": u_cruise, "vessel_v": v, "vessel_r": r,
        "reference_s": s, "psi_filter_psi_d": psi, "psi_filter_psi_d_dot": r,
        "fgo_uh": u_cruise, "fgo_rh": r,
        "fgo_I1": t1 / V["m11"] / 25.0, "fgo_I3": t3 / V["m33"] / 25.0,
        "eso_z1": 0.0, "eso_z2": math.tan(beta),
        "alos_beta_hat_alos": beta - lag,
    }  # fmt: skip
    beta = beta - lag
    if "ilos_y_int" in sys.state_labels:
        from amsv_blocks.ilos import DEFAULT_PARAMS as IL

        p = {**IL, **(params or {})}
        g["ilos_y_int"] = p["Delta_ilos"] * math.tan(beta) / p["sigma_ilos"]
    x0 = np.zeros(sys.nstates)
    for k, val in g.items():
        if k in sys.state_labels:
            x0[sys.state_labels.index(k)] = val
    return x0


def _loop_inputs(sys, u_cruise):
    u0 = np.zeros(sys.ninputs)
    u0[sys.input_labels.index("u_ref")] = u_cruise
    return u0


def trim_loop(sys, guidance, kind="straight", u_cruise=3.0, kappa=0.0, params=None, iterations=4):
    """Operating point of a closed loop on a straight line or a steady turn.

    Parameters
    ----------
    sys : InterconnectedSystem
        A loop of ``systems.loops`` built on :func:`straight_path` (kind
        ``"straight"``) or :func:`arc_path` of curvature ``kappa`` (``"turn"``).
    guidance : str
        Its guidance law (for the initial guess).
    kind : {"straight", "turn"}
    u_cruise : float
        Surge speed reference (m/s).
    kappa : float
        Path curvature of the turn (1/m).
    params : dict, optional
        The loop's parameter overrides (for the guess).
    iterations : int
        Fixed-point iterations on ``psi' = kappa s'`` (turn only).

    Returns
    -------
    dict
        ``x`` (state), ``u`` (input), ``dx`` (derivative there), ``residual``
        (largest constrained derivative), ``outputs`` by name.
    """
    if kind not in ("straight", "turn"):
        raise ValueError(f"kind must be 'straight' or 'turn', got {kind!r}")
    labels = list(sys.state_labels)
    x0 = state_guess(sys, guidance, kind, u_cruise, kappa, params)
    u0 = _loop_inputs(sys, u_cruise)
    if kind == "straight":
        fixed = ["vessel_x", "reference_s"]
        free_d = ["vessel_x", "reference_s"]
        rate = {}
    else:
        fixed = ["vessel_y", "reference_s"]
        free_d = ["vessel_y", "reference_s"]
        rate = {"vessel_psi": kappa * u_cruise, "psi_filter_psi_d": kappa * u_cruise}
    for _ in range(iterations if kind == "turn" else 1):
        idx = [i for i, n in enumerate(labels) if n not in free_d]
        dx0 = np.zeros(sys.nstates)
        for n, val in rate.items():
            dx0[labels.index(n)] = val
        with warnings.catch_warnings():
            # find_operating_point counts every output as a constraint when
            # y0 is None (it evaluates none): the system here is square.
            warnings.filterwarnings("ignore", "number of constraints")
            op = ct.find_operating_point(
                sys, x0, u0, iu=list(range(sys.ninputs)), ix=_idx(sys, fixed), idx=idx, dx0=dx0,
                return_result=True,
            )
        xop = np.asarray(op.states, dtype=float)
        x0 = xop
        if kind == "turn":
            s_dot = float(sys._rhs(0.0, xop, u0)[labels.index("reference_s")])
            rate = {n: kappa * s_dot for n in rate}
    dx = np.asarray(sys._rhs(0.0, xop, u0), dtype=float)
    idx = [i for i, n in enumerate(labels) if n not in free_d]
    target = np.zeros(sys.nstates)
    for n, val in rate.items():
        target[labels.index(n)] = val
    y = np.asarray(sys._out(0.0, xop, u0), dtype=float)
    return {
        "x": xop,
        "u": u0,
        "dx": dx,
        "residual": float(np.max(np.abs(dx[idx] - target[idx]))),
        "outputs": dict(zip(sys.output_labels, y.tolist())),
        "kind": kind,
        "kappa": kappa,
    }


def linearise_loop(sys, op, eps=1e-6):
    """``control.linearize`` of ``sys`` at an operating point, names kept."""
    return ct.linearize(sys, op["x"], op["u"], eps=eps, copy_names=True, name=f"{sys.name}_lin")


def loop_eigenvalues(lin, op, exogenous=("waves_",)):
    """Eigenvalues of a linearised loop, the symmetry mode reported apart.

    The wave block is an exogenous signal generator (nothing feeds back
    into it), so ``A`` is block-triangular and its modes (the shaping
    filters, the drift processes at ``-1/drift_T``) are the same in every
    loop: they are left out (``exogenous`` state-name prefixes). The mode
    whose eigenvector is most parallel to the direction of motion
    ``f(x_op)`` (shift along the straight path, rotation about the turn's
    centre) is the symmetry mode (eigenvalue ~0), reported apart.

    Returns
    -------
    dict
        ``eigs`` (feedback modes, complex), ``symmetry_eig``,
        ``max_real_eig`` (the others), ``slowest`` and ``fastest`` (by
        magnitude), the least-damped mode and its main state, and
        ``exogenous_eigs``.
    """
    labels = list(lin.state_labels)
    keep = [i for i, n in enumerate(labels) if not n.startswith(tuple(exogenous))]
    drop = [i for i in range(len(labels)) if i not in keep]
    A_full = np.asarray(lin.A, dtype=float).copy()
    f = np.asarray(op["dx"], dtype=float).copy()
    if op.get("kind") == "turn":
        # A steady turn is an equilibrium only in the frame rotating with the
        # path point (omega = psi'): there x' = A x - omega J x on (x, y),
        # J = [[0, -1], [1, 0]], and the ship's velocity is constant.
        ix, iy = labels.index("vessel_x"), labels.index("vessel_y")
        omega = float(op["dx"][labels.index("vessel_psi")])
        A_full[ix, iy] += omega
        A_full[iy, ix] -= omega
        kc = op["kappa"]
        # Generator of the rotation at the trim point (centre (0, 1/kappa)).
        g = np.zeros_like(f)
        x, y = op["x"][ix], op["x"][iy]
        g[ix], g[iy] = -(y - 1.0 / kc), x
        for n, val in (("vessel_psi", 1.0), ("psi_filter_psi_d", 1.0), ("reference_s", 1.0 / kc)):
            g[labels.index(n)] = val
        f = g
    A = A_full[np.ix_(keep, keep)]
    ev, V = np.linalg.eig(A)
    f = f[keep]
    f = f / np.linalg.norm(f)
    Vn = V / np.linalg.norm(V, axis=0)
    # The symmetry makes f(x_op) a null vector of A: A f ~ 0. Its eigenvalue
    # is the one nearest 0 (eigenvector overlaps are unit-dependent).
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


# ---------------------------------------------------------------------------
# The inner surge / heading loop
# ---------------------------------------------------------------------------

_INNER_INPUTS = [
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
_INNER_OUTPUTS = ["psi", "u", "v", "r", "U", "beta", "tau_u", "tau_r", "s_psi", "tau1_hat", "tau3_hat"]
_INNER_SOURCES = {
    "psi": "vessel.psi", "u": "vessel.u", "v": "vessel.v", "r": "vessel.r", "U": "vessel.U",
    "beta": "vessel.beta", "tau_u": "surge.tau_u", "tau_r": "heading.tau_r", "s_psi": "heading.s_psi",
    "tau1_hat": "fgo.tau1_hat", "tau3_hat": "fgo.tau3_hat",
}  # fmt: skip


def inner_loop(params=None):
    """Vessel + FGO + surge + heading controllers, closed, as one system.

    ::

        psi_d, psi_d', psi_d'' --> heading --tau_r--+--> vessel --psi, r, U--+
        u_ref, u_ref'  --------> surge ---tau_u--+--|-->                      |
                                  ^  ^            v  v                         |
        beta_hat ---------------> fgo (tau1_hat, tau3_hat) <----- U, r -------+

    Inputs ``psi_d, psi_d_dot, psi_d_ddot, beta_hat, u_ref, u_ref_dot,
    tau_d[0..2]``; outputs ``psi, u, v, r, U, beta, tau_u, tau_r, s_psi,
    tau1_hat, tau3_hat``. ``params`` go to the blocks that know the key.
    """
    from amsv_blocks import fgo, heading, surge, vessel

    mods = {"vessel": vessel, "fgo": fgo, "surge": surge, "heading": heading}
    params = dict(params or {})
    known = set().union(*(set(m.DEFAULT_PARAMS) for m in mods.values()))
    bad = sorted(set(params) - known)
    if bad:
        raise ValueError(f"inner_loop: unknown parameter(s) {bad}")
    blocks = []
    for name, m in mods.items():
        own = {k: v for k, v in params.items() if k in m.DEFAULT_PARAMS} or None
        factory = getattr(m, f"{name}_block")
        blocks.append(factory(params=own, name=name))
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
        inplist=[dest for _n, dest in _INNER_INPUTS],
        inputs=[n for n, _d in _INNER_INPUTS],
        outlist=[_INNER_SOURCES[n] for n in _INNER_OUTPUTS],
        outputs=list(_INNER_OUTPUTS),
        check_unused=False,
        name="inner",
    )


def trim_inner(sys, u_cruise=3.0, psi_d=0.0, beta_hat=None, drift=True, params=None):
    """Straight-line operating point of :func:`inner_loop` (``r = 0``).

    With ``drift`` the wave block's mean drift loads are applied
    (``tau_d``) and ``beta_hat`` defaults to the resulting crab angle;
    without, ``tau_d = 0`` and ``beta_hat = 0`` (``v = 0``).
    """
    from amsv_blocks.vessel import SUPPLY_VESSEL as V

    t = _drift(params) if drift else (0.0, 0.0, 0.0)
    v = t[1] / V["d22"]
    if beta_hat is None:
        beta_hat = math.atan2(v, u_cruise) if drift else 0.0
    u = dict.fromkeys(sys.input_labels, 0.0)
    u.update({"psi_d": psi_d, "beta_hat": beta_hat, "u_ref": u_cruise, "tau_d[0]": t[0], "tau_d[1]": t[1], "tau_d[2]": t[2]})
    u0 = np.array([u[k] for k in sys.input_labels])
    guess = {"vessel_x": 0.0, "vessel_y": 0.0, "vessel_psi": psi_d, "vessel_u": u_cruise, "vessel_v": v,
             "fgo_uh": u_cruise, "fgo_I1": t[0] / V["m11"] / 25.0, "fgo_I3": t[2] / V["m33"] / 25.0}  # fmt: skip
    x0 = np.array([guess.get(k, 0.0) for k in sys.state_labels])
    fixed = _idx(sys, ["vessel_x", "vessel_y"])
    idx = [i for i in range(sys.nstates) if i not in fixed]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "number of constraints")
        op = ct.find_operating_point(sys, x0, u0, iu=list(range(sys.ninputs)), ix=fixed, idx=idx)
    xop = np.asarray(op.states, dtype=float)
    dx = np.asarray(sys._rhs(0.0, xop, u0), dtype=float)
    return {"x": xop, "u": u0, "dx": dx, "residual": float(np.max(np.abs(dx[idx]))),
            "outputs": dict(zip(sys.output_labels, np.asarray(sys._out(0.0, xop, u0)).tolist()))}  # fmt: skip


# ---------------------------------------------------------------------------
# Opening a loop at a signal
# ---------------------------------------------------------------------------


def wiring(sys):
    """The connections, input and output lists of an interconnected system, by name.

    Read back from ``connect_map``, ``input_map`` and ``output_map``, so a
    loop can be rebuilt with a connection changed (:func:`open_at`).

    Returns
    -------
    connections : list of [dest, source]
    inplist : list of list of dest (one list per external input)
    outlist : list of str (the source of each output)
    """
    dest_names, src_names = [], []
    for sub in sys.syslist:
        dest_names += [f"{sub.name}.{lab}" for lab in sub.input_labels]
        src_names += [f"{sub.name}.{lab}" for lab in sub.output_labels]
    C = np.asarray(sys.connect_map)
    connections = [[dest_names[i], src_names[j]] for i, j in zip(*np.nonzero(C))]
    if not np.all(C[np.nonzero(C)] == 1):
        raise ValueError("wiring: only unit-gain connections are supported")
    B = np.asarray(sys.input_map)
    inplist = [[dest_names[i] for i in np.nonzero(B[:, k])[0]] for k in range(B.shape[1])]
    O = np.asarray(sys.output_map)
    every = src_names + dest_names
    outlist = []
    for k in range(O.shape[0]):
        nz = np.nonzero(O[k])[0]
        if len(nz) != 1 or O[k, nz[0]] != 1:
            raise ValueError("wiring: only outputs that copy one signal are supported")
        outlist.append(every[nz[0]])
    return connections, inplist, outlist


def open_at(sys, dest, scale=1.0, cut=True, name=None):
    """Rebuild ``sys`` with an injection point at the block input ``dest``.

    A static block ``brk`` feeds ``dest`` with ``hold + scale * d``. With
    ``cut`` the original connection into ``dest`` is removed (the loop is
    opened there: ``hold`` carries the operating-point value); without,
    ``hold`` is the original source (a disturbance is added there). The
    new system has the inputs of ``sys`` plus ``brk_hold``, ``brk_d`` and
    the outputs of ``sys`` plus ``brk_src``, the original source signal.
    The loop transfer function (negative-feedback convention,
    ``closed = L / (1 + L)``) is ``L = -G_{brk_d -> brk_src} / scale``.

    ``scale`` keeps the forward difference of ``linearize`` well
    conditioned: an input of 1e7 N m perturbed by 1e-6 loses 9 digits, a
    unit-order ``d`` with ``scale = 1e6`` does not.
    """
    conns, inplist, outlist = wiring(sys)
    srcs = [s for d, s in conns if d == dest]
    if len(srcs) != 1:
        raise ValueError(f"open_at: {dest!r} is not fed by exactly one connection (found {srcs})")
    src = srcs[0]
    D = np.array([[1.0, float(scale)]])
    brk = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), D, inputs=["hold", "d"], outputs=["out"], name="brk")
    if cut:
        conns = [c for c in conns if c[0] != dest] + [[dest, "brk.out"]]
        extra_in = [["brk.hold"], ["brk.d"]]
        inputs_new = list(sys.input_labels) + ["brk_hold", "brk_d"]
    else:
        conns = [c for c in conns if c[0] != dest] + [[dest, "brk.out"], ["brk.hold", src]]
        extra_in = [["brk.d"]]
        inputs_new = list(sys.input_labels) + ["brk_d"]
    return ct.interconnect(
        list(sys.syslist) + [brk],
        connections=conns,
        inplist=inplist + extra_in,
        inputs=inputs_new,
        outlist=outlist + [src],
        outputs=list(sys.output_labels) + ["brk_src"],
        check_unused=False,
        name=name or f"{sys.name}_open_{dest.replace('.', '_')}",
    )


def opened_op(opened, op, hold=None):
    """Operating point of an :func:`open_at` system from that of the closed one."""
    u = list(op["u"])
    if "brk_hold" in opened.input_labels:
        u.append(0.0 if hold is None else float(hold))
    u.append(0.0)
    return {"x": op["x"], "u": np.asarray(u, dtype=float)}


def loop_transfer(sys, op, dest, source_output, scale):
    """Linear loop transfer ``L(s)`` of ``sys`` opened at ``dest`` (a ``StateSpace``).

    ``source_output`` is the output name of ``sys`` that carries the
    signal feeding ``dest`` (its value at ``op`` is the ``hold``).
    """
    opened = open_at(sys, dest, scale=scale, cut=True)
    hold = op["outputs"][source_output]
    oop = opened_op(opened, op, hold)
    lin = ct.linearize(opened, oop["x"], oop["u"], copy_names=True)
    k_in = lin.input_labels.index("brk_d")
    k_out = lin.output_labels.index("brk_src")
    G = ct.ss(lin.A, lin.B[:, [k_in]], lin.C[[k_out], :], lin.D[[k_out]][:, [k_in]],
              states=lin.state_labels)  # fmt: skip
    return -G * (1.0 / scale)


# ---------------------------------------------------------------------------
# Consequences of the treatment of the non-smooth terms
# ---------------------------------------------------------------------------


def width_sweep(guidance, kind="straight", factors=(1e-3, 1e-2, 1e-1, 1.0, 10.0), kappa=0.0, u_cruise=3.0):
    """Eigen-summary of a loop against a common factor on the surrogate widths."""
    rows = []
    for fac in factors:
        with surrogate(scale=fac):
            path = straight_path() if kind == "straight" else arc_path(kappa)
            sys = build_analysis_loop(guidance, path)
            op = trim_loop(sys, guidance, kind, u_cruise, kappa)
            ev = loop_eigenvalues(linearise_loop(sys, op), op)
        rows.append({"factor": fac, "max_real_eig": ev["max_real_eig"], "fastest": ev["fastest"],
                     "slowest": ev["slowest"], "symmetry_eig": ev["symmetry_eig"], "trim_residual": op["residual"]})  # fmt: skip
    return rows


def eps_sweep(guidance, eps_values=(1e-4, 1e-6, 1e-8), u_cruise=3.0):
    """Eigen-summary of the *exact* loop (no surrogate) against the ``linearize`` step."""
    sys = build_analysis_loop(guidance, straight_path())
    op = trim_loop(sys, guidance, "straight", u_cruise)
    rows = []
    for eps in eps_values:
        ev = loop_eigenvalues(linearise_loop(sys, op, eps=eps), op)
        rows.append({"eps": eps, "max_real_eig": ev["max_real_eig"], "fastest": ev["fastest"],
                     "symmetry_eig": ev["symmetry_eig"], "trim_residual": op["residual"]})  # fmt: skip
    return rows, op


def sgn_contribution(u_cruise=3.0, eps=1e-6):
    """Jacobian change of the inner loop when the switching gains ``k3, k5`` are removed.

    Returns the largest relative change of ``A`` (the forward difference
    across ``sgn`` at 0 gives ``2 k / eps`` or 0, depending on the side).
    """
    with surrogate():
        on = inner_loop()
        off = inner_loop({"k3": 1e-30, "k5": 1e-30})
        ops = trim_inner(on, u_cruise)
        A_on = np.asarray(ct.linearize(on, ops["x"], ops["u"], eps=eps).A)
        A_off = np.asarray(ct.linearize(off, ops["x"], ops["u"], eps=eps).A)
    return float(np.max(np.abs(A_on - A_off)) / np.max(np.abs(A_off)))


def _cplx(z):
    return [float(np.real(z)), float(np.imag(z))]


def run_linearise(out_dir, quick=False):
    """Trim and linearise the three loops (straight and turn) with the surrogate; sweeps.

    Returns
    -------
    dict
        ``files``, ``data``, ``markdown`` (a report section), and
        ``loops``: guidance -> {kind: (sys, op, lin)} for the frequency study.
    """
    from amsv_blocks.systems.loops import GUIDANCE_LAWS
    from amsv_blocks.systems.scenario import PAPER_SCENARIO

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    u_c = PAPER_SCENARIO.u_cruise
    kappa = float(PAPER_SCENARIO.path().max_abs_kappa())
    data, loops = {}, {}
    md = [
        f"Operating points: straight line at u_ref = {u_c:g} m/s with the mean drift loads, and a steady turn "
        f"of the planned path's largest curvature kappa = {kappa:.4g} 1/m (radius {1 / kappa:.0f} m). "
        f"Surrogate widths {DEFAULT_WIDTHS} (see the treatment of the non-smooth terms).",
        "",
        "| loop | point | trim residual | symmetry eig | max Re eig (others) | least-damped mode, main state | fastest |",
        "|---|---|---|---|---|---|---|",
    ]
    with surrogate():
        for g in GUIDANCE_LAWS:
            loops[g], data[g] = {}, {}
            for kind in ("straight", "turn"):
                path = straight_path() if kind == "straight" else arc_path(kappa)
                sys = build_analysis_loop(g, path)
                op = trim_loop(sys, g, kind, u_c, kappa if kind == "turn" else 0.0)
                lin = linearise_loop(sys, op)
                ev = loop_eigenvalues(lin, op)
                loops[g][kind] = (sys, op, lin)
                data[g][kind] = {
                    "trim_residual": op["residual"],
                    "y_e": op["outputs"]["y_e"],
                    "beta_deg": math.degrees(op["outputs"]["beta"]),
                    "beta_hat_deg": math.degrees(op["outputs"]["beta_hat"]),
                    "max_real_eig": ev["max_real_eig"],
                    "symmetry_eig": _cplx(ev["symmetry_eig"]),
                    "max_real_mode": _cplx(ev["max_real_mode"]),
                    "max_real_mode_state": ev["max_real_mode_state"],
                    "fastest": _cplx(ev["fastest"]),
                    "eigs": [_cplx(z) for z in sorted(ev["eigs"], key=lambda z: z.real)],
                    "states": list(lin.state_labels),
                }
                m = ev["max_real_mode"]
                md.append(
                    f"| {g} | {kind} | {op['residual']:.1e} | {abs(ev['symmetry_eig']):.1e} | {ev['max_real_eig']:.4g} | "
                    f"{m.real:.3g}{m.imag:+.3g}j, {ev['max_real_mode_state']} | {abs(ev['fastest']):.3g} |"
                )
    factors = (1e-2, 1.0) if quick else (1e-3, 1e-2, 1e-1, 1.0, 10.0)
    sweep = {g: width_sweep(g, factors=factors) for g in (GUIDANCE_LAWS[:1] if quick else GUIDANCE_LAWS)}
    eps_rows, _op = eps_sweep("ft-eso-los", (1e-4, 1e-6) if quick else (1e-4, 1e-6, 1e-8))
    sgn_rel = sgn_contribution(u_c)
    data["width_sweep"] = {g: [{k: (_cplx(v) if isinstance(v, complex) else v) for k, v in r.items()} for r in rows]
                           for g, rows in sweep.items()}  # fmt: skip
    data["eps_sweep_exact"] = [{k: (_cplx(v) if isinstance(v, complex) else v) for k, v in r.items()} for r in eps_rows]
    data["sgn_relative_jacobian_change"] = sgn_rel
    md += ["", "Consequence of the surrogate width (common factor on all widths), straight line:", "",
           "| loop | factor | max Re eig | fastest |eig| |", "|---|---|---|---|"]  # fmt: skip
    for g, rows in sweep.items():
        md += [f"| {g} | {r['factor']:g} | {r['max_real_eig']:.4g} | {abs(r['fastest']):.4g} |" for r in rows]
    md += ["", "Exact terms (no surrogate), FT-ESO-LOS loop, against the forward-difference step of `linearize`:", "",
           "| eps | max Re eig | fastest |eig| |", "|---|---|---|"]  # fmt: skip
    md += [f"| {r['eps']:g} | {r['max_real_eig']:.4g} | {abs(r['fastest']):.4g} |" for r in eps_rows]
    md += ["", f"Switching terms k3 sgn, k5 sgn: removing them changes the inner loop's A by {sgn_rel:.1e} (relative)."]
    fig = _plot_sweep(out / "linearise_width_sweep.png", sweep)
    md += ["", f"![eigenvalues vs surrogate width]({fig.name})"]
    return {"files": [str(fig)], "data": data, "markdown": "\n".join(md), "loops": loops}


def _plot_sweep(path, sweep):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    for g, rows in sweep.items():
        f = [r["factor"] for r in rows]
        axes[0].semilogx(f, [r["max_real_eig"] for r in rows], "o-", label=g)
        axes[1].loglog(f, [abs(r["fastest"]) for r in rows], "o-", label=g)
    axes[0].set_ylabel("max Re eig, symmetry mode excluded (1/s)")
    axes[1].set_ylabel("|fastest eigenvalue| (1/s)")
    for ax in axes:
        ax.set_xlabel("factor on the surrogate widths")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m amsv_blocks.analysis.linearise", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    res = run_linearise(args.out, quick=args.quick)
    print(res["markdown"])
    pathlib.Path(args.out, "linearise.json").write_text(json.dumps(res["data"], indent=1, default=str))


if __name__ == "__main__":
    main()
