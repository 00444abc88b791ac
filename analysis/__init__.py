"""Linearisation, stability, Lyapunov and frequency analysis of the closed loops.

Installed as ``amsv_blocks.analysis``: functions only, no files written
(the studies that write files are in ``amsv_blocks.analysis.studies``)::

    from amsv_blocks.analysis import operating_point, linearize_loop, loop_eigenvalues

    op = operating_point(loop, path, s=800.0, U=3.0)   # a straight or constant-curvature part
    lin = linearize_loop(loop, op)                      # control.StateSpace, states named
    ev = loop_eigenvalues(lin, op)                      # ev["eigs"], ev["symmetry_eig"], ev["exogenous_eigs"]

Modules: ``trim`` (operating points on the user's path), ``smoothing`` (the
blocks' smoothing widths as parameters), ``linearize`` (linearisation and
eigenvalues), ``opening`` (loop opening, loop transfer functions), ``inner``
(the inner surge/heading loop), ``stability`` (the ESO's Theorem 1: ``A0``,
(18), (27), common Lyapunov functions), ``error_dynamics`` (the
subsystems' linearised error dynamics, convergence times), ``lyapunov``
(the paper's Lyapunov functions along runs, step experiments) and
``frequency`` (margins, hand-built loops, wave sensitivity, ESO bandwidth),
``common_lyapunov`` (common quadratic Lyapunov functions of ``A0``),
``limit_cycle`` (the FT loop's critical width and limit cycle) and
``open_loop`` (the vessel in waves without control).
"""

from .error_dynamics import block_gains, error_dynamics_eigenvalues, surge_convergence_time, tsm_reaching_time
from .frequency import (
    eso_bandwidth,
    hand_built_surge_loop,
    hand_built_yaw_loop,
    inner_margins,
    loop_margins,
    margins,
    predicted_ye_rms,
    wave_sensitivity,
)
from .inner import inner_loop, trim_inner
from .linearize import eps_sweep, linearize_loop, loop_eigenvalues, width_sweep
from .lyapunov import decrease_profile, eso_transient, lyapunov_signals, step_convergence
from .opening import loop_transfer, open_at, opened_op, wiring
from .smoothing import smoothing_params, smoothing_widths
from .common_lyapunov import common_lyapunov_check, cqlf_exists
from .limit_cycle import critical_width, limit_cycle
from .stability import a0_hurwitz_check, eso_A0, finite_time_bound_27, solve_lyapunov_18
from .trim import arc_path, operating_point, path_point, straight_path

__all__ = [
    "operating_point",
    "path_point",
    "straight_path",
    "arc_path",
    "linearize_loop",
    "loop_eigenvalues",
    "width_sweep",
    "eps_sweep",
    "smoothing_params",
    "smoothing_widths",
    "open_at",
    "opened_op",
    "loop_transfer",
    "wiring",
    "inner_loop",
    "trim_inner",
    "margins",
    "inner_margins",
    "loop_margins",
    "hand_built_yaw_loop",
    "hand_built_surge_loop",
    "wave_sensitivity",
    "predicted_ye_rms",
    "eso_bandwidth",
    "critical_width",
    "limit_cycle",
    "eso_A0",
    "a0_hurwitz_check",
    "solve_lyapunov_18",
    "common_lyapunov_check",
    "cqlf_exists",
    "finite_time_bound_27",
    "block_gains",
    "error_dynamics_eigenvalues",
    "surge_convergence_time",
    "tsm_reaching_time",
    "lyapunov_signals",
    "decrease_profile",
    "step_convergence",
    "eso_transient",
]
