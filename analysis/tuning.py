"""One tuning protocol for every guidance law: the cost, the optimiser, the budget.

The fair comparison tunes each law's free parameters (its
look-ahead and its own gain) by the same procedure, on the same training
wave seeds, and scores them on held-out seeds. This module is that
procedure, generic over a *run function*, so the Python loop, the compiled
backend or a toy loop plug in alike:

    run_fn(gains: Mapping[str, float], seed: int) -> Mapping[str, array]

returning the signals of one run on a uniform time grid: ``t``, ``y_e``,
``tau_r`` and, for constraint (10), ``psi`` and ``gamma_p``. A run that
diverges raises (``amsv_blocks.simulate.SimulationDiverged``, or any
``ArithmeticError``) or returns non-finite signals.

The cost of one run (``cost_terms``)::

    J = RMS(y_e) + w RMS(tau_r) / tau_r_scale + w_rate rate_r + w_sat f_sat + penalty_10 * f_10

over the whole run (``t >= t_start``, default 0), where ``f_10`` is the
fraction of samples breaking constraint (10) of the paper, ``rate_r`` the
mean absolute rate of ``tau_r`` over ``tau_r_scale`` (1/s: the thrusters'
travel, the wear proxy of ``amsv_blocks.metrics.mean_abs_rate``), ``f_sat``
the share of time with ``|tau_r|`` within 1 % of ``tau_r_scale`` or above
(``metrics.time_at_limit_fraction``; ``RMS(tau_r) / tau_r_max``
alone saturates at 1 and cannot see a loop that sits at the limit),
``|psi - gamma_p| <= delta < pi/2`` (EQUATIONS.md: the heading must stay
within ``delta`` of the path tangent, else the path is replanned), and
a diverged run costs ``penalty_diverged`` (above any finite cost a law can
reach, so the optimiser leaves such gains). ``tau_r_scale`` is the supply
vessel's yaw-moment limit 7.8e6 N m in both regimes, so a cost means the
same with the limits on and off. A gain set's cost is the mean over the
training seeds.

The optimiser (``tune``): ``scipy.optimize.minimize(method="Nelder-Mead")``
in the logarithms of the gains (all positive; a factor of 2 is the same
step at 15 m as at 381 m), inside box bounds, from a stated start, with a
hard budget of ``budget`` cost evaluations (each one run per training seed)
counted by this module, not by scipy. Nelder-Mead because the cost of a
closed loop with switching terms and divergence is not differentiable, the
free parameters are few (two per law) and a derivative-free simplex is
deterministic for a given start: the same seeds give the same gains.

The global stage (``tune_global``): a log grid over the whole box
(``log_grid``, the same number of points for every law), then
Nelder-Mead from the best grid point, the same total budget of evaluations
for every law. It reports the parameters the cost does not identify (a
*flat* direction: along the grid line through the best point the cost stays
within ``flat_tol`` of the best; it is held at its nominal value, not tuned)
and the tuned gains sitting on a bound of the box. A *terms function*
``terms_fn(cases) -> list of cost terms``, ``cases`` a list of
``(gains, seed)``, evaluates many runs at once (a batched simulation); by
default the cases run one by one through ``run_fn``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence

import numpy as np
from scipy.optimize import minimize

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX
from amsv_blocks.simulate import SimulationDiverged
from amsv_blocks.utils import check_positive

__all__ = [
    "CostSpec",
    "GainSpace",
    "TuningResult",
    "cost_terms",
    "run_cost",
    "mean_cost",
    "tune",
    "tune_laws",
    "diverged_terms",
    "seeds_disjoint",
    "pareto_front",
    "log_grid",
    "tune_global",
    "DEFAULT_BUDGET",
]

#: Cost evaluations per law (each one run per training seed).
DEFAULT_BUDGET = 60


@dataclasses.dataclass(frozen=True)
class CostSpec:
    """The cost of one run (module docstring).

    Parameters
    ----------
    w : float
        Weight of the effort term ``RMS(tau_r) / tau_r_scale`` (m per unit).
    tau_r_scale : float
        Yaw-moment scale (N m); the supply vessel's limit in both regimes.
    delta_10 : float
        The bound ``delta`` of constraint (10) (rad), ``0 < delta < pi/2``;
        60 deg: beyond it the ship heads across the path rather than along it.
    penalty_10 : float
        Cost per unit fraction of samples breaking (10) (m).
    penalty_diverged : float
        Cost of a diverged run (m).
    t_start : float
        Start of the scored window (s); 0 = the whole run.
    w_rate : float
        Weight of the travel term ``mean |d tau_r / dt| / tau_r_scale`` (m s);
        0 (default) leaves it out.
    w_sat : float
        Weight of the share of time at the yaw-moment limit (m); 0 (default)
        leaves it out.
    """

    w: float = 1.0
    tau_r_scale: float = SUPPLY_TAU_R_MAX
    delta_10: float = math.radians(60.0)
    penalty_10: float = 100.0
    penalty_diverged: float = 1.0e4
    t_start: float = 0.0
    w_rate: float = 0.0
    w_sat: float = 0.0

    def __post_init__(self):
        check_positive("w", self.w, allow_zero=True)
        check_positive("tau_r_scale", self.tau_r_scale)
        if not 0.0 < self.delta_10 < 0.5 * math.pi:
            raise ValueError(f"delta_10 must lie in (0, pi/2), got {self.delta_10!r}")
        check_positive("penalty_10", self.penalty_10, allow_zero=True)
        check_positive("penalty_diverged", self.penalty_diverged)
        check_positive("t_start", self.t_start, allow_zero=True)
        check_positive("w_rate", self.w_rate, allow_zero=True)
        check_positive("w_sat", self.w_sat, allow_zero=True)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def cost_terms(signals: Mapping, spec: CostSpec = CostSpec()) -> dict:
    """The cost of one run and its terms.

    Parameters
    ----------
    signals : Mapping
        ``t``, ``y_e`` (m), ``tau_r`` (N m); optional ``psi``, ``gamma_p``
        (rad) for constraint (10) (absent: ``f_10 = 0``).
    spec : CostSpec
        Weights and penalties.

    Returns
    -------
    dict
        ``ye_rms_m``, ``effort`` (``RMS(tau_r) / tau_r_scale``), ``rate_r``
        (``mean |d tau_r / dt| / tau_r_scale``, 1/s), ``f_sat``, ``f_10``,
        ``diverged`` (bool) and ``cost``. Non-finite signals count as diverged.

    Raises
    ------
    ValueError
        Missing signals or mismatched lengths.
    """
    for key in ("t", "y_e", "tau_r"):
        if key not in signals:
            raise ValueError(f"cost_terms: the run returned no {key!r} signal")
    t = np.asarray(signals["t"], dtype=float)
    keep = t >= spec.t_start
    arrs = {k: np.asarray(signals[k], dtype=float) for k in ("y_e", "tau_r", "psi", "gamma_p") if k in signals}
    for k, a in arrs.items():
        if a.shape != t.shape:
            raise ValueError(f"cost_terms: signal {k!r} has shape {a.shape}, t has {t.shape}")
    if not keep.any():
        raise ValueError(f"cost_terms: no sample at t >= t_start = {spec.t_start}")
    if not all(np.all(np.isfinite(a)) for a in arrs.values()):
        return diverged_terms(spec)
    ye = _rms(arrs["y_e"][keep])
    effort = _rms(arrs["tau_r"][keep]) / spec.tau_r_scale
    f10 = 0.0
    if "psi" in arrs and "gamma_p" in arrs:
        gap = np.angle(np.exp(1j * (arrs["psi"][keep] - arrs["gamma_p"][keep])))  # wrapped psi - gamma_p
        f10 = float(np.mean(np.abs(gap) > spec.delta_10))
    tr, tt = arrs["tau_r"][keep], t[keep]
    rate = float(np.sum(np.abs(np.diff(tr))) / (tt[-1] - tt[0])) / spec.tau_r_scale if tt.size > 1 else 0.0
    f_sat = float(np.mean(np.abs(tr) >= (1.0 - 0.01) * spec.tau_r_scale))
    cost = ye + spec.w * effort + spec.w_rate * rate + spec.w_sat * f_sat + spec.penalty_10 * f10
    return {"ye_rms_m": ye, "effort": effort, "rate_r": rate, "f_sat": f_sat, "f_10": f10, "diverged": False,
            "cost": cost}


def diverged_terms(spec: CostSpec = CostSpec()) -> dict:
    """The cost terms of a diverged run: NaN terms, ``cost = penalty_diverged``.

    Parameters
    ----------
    spec : CostSpec
        Penalties.

    Returns
    -------
    dict
    """
    nan = float("nan")
    return {"ye_rms_m": nan, "effort": nan, "rate_r": nan, "f_sat": nan, "f_10": nan, "diverged": True,
            "cost": spec.penalty_diverged}


def run_cost(run_fn: Callable, gains: Mapping, seed: int, spec: CostSpec = CostSpec()) -> dict:
    """Run once and score it; a divergence is a penalised cost, not an error.

    Parameters
    ----------
    run_fn : callable
        ``run_fn(gains, seed) -> signals`` (module docstring).
    gains : Mapping
        Gain name -> value.
    seed : int
        Wave seed.
    spec : CostSpec
        Weights and penalties.

    Returns
    -------
    dict
        ``cost_terms`` of the run.
    """
    try:
        signals = run_fn(dict(gains), int(seed))
    except (SimulationDiverged, ArithmeticError):
        return diverged_terms(spec)
    return cost_terms(signals, spec)


def _one(run_fn, spec, gains, seed):
    return run_cost(run_fn, gains, seed, spec)


def mean_cost(run_fn: Callable, gains: Mapping, seeds: Sequence[int], spec: CostSpec = CostSpec(),
              map_fn: Callable = map, terms_fn: Callable | None = None) -> tuple[float, list[dict]]:
    """Mean cost of one gain set over seeds.

    Parameters
    ----------
    run_fn : callable
        ``run_fn(gains, seed) -> signals``.
    gains : Mapping
        Gain name -> value.
    seeds : sequence of int
        Training seeds.
    spec : CostSpec
        Weights and penalties.
    map_fn : callable
        ``map``-like evaluator of the seeds (e.g. a process pool's ``map``).
    terms_fn : callable, optional
        ``terms_fn([(gains, seed), ...]) -> [terms, ...]`` (module
        docstring); replaces ``run_fn`` and ``map_fn``.

    Returns
    -------
    float
        The mean cost.
    list of dict
        The per-seed cost terms.
    """
    if terms_fn is not None:
        terms = list(terms_fn([(dict(gains), int(s)) for s in seeds]))
    else:
        terms = list(map_fn(functools.partial(_one, run_fn, spec, dict(gains)), list(seeds)))
    return float(np.mean([t["cost"] for t in terms])), terms


@dataclasses.dataclass(frozen=True)
class GainSpace:
    """The free parameters of one law: names, box bounds and the start (all positive).

    Parameters
    ----------
    names : tuple of str
        Parameter keys, e.g. ``("Delta_ilos", "sigma_ilos")``.
    lower, upper : tuple of float
        Bounds, ``0 < lower < upper``.
    start : tuple of float
        Starting point inside the bounds.
    """

    names: tuple
    lower: tuple
    upper: tuple
    start: tuple

    def __post_init__(self):
        n = len(self.names)
        if n == 0 or not (len(self.lower) == len(self.upper) == len(self.start) == n):
            raise ValueError(f"GainSpace: names, lower, upper and start need the same length >= 1, got {self!r}")
        for name, lo, hi, x0 in zip(self.names, self.lower, self.upper, self.start):
            if not (0.0 < lo < hi and lo <= x0 <= hi and math.isfinite(hi)):
                raise ValueError(f"GainSpace: {name!r} needs 0 < lower <= start <= upper < inf, got {lo}, {x0}, {hi}")

    def to_gains(self, z: np.ndarray) -> dict:
        """Gains of a point in log space, clipped into the bounds.

        Parameters
        ----------
        z : ndarray
            Logarithms of the gains, in the order of ``names``.

        Returns
        -------
        dict
            Gain name -> value.
        """
        lo, hi = np.log(self.lower), np.log(self.upper)
        # clipped again after exp: exp(log(b)) can miss the bound b by an ulp
        return {n: float(min(max(math.exp(v), a), b))
                for n, v, a, b in zip(self.names, np.clip(z, lo, hi), self.lower, self.upper)}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class TuningResult:
    """The outcome of ``tune``.

    Parameters
    ----------
    gains : dict
        The best gains found.
    cost : float
        Their mean training cost.
    n_evaluations : int
        Cost evaluations spent (``<= budget``).
    budget : int
        The budget.
    optimizer : str
        Description of the optimiser.
    history : list of (dict, float)
        Every evaluated gain set and its cost, in order.
    terms : list of dict
        Per-seed cost terms of the best gains.
    history_terms : list of dict
        Per evaluation (in the order of ``history``), the mean over the
        seeds of each numeric cost term (NaN where a seed diverged) and
        ``n_diverged``: the points of the Pareto fronts.
    """

    gains: dict
    cost: float
    n_evaluations: int
    budget: int
    optimizer: str
    history: list
    terms: list
    history_terms: list = dataclasses.field(default_factory=list)
    n_grid: int = 0
    flat: tuple = ()
    at_bound: tuple = ()
    fixed: dict = dataclasses.field(default_factory=dict)


class _BudgetSpent(Exception):
    pass


def tune(
    run_fn: Callable,
    space: GainSpace,
    seeds: Sequence[int],
    spec: CostSpec = CostSpec(),
    budget: int = DEFAULT_BUDGET,
    *,
    initial_step: float = math.log(2.0),
    map_fn: Callable = map,
    terms_fn: Callable | None = None,
) -> TuningResult:
    """Tune one law's gains: Nelder-Mead in log-gains, hard evaluation budget.

    Parameters
    ----------
    run_fn : callable
        ``run_fn(gains, seed) -> signals``.
    space : GainSpace
        Free parameters, bounds, start.
    seeds : sequence of int
        Training seeds (the same for every law).
    spec : CostSpec
        The cost.
    budget : int
        Cost evaluations allowed (each ``len(seeds)`` runs).
    initial_step : float
        Initial simplex edge in log space (``log 2``: a factor 2 per gain).
    map_fn : callable
        ``map``-like evaluator of the seeds.
    terms_fn : callable, optional
        Batched evaluator of ``(gains, seed)`` cases (module docstring).

    Returns
    -------
    TuningResult

    Raises
    ------
    ValueError
        No seeds, a budget below ``len(names) + 2``, a bad step.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("tune: at least one training seed is needed")
    n = len(space.names)
    budget = int(budget)
    if budget < n + 2:
        raise ValueError(f"tune: budget must be >= {n + 2} evaluations (a simplex and one step), got {budget}")
    check_positive("initial_step", initial_step)
    history: list = []
    history_terms: list = []
    cache: dict = {}
    best = {"cost": math.inf, "gains": None, "terms": None}

    def objective(z):
        gains = space.to_gains(np.asarray(z, dtype=float))
        key = tuple(round(math.log(v), 12) for v in gains.values())
        if key in cache:
            return cache[key]
        if len(history) >= budget:
            raise _BudgetSpent
        cost, terms = mean_cost(run_fn, gains, seeds, spec, map_fn, terms_fn)
        history.append((gains, cost))
        history_terms.append(_mean_terms(terms))
        cache[key] = cost
        if cost < best["cost"]:
            best.update(cost=cost, gains=gains, terms=terms)
        return cost

    z0 = np.log(np.asarray(space.start, dtype=float))
    lo, hi = np.log(space.lower), np.log(space.upper)
    simplex = [z0]
    for i in range(n):
        z = z0.copy()
        # step up, or down when the start is near the upper bound
        z[i] = z0[i] + initial_step if z0[i] + initial_step <= hi[i] else z0[i] - initial_step
        simplex.append(np.clip(z, lo, hi))
    try:
        minimize(objective, z0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                 options={"initial_simplex": np.array(simplex), "maxfev": 10 * budget,
                          "xatol": 1e-3, "fatol": 1e-6})
    except _BudgetSpent:
        pass
    desc = (f"scipy.optimize.minimize Nelder-Mead in log-gains, box bounds, initial step "
            f"{initial_step:.3f} (log), budget {budget} evaluations x {len(seeds)} seeds")
    return TuningResult(best["gains"], best["cost"], len(history), budget, desc, history, best["terms"], history_terms)


def log_grid(space: GainSpace, size: int) -> list[dict]:
    """A grid over the box, evenly spaced in the logarithms, ``size`` points in all.

    ``size ** (1 / d)`` points per axis for ``d`` parameters (it must be a
    whole number: 25 points are 5 x 5 for two gains, 25 along one).

    Parameters
    ----------
    space : GainSpace
        Names and bounds.
    size : int
        Points in all.

    Returns
    -------
    list of dict
        The points, last parameter fastest.

    Raises
    ------
    ValueError
        ``size`` not a whole power ``d`` of an integer >= 2.
    """
    d = len(space.names)
    per = int(round(int(size) ** (1.0 / d)))
    if per < 2 or per**d != int(size):
        raise ValueError(f"log_grid: size must be n**{d} with n >= 2 for {d} parameter(s), got {size!r}")
    axes = [np.clip(np.exp(np.linspace(math.log(lo), math.log(hi), per)), lo, hi)  # exp(log b) can miss b by an ulp
            for lo, hi in zip(space.lower, space.upper)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return [{n: float(m.flat[i]) for n, m in zip(space.names, mesh)} for i in range(int(size))]


def tune_global(
    run_fn: Callable | None,
    space: GainSpace,
    seeds: Sequence[int],
    spec: CostSpec = CostSpec(),
    budget: int = DEFAULT_BUDGET,
    *,
    grid_size: int = 25,
    flat_tol: float = 0.03,
    nominal: Mapping[str, float] | None = None,
    bound_rtol: float = 0.02,
    terms_fn: Callable | None = None,
) -> TuningResult:
    """Tune one law: a log grid over the box, then Nelder-Mead from its best point (module docstring).

    Parameters
    ----------
    run_fn : callable or None
        ``run_fn(gains, seed) -> signals`` (None with ``terms_fn``).
    space : GainSpace
        Free parameters and bounds (``start`` is the nominal value unless ``nominal`` is given).
    seeds : sequence of int
        Training seeds.
    spec : CostSpec
        The cost.
    budget : int
        Evaluations in all, the grid's included.
    grid_size : int
        Grid points (``log_grid``).
    flat_tol : float
        A parameter whose grid line through the best point keeps the cost
        within this fraction of the best is flat: held at its nominal value.
    nominal : Mapping, optional
        Values of flat parameters (default ``space.start``).
    bound_rtol : float
        A tuned gain within this relative distance of a bound is at it.
    terms_fn : callable, optional
        Batched evaluator of ``(gains, seed)`` cases; the grid runs as one call.

    Returns
    -------
    TuningResult
        ``history`` holds the grid, then the local stage; ``n_grid``,
        ``flat``, ``fixed`` (flat name -> held value) and ``at_bound``
        (``"name=lower"`` / ``"name=upper"``) are set.

    Raises
    ------
    ValueError
        No seeds, or a budget that leaves the local stage fewer than
        ``free + 2`` evaluations.
    """
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("tune_global: at least one training seed is needed")
    check_positive("flat_tol", flat_tol)
    if terms_fn is None:
        if run_fn is None:
            raise ValueError("tune_global: give run_fn or terms_fn")
        terms_fn = functools.partial(_serial_terms, run_fn, spec)
    grid = log_grid(space, grid_size)
    flat_terms = list(terms_fn([(g, s) for g in grid for s in seeds]))
    k = len(seeds)
    per_point = [flat_terms[i * k:(i + 1) * k] for i in range(len(grid))]
    costs = np.array([float(np.mean([t["cost"] for t in tt])) for tt in per_point])
    ib = int(np.argmin(costs))
    best_grid, j_best = grid[ib], float(costs[ib])
    nominal = dict(zip(space.names, space.start)) if nominal is None else dict(nominal)
    flat = []
    for n in space.names:
        line = [i for i, g in enumerate(grid) if all(g[m] == best_grid[m] for m in space.names if m != n)]
        if np.max(np.abs(costs[line] - j_best)) <= flat_tol * abs(j_best):
            flat.append(n)
    fixed = {n: float(nominal[n]) for n in flat}
    free = [i for i, n in enumerate(space.names) if n not in fixed]
    history = list(zip(grid, costs.tolist()))
    history_terms = [_mean_terms(tt) for tt in per_point]
    local_budget = int(budget) - len(grid)
    if free:
        if local_budget < len(free) + 2:
            raise ValueError(f"tune_global: budget {budget} leaves {local_budget} evaluations after the "
                             f"{len(grid)}-point grid; the local stage needs >= {len(free) + 2}")
        sub = GainSpace(tuple(space.names[i] for i in free), tuple(space.lower[i] for i in free),
                        tuple(space.upper[i] for i in free), tuple(best_grid[space.names[i]] for i in free))
        per_axis = round(len(grid) ** (1.0 / len(space.names)))
        step = 0.5 * max(math.log(hi / lo) for lo, hi in zip(space.lower, space.upper)) / (per_axis - 1)
        local = tune(None, sub, seeds, spec, local_budget, initial_step=step,
                     terms_fn=functools.partial(_with_fixed, terms_fn, fixed))
        gains = {n: (fixed[n] if n in fixed else local.gains[n]) for n in space.names}
        cost, terms = local.cost, local.terms
        history += [({**g, **fixed}, c) for g, c in local.history]
        history_terms += local.history_terms
    else:  # nothing identified: the nominal point, once
        gains = {n: fixed[n] for n in space.names}
        cost, terms = mean_cost(None, gains, seeds, spec, terms_fn=terms_fn)
        history.append((gains, cost))
        history_terms.append(_mean_terms(terms))
    at_bound = []
    for n, lo, hi in zip(space.names, space.lower, space.upper):
        if n in fixed:
            continue
        if abs(math.log(gains[n] / lo)) <= bound_rtol:
            at_bound.append(f"{n}=lower")
        elif abs(math.log(gains[n] / hi)) <= bound_rtol:
            at_bound.append(f"{n}=upper")
    desc = (f"log grid of {len(grid)} points over the box, then Nelder-Mead in log-gains from the best grid point "
            f"(initial step half a grid cell), {int(budget)} evaluations in all x {len(seeds)} seeds; a parameter "
            f"whose grid line stays within {flat_tol:.0%} of the best cost is flat, held at its nominal value")
    return TuningResult(gains, cost, len(history), int(budget), desc, history, terms, history_terms,
                        n_grid=len(grid), flat=tuple(flat), at_bound=tuple(at_bound), fixed=fixed)


def _serial_terms(run_fn, spec, cases):
    return [run_cost(run_fn, g, s, spec) for g, s in cases]


def _with_fixed(terms_fn, fixed, cases):
    return terms_fn([({**g, **fixed}, s) for g, s in cases])


def _mean_terms(terms: list) -> dict:
    """Mean over seeds of every numeric cost term (NaN if any seed diverged), and the divergences."""
    out = {"n_diverged": int(sum(bool(t["diverged"]) for t in terms))}
    for key in terms[0]:
        if key != "diverged":
            out[key] = float(np.mean([float(t[key]) for t in terms]))
    return out


def _law_run(run_fn, law, gains, seed):
    return run_fn(law, gains, seed)


def tune_laws(
    run_fn: Callable,
    spaces: Mapping[str, GainSpace],
    seeds: Sequence[int],
    spec: CostSpec = CostSpec(),
    budget: int = DEFAULT_BUDGET,
    *,
    map_fn: Callable = map,
) -> dict[str, TuningResult]:
    """Tune every law by the same protocol (same seeds, cost, optimiser, budget).

    Parameters
    ----------
    run_fn : callable
        ``run_fn(law, gains, seed) -> signals``.
    spaces : Mapping
        Law -> its ``GainSpace``.
    seeds : sequence of int
        Training seeds.
    spec : CostSpec
        The cost.
    budget : int
        Evaluations per law.
    map_fn : callable
        ``map``-like evaluator of the seeds.

    Returns
    -------
    dict
        Law -> ``TuningResult``.
    """
    return {law: tune(functools.partial(_law_run, run_fn, law), space, seeds, spec, budget, map_fn=map_fn)
            for law, space in spaces.items()}


def seeds_disjoint(train: Iterable[int], heldout: Iterable[int]) -> bool:
    """True when no held-out seed was used in tuning.

    Parameters
    ----------
    train, heldout : iterable of int
        Seeds.

    Returns
    -------
    bool
    """
    return not (set(map(int, train)) & set(map(int, heldout)))


def pareto_front(error, effort) -> np.ndarray:
    """Indices of the non-dominated points of (error, effort), both minimised.

    A point is dominated when another is no worse in both and better in one.
    Used for the error-against-effort front over the weight ``w``.

    Parameters
    ----------
    error, effort : array_like
        One value per candidate (NaN candidates, e.g. diverged, are left out).

    Returns
    -------
    ndarray of int
        Indices of the front, sorted by increasing effort.
    """
    e = np.asarray(error, dtype=float).ravel()
    f = np.asarray(effort, dtype=float).ravel()
    if e.shape != f.shape:
        raise ValueError(f"pareto_front: error and effort need the same length, got {e.size} and {f.size}")
    ok = np.flatnonzero(np.isfinite(e) & np.isfinite(f))
    order = ok[np.lexsort((e[ok], f[ok]))]  # by effort, then error
    front, best = [], math.inf
    for i in order:
        if e[i] < best:
            front.append(int(i))
            best = e[i]
    return np.array(front, dtype=int)
