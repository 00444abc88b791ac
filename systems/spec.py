"""What one run is: ``RunSpec`` (the loop, the case, the sea, the start, the grid, what to keep) and its time grid.

``systems.run.run`` runs a spec and ``systems.run.run_many`` many; a spec is
plain data (it pickles to process pools and Dask) and checks its fields
when it is made. ``time_grid`` is the one builder of a run's time grid.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from .scenario import Scenario

__all__ = ["RunSpec", "START_KEYS", "time_grid"]

#: Keys of ``RunSpec.start`` that place the ship (``initial_state``'s keywords), over the scenario's.
START_KEYS = ("s0", "y_e0", "psi_offset", "u0", "v0", "r0")

def time_grid(t_final: float, step: float) -> np.ndarray:
    """The time grid of a run: ``k * step`` for ``k = 0..n``, ``n step = t_final``.

    The one grid builder of the package's runs (the runner, the studies, the
    analysis modules): the grid is built from whole multiples of the step,
    so a run's samples never drift from ``k * step``.

    Parameters
    ----------
    t_final : float
        Simulated time (s), a positive whole multiple of ``step``.
    step : float
        RK4 step (s), ``> 0``.

    Returns
    -------
    ndarray
        ``n + 1`` times from 0 to ``t_final``.

    Raises
    ------
    ValueError
        A step or length that is not positive and finite, or a length that is
        not a whole multiple of the step.
    """
    for name, value in (("t_final", t_final), ("step", step)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                or not (math.isfinite(value) and value > 0):
            raise ValueError(f"time_grid: {name} must be a positive finite number (s), got {value!r}")
    n = int(round(t_final / step))
    if n < 1 or abs(n * step - t_final) > 1e-9 * max(1.0, t_final):
        raise ValueError(f"t_final ({t_final}) must be a positive whole multiple of the step ({step})")
    return np.arange(n + 1) * step


def _real(name: str, value) -> float:
    """A real number field of a ``RunSpec`` (a ValueError naming it otherwise)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"RunSpec: {name} must be a number, got {value!r}")
    return float(value)


@dataclasses.dataclass(frozen=True, eq=False)
class RunSpec:
    """What one run is: the loop, the case, the sea, the start, the grid, what to keep.

    Every field but ``law`` and ``scenario`` defaults to the scenario's own
    value; a spec is plain data (it pickles to process pools and Dask).

    Parameters
    ----------
    law : str, GuidanceLaw or control.InterconnectedSystem, optional
        A guidance law as ``build_loop`` takes it (a registered name, or a
        law record), built on the scenario's options; or a loop built by the
        caller (any ``interconnect``-ed loop with the vessel contract),
        simulated as given with ``overrides`` as ``simulate``'s ``params``.
        Default: the scenario's ``guidance``.
    scenario : Scenario, optional
        Default ``PAPER_SCENARIO``.
    overrides : Mapping, optional
        Block-parameter overrides applied after the scenario's (gains,
        masses...); every key must belong to a block of the loop.
    path : ReferencePath, optional
        The path to follow instead of ``scenario.path()`` (an avoided or
        regime route); the start is placed on it the same way.
    seed : int, optional
        Noise seed (>= 0); default the scenario's.
    start : Mapping, optional
        The start: keys of ``START_KEYS`` (``initial_state``'s ``s0``,
        ``y_e0``, ``psi_offset``, ``u0``, ``v0``, ``r0``) over the
        scenario's ``s0_m``, ``y_e0_m``, ``u_cruise``, initial sway; and
        ``"<block>.<state>"`` keys set after (e.g. ``"eso.z2"``).
    step : float, optional
        RK4 step (s); default the scenario's ``dt_s``. Must divide the
        noise sample time ``noise_dt_s``.
    t_final : float, optional
        Simulated time (s); default ``scenario.t_final()``.
    keep : sequence of str, optional
        Outputs and states to record (``simulate``'s ``keep``); default all.
    every : int
        Record every ``every``-th sample (``simulate``'s ``every``); default 1.
    mass_scale : float, optional
        Plant inertia factor (Table 3: 5/6, 1, 7/6); the controllers keep
        the nominal model. Default the scenario's ``mass_scale``.
    vessel : control.InputOutputSystem, optional
        A ship of your own instead of the scenario's ``vessel_model``.
    backend : {"auto", "numba", "python"}
        ``simulate``'s backend (a batch in ``run_many`` is always compiled).
    obstacles : ObstacleSet, optional
        Obstacles a sensor reveals on the way: the run replans online
        (``systems.online.run_online``) and returns an ``OnlineResult``.
    online : Mapping, optional
        ``run_online``'s keywords (``sensor_range``, ``check_every_s``,
        ``lead_length``, ``t_lead``, ``replanner``), with ``obstacles``.

    Raises
    ------
    ValueError
        A field of the wrong kind or out of range (named with its value).
    """

    law: object = None
    scenario: Scenario | None = None
    overrides: Mapping = dataclasses.field(default_factory=dict)
    path: object = None
    seed: int | None = None
    start: Mapping | None = None
    step: float | None = None
    t_final: float | None = None
    keep: tuple | None = None
    every: int = 1
    mass_scale: float | None = None
    vessel: object = None
    backend: str = "auto"
    obstacles: object = None
    online: Mapping | None = None

    def __post_init__(self):
        if self.scenario is not None and not isinstance(self.scenario, Scenario):
            raise ValueError(f"RunSpec: scenario must be a Scenario, got {type(self.scenario).__name__}")
        if self.overrides is None:
            object.__setattr__(self, "overrides", {})
        if not isinstance(self.overrides, Mapping):
            raise ValueError(f"RunSpec: overrides must be a mapping of block-parameter overrides, "
                             f"got {type(self.overrides).__name__}")
        object.__setattr__(self, "overrides", dict(self.overrides))
        for name in ("step", "t_final"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(_real(name, value)) and value > 0):
                raise ValueError(f"RunSpec: {name} must be a positive finite number (s), got {value!r}")
        if self.mass_scale is not None:
            _real("mass_scale", self.mass_scale)
        if self.seed is not None and (isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer))
                                      or self.seed < 0):
            raise ValueError(f"RunSpec: seed must be an integer >= 0, got {self.seed!r}")
        if self.start is not None:
            if not isinstance(self.start, Mapping):
                raise ValueError(f"RunSpec: start must be a mapping, got {type(self.start).__name__}")
            bad = [k for k in self.start if k not in START_KEYS and "." not in str(k)]
            if bad:
                raise ValueError(f"RunSpec: unknown start key(s) {bad}; keys are {list(START_KEYS)} "
                                 f"or '<block>.<state>'")
            object.__setattr__(self, "start", dict(self.start))
        if self.keep is not None:
            if isinstance(self.keep, str):
                raise ValueError(f"RunSpec: keep must be a sequence of signal names, got the string {self.keep!r}")
            object.__setattr__(self, "keep", tuple(self.keep))
        if isinstance(self.every, bool) or not isinstance(self.every, (int, np.integer)) or self.every < 1:
            raise ValueError(f"RunSpec: every must be a positive integer, got {self.every!r}")
        if self.online is not None and self.obstacles is None:
            raise ValueError("RunSpec: online options need obstacles")

    def replace(self, **changes) -> RunSpec:
        """This spec with some fields changed (``dataclasses.replace``).

        Parameters
        ----------
        **changes
            Fields and their new values.

        Returns
        -------
        RunSpec
        """
        return dataclasses.replace(self, **changes)
