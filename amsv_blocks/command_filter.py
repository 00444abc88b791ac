"""Second-order command filter for the heading command: ``psi_d, psi_d', psi_d''``.

The TSM heading controller (50) needs ``psi_d'`` and ``psi_d''``. The
analytic derivative of the LOS law (34) grows like ``|y_e|^(rho2 - 1)``
near the path (unbounded at ``y_e = 0``), and differentiating the noisy
``beta_hat`` term twice would amplify the wave-frequency content, so the
LOS command ``psi_los`` is passed through a critically damped second-order
filter whose states are the smoothed command and its rate::

    psi_d'     = psi_d_dot
    psi_d_dot' = omega_f^2 wrap(psi_los - psi_d) - 2 zeta_f omega_f psi_d_dot
    psi_d''    = psi_d_dot'

so ``psi_d``, ``psi_d'`` and ``psi_d''`` are consistent (exact derivatives
of one another) and bounded for a bounded input. The difference
``psi_los - psi_d`` is wrapped with ``wrap_angle``, so a command crossing
``+-pi`` is followed the short way round; the state ``psi_d`` is
integrated unwrapped and the output ``psi_d`` is wrapped.

Bandwidth (not in the paper): ``omega_f = 1 rad/s``, ``zeta_f = 1``.

* Fast against the guidance: the filter lag is ``2 zeta_f / omega_f = 2 s``;
  the linear laws' command changes on the time scale ``Delta / U ~ 130 s``
  (381 m at 3 m/s).
* Slower than the TSM heading loop it feeds (``a = 5 1/s`` on the sliding
  surface), so the controller tracks ``psi_d`` closely, and it attenuates
  the wave band (Pierson-Moskowitz peak ~0.64 rad/s for H1/3 = 3.8 m) that
  the fast ESO passes into ``beta_hat``: for ``zeta_f = 1`` the gain is
  ``1 / (1 + (w / omega_f)^2)``, -3 dB at the peak, -6 dB at 1 rad/s,
  -14 dB at 2 rad/s.
* Critically damped: the smoothed heading command never overshoots a
  step of ``psi_los`` (the paper stresses overshoot-free following).

The price is the lag on turns: a ramp of ``psi_los`` at rate ``r`` is
followed ``(2 zeta_f / omega_f) r`` behind, 1.6 deg at the paper path's
sharpest turn (curvature 0.0047 1/m at 3 m/s, ``r = 0.014 rad/s``), which
the guidance law then corrects as cross-track error. A closed loop that
needs tighter following raises ``omega_f`` (the lag halves per doubling)
at the cost of passing more wave-band content into ``psi_d''`` and the
yaw moment. Along the whole paper path the FT loop's steady ``y_e`` max /
RMS are 2.2 / 0.48 m at 0.5 rad/s, 0.51 / 0.11 m at 1 rad/s and
0.16 / 0.046 m at 2 rad/s (``systems/scenario.py``): 1 rad/s, five times
slower than the TSM surface, is the compromise.

Rate feed-forward (optional, ``rate_feedforward=True``): most of the
command's rate on a curve is known, the path tangent rate
``gamma_p' = kappa_p s'``. With it as the input ``psi_rate_ff`` the filter is

    psi_d_dot' = omega_f^2 wrap(psi_los - psi_d) + 2 zeta_f omega_f (psi_rate_ff - psi_d_dot)

so the error ``e = psi_los - psi_d`` obeys
``e'' + 2 zeta_f omega_f e' + omega_f^2 e = psi_los'' + 2 zeta_f omega_f (psi_los' - psi_rate_ff)``:
a command turning at the fed-forward rate is followed with no steady lag,
and only the unknown part of the rate (the guidance correction) is
filtered. ``psi_d''`` stays the state derivative, bounded and consistent.
"""

from __future__ import annotations

import dataclasses

from ._factory import Block, BlockSpec, compilable, make_block
from .utils import check_positive, wrap_s

__all__ = [
    "DEFAULT_PARAMS",
    "SPEC",
    "SPEC_FF",
    "command_filter_block",
    "command_filter_update",
    "command_filter_output",
    "command_filter_ff_update",
    "command_filter_ff_output",
    "validate_params",
]

DEFAULT_PARAMS = {
    "omega_f": 1.0,  # command filter natural frequency (rad/s)
    "zeta_f": 1.0,  # command filter damping ratio (-)
}


def validate_params(p: dict) -> dict:
    """Check the filter parameters in place; raise ``ValueError`` naming a bad one.

    Parameters
    ----------
    p : dict
        Every key of ``DEFAULT_PARAMS``.

    Returns
    -------
    dict
        ``p``, values as floats.
    """
    p["omega_f"] = check_positive("omega_f", p["omega_f"])
    p["zeta_f"] = check_positive("zeta_f", p["zeta_f"])
    return p


