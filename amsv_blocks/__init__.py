"""amsv-blocks: python-control blocks for autonomous marine surface vessels.

Path planning (multi-waypoint spirals, obstacle avoidance), finite-time
path following and its ALOS / ILOS baselines, each subsystem a
``control.NonlinearIOSystem`` to be wired with ``control.interconnect``.
"""

__version__ = "0.1.0"
