"""Closed loops of amsv-blocks, composed with ``control.interconnect``.

``systems.loops`` builds the three path-following loops (FT-ESO-LOS, ALOS,
ILOS), ``systems.scenario`` holds the paper's test scenario in one place and
``systems.run`` simulates a loop over a scenario and returns its signals by
name. Installed as ``amsv_blocks.systems``.
"""
