"""The true path-following errors of a loop whose reference block reads estimates.

With the position filter in a loop (``amsv_blocks.position_filter``) the
reference block's ``x_e``, ``y_e`` are those of the estimated position:
what the guidance reads. This static block gives the true ones, (3) from
the ship's position and the same path point, for the loop's outputs and
the metrics.
"""

from __future__ import annotations

import math

from ._factory import Block, BlockSpec, make_block

__all__ = ["DEFAULT_PARAMS", "SPEC", "track_error_block", "track_error_output"]

#: No parameters.
DEFAULT_PARAMS: dict = {}


def track_error_output(t, x, u):
    """The true along- and cross-track errors (3) of the ship from the path point.

    Parameters
    ----------
    t : float
        Time (s), unused.
    x : array_like
        No states.
    u : array_like
        ``[x, y, x_p, y_p, gamma_p]``: the true position and the path point.

    Returns
    -------
    tuple of float
        ``(x_e, y_e)`` (m).
    """
    dx = u[0] - u[2]
    dy = u[1] - u[3]
    c = math.cos(u[4])
    s = math.sin(u[4])
    return (dx * c + dy * s, -dx * s + dy * c)


SPEC = BlockSpec(
    name="track_error",
    states=(),
    inputs=("x", "y", "x_p", "y_p", "gamma_p"),
    outputs=("x_e", "y_e"),
    defaults={},
    output=track_error_output,
    feedthrough={"x_e": ("x", "y", "x_p", "y_p", "gamma_p"), "y_e": ("x", "y", "x_p", "y_p", "gamma_p")},
)

def track_error_block(params: dict | None = None, name: str = "track_error") -> Block:
    """The true path-following errors (3) as a ``control.NonlinearIOSystem``.

    Inputs
    ------
    x, y : true position (m)
    x_p, y_p : the path point (m)
    gamma_p : path tangent angle (rad)

    Outputs
    -------
    x_e, y_e : true along- and cross-track errors (m)

    Parameters
    ----------
    params : dict, optional
        None (the block has no parameters).
    name : str
        System name.

    Returns
    -------
    Block
    """
    return make_block(SPEC, params, name)
