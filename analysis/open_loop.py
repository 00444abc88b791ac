"""The open-loop supply vessel in Pierson-Moskowitz waves: the system and its runs.

The vessel runs with a constant surge force (the one that holds the cruise
speed in calm water, ``d11 u_c``) and no yaw moment, through the wave block
driven by seeded white noise; and the vessel's surge and yaw time constants
from free-decay runs, against ``m11/d11`` and ``m33/d33``. The study
``python -m amsv_blocks.analysis.studies.open_loop`` shows them.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from amsv_blocks.simulate import simulate
from amsv_blocks.vessel import DEFAULT_PARAMS, vessel_block
from amsv_blocks.waves import wave_block, white_noise

__all__ = ["open_loop_system", "run_open_loop", "measured_time_constants"]


def open_loop_system(wave_params=None, vessel_params=None):
    """Vessel with the wave block on its disturbance inputs.

    Parameters
    ----------
    wave_params, vessel_params : dict, optional
        Overrides of the wave and vessel blocks.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``tau_u, tau_r, w[0..5]``; outputs the vessel's and ``tau_w[0..2]``.
    """
    vessel = vessel_block(vessel_params)
    waves = wave_block(wave_params)
    return ct.interconnect(
        [vessel, waves],
        connections=[[f"vessel.tau_d[{i}]", f"waves.tau_w[{i}]"] for i in range(3)],
        inplist=["vessel.tau_u", "vessel.tau_r"] + [f"waves.w[{i}]" for i in range(6)],
        inputs=["tau_u", "tau_r"] + [f"w[{i}]" for i in range(6)],
        outlist=[f"vessel.{s}" for s in vessel.output_labels] + [f"waves.tau_w[{i}]" for i in range(3)],
        outputs=list(vessel.output_labels) + [f"tau_w[{i}]" for i in range(3)],
        name="open_loop",
    )


def run_open_loop(t_final=600.0, dt=0.1, u_cruise=2.5, seed=0, wave_params=None):
    """Simulate the open-loop ship in waves; returns the response.

    Parameters
    ----------
    t_final : float
        Duration (s).
    dt : float
        Grid and RK4 step (s).
    u_cruise : float
        Calm-water speed the constant thrust ``d11 u_cruise`` holds (m/s).
    seed : int
        Noise seed.
    wave_params : dict, optional
        Overrides of the wave block's parameters.

    Returns
    -------
    control.TimeResponseData
        The response of ``open_loop_system``.
    """
    sys = open_loop_system(wave_params)
    from amsv_blocks.systems.spec import time_grid

    T = time_grid(t_final, dt)
    U = np.vstack([np.full((1, T.size), DEFAULT_PARAMS["d11"] * u_cruise), np.zeros((1, T.size)), white_noise(T, 6, seed)])
    X0 = np.zeros(sys.nstates)
    X0[sys.state_labels.index("vessel_u")] = u_cruise
    return simulate(sys, T, U, X0)


def measured_time_constants():
    """Surge and yaw time constants from free decay (time to fall to 1/e).

    Returns
    -------
    dict
        ``u`` and ``r``: ``measured_s`` and ``model_s`` (``m11/d11``, ``m33/d33``).
    """
    out = {}
    for state, m, d, x0 in (("u", "m11", "d11", 1.0), ("r", "m33", "d33", 0.01)):
        tc = DEFAULT_PARAMS[m] / DEFAULT_PARAMS[d]
        T = np.linspace(0.0, 3.0 * tc, 30001)
        X0 = [0, 0, 0, x0 if state == "u" else 0.0, 0, x0 if state == "r" else 0.0]
        sig = simulate(vessel_block(), T, 0.0, X0).states[state] / x0
        k = int(np.argmax(sig < math.exp(-1.0)))
        # Linear interpolation between the two samples around 1/e.
        t_e = T[k - 1] + (sig[k - 1] - math.exp(-1.0)) / (sig[k - 1] - sig[k]) * (T[k] - T[k - 1])
        out[state] = {"measured_s": float(t_e), "model_s": float(tc)}
    return out
