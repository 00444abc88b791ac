"""Smoothing widths of a loop's non-smooth terms, as block parameters.

``sig^a(x) = |x|^a sign(x)`` with ``a < 1`` has an infinite slope at 0, and
the operating points of the loops sit there (``y_e - z1 = 0``,
``u - uh = 0``, ``u_tilde = 0``, ``s_psi = 0``, ``x_e = 0``). A forward
difference of step ``eps`` across it returns ``eps^(a - 1)``: 2000 for
``rho2 = 0.45`` at ``linearize``'s ``eps = 1e-6``, growing without bound as
``eps -> 0``; the "linearisation" is then a property of ``eps``, not of the
loop (spurious unstable modes, margins of 1e-35).

Each block declares, in its ``BlockSpec.smoothing``, the parameter key that
smooths its terms (``eps_eso``, ...) and a width in the unit of the term's
argument: ``utils.sig_s(x, a, w) = x (x^2 + w^2)^((a - 1)/2)`` equals
``sig^a`` for ``|x| >> w`` and has the slope ``w^(a - 1)`` at 0. The widths
are the error amplitudes at which the linear model is meant to hold (the
describing function of ``sig^a`` at amplitude ``A`` is ``~ c(a) A^(a-1)``,
the same law with ``w ~ A``): 0.05 m for the position errors (the boundary
layer that lets adaptive solvers run, DESIGN.md), 1e-3 for the
velocity-level errors, which stay below that in the steady runs. The
default factor 1 therefore gives the loop's small-signal behaviour at the
error sizes it actually has; the factor is swept in the linearisation
study, and the feedback eigenvalues converge as it goes to 0 on the smooth
parts of the loop (``tests/test_linearise.py``).

Nothing is patched at run time: the widths are parameters passed to
``control.find_operating_point`` and ``control.linearize`` (0 = the exact
terms, every block's default for simulation).
"""

from __future__ import annotations

import math

__all__ = ["DEFAULT_SMOOTHING", "smoothing_widths", "smoothing_params", "op_params"]

#: The factor on the declared widths that trims and linearisations use unless told otherwise.
DEFAULT_SMOOTHING = 1.0


def smoothing_widths(loop) -> dict[str, float]:
    """Smoothing key -> declared width, over the blocks of a loop that declare any.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        A loop of factory-made blocks (blocks without a ``spec`` declare none).

    Returns
    -------
    dict
        ``{key: width}`` from each block's ``spec.smoothing``.
    """
    widths = {}
    for sub in loop.syslist:
        spec = getattr(sub, "spec", None)
        for key, w in dict(getattr(spec, "smoothing", None) or {}).items():
            widths[key] = float(w)
    return widths


def smoothing_params(loop, smoothing: float = 1.0) -> dict[str, float]:
    """Parameter overrides that smooth a loop: every declared key set to ``smoothing * width``.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    smoothing : float
        Common factor on the declared widths, ``>= 0`` (0 = exact terms).

    Returns
    -------
    dict
        ``{key: smoothing * width}``, for ``params=`` of ``find_operating_point``,
        ``linearize`` or ``simulate``.

    Raises
    ------
    ValueError
        ``smoothing`` negative or not finite.
    """
    if isinstance(smoothing, bool) or not isinstance(smoothing, (int, float)) or not (math.isfinite(smoothing) and smoothing >= 0):
        raise ValueError(f"smoothing must be a finite number >= 0 (0 = exact terms), got {smoothing!r}")
    return {k: float(smoothing) * w for k, w in smoothing_widths(loop).items()}


def op_params(loop, op) -> dict[str, float]:
    """The smoothing parameters an operating point was found with, or the default ones.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        The loop.
    op : Mapping
        An operating point; ``op["params"]`` when it has them
        (``analysis.operating_point`` records them).

    Returns
    -------
    dict
        ``op["params"]``, else ``smoothing_params`` at ``DEFAULT_SMOOTHING``.
    """
    if "params" in op:
        return dict(op["params"] or {})
    return smoothing_params(loop, DEFAULT_SMOOTHING)
