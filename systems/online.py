"""The closed loop with online replanning: obstacles revealed by a sensor, the path spliced on the way.

``run_online`` simulates a loop built by the caller (e.g. with
``amsv_blocks.systems.loops.build_loop``) in segments; at each cut it
reveals the obstacles within sensor range and, when one is new, replans
with ``LocalReplanner``, rebuilds the
loop on the spliced path and continues from the final state. It builds and
simulates loops, so it lives here with the other loops rather than in
``amsv_blocks.avoidance`` (which plans only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from amsv_blocks.avoidance.obstacles import ObstacleSet
from amsv_blocks.avoidance.replan import LocalReplanner
from amsv_blocks.planning import ReferencePath
from amsv_blocks.checks import check_real
from amsv_blocks.simulate import simulate

__all__ = ["OnlineResult", "run_online"]


@dataclass
class OnlineResult:
    """A segmented closed-loop run with online replanning.

    Attributes
    ----------
    t : ndarray
        Time grid (s).
    signals : dict
        Output name -> array over ``t``, segments joined.
    path : ReferencePath
        The reference at the end of the run (every splice applied).
    events : list of dict
        One per replan: ``t`` (s), ``s_ship`` (m), ``revealed`` (obstacle
        names), ``result`` (``ReplanResult``), ``gamma_p_jump`` (rad,
        the change of ``gamma_p`` at the ship's ``s`` across the switch).
    known : ObstacleSet
        Obstacles revealed by the end.
    """

    t: np.ndarray
    signals: dict
    path: object
    events: list
    known: object

    def __getitem__(self, name):
        """The signal ``name`` over ``t``."""
        return self.signals[name]


def run_online(build, path, obstacles, T, U, X0, *, speed: float, sensor_range: float = 500.0,
               check_every_s: float = 5.0, lead_length: float = 60.0, t_lead: float = 20.0,
               replanner: LocalReplanner | None = None, divergence=None) -> OnlineResult:
    """Simulate a closed loop in segments, revealing obstacles and replanning on the way.

    The run is cut every ``check_every_s`` seconds (on the grid ``T``). At
    each cut the obstacles whose nearest point is within ``sensor_range`` of
    the ship are revealed; when that adds one, the path is replanned around
    every known obstacle from the splice point ``s_ship + max(lead_length,
    U t_lead)`` ahead of the ship, the loop is rebuilt with the spliced path
    and the simulation continues from the final state. The spliced path is
    identical to the old one up to the splice point, so the reference
    state ``s`` carries over and ``gamma_p`` does not jump. A fixed-step
    RK4 run cut into segments on the same grid is the same run.

    Parameters
    ----------
    build : callable
        ``build(path) -> control.InterconnectedSystem``, a closed loop with
        outputs ``x``, ``y``, ``s``, ``gamma_p`` (e.g. ``lambda p:
        build_loop("ft-eso-los", p, params)`` with
        ``amsv_blocks.systems.loops.build_loop``).
    path : ReferencePath
        The global reference at the start.
    obstacles : ObstacleSet
        All obstacles (the sensor reveals them).
    T : array_like
        Uniform time grid (s).
    U : dict
        Inputs by name, each a scalar or an array over ``T``.
    X0 : dict or array_like
        Initial state.
    speed : float
        Ship speed used by the replanner (m/s).
    sensor_range : float
        Obstacles whose nearest point is within this of the ship are revealed (m), ``> 0``.
    check_every_s : float
        Time between sensor checks (s), ``> 0``; rounded to whole steps of ``T``.
    lead_length, t_lead : float
        The splice point lies ``max(lead_length, speed t_lead)`` ahead of the ship (m, s), ``>= 0``.
    replanner : LocalReplanner, optional
        Default ``LocalReplanner()``.
    divergence : dict, optional
        Passed to ``amsv_blocks.simulate.simulate``.

    Returns
    -------
    OnlineResult

    Raises
    ------
    AvoidanceError
        A replan found no safe path (the run stops there).
    ValueError
        Bad arguments (named).
    """
    arg = "run_online: argument"
    if not callable(build):
        raise ValueError(f"run_online: build must be a callable path -> loop, got {type(build).__name__}")
    if not isinstance(path, ReferencePath):
        raise ValueError(f"run_online: path must be a ReferencePath, got {type(path).__name__}")
    if not isinstance(obstacles, ObstacleSet):
        raise ValueError(f"run_online: obstacles must be an ObstacleSet, got {type(obstacles).__name__}")
    if replanner is not None and not isinstance(replanner, LocalReplanner):
        raise ValueError(f"run_online: replanner must be a LocalReplanner, got {type(replanner).__name__}")
    speed = check_real("speed", speed, low=0.0, label=arg)
    sensor_range = check_real("sensor_range", sensor_range, low=0.0, low_open=True, label=arg)
    check_every_s = check_real("check_every_s", check_every_s, low=0.0, low_open=True, label=arg)
    lead_length = check_real("lead_length", lead_length, low=0.0, label=arg)
    t_lead = check_real("t_lead", t_lead, low=0.0, label=arg)
    T = np.asarray(T, dtype=float)
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)):
        raise ValueError("run_online: T must be a finite 1-D time grid with at least two points")
    dt = float(T[1] - T[0])
    if not dt > 0.0 or not np.allclose(np.diff(T), dt, rtol=1e-9, atol=1e-12):
        raise ValueError(f"run_online: T must be uniform and increasing (first step {dt!r})")
    every = max(1, int(round(check_every_s / dt)))
    rp = replanner or LocalReplanner()
    lead = max(lead_length, speed * t_lead)
    known = ObstacleSet()
    loop = build(path)
    x0 = X0
    chunks: dict[str, list] = {}
    events = []
    k0 = 0
    n = T.size
    while k0 < n - 1:
        k1 = min(k0 + every, n - 1)
        Uk = {key: (val[k0:k1 + 1] if np.ndim(val) else val) for key, val in U.items()}
        resp = simulate(loop, T[k0:k1 + 1], U=Uk, X0=x0, divergence=divergence)
        first = 0 if k0 == 0 else 1  # the boundary sample belongs to the previous segment
        for name in loop.output_labels:
            chunks.setdefault(name, []).append(np.asarray(resp.outputs[name], dtype=float)[first:])
        x0 = np.asarray(resp.states, dtype=float).reshape(loop.nstates, -1)[:, -1]
        k0 = k1
        if k0 >= n - 1:
            break
        xs = float(chunks["x"][-1][-1])
        ys = float(chunks["y"][-1][-1])
        s_ship = float(chunks["s"][-1][-1])
        seen = obstacles.within(xs, ys, sensor_range)
        new = [ob for ob in seen if all(ob is not o for o in known)]
        if not new:
            continue
        known = known.union(ObstacleSet(new))
        s_splice = s_ship + lead
        if s_splice >= path.length - 1.0:
            continue
        res = rp.replan(path, known, s_splice, speed)
        event = {"t": float(T[k0]), "s_ship": s_ship, "revealed": [ob.name for ob in new], "result": res}
        if res is not None:
            g_old = float(path.evaluate(s_ship)[2])
            path = res.path
            event["gamma_p_jump"] = abs(float(path.evaluate(s_ship)[2]) - g_old)
            loop = build(path)
        events.append(event)
    signals = {name: np.concatenate(parts) for name, parts in chunks.items()}
    return OnlineResult(t=T[: next(iter(signals.values())).size], signals=signals, path=path, events=events,
                        known=known)
