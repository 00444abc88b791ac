"""A user's own script against the installed package (plan, build, simulate, trim, linearise).

Plans a path through its own poses, builds the paper's FT-ESO-LOS loop,
starts it 20 m off the path, simulates 120 s, trims it on a straight part
of that path and checks that every feedback mode lies in the open left
half-plane; then shows that a misspelt or out-of-range parameter is refused.
Run it from any directory after ``pip install .``.
"""

import math

import numpy as np

from amsv_blocks.analysis import linearize_loop, loop_eigenvalues, operating_point
from amsv_blocks.planning import plan_path
from amsv_blocks.simulate import simulate
from amsv_blocks.systems import build_loop, initial_state

# Own poses (x m, y m, heading rad, curvature 1/m): a long straight, a turn, a straight.
poses = np.array([[0.0, 0.0, 0.0, 0.0], [1500.0, 0.0, 0.0, 0.0], [2500.0, 1200.0, math.pi / 2, 0.0]])
path = plan_path(poses)
loop = build_loop("ft-eso-los", path)  # the blocks' defaults: the loop the docs run
X0 = initial_state(loop, path, s0=0.0, y_e0=20.0, u0=2.5)
T = np.arange(0.0, 120.0 + 1e-9, 0.05)
resp = simulate(loop, T, {"u_ref": 2.5}, X0)
y_e = resp.outputs["y_e"]
print(f"y_e: {y_e[0]:.2f} m at 0 s, {y_e[-1]:.3f} m at 120 s")

op = operating_point(loop, path, s=700.0, U=2.5)  # on the first straight
eig = loop_eigenvalues(linearize_loop(loop, op), op)
# "eigs" holds the path's symmetry mode (0: sliding along a straight changes nothing) apart.
worst = eig["max_real_eig"]
print(f"feedback modes: {len(eig['eigs'])} (symmetry mode {abs(eig['symmetry_eig']):.1e}), max real part {worst:.4f} 1/s")
assert worst < 0.0, "a feedback mode is not in the open left half-plane"

for bad in ({"Delat": 15.0}, {"Delta": -3.0}):
    try:
        simulate(loop, T[:10], {"u_ref": 2.5}, X0, params=bad)
    except ValueError as exc:
        print(f"{bad} refused: {exc}")
    else:
        raise AssertionError(f"{bad} was accepted")
