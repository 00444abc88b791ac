"""Heading command filter: analytic responses, derivative consistency, angle wrap."""

import math

import numpy as np
import pytest

from amsv_blocks.command_filter import DEFAULT_PARAMS, command_filter_block
from amsv_blocks.simulate import simulate
from amsv_blocks.utils import wrap_angle

W, Z = DEFAULT_PARAMS["omega_f"], DEFAULT_PARAMS["zeta_f"]


def test_signals_and_sizes():
    sys = command_filter_block()
    assert sys.name == "psi_filter"
    assert sys.state_labels == ["psi_d", "psi_d_dot"]
    assert sys.input_labels == ["psi_los"]
    assert sys.output_labels == ["psi_d", "psi_d_dot", "psi_d_ddot"]


def test_hand_calculation():
    sys = command_filter_block()
    # omega_f = 1, zeta_f = 1 (the defaults), psi_d = 0.1, rate 0.02, command 0.3:
    # psi_d'' = 1 * 0.2 - 2 * 1 * 1 * 0.02 = 0.16
    assert (W, Z) == (1.0, 1.0)
    assert sys.output(0, [0.1, 0.02], [0.3]) == pytest.approx([0.1, 0.02, 0.16])
    assert sys.dynamics(0, [0.1, 0.02], [0.3]) == pytest.approx([0.02, 0.16])
    # the difference is wrapped: command -pi + 0.1 seen from pi - 0.1 is +0.2 rad away
    assert sys.output(0, [math.pi - 0.1, 0.0], [-math.pi + 0.1])[2] == pytest.approx(1.0 * 0.2)
    # the output psi_d is wrapped even when the integrated state has wound up
    assert sys.output(0, [2 * math.pi + 0.1, 0.0], [0.1])[0] == pytest.approx(0.1)


def test_sinusoid_matches_frequency_response():
    """Steady state of a sine input equals |H| and arg H of H = w^2 / (s^2 + 2 z w s + w^2),
    and the outputs are the analytic derivatives of that response."""
    w_in, amp, dt = 0.1, 0.4, 0.01
    T = np.arange(0.0, 120.0, dt)
    r = simulate(command_filter_block(), T, U=amp * np.sin(w_in * T), X0=[0.0, 0.0])
    h = W**2 / (W**2 - w_in**2 + 2j * Z * W * w_in)
    # the simulator holds the input over each step: a zero-order hold, i.e. a
    # delay of dt / 2 seen by the states
    ph = w_in * (T - dt / 2) + np.angle(h)
    ref = amp * abs(h) * np.sin(ph)
    ref_dot = amp * abs(h) * w_in * np.cos(ph)
    ref_ddot = -amp * abs(h) * w_in**2 * np.sin(ph)
    ss = T >= 60.0  # transient ~ exp(-0.5 t) long gone
    assert np.max(np.abs(r.outputs["psi_d"][ss] - ref[ss])) < 1e-6
    assert np.max(np.abs(r.outputs["psi_d_dot"][ss] - ref_dot[ss])) < 1e-6
    # psi_d_ddot sees the input undelayed: an error of w^2 (input change over dt / 2)
    assert np.max(np.abs(r.outputs["psi_d_ddot"][ss] - ref_ddot[ss])) < 1.1 * W**2 * amp * w_in * dt / 2
    # against the input's own analytic rate the error is the filter lag, |1 - H| of it
    true_rate = amp * w_in * np.cos(w_in * T)
    lag_err = np.max(np.abs(r.outputs["psi_d_dot"][ss] - true_rate[ss]))
    assert lag_err == pytest.approx(abs(1 - h) * amp * w_in, rel=0.01)


def test_ramp_lag_and_wrap_across_pi():
    """A heading ramp crossing +-pi: the wrapped input jumps by 2 pi, the filter does not."""
    c, dt = 0.05, 0.01  # rad/s, s
    T = np.arange(0.0, 80.0, dt)
    cmd = wrap_angle(2.5 + c * T)  # crosses pi at t = 12.8 s
    assert np.max(np.abs(np.diff(cmd))) > 6.0
    r = simulate(command_filter_block(), T, U=cmd, X0=[2.5 - c * (2 * Z / W + dt / 2), c])
    # steady state on the ramp: lag 2 z / w (+ dt / 2 of the input hold), rate c, no acceleration
    ss = T >= 40.0
    lag = wrap_angle(cmd - r.outputs["psi_d"])
    assert np.max(np.abs(lag[ss] - c * (2 * Z / W + dt / 2))) < 1e-6
    assert np.max(np.abs(r.outputs["psi_d_dot"] - c)) < 0.02 * c
    assert np.max(np.abs(r.outputs["psi_d_ddot"])) < 0.01
    assert np.all(np.abs(r.outputs["psi_d"]) <= math.pi)


def test_step_no_overshoot_and_analytic():
    """Critically damped: psi_d(t) = A (1 - (1 + w t) e^(-w t)) for a step A."""
    A = 0.5
    T = np.arange(0.0, 40.0, 0.01)
    r = simulate(command_filter_block(), T, U=A, X0=[0.0, 0.0])
    ref = A * (1 - (1 + W * T) * np.exp(-W * T))
    assert np.max(np.abs(r.outputs["psi_d"] - ref)) < 1e-7
    assert np.max(np.abs(r.outputs["psi_d_dot"] - A * W**2 * T * np.exp(-W * T))) < 1e-7
    assert r.outputs["psi_d"].max() <= A


def test_rate_feedforward_removes_the_ramp_lag():
    """With the path rate fed forward, a turning command is followed without lag; with a
    partial feed-forward the lag is (2 zeta / omega) (c - ff)."""
    sys_ff = command_filter_block(rate_feedforward=True)
    assert sys_ff.input_labels == ["psi_los", "psi_rate_ff"]
    assert command_filter_block().input_labels == ["psi_los"]
    # hand value (omega_f = zeta_f = 1): 1 * 0.2 + 2 * 1 * (0.03 - 0.02) = 0.22
    assert sys_ff.output(0, [0.1, 0.02], [0.3, 0.03])[2] == pytest.approx(0.22)
    c, dt = 0.05, 0.01
    T = np.arange(0.0, 80.0, dt)
    cmd = wrap_angle(2.5 + c * T)  # crosses pi at t = 12.8 s
    for ff in (c, 0.6 * c):
        r = simulate(sys_ff, T, U={"psi_los": cmd, "psi_rate_ff": ff}, X0=[2.5, ff])
        lag = wrap_angle(cmd - r.outputs["psi_d"])
        ss = T >= 40.0
        expected = (2 * Z / W) * (c - ff) + c * dt / 2  # + the half step of the input hold
        assert np.max(np.abs(lag[ss] - expected)) < 1e-6
        assert np.max(np.abs(r.outputs["psi_d_dot"][ss] - c)) < 1e-6
        assert np.all(np.abs(r.outputs["psi_d"]) <= math.pi)


@pytest.mark.parametrize("key, value", [("omega_f", 0.0), ("omega_f", -1.0), ("zeta_f", 0.0), ("zeta_f", math.inf)])
def test_bad_params_raise(key, value):
    with pytest.raises(ValueError, match=key):
        command_filter_block({key: value})
