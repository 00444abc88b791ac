"""Opening a closed loop at a signal: injection points and loop transfer functions.

``open_at`` rebuilds an interconnected system with a static block
``brk`` in front of one block input, so a loop can be cut there (the loop
transfer function) or a disturbance added (a sensitivity). The wiring is
read back from the system's ``connect_map``, ``input_map`` and
``output_map`` (``wiring``), so any loop made with
``control.interconnect`` from unit-gain connections can be opened.
"""

from __future__ import annotations

from collections.abc import Mapping

import control as ct
import numpy as np

from .smoothing import op_params

__all__ = ["wiring", "open_at", "opened_op", "loop_transfer"]


def wiring(sys) -> tuple[list, list, list]:
    """The connections, input and output lists of an interconnected system, by name.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        Built from unit-gain connections.

    Returns
    -------
    connections : list of [dest, source]
        Every connection, by signal name.
    inplist : list of list of dest
        One list per external input.
    outlist : list of str
        The source of each output.

    Raises
    ------
    ValueError
        A connection or output that is not a unit-gain copy of one signal.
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


def open_at(sys, dest: str, scale: float = 1.0, cut: bool = True, name: str | None = None):
    """Rebuild ``sys`` with an injection point at the block input ``dest``.

    A static block ``brk`` feeds ``dest`` with ``hold + scale * d``. With
    ``cut`` the original connection into ``dest`` is removed (the loop is
    opened there: ``hold`` carries the operating-point value); without,
    ``hold`` is the original source (a disturbance is added there). The
    new system has the inputs of ``sys`` plus ``brk_hold`` (with ``cut``)
    and ``brk_d``, and the outputs of ``sys`` plus ``brk_src``, the
    original source signal. The loop transfer function (negative-feedback
    convention, ``closed = L / (1 + L)``) is ``L = -G_{brk_d -> brk_src} / scale``.

    ``scale`` keeps the forward difference of ``linearize`` well
    conditioned: an input of 1e7 N m perturbed by 1e-6 loses 9 digits, a
    unit-order ``d`` with ``scale = 1e6`` does not.

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The closed system.
    dest : str
        ``"block.input"`` fed by exactly one connection.
    scale : float
        Gain of the injected ``d``.
    cut : bool
        Open the loop (True) or add a disturbance (False).
    name : str, optional
        Name of the new system.

    Returns
    -------
    control.InterconnectedSystem
        The rebuilt system.

    Raises
    ------
    ValueError
        ``dest`` is not fed by exactly one connection.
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
        check_unused=False,  # the loop's own unused signals stay unused
        name=name or f"{sys.name}_open_{dest.replace('.', '_')}",
    )


def opened_op(opened, op: Mapping, hold: float | None = None) -> dict:
    """Operating point of an ``open_at`` system from that of the closed one.

    Parameters
    ----------
    opened : control.InterconnectedSystem
        ``open_at`` of the loop.
    op : Mapping
        The closed loop's operating point (``x``, ``u``).
    hold : float, optional
        Value of ``brk_hold`` (the cut signal at ``op``; default 0).

    Returns
    -------
    dict
        ``x``, ``u`` (with ``brk_hold`` and ``brk_d = 0`` appended),
        ``params`` (those of ``op``).
    """
    u = list(op["u"])
    if "brk_hold" in opened.input_labels:
        u.append(0.0 if hold is None else float(hold))
    u.append(0.0)
    return {"x": op["x"], "u": np.asarray(u, dtype=float), "params": dict(op.get("params") or {})}


def loop_transfer(sys, op: Mapping, dest: str, source_output: str, scale: float) -> ct.StateSpace:
    """Linear loop transfer ``L(s)`` of ``sys`` opened at ``dest``.

    Linearised with the smoothing parameters of ``op`` (``op["params"]``;
    the default widths for an ``op`` without them).

    Parameters
    ----------
    sys : control.InterconnectedSystem
        The closed loop.
    op : Mapping
        Its operating point (``x``, ``u``, ``outputs`` by name, ``params``).
    dest : str
        The block input to cut (``"vessel.tau_r"``).
    source_output : str
        The output of ``sys`` that carries the signal feeding ``dest`` (its
        value at ``op`` is held).
    scale : float
        Gain of the injection (see ``open_at``).

    Returns
    -------
    control.StateSpace
        ``L`` in the negative-feedback convention.
    """
    opened = open_at(sys, dest, scale=scale, cut=True)
    oop = opened_op(opened, op, op["outputs"][source_output])
    lin = ct.linearize(opened, oop["x"], oop["u"], params=op_params(sys, op), copy_names=True)
    k_in = lin.input_labels.index("brk_d")
    k_out = lin.output_labels.index("brk_src")
    G = ct.ss(lin.A, lin.B[:, [k_in]], lin.C[[k_out], :], lin.D[[k_out]][:, [k_in]],
              states=lin.state_labels)  # fmt: skip
    return -G * (1.0 / scale)
