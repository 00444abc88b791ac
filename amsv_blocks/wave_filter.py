"""Wave filter: low-frequency heading and yaw rate from a wave-disturbed compass.

Not in the paper (its controllers see the true ``psi`` and ``r``, waves
included). A ship's autopilot must not answer the first-order wave motion:
it cannot cancel it and only wears its thrusters trying. This block is the
heading observer with Fossen's linear wave model as extra states (Fossen
2011, *Handbook of Marine Craft Hydrodynamics and Motion Control*, Sections
8.2.5 and 11.3-11.4), the ship's nominal yaw model driven by the commanded
moment, and a bias state for the slowly varying moments::

    xi'    = psi_w                                    wave model (waves.py):
    psi_w' = -omega0^2 xi - 2 lambda omega0 psi_w     K_w s / (s^2 + 2 lambda omega0 s + omega0^2)
    psi'   = r
    r'     = (-d33 r + tau_r + (m11 - m22) u v + b) / m33     yaw row of (5), nominal model
    b'     = 0                                        bias: drift and unmodelled moments
    psi_m  = psi + psi_w                              the compass (measured heading)

with ``u = U cos(beta_hat)``, ``v = U sin(beta_hat)`` as the FGO (45) forms
them. In textbook symbols ``x = [xi, psi_w, psi, r, b]``,
``x' = A x + B (tau_r + munk)``, ``psi_m = C x`` with ``C = [0, 1, 1, 0, 0]``.

The observer is ``x_hat' = A x_hat + B (tau_r + munk) + K e`` with the
innovation ``e = wrap(psi_m - psi_hat - psi_w_hat)``; the gain
``K = [k1 .. k5]`` places the error dynamics' characteristic polynomial
``det(sI - A + K C)`` at

    (s^2 + 2 zeta_n omega0 s + omega0^2) (s + omega_c)^3,

the notch polynomial of Fossen's passive observer (damping ``zeta_n >
lambda``, the depth of the notch is ``lambda / zeta_n``) times a triple
low-frequency pole at ``omega_c``. The gains are computed in closed form
(``observer_gains``, from matching the coefficients, a linear system in
``K``) inside the update function, so every parameter can be overridden at
simulation time. ``(A, C)`` is observable whenever ``omega0 > 0``,
``0 < lambda < 1`` and ``m33 > 0``.

From the compass to the low-frequency heading the filter is (the wave
model's poles become its zeros: the internal model of the waves)::

    psi_hat / psi_m = P(s) (k3 s^2 + (k3 a + k4) s + k5 / m33) / (Q(s) (s + omega_c)^3)
    P(s) = s^2 + 2 lambda omega0 s + omega0^2,   Q(s) = s^2 + 2 zeta_n omega0 s + omega0^2,
    a = d33 / m33,

unity at DC; and because the model carries the moment, the estimation
error does not see ``tau_r``: when the compass reads the ship's response
``psi_m = G tau_r``, ``G = 1 / (s (m33 s + d33))``, the estimate is
``psi_hat = G tau_r`` too. The filter does not lag the controller's own
action; it removes only what its model attributes to the waves.

Defaults (``DEFAULT_PARAMS``): ``omega0`` is the Pierson-Moskowitz peak of
the sea's ``hs`` (``amsv_blocks.waves.pm_peak_frequency``, 0.644 rad/s
at 3.8 m) unless ``wf_omega0 > 0`` is given; ``lambda = 0.2582`` is the
damping ``amsv_blocks.waves.fit_wave_filter`` fits to the spectrum (the
same for every ``hs``); ``zeta_n = 1`` (Fossen's choice); ``omega_c =
0.1 rad/s``: with these the compass-to-heading gain is 0.094 at ``omega0``
(-20.5 dB), at most 0.118 from ``omega0`` to ``3 omega0``, 0.45 at the wave
band's lower edge (0.05 Hz), 1.22 at most (near 0.1 rad/s) and 1 at DC; of
the RMS of a wave heading with the PM spectrum's shape 11.0 % passes. See
``docs/wave_filter.md``.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_in_interval, check_positive, wrap_s
from .vessel import nominal_params
from .waves import DEFAULT_PARAMS as _WAVE_DEFAULTS
from .waves import PM_B_COEFF

__all__ = [
    "DEFAULT_PARAMS",
    "SPEC",
    "peak_frequency",
    "observer_gains",
    "wave_filter_update",
    "wave_filter_output",
    "wave_filter_block",
    "validate_params",
    "validate_wave_model",
]

_NOMINAL = nominal_params()

DEFAULT_PARAMS = {
    "hs": _WAVE_DEFAULTS["hs"],  # the sea's significant wave height H_1/3 (m): sets omega0 unless wf_omega0 > 0
    "wf_omega0": 0.0,  # wave model peak frequency (rad/s); 0 = the PM peak of hs
    "wf_lambda": 0.2582,  # wave model relative damping (-): fit_wave_filter's lam
    "wf_zeta": 1.0,  # notch damping zeta_n > wf_lambda (-)
    "wf_omega_c": 0.1,  # low-frequency observer poles (rad/s)
    "wf_munk": 1.0,  # factor on the modelled Munk moment (-): 0 leaves it to the bias state
    "m11_nom": _NOMINAL["m11_nom"],  # nominal surge inertia (kg), Munk moment
    "m22_nom": _NOMINAL["m22_nom"],  # nominal sway inertia (kg), Munk moment
    "m33_nom": _NOMINAL["m33_nom"],  # nominal yaw inertia (kg m^2)
    "d33_nom": _NOMINAL["d33_nom"],  # nominal yaw damping (kg m^2/s)
}


def validate_wave_model(p: dict) -> dict:
    """Check the wave model's keys in place (``hs``, ``wf_omega0``, ``wf_lambda``, ``wf_zeta``).

    The heading and the cross-track filters share this model and its checks.

    Parameters
    ----------
    p : dict
        At least those four keys.

    Returns
    -------
    dict
        ``p``, those values as floats.

    Raises
    ------
    ValueError
        ``hs`` or ``wf_zeta`` not positive, ``wf_omega0`` negative,
        ``wf_lambda`` outside (0, 1), or ``wf_zeta`` not above
        ``wf_lambda`` (the notch would amplify); the message names the key.
    """
    p["hs"] = check_positive("hs", p["hs"])
    p["wf_omega0"] = check_positive("wf_omega0", p["wf_omega0"], allow_zero=True)
    p["wf_lambda"] = check_in_interval("wf_lambda", p["wf_lambda"], 0.0, 1.0)
    p["wf_zeta"] = check_positive("wf_zeta", p["wf_zeta"])
    if not p["wf_zeta"] > p["wf_lambda"]:
        raise ValueError(
            f"parameter 'wf_zeta' must exceed wf_lambda = {p['wf_lambda']!r} (notch depth wf_lambda / wf_zeta < 1), "
            f"got {p['wf_zeta']!r}"
        )
    return p


def validate_params(p: dict) -> dict:
    """Check the wave filter's parameters in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.

    Raises
    ------
    ValueError
        ``hs``, ``wf_omega_c``, ``m33_nom`` not positive; ``wf_omega0``
        negative; ``wf_lambda`` outside (0, 1); ``wf_zeta`` not above
        ``wf_lambda`` (the notch would amplify); a negative inertia or
        damping.
    """
    validate_wave_model(p)
    p["wf_omega_c"] = check_positive("wf_omega_c", p["wf_omega_c"])
    p["wf_munk"] = check_positive("wf_munk", p["wf_munk"], allow_zero=True)
    p["m33_nom"] = check_positive("m33_nom", p["m33_nom"])
    for key in ("m11_nom", "m22_nom", "d33_nom"):
        p[key] = check_positive(key, p[key], allow_zero=key.startswith("d"))
    return p


@compilable
def peak_frequency(hs, wf_omega0):
    """The wave model's peak frequency: ``wf_omega0`` if given, else the PM peak of ``hs``.

    Parameters
    ----------
    hs : float
        Significant wave height (m), ``> 0``.
    wf_omega0 : float
        Given peak frequency (rad/s); ``<= 0`` means "from ``hs``".

    Returns
    -------
    float
        ``omega0`` (rad/s): ``(4 B / 5)^(1/4)``, ``B = 3.11 / hs^2`` (as
        ``amsv_blocks.waves.pm_peak_frequency``).
    """
    if wf_omega0 > 0.0:
        return wf_omega0
    return (4.0 * PM_B_COEFF / (5.0 * hs * hs)) ** 0.25


@compilable
def observer_gains(omega0, lam, zeta, omega_c, m33, d33):
    """Closed-form gains ``k1 .. k5`` placing the error poles of the wave filter.

    ``det(sI - A + K C) = (s^2 + 2 zeta omega0 s + omega0^2) (s + omega_c)^3``
    for the model of the module docstring; obtained by matching the five
    coefficients of ``s^4 .. s^0`` (a linear system in ``K``, solved
    symbolically once).

    Parameters
    ----------
    omega0 : float
        Wave model peak frequency (rad/s), ``> 0``.
    lam : float
        Wave model damping, ``0 < lam < 1``.
    zeta : float
        Notch damping ``zeta_n`` (-).
    omega_c : float
        Triple low-frequency pole (rad/s).
    m33, d33 : float
        Nominal yaw inertia (kg m^2) and damping (kg m^2/s).

    Returns
    -------
    tuple of float
        ``(k1, k2, k3, k4, k5)``: gains on the innovation of ``xi, psi_w``
        (rad s, rad), ``psi`` (1/s), ``r`` (1/s^2) and ``b`` (N m / (rad s)).
    """
    a = d33 / m33
    w = omega0
    w2 = w * w
    # desired polynomial s^5 + d4 s^4 + ... + d0 = Q(s) (s + omega_c)^3
    q1, q0 = 2.0 * zeta * w, w2
    c3, c2, c1, c0 = 1.0, 3.0 * omega_c, 3.0 * omega_c * omega_c, omega_c * omega_c * omega_c
    d4 = c2 + q1 * c3
    d3 = c1 + q1 * c2 + q0 * c3
    d2 = c0 + q1 * c1 + q0 * c2
    d1 = q1 * c0 + q0 * c1
    d0 = q0 * c0
    # P(-a) = a^2 - 2 lam omega0 a + omega0^2 > 0 for lam < 1 (observability)
    pa = a * a - 2.0 * a * lam * w + w2
    lam2 = lam * lam
    k1 = (
        -4.0 * a * d0 * lam2 + a * d0 + 2.0 * a * d1 * lam * w - a * d2 * w2 + a * d4 * w2 * w2
        - 2.0 * a * lam * w2 * w2 * w + 8.0 * d0 * lam2 * lam * w - 4.0 * d0 * lam * w
        - 4.0 * d1 * lam2 * w2 + d1 * w2 + 2.0 * d2 * lam * w2 * w - d3 * w2 * w2 + w2 * w2 * w2
    ) / (w2 * w2 * pa)
    k2 = (
        2.0 * a * d0 * lam - a * d1 * w + a * d3 * w2 * w - 2.0 * a * d4 * lam * w2 * w2
        + 4.0 * a * lam2 * w2 * w2 * w - a * w2 * w2 * w - 4.0 * d0 * lam2 * w + d0 * w
        + 2.0 * d1 * lam * w2 - d2 * w2 * w + d4 * w2 * w2 * w - 2.0 * lam * w2 * w2 * w2
    ) / (w2 * w * pa)
    k3 = (
        -a * a * a * w2 * w + a * a * d4 * w2 * w - 2.0 * a * d0 * lam + a * d1 * w - a * d3 * w2 * w
        + 4.0 * d0 * lam2 * w - d0 * w - 2.0 * d1 * lam * w2 + d2 * w2 * w
    ) / (w2 * w * pa)
    k4 = (
        a * a * a * a * w2 - a * a * a * d4 * w2 + a * a * d3 * w2 + a * d0 - a * d2 * w2
        - 2.0 * d0 * lam * w + d1 * w2
    ) / (w2 * pa)
    k5 = d0 * m33 / w2
    return (k1, k2, k3, k4, k5)


@compilable
def wave_filter_update(
    t, x, u, hs, wf_omega0, wf_lambda, wf_zeta, wf_omega_c, wf_munk, m11_nom, m22_nom, m33_nom, d33_nom
):
    """Right-hand side of the wave filter (module docstring).

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[xi_hat, psi_w_hat, psi_hat, r_hat, b_hat]`` (rad s, rad, rad, rad/s, N m).
    u : array_like
        ``[psi_m, tau_r, U, beta_hat]`` (rad, N m, m/s, rad).
    hs, wf_omega0, wf_lambda, wf_zeta, wf_omega_c : float
        Wave model and observer poles (see ``DEFAULT_PARAMS``).
    wf_munk : float
        Factor on the modelled Munk moment (1 = the model, 0 = none).
    m11_nom, m22_nom, m33_nom, d33_nom : float
        The nominal model (kg, kg, kg m^2, kg m^2/s).

    Returns
    -------
    tuple of float
        The five state derivatives.
    """
    w0 = peak_frequency(hs, wf_omega0)
    k1, k2, k3, k4, k5 = observer_gains(w0, wf_lambda, wf_zeta, wf_omega_c, m33_nom, d33_nom)
    xi, psi_w, psi, r, b = x[0], x[1], x[2], x[3], x[4]
    e = wrap_s(u[0] - psi - psi_w)  # the compass crosses +-pi the short way round
    speed, beta = u[2], u[3]
    munk = wf_munk * (m11_nom - m22_nom) * speed * speed * math.cos(beta) * math.sin(beta)
    return (
        psi_w + k1 * e,
        -w0 * w0 * xi - 2.0 * wf_lambda * w0 * psi_w + k2 * e,
        r + k3 * e,
        (-d33_nom * r + u[1] + munk + b) / m33_nom + k4 * e,
        k5 * e,
    )


@compilable
def wave_filter_output(t, x, u):
    """Outputs ``(psi_hat, r_hat, psi_w_hat, b_hat)``: states only.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        The five states.
    u : array_like
        Inputs, unused.

    Returns
    -------
    tuple of float
    """
    return (x[2], x[3], x[1], x[4])


SPEC = BlockSpec(
    name="wave_filter",
    states=("xi_hat", "psi_w_hat", "psi_hat", "r_hat", "b_hat"),
    inputs=("psi_m", "tau_r", "U", "beta_hat"),
    outputs=("psi_hat", "r_hat", "psi_w_hat", "b_hat"),
    defaults=DEFAULT_PARAMS,
    update=wave_filter_update,
    output=wave_filter_output,
    feedthrough={},
    validate=validate_params,
)


def wave_filter_block(params: dict | None = None, name: str = "wave_filter") -> Block:
    """Heading wave filter as a ``control.NonlinearIOSystem`` (module docstring).

    States
    ------
    xi_hat : integral of the wave heading (rad s)
    psi_w_hat : first-order wave heading (rad)
    psi_hat : low-frequency heading (rad), not wrapped
    r_hat : low-frequency yaw rate (rad/s)
    b_hat : slowly varying yaw moment (N m)

    Inputs
    ------
    psi_m : measured heading (compass, rad)
    tau_r : yaw moment commanded (or applied) (N m)
    U : speed over ground (m/s)
    beta_hat : sideslip estimate (rad), for the Munk moment

    Outputs
    -------
    psi_hat, r_hat : low-frequency heading and yaw rate, named as the
        navigation filter's so a loop reads either
    psi_w_hat : wave-frequency heading (rad)
    b_hat : bias moment (N m)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``hs``, ``wf_omega0``,
        ``wf_lambda``, ``wf_zeta``, ``wf_omega_c``, ``wf_munk``, ``m11_nom``,
        ``m22_nom``, ``m33_nom``, ``d33_nom``); all may also be overridden
        at simulation time (the gains are computed from them in the update
        function).
    name : str
        System name.

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        A bad value (see ``validate_params``) or an unknown key; the
        message names it.
    """
    return make_block(SPEC, params, name)