@compilable
def _accel(psi_d, psi_d_dot, psi_los, rate_ff, omega_f, zeta_f):
    """``psi_d_dot'``: with a rate feed-forward the damping acts on the rate error."""
    return omega_f * omega_f * wrap_s(psi_los - psi_d) + 2.0 * zeta_f * omega_f * (rate_ff - psi_d_dot)


@compilable
def command_filter_update(t, x, u, omega_f, zeta_f):
    """Right-hand side ``(psi_d', psi_d_dot')`` of the filter, input ``[psi_los]``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[psi_d, psi_d_dot]``.
    u : array_like
        ``[psi_los]``.
    omega_f, zeta_f : float
        Natural frequency (rad/s) and damping (-).

    Returns
    -------
    tuple of float
    """
    return (x[1], _accel(x[0], x[1], u[0], 0.0, omega_f, zeta_f))


@compilable
def command_filter_output(t, x, u, omega_f, zeta_f):
    """Outputs ``(psi_d wrapped, psi_d', psi_d'')``, input ``[psi_los]``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[psi_d, psi_d_dot]``.
    u : array_like
        ``[psi_los]``.
    omega_f, zeta_f : float
        Natural frequency (rad/s) and damping (-).

    Returns
    -------
    tuple of float
    """
    return (wrap_s(x[0]), x[1], _accel(x[0], x[1], u[0], 0.0, omega_f, zeta_f))


@compilable
def command_filter_ff_update(t, x, u, omega_f, zeta_f):
    """As ``command_filter_update``, inputs ``[psi_los, psi_rate_ff]``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[psi_d, psi_d_dot]``.
    u : array_like
        ``[psi_los, psi_rate_ff]``.
    omega_f, zeta_f : float
        Natural frequency (rad/s) and damping (-).

    Returns
    -------
    tuple of float
    """
    return (x[1], _accel(x[0], x[1], u[0], u[1], omega_f, zeta_f))


@compilable
def command_filter_ff_output(t, x, u, omega_f, zeta_f):
    """As ``command_filter_output``, inputs ``[psi_los, psi_rate_ff]``.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        ``[psi_d, psi_d_dot]``.
    u : array_like
        ``[psi_los, psi_rate_ff]``.
    omega_f, zeta_f : float
        Natural frequency (rad/s) and damping (-).

    Returns
    -------
    tuple of float
    """
    return (wrap_s(x[0]), x[1], _accel(x[0], x[1], u[0], u[1], omega_f, zeta_f))


SPEC = BlockSpec(
    name="psi_filter",
    states=("psi_d", "psi_d_dot"),
    inputs=("psi_los",),
    outputs=("psi_d", "psi_d_dot", "psi_d_ddot"),
    defaults=DEFAULT_PARAMS,
    update=command_filter_update,
    output=command_filter_output,
    feedthrough={"psi_d_ddot": ("psi_los",)},
    validate=validate_params,
    state_rates={"psi_d": "psi_d_dot", "psi_d_dot": "psi_d_ddot"},  # the update is (x[1], psi_d_ddot)
)

#: The structural variant with the rate feed-forward input ``psi_rate_ff``.
SPEC_FF = dataclasses.replace(
    SPEC,
    inputs=("psi_los", "psi_rate_ff"),
    update=command_filter_ff_update,
    output=command_filter_ff_output,
    feedthrough={"psi_d_ddot": ("psi_los", "psi_rate_ff")},
)


def command_filter_block(
    params: dict | None = None, name: str = "psi_filter", rate_feedforward: bool = False
) -> Block:
    """Heading command filter as a ``control.NonlinearIOSystem``.

    States
    ------
    psi_d : filtered heading command, integrated unwrapped (rad)
    psi_d_dot : its rate (rad/s)

    Inputs
    ------
    psi_los : raw heading command of the guidance law (rad)
    psi_rate_ff : only with ``rate_feedforward=True``: a known part of the
        command's rate (rad/s), typically the path tangent rate
        ``gamma_p_dot``; the filter's damping then acts on
        ``psi_rate_ff - psi_d_dot``, so a command turning at that rate is
        followed without lag (see the module docstring)

    Outputs
    -------
    psi_d : filtered heading command, wrapped to ``(-pi, pi]`` (rad)
    psi_d_dot : ``psi_d'`` (rad/s)
    psi_d_ddot : ``psi_d''`` (rad/s^2)

    Parameters
    ----------
    params : dict, optional
        Overrides of ``DEFAULT_PARAMS`` (``omega_f``, ``zeta_f``).
    name : str
        System name.
    rate_feedforward : bool
        Add the ``psi_rate_ff`` input (``SPEC_FF``; default off: the
        contract's single input ``psi_los``, ``SPEC``).

    Returns
    -------
    Block

    Raises
    ------
    ValueError
        ``omega_f`` or ``zeta_f`` not positive, or an unknown key.
    """
    return make_block(SPEC_FF if rate_feedforward else SPEC, params, name)
