"""Steady turns of the vessel: what a turn of speed U and curvature kappa needs.

In a steady turn every body velocity is constant, ``nu = (u, v, r)`` with
``r = U kappa`` (the course rate of a circle of curvature ``kappa`` sailed at
speed ``U``), ``u = U cos(beta)``, ``v = U sin(beta)``. The 3-DOF dynamics
(5), in Fossen's matrix form ``M nu' + C(nu) nu + D nu = tau`` with
``tau = (tau_u, 0, tau_r)`` (no sway actuation: the model is underactuated),
give three equations at ``nu' = 0``:

* sway, ``[C(nu) nu + D nu]_2 = 0``: one equation for the sideslip ``beta``;
* surge and yaw: the ``tau_u`` and ``tau_r`` the thrusters must hold.

For the diagonal model (5) (``M = diag(m11, m22, m33)``, ``D = diag(d11, d22, d33)``,
``C(nu) nu = (-m22 v r, m11 u r, (m22 - m11) u v)``) in closed form::

    tan(beta) = -m11 r / d22                                   (sway)
    tau_u = d11 u - m22 v r                                    (surge)
    tau_r = r (d33 + (m11 - m22) m11 u^2 / d22)                (yaw)

With ``m22 > m11`` (the supply vessel: 1.13e7 against 6.76e6 kg) the yaw
bracket changes sign at ``u^2 = d33 d22 / ((m22 - m11) m11)``, ``u = 1.78 m/s``:
faster, the Munk moment ``(m22 - m11) u v`` exceeds the yaw damping, the ship
is directionally unstable and the thrusters must hold it *out* of the turn
(``tau_r`` opposes ``r``). ``docs/steady_turn.md`` has the numbers.

For a general 3-DOF model (a sway-yaw coupled ``M``, a full linear ``D``)
``steady_turn`` solves the sway equation for ``beta`` by a bracketed
root search (it has one root in ``(-pi/2, pi/2)`` for the models here) and
reads ``tau_u``, ``tau_r`` off the other two rows.

The feasible region: turns whose ``tau_u``, ``tau_r`` fit within the thruster
limits less a margin for the sea (``sea_load``: the mean drift plus
``n_sigma`` standard deviations of the wave block's load, from its filter
in closed form), optionally with a sideslip bound. ``feasible_boundary``
returns the largest feasible curvature per speed, ``plot_feasible_region``
draws it. Library code: nothing is written to disk.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping

import numpy as np
from scipy.optimize import brentq

from amsv_blocks.actuator import SUPPLY_TAU_R_MAX, SUPPLY_TAU_U_MAX
from amsv_blocks.utils import check_finite, check_positive
from amsv_blocks.vessel import DEFAULT_PARAMS as VESSEL_PARAMS
from amsv_blocks.vessel import SUPPLY_VESSEL

__all__ = [
    "VesselModel",
    "SteadyTurn",
    "SeaLoad",
    "coriolis_times_nu",
    "steady_turn",
    "steady_turn_diagonal",
    "sea_load",
    "turn_margins",
    "feasible",
    "feasible_boundary",
    "plot_feasible_region",
    "route_kappa_max",
    "route_speed",
    "DEFAULT_N_SIGMA",
    "DEFAULT_KAPPA_CAP",
    "ROUTE_BETA_MAX",
]

#: Standard deviations of the sea's load kept free as margin (-): a Gaussian
#: load exceeds 2 sigma 4.6 % of the time, a short saturation the loop rides out.
DEFAULT_N_SIGMA = 2.0
#: Largest curvature searched (1/m): a 50 m radius, 0.66 ship lengths.
DEFAULT_KAPPA_CAP = 0.02
#: Steady sideslip bound of a planned route with the limits on (rad): 12 deg.
#: Below 2.5 m/s the thrusters are not the binding limit (57 m turns at 2 m/s
#: with the sea margin), the low-speed model's sideslip is: the feasible
#: regime's 300 m turns at 2.25 m/s crab by 11.3 deg, the paper's 213 m at
#: 3 m/s by 20 deg (docs/steady_turn.md).
ROUTE_BETA_MAX = math.radians(12.0)

# Off-diagonal Bis entries of the supply vessel (MSS supply.m / supply.py):
# Mbis[1, 2] = Mbis[2, 1] = -0.0744, Dbis[1, 2] = -0.0124, Dbis[2, 1] = -0.0041.
_MBIS_23 = -0.0744
_DBIS_23, _DBIS_32 = -0.0124, -0.0041
_G_SOURCE = 9.8  # gravity of the Bis scaling in vessel.py (m/s^2)


@dataclasses.dataclass(frozen=True)
class VesselModel:
    """A 3-DOF model ``M nu' + C(nu) nu + D nu = tau``, SI units.

    Parameters
    ----------
    M : array_like
        3x3 inertia matrix incl. added mass (kg, kg m, kg m^2); its
        symmetric part enters ``C(nu)``.
    D : array_like
        3x3 linear damping (kg/s, kg m/s, kg m^2/s).
    """

    M: np.ndarray
    D: np.ndarray

    def __post_init__(self):
        M = np.array(self.M, dtype=float)
        D = np.array(self.D, dtype=float)
        if M.shape != (3, 3) or D.shape != (3, 3) or not (np.all(np.isfinite(M)) and np.all(np.isfinite(D))):
            raise ValueError(f"VesselModel: M and D must be finite 3x3 matrices, got shapes {M.shape}, {D.shape}")
        if np.any(np.diag(M) <= 0):
            raise ValueError(f"VesselModel: the diagonal of M must be positive, got {np.diag(M)}")
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "D", D)

    @property
    def is_diagonal(self) -> bool:
        """True when ``M`` and ``D`` are diagonal (the paper's model (5))."""
        return bool(np.all(self.M == np.diag(np.diag(self.M))) and np.all(self.D == np.diag(np.diag(self.D))))

    @classmethod
    def from_params(cls, params: Mapping | None = None) -> "VesselModel":
        """The diagonal model (5) of the vessel block's parameters.

        Parameters
        ----------
        params : Mapping, optional
            Overrides of ``amsv_blocks.vessel.DEFAULT_PARAMS`` (``m11`` ...
            ``d33``, ``mass_scale``; the current keys are ignored).

        Returns
        -------
        VesselModel
        """
        p = {**VESSEL_PARAMS, **(params or {})}
        k = check_positive("mass_scale", p["mass_scale"])
        m = [check_positive(key, p[key]) * k for key in ("m11", "m22", "m33")]
        d = [check_positive(key, p[key], allow_zero=True) for key in ("d11", "d22", "d33")]
        return cls(np.diag(m), np.diag(d))

    @classmethod
    def supply_vessel(cls, coupled: bool = False) -> "VesselModel":
        """Fossen's supply vessel: diagonal (5), or with the sway-yaw couplings of the source.

        Parameters
        ----------
        coupled : bool
            Keep the off-diagonal Bis terms of MSS ``supply.m``
            (``Mbis_23 = -0.0744``, ``Dbis_23 = -0.0124``, ``Dbis_32 = -0.0041``),
            scaled with one factor ``L`` (``M = m Tinv Mbis Tinv``, ``Tinv = diag(1, 1, L)``).

        Returns
        -------
        VesselModel
        """
        model = cls.from_params()
        if not coupled:
            return model
        L, m = SUPPLY_VESSEL["L"], SUPPLY_VESSEL["mass"]
        M, D = model.M.copy(), model.D.copy()
        M[1, 2] = M[2, 1] = m * L * _MBIS_23
        scale_d = m * math.sqrt(_G_SOURCE / L) * L
        D[1, 2], D[2, 1] = scale_d * _DBIS_23, scale_d * _DBIS_32
        return cls(M, D)


@dataclasses.dataclass(frozen=True)
class SteadyTurn:
    """One steady turn (SI units, radians).

    Parameters
    ----------
    U, kappa : float
        Speed over ground (m/s) and path curvature (1/m); ``kappa > 0`` turns left.
    u, v, r : float
        Surge, sway (m/s) and yaw rate (rad/s).
    beta : float
        Sideslip ``atan2(v, u)`` (rad).
    tau_u, tau_r : float
        Surge force (N) and yaw moment (N m) the turn needs.
    """

    U: float
    kappa: float
    u: float
    v: float
    r: float
    beta: float
    tau_u: float
    tau_r: float


@dataclasses.dataclass(frozen=True)
class SeaLoad:
    """Statistics of one axis of the wave block's load (N or N m).

    Parameters
    ----------
    mean : float
        Mean drift load.
    std_wave, std_drift : float
        Standard deviations of the first-order wave load and of the slowly
        varying drift.
    std : float
        Total standard deviation ``hypot(std_wave, std_drift)``.
    """

    mean: float
    std_wave: float
    std_drift: float
    std: float

    def margin(self, n_sigma: float = DEFAULT_N_SIGMA) -> float:
        """``|mean| + n_sigma std``: the load kept free for the sea.

        Parameters
        ----------
        n_sigma : float
            Standard deviations, ``>= 0``.

        Returns
        -------
        float
        """
        return abs(self.mean) + check_positive("n_sigma", n_sigma, allow_zero=True) * self.std


def coriolis_times_nu(M, nu) -> np.ndarray:
    """``C(nu) nu`` of a 3-DOF model with inertia ``M`` (rigid body plus added mass).

    Fossen's skew-symmetric parametrisation for ``M`` with
    ``m12 = m21 = 0`` and (the symmetric part of) ``m23 = m32``::

        C(nu) nu = (-(m22 v + m23 r) r,  m11 u r,  (m22 v + m23 r) u - m11 u v)

    For the diagonal ``M`` these are the terms of (5).

    Parameters
    ----------
    M : array_like
        3x3 inertia matrix.
    nu : array_like
        ``(u, v, r)``.

    Returns
    -------
    ndarray
        Shape (3,).
    """
    M = np.asarray(M, dtype=float)
    u, v, r = (float(c) for c in nu)
    m23 = 0.5 * (M[1, 2] + M[2, 1])
    a = M[1, 1] * v + m23 * r
    return np.array([-a * r, M[0, 0] * u * r, a * u - M[0, 0] * u * v])


def _check_turn(U, kappa):
    U = check_positive("U", U)
    kappa = check_finite("kappa", kappa)
    return U, kappa


def steady_turn(U: float, kappa: float, model: VesselModel | None = None) -> SteadyTurn:
    """The steady turn of speed ``U`` and curvature ``kappa`` of a 3-DOF model.

    Parameters
    ----------
    U : float
        Speed over ground (m/s), ``> 0``.
    kappa : float
        Curvature (1/m); 0 is straight ahead, ``> 0`` turns left.
    model : VesselModel, optional
        Default: the supply vessel's diagonal model (5).

    Returns
    -------
    SteadyTurn

    Raises
    ------
    ValueError
        ``U`` not positive, ``kappa`` not finite, or a model whose sway
        equation has no root in ``(-pi/2, pi/2)``.
    """
    U, kappa = _check_turn(U, kappa)
    model = VesselModel.supply_vessel() if model is None else model
    r = U * kappa

    def load(beta):
        nu = np.array([U * math.cos(beta), U * math.sin(beta), r])
        return coriolis_times_nu(model.M, nu) + model.D @ nu

    lo, hi = -0.5 * math.pi + 1e-12, 0.5 * math.pi - 1e-12
    f_lo, f_hi = load(lo)[1], load(hi)[1]
    if not f_lo * f_hi < 0.0:
        raise ValueError(f"steady_turn: no sideslip balances the sway equation at U = {U}, kappa = {kappa}")
    beta = brentq(lambda b: load(b)[1], lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    tau = load(beta)
    return SteadyTurn(U, kappa, U * math.cos(beta), U * math.sin(beta), r, beta, float(tau[0]), float(tau[2]))


def steady_turn_diagonal(U, kappa, params: Mapping | None = None) -> dict:
    """Closed-form steady turn of the diagonal model (5), vectorised.

    Parameters
    ----------
    U : float or array_like
        Speed over ground (m/s), ``> 0``.
    kappa : float or array_like
        Curvature (1/m); broadcast against ``U``.
    params : Mapping, optional
        Vessel parameters (``amsv_blocks.vessel.DEFAULT_PARAMS`` keys).

    Returns
    -------
    dict
        ``u, v, r, beta, tau_u, tau_r`` as arrays of the broadcast shape.

    Raises
    ------
    ValueError
        A non-positive or non-finite speed, a non-finite curvature.
    """
    U, kappa = np.broadcast_arrays(np.asarray(U, dtype=float), np.asarray(kappa, dtype=float))
    if not (np.all(np.isfinite(U)) and np.all(U > 0)):
        raise ValueError(f"steady_turn_diagonal: U must be positive and finite, got {U!r}")
    if not np.all(np.isfinite(kappa)):
        raise ValueError(f"steady_turn_diagonal: kappa must be finite, got {kappa!r}")
    model = VesselModel.from_params(params)
    m11, m22 = model.M[0, 0], model.M[1, 1]
    d11, d22, d33 = model.D[0, 0], model.D[1, 1], model.D[2, 2]
    r = U * kappa
    beta = np.arctan2(-m11 * r, d22)
    u, v = U * np.cos(beta), U * np.sin(beta)
    return {
        "u": u,
        "v": v,
        "r": r,
        "beta": beta,
        "tau_u": d11 * u - m22 * v * r,
        "tau_r": r * (d33 + (m11 - m22) * m11 * u * u / d22),
    }


def sea_load(axis: str = "yaw", params: Mapping | None = None) -> SeaLoad:
    """Mean and standard deviations of the wave block's load on one axis, in closed form.

    The first-order wave load is ``wave_gain * xw2`` with ``xw2`` the output
    of ``K_w s / (s^2 + 2 lam omega0 s + omega0^2)`` driven by unit
    white noise (two-sided PSD 1): variance ``K_w^2 / (4 lam omega0)``. The
    drift bias ``b' = -b / T + sigma w`` has variance ``sigma^2 T / 2``.

    Parameters
    ----------
    axis : {"surge", "sway", "yaw"}
        Load channel.
    params : Mapping, optional
        Overrides of ``amsv_blocks.waves.DEFAULT_PARAMS``.

    Returns
    -------
    SeaLoad

    Raises
    ------
    ValueError
        An unknown axis or a bad wave parameter.
    """
    from amsv_blocks import waves

    if axis not in waves.AXES:
        raise ValueError(f"sea_load: axis must be one of {waves.AXES}, got {axis!r}")
    p = {**waves.DEFAULT_PARAMS, **(params or {})}
    omega0, lam, K_w, _sigma = waves.fit_wave_filter(p["hs"])
    std_wave = abs(check_finite(f"wave_gain_{axis}", p[f"wave_gain_{axis}"])) * K_w / math.sqrt(4.0 * lam * omega0)
    T_d = check_positive("drift_T", p["drift_T"])
    std_drift = abs(check_finite(f"drift_sigma_{axis}", p[f"drift_sigma_{axis}"])) * math.sqrt(0.5 * T_d)
    mean = check_finite(f"drift_mean_{axis}", p[f"drift_mean_{axis}"])
    return SeaLoad(mean, std_wave, std_drift, math.hypot(std_wave, std_drift))


def turn_margins(
    U,
    kappa,
    *,
    tau_u_max: float = SUPPLY_TAU_U_MAX,
    tau_r_max: float = SUPPLY_TAU_R_MAX,
    n_sigma: float = DEFAULT_N_SIGMA,
    wave_params: Mapping | None = None,
    params: Mapping | None = None,
    sea: bool = True,
) -> dict:
    """Thruster slack of steady turns: what is left after the turn and the sea.

    Parameters
    ----------
    U, kappa : float or array_like
        Speed (m/s) and curvature (1/m), broadcast.
    tau_u_max, tau_r_max : float
        Thruster limits (N, N m); default the supply vessel's.
    n_sigma : float
        Standard deviations of the sea's load kept free (``SeaLoad.margin``).
    wave_params : Mapping, optional
        Wave-block parameters for ``sea_load``.
    params : Mapping, optional
        Vessel parameters (diagonal model).
    sea : bool
        Keep the sea margin (False: the calm-water limits).

    Returns
    -------
    dict
        The steady turn's arrays (``steady_turn_diagonal``) plus
        ``slack_u = tau_u_max - margin_u - |tau_u|``,
        ``slack_r = tau_r_max - margin_r - |tau_r|`` and the margins used.
    """
    turn = steady_turn_diagonal(U, kappa, params)
    lim_u = check_positive("tau_u_max", tau_u_max)
    lim_r = check_positive("tau_r_max", tau_r_max)
    mu = sea_load("surge", wave_params).margin(n_sigma) if sea else 0.0
    mr = sea_load("yaw", wave_params).margin(n_sigma) if sea else 0.0
    return {
        **turn,
        "margin_u": mu,
        "margin_r": mr,
        "slack_u": lim_u - mu - np.abs(turn["tau_u"]),
        "slack_r": lim_r - mr - np.abs(turn["tau_r"]),
    }


def feasible(U, kappa, *, beta_max: float | None = None, **limits) -> np.ndarray:
    """Can the ship hold the steady turn ``(U, kappa)`` within its thrusters and the sea margin?

    Parameters
    ----------
    U, kappa : float or array_like
        Speed (m/s) and curvature (1/m), broadcast.
    beta_max : float, optional
        Largest admissible steady sideslip (rad), e.g. ``radians(5)`` for the
        paper's small-sideslip claim; None: no bound.
    **limits
        Keywords of ``turn_margins``.

    Returns
    -------
    ndarray of bool
    """
    m = turn_margins(U, kappa, **limits)
    ok = (m["slack_u"] >= 0.0) & (m["slack_r"] >= 0.0)
    if beta_max is not None:
        ok &= np.abs(m["beta"]) <= check_positive("beta_max", beta_max)
    return ok


def _slack(U, kappa, beta_max, limits):
    m = turn_margins(U, kappa, **limits)
    s = min(float(m["slack_u"]) / SUPPLY_TAU_U_MAX, float(m["slack_r"]) / SUPPLY_TAU_R_MAX)
    if beta_max is not None:
        s = min(s, (beta_max - abs(float(m["beta"]))))
    return s


def feasible_boundary(
    U_values,
    *,
    kappa_cap: float = DEFAULT_KAPPA_CAP,
    beta_max: float | None = None,
    n_scan: int = 400,
    **limits,
) -> np.ndarray:
    """Largest feasible curvature ``kappa_max(U)`` per speed (left turns; right turns mirror).

    The smallest ``kappa > 0`` at which a limit is first met (scan of
    ``n_scan`` points on ``(0, kappa_cap]``, refined by a root search):
    every curvature below it is feasible. ``kappa_cap`` where no limit is
    met up to the cap; 0 where even straight running is infeasible.

    Parameters
    ----------
    U_values : array_like
        Speeds (m/s), positive.
    kappa_cap : float
        Largest curvature searched (1/m).
    beta_max : float, optional
        Sideslip bound (rad), see ``feasible``.
    n_scan : int
        Scan points.
    **limits
        Keywords of ``turn_margins``.

    Returns
    -------
    ndarray
        ``kappa_max`` (1/m), one per speed.
    """
    cap = check_positive("kappa_cap", kappa_cap)
    if int(n_scan) < 2:
        raise ValueError(f"n_scan must be >= 2, got {n_scan!r}")
    ks = np.linspace(0.0, cap, int(n_scan))
    out = []
    for U in np.atleast_1d(np.asarray(U_values, dtype=float)):
        check_positive("U", U)
        s = np.array([_slack(U, k, beta_max, limits) for k in ks])
        if s[0] < 0.0:
            out.append(0.0)
            continue
        bad = np.flatnonzero(s < 0.0)
        if bad.size == 0:
            out.append(cap)
            continue
        j = bad[0]
        out.append(brentq(lambda k: _slack(U, k, beta_max, limits), ks[j - 1], ks[j], xtol=1e-12))
    return np.array(out)


def route_kappa_max(U: float, hs: float = 3.8, *, beta_max: float = ROUTE_BETA_MAX, n_sigma: float = DEFAULT_N_SIGMA,
                    **limits) -> float:
    """The curvature bound of a route sailed at ``U`` with the thrusters' limits: what the ship can hold.

    The largest steady-turn curvature (``feasible_boundary``) within the
    thrusters less the sea's ``n_sigma`` margin at significant wave height
    ``hs``, and with a steady sideslip of at most ``beta_max``.

    Parameters
    ----------
    U : float
        Speed (m/s).
    hs : float
        Significant wave height of the sea margin (m).
    beta_max : float
        Sideslip bound (rad), default ``ROUTE_BETA_MAX``.
    n_sigma : float
        Standard deviations of the sea's load kept free.
    **limits
        Other keywords of ``turn_margins`` (``tau_u_max``, ``tau_r_max``, ``params``).

    Returns
    -------
    float
        ``kappa_max`` (1/m); 0 when even straight running is infeasible.
    """
    wave = tuple(sorted({**dict(limits.pop("wave_params", None) or {}), "hs": check_positive("hs", hs)}.items()))
    return _route_kappa_max(float(check_positive("U", U)), wave, float(beta_max), float(n_sigma),
                            tuple(sorted((k, v if not isinstance(v, Mapping) else tuple(sorted(v.items())))
                                         for k, v in limits.items())))


@functools.lru_cache(maxsize=256)
def _route_kappa_max(U, wave_items, beta_max, n_sigma, limit_items):
    """``route_kappa_max`` with the sea margins computed once (cached; the scan is vectorised)."""
    wave = dict(wave_items)
    limits = {k: (dict(v) if isinstance(v, tuple) else v) for k, v in limit_items}
    lim_u = check_positive("tau_u_max", limits.get("tau_u_max", SUPPLY_TAU_U_MAX))
    lim_r = check_positive("tau_r_max", limits.get("tau_r_max", SUPPLY_TAU_R_MAX))
    mu = sea_load("surge", wave).margin(n_sigma)
    mr = sea_load("yaw", wave).margin(n_sigma)
    params = limits.get("params")

    def slack(kappa):
        t = steady_turn_diagonal(U, kappa, params)
        return np.minimum.reduce([(lim_u - mu - np.abs(t["tau_u"])) / SUPPLY_TAU_U_MAX,
                                  (lim_r - mr - np.abs(t["tau_r"])) / SUPPLY_TAU_R_MAX,
                                  beta_max - np.abs(t["beta"])])

    ks = np.linspace(0.0, DEFAULT_KAPPA_CAP, 4001)
    sl = slack(ks)
    if sl[0] < 0.0:
        return 0.0
    bad = np.flatnonzero(sl < 0.0)
    if bad.size == 0:
        return float(DEFAULT_KAPPA_CAP)
    j = bad[0]
    return float(brentq(lambda k: float(slack(k)), ks[j - 1], ks[j], xtol=1e-12))


def route_speed(kappa: float, hs: float = 3.8, *, U_max: float = 3.0, U_min: float = 0.5, tol: float = 0.01,
                **limits) -> float | None:
    """The largest speed at most ``U_max`` at which a turn of curvature ``kappa`` fits ``route_kappa_max``.

    Parameters
    ----------
    kappa : float
        Curvature the route needs (1/m).
    hs : float
        Significant wave height of the sea margin (m).
    U_max, U_min : float
        Speed range searched (m/s).
    tol : float
        Speed tolerance of the bisection (m/s).
    **limits
        Keywords of ``route_kappa_max``.

    Returns
    -------
    float or None
        The speed (m/s, rounded down to ``tol``), or None when not even
        ``U_min`` holds the turn.
    """
    kappa = abs(check_finite("kappa", kappa))

    def ok(U):
        return route_kappa_max(U, hs, **limits) >= kappa

    if ok(U_max):
        return float(U_max)
    if not ok(U_min):
        return None
    lo, hi = float(U_min), float(U_max)
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return round(math.floor(lo / tol + 1e-9) * tol, 10)


def plot_feasible_region(
    U_range=(0.5, 4.0),
    kappa_range=(0.0, 0.012),
    *,
    points: Mapping[str, tuple[float, float]] | None = None,
    beta_max: float | None = math.radians(5.0),
    n: int = 121,
    ax=None,
    **limits,
):
    """Figure of the feasible (U, kappa) region of steady turns.

    Colour: the yaw moment a steady turn needs over what the tunnel thrusters
    leave after the sea margin; the region where the turn fits is outlined
    (with and without the sea margin), the sideslip contour ``beta_max``
    dashed, and ``points`` (label -> (U, kappa)) marked.

    Parameters
    ----------
    U_range, kappa_range : tuple of float
        Axes ranges (m/s, 1/m).
    points : Mapping, optional
        Operating points to mark, e.g. ``{"paper": (3.0, 1 / 213)}``.
    beta_max : float or None
        Sideslip contour to draw (rad); None: none.
    n : int
        Grid points per axis.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on (default: a new figure).
    **limits
        Keywords of ``turn_margins``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    Us = np.linspace(*U_range, int(n))
    ks = np.linspace(*kappa_range, int(n))
    UU, KK = np.meshgrid(Us, ks)
    m = turn_margins(UU, KK, **limits)
    lim_r = limits.get("tau_r_max", SUPPLY_TAU_R_MAX)
    ratio = np.abs(m["tau_r"]) / max(lim_r - m["margin_r"], 1e-9)
    if ax is None:
        fig, ax = plt.subplots(figsize=(7.0, 4.8))
    else:
        fig = ax.figure
    pcm = ax.pcolormesh(UU, KK * 1e3, np.minimum(ratio, 3.0), shading="auto", cmap="viridis")
    fig.colorbar(pcm, ax=ax, label="|tau_r| needed / (tau_r_max - sea margin)")
    ok = (m["slack_u"] >= 0) & (m["slack_r"] >= 0)
    ax.contour(UU, KK * 1e3, ok.astype(float), levels=[0.5], colors="w", linewidths=2.0)
    calm = turn_margins(UU, KK, **{**limits, "sea": False})
    ok_calm = (calm["slack_u"] >= 0) & (calm["slack_r"] >= 0)
    ax.contour(UU, KK * 1e3, ok_calm.astype(float), levels=[0.5], colors="w", linewidths=1.0, linestyles=":")
    if beta_max is not None:
        cs = ax.contour(UU, KK * 1e3, np.abs(m["beta"]), levels=[beta_max], colors="orange", linestyles="--")
        ax.clabel(cs, fmt={beta_max: f"|beta| = {math.degrees(beta_max):.0f} deg"}, fontsize=8)
    for label, (U, kappa) in (points or {}).items():
        ax.plot(U, kappa * 1e3, "r*", ms=12)
        ax.annotate(label, (U, kappa * 1e3), textcoords="offset points", xytext=(6, 4), color="r")
    ax.set_xlabel("speed U (m/s)")
    ax.set_ylabel("curvature kappa (1/km)")
    ax.set_title("Steady turns within the thrusters (white: with sea margin; dotted: calm)")
    return fig
