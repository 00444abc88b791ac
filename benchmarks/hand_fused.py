"""A hand-fused numba RK4 of the paper's FT-ESO-LOS loop: the yardstick of the generated kernel.

The loop of ``build_loop("ft-eso-los", ...)`` with the scenario's options
(no thruster limits, no navigation filter, no wave filters), written by hand
as one function: every block's arithmetic in the block's own order of
operations (so the trajectory is the generated kernel's, bit for bit), but
each quantity computed once per RK4 stage (``cos``/``sin`` of ``beta_hat``
once for the FGO, the surge and the heading laws; the FGO's fractional
powers once for its output and its update; the path looked up once), the
parameter-only expressions (the wave filter's coefficients, ``p1 / q1``)
once per run, states and signals in locals. It records what the generated
kernel records at each sample: every state and every output, one row per
sample.

Used by ``benchmarks/bench_simulate.py`` (generated against hand-fused, per
step) and by ``tests/test_simulate_numba.py`` (the same trajectory on a short
run). It is tied to that loop's structure: ``check_loop`` refuses a loop
whose blocks, signals or options differ.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from amsv_blocks._compiled import py_hypot
from amsv_blocks.actuator import saturate
from amsv_blocks.heading import tsm_phi
from amsv_blocks.planning.path_table import evaluate_flat
from amsv_blocks.utils import sig_s, wrap_s
from amsv_blocks.vessel import current_body
from amsv_blocks.waves import PM_FILTER_LAMBDA

__all__ = ["BLOCKS", "OUTPUTS", "STATES", "INPUTS", "check_loop", "pack", "run_hand", "hand_fused"]

BLOCKS = ("eso", "los", "reference", "psi_filter", "fgo", "surge", "heading", "actuator", "vessel", "waves")
INPUTS = ("u_ref", "u_ref_dot", "w[0]", "w[1]", "w[2]", "w[3]", "w[4]", "w[5]")
STATES = ("eso_z1", "eso_z2", "reference_s", "psi_filter_psi_d", "psi_filter_psi_d_dot", "fgo_uh", "fgo_rh", "fgo_I1",
          "fgo_I3", "vessel_x", "vessel_y", "vessel_psi", "vessel_u", "vessel_v", "vessel_r", "waves_xw1[0]",
          "waves_xw1[1]", "waves_xw1[2]", "waves_xw2[0]", "waves_xw2[1]", "waves_xw2[2]", "waves_b[0]", "waves_b[1]",
          "waves_b[2]")  # fmt: skip
OUTPUTS = ("x", "y", "psi", "u", "v", "r", "U", "beta", "s", "x_p", "y_p", "gamma_p", "kappa_p", "gamma_p_dot", "s_dot",
           "x_e", "y_e", "psi_d", "psi_d_dot", "psi_d_ddot", "tau_u", "tau_r", "tau_u_c", "tau_r_c", "s_psi",
           "tau1_hat", "tau3_hat", "tau_w[0]", "tau_w[1]", "tau_w[2]", "psi_los", "beta_hat", "ye_hat")  # fmt: skip

# (block, key) of each entry of the parameter vector, in the order run_hand unpacks them
_KEYS = (
    ("eso", "lambda1"), ("eso", "lambda2"), ("eso", "rho1"), ("eso", "eps_eso"),
    ("los", "Delta"), ("los", "rho2"), ("los", "eps_los"),
    ("reference", "k1"), ("reference", "rho2"), ("reference", "eps_reference"), ("reference", "path_length"),
    ("psi_filter", "omega_f"), ("psi_filter", "zeta_f"),
    ("fgo", "lambda3"), ("fgo", "lambda4"), ("fgo", "lambda5"), ("fgo", "lambda6"), ("fgo", "rho3"), ("fgo", "rho4"),
    ("fgo", "eps_fgo"), ("fgo", "m11_nom"), ("fgo", "m22_nom"), ("fgo", "m33_nom"), ("fgo", "d11_nom"), ("fgo", "d33_nom"),
    ("surge", "k2"), ("surge", "k3"), ("surge", "rho5"), ("surge", "eps_surge"), ("surge", "m11_nom"),
    ("surge", "m22_nom"), ("surge", "d11_nom"),
    ("heading", "a_tsm"), ("heading", "b_tsm"), ("heading", "k4"), ("heading", "k5"), ("heading", "rho6"),
    ("heading", "eps_tsm"), ("heading", "eps_heading"), ("heading", "m11_nom"), ("heading", "m22_nom"),
    ("heading", "m33_nom"), ("heading", "d33_nom"),
    ("actuator", "tau_u_max"), ("actuator", "tau_r_max"),
    ("vessel", "m11"), ("vessel", "m22"), ("vessel", "m33"), ("vessel", "d11"), ("vessel", "d22"), ("vessel", "d33"),
    ("vessel", "mass_scale"), ("vessel", "current_speed"), ("vessel", "current_dir"),
    ("waves", "wave_omega0"), ("waves", "wave_K_w"), ("waves", "drift_T"), ("waves", "drift_sigma_surge"),
    ("waves", "drift_sigma_sway"), ("waves", "drift_sigma_yaw"), ("waves", "wave_gain_surge"),
    ("waves", "wave_gain_sway"), ("waves", "wave_gain_yaw"), ("waves", "drift_mean_surge"),
    ("waves", "drift_mean_sway"), ("waves", "drift_mean_yaw"),
)  # fmt: skip
_PATH = ("path_seg_s0", "path_theta0", "path_h", "path_nint", "path_koff", "path_theta_coef", "path_kappa_coef",
         "path_knot_x", "path_knot_y")  # fmt: skip


def check_loop(loop) -> None:
    """Raise ``ValueError`` unless ``loop`` is the structure this kernel is written for."""
    from amsv_blocks.actuator import actuator_output
    from amsv_blocks.command_filter import command_filter_output

    names = tuple(s.name for s in loop.syslist)
    if names != BLOCKS:
        raise ValueError(f"hand-fused kernel: blocks {names}, written for {BLOCKS}")
    if (tuple(loop.input_labels), tuple(loop.state_labels), tuple(loop.output_labels)) != (INPUTS, STATES, OUTPUTS):
        raise ValueError("hand-fused kernel: the loop's signals differ from the ones it is written for")
    by = {s.name: s for s in loop.syslist}
    if by["actuator"].spec.output is not actuator_output or by["psi_filter"].spec.output is not command_filter_output:
        raise ValueError("hand-fused kernel: written for the static actuator and the filter without feed-forward")


def pack(loop, params=None):
    """``(q, p1, q1, path arrays)``: the run's parameters as ``run_hand`` takes them."""
    from amsv_blocks.simulate import resolve_params

    check_loop(loop)
    res = dict(zip(BLOCKS, resolve_params(loop, params)))
    q = np.array([float(res[b][k]) for b, k in _KEYS])
    return q, int(res["heading"]["p1"]), int(res["heading"]["q1"]), tuple(res["reference"][k] for k in _PATH)


@njit(cache=True, nogil=True)
def run_hand(T, U, x, q, p1, q1, hs, X, Y, d0, d1, d2, d3, d4, d5, d6, d7, d8):
    """RK4 over ``T`` (one inner step per interval); ``U`` ``(n, 8)``; records ``X`` ``(n, 24)``, ``Y`` ``(n, 33)``.

    Returns the sample index where a non-finite output or state stopped it, or -1.
    """
    lambda1, lambda2, rho1, eps_eso = q[0], q[1], q[2], q[3]
    Delta, rho2_los, eps_los = q[4], q[5], q[6]
    k1, rho2, eps_ref, L = q[7], q[8], q[9], q[10]
    omega_f, zeta_f = q[11], q[12]
    lambda3, lambda4, lambda5, lambda6, rho3, rho4, eps_fgo = q[13], q[14], q[15], q[16], q[17], q[18], q[19]
    f_m11, f_m22, f_m33, f_d11, f_d33 = q[20], q[21], q[22], q[23], q[24]
    k2, k3, rho5, eps_surge, s_m11, s_m22, s_d11 = q[25], q[26], q[27], q[28], q[29], q[30], q[31]
    a_tsm, b_tsm, k4, k5, rho6, eps_tsm, eps_heading = q[32], q[33], q[34], q[35], q[36], q[37], q[38]
    h_m11, h_m22, h_m33, h_d33 = q[39], q[40], q[41], q[42]
    tau_u_max, tau_r_max = q[43], q[44]
    ks = q[51]
    m11, m22, m33 = ks * q[45], ks * q[46], ks * q[47]
    d11, d22, d33, c_speed, c_dir = q[48], q[49], q[50], q[52], q[53]
    omega0, K_w, drift_T, sg0, sg1, sg2 = q[54], q[55], q[56], q[57], q[58], q[59]
    wg0, wg1, wg2, dm0, dm1, dm2 = q[60], q[61], q[62], q[63], q[64], q[65]
    # parameter-only expressions, once
    alpha = p1 / q1
    w0sq = omega0 * omega0
    two_lam_w0 = 2.0 * PM_FILTER_LAMBDA * omega0
    inv_T = 1.0 / drift_T
    ww = omega_f * omega_f
    zw = 2.0 * zeta_f * omega_f
    hm = (h_m11 - h_m22)
    fm = (f_m11 - f_m22)
    s_mk = s_m11 * k2
    h_mk = h_m33 * k4
    xs = np.empty(24)
    ys = np.empty(33)
    dx = np.empty(24)
    acc = np.zeros(24)
    n = T.shape[0]
    for i in range(24):
        xs[i] = x[i]
    for k in range(n):
        t = T[k]
        u_ref, u_ref_dot = U[k, 0], U[k, 1]
        w0, w1, w2, w3, w4, w5 = U[k, 2], U[k, 3], U[k, 4], U[k, 5], U[k, 6], U[k, 7]
        for stage in range(4):
            if stage == 0:
                for i in range(24):
                    xs[i] = x[i]
            elif stage == 3:
                for i in range(24):
                    xs[i] = x[i] + hs * dx[i]
            else:
                for i in range(24):
                    xs[i] = x[i] + 0.5 * hs * dx[i]
            z1, z2, s, psi_d, psi_d_dot = xs[0], xs[1], xs[2], xs[3], xs[4]
            uh, rh, i1, i3 = xs[5], xs[6], xs[7], xs[8]
            vx, vy, psi, ur, vr, r = xs[9], xs[10], xs[11], xs[12], xs[13], xs[14]
            # vessel outputs
            uc, vc = current_body(psi, c_speed, c_dir)
            ug, vg = ur + uc, vr + vc
            speed = py_hypot(ug, vg)
            beta = math.atan2(vg, ug)
            # sea
            tw0 = wg0 * xs[18] + dm0 + xs[21]
            tw1 = wg1 * xs[19] + dm1 + xs[22]
            tw2 = wg2 * xs[20] + dm2 + xs[23]
            # reference (35), (3): one path lookup
            sc = 0.0 if s <= 0.0 else (L if s >= L else s)
            xp, yp, gp, kp = evaluate_flat(sc, L, d0, d1, d2, d3, d4, d5, d6, d7, d8)
            ddx = vx - xp
            ddy = vy - yp
            cg = math.cos(gp)
            sg = math.sin(gp)
            x_e = ddx * cg + ddy * sg
            y_e = -ddx * sg + ddy * cg
            s_dot = speed * math.cos(psi - gp + z2) + k1 * sig_s(x_e, rho2, eps_ref)
            if (sc <= 0.0 and s_dot < 0.0) or (sc >= L and s_dot > 0.0):
                s_dot = 0.0
            gp_dot = kp * s_dot
            # the ship's speed split by the sideslip estimate: FGO, surge, heading
            cb = math.cos(z2)
            sb = math.sin(z2)
            su = speed * cb
            sv = speed * sb
            # FGO: output and update from one evaluation
            cu = sig_s(su - uh, rho3, eps_fgo)
            cr = sig_s(r - rh, rho4, eps_fgo)
            d1_hat = lambda3 * cu + lambda4 * i1
            d3_hat = lambda5 * cr + lambda6 * i3
            tau1_hat = f_m11 * d1_hat
            tau3_hat = f_m33 * d3_hat
            # FT-LOS (34)
            psi_los = wrap_s(gp - math.atan(sig_s(y_e, rho2_los, eps_los) / Delta) - z2)
            # surge law
            u_tilde = su - u_ref
            tau_u_c = (
                -s_m22 * sv * r + s_d11 * su + s_m11 * u_ref_dot
                - s_mk * sig_s(u_tilde, rho5, eps_surge) - k3 * sig_s(u_tilde, 0.0, eps_surge) - tau1_hat
            )
            # heading command filter
            psi_d_ddot = ww * wrap_s(psi_los - psi_d) + zw * (0.0 - psi_d_dot)
            # heading TSM law
            psi_t = wrap_s(psi - wrap_s(psi_d))
            r_t = r - psi_d_dot
            phi, dphi = tsm_phi(psi_t, alpha, eps_tsm)
            s_psi = r_t + a_tsm * psi_t + b_tsm * phi
            tau_r_c = (
                -hm * su * sv + h_d33 * r + h_m33 * psi_d_ddot - h_m33 * (a_tsm + b_tsm * dphi) * r_t
                - h_mk * sig_s(s_psi, rho6, eps_heading) - k5 * sig_s(s_psi, 0.0, eps_heading) - tau3_hat
            )
            tau_u = saturate(tau_u_c, tau_u_max)
            tau_r = saturate(tau_r_c, tau_r_max)
            if stage == 0:
                ys[0], ys[1], ys[2], ys[3], ys[4], ys[5], ys[6], ys[7] = vx, vy, psi, ug, vg, r, speed, beta
                ys[8], ys[9], ys[10], ys[11], ys[12], ys[13], ys[14], ys[15], ys[16] = sc, xp, yp, gp, kp, gp_dot, s_dot, x_e, y_e
                ys[17], ys[18], ys[19] = wrap_s(psi_d), psi_d_dot, psi_d_ddot
                ys[20], ys[21], ys[22], ys[23], ys[24], ys[25], ys[26] = tau_u, tau_r, tau_u_c, tau_r_c, s_psi, tau1_hat, tau3_hat
                ys[27], ys[28], ys[29], ys[30], ys[31], ys[32] = tw0, tw1, tw2, psi_los, z2, z1
                for j in range(33):
                    if not np.isfinite(ys[j]):
                        return k
                for j in range(24):
                    X[k, j] = x[j]
                for j in range(33):
                    Y[k, j] = ys[j]
                if k == n - 1:
                    return -1
            # derivatives
            n_ang = wrap_s(psi - gp)
            corr = sig_s(y_e - z1, rho1, eps_eso)
            dx[0] = speed * math.sin(n_ang) + speed * math.cos(n_ang) * z2 - gp_dot * x_e + lambda1 * corr
            dx[1] = lambda2 * corr
            dx[2] = s_dot
            dx[3] = psi_d_dot
            dx[4] = psi_d_ddot
            dx[5] = (f_m22 * sv * r - f_d11 * su + tau_u) / f_m11 + d1_hat
            dx[6] = (fm * su * sv - f_d33 * r + tau_r) / f_m33 + d3_hat
            dx[7] = cu
            dx[8] = cr
            c = math.cos(psi)
            sn = math.sin(psi)
            dx[9] = ug * c - vg * sn
            dx[10] = ug * sn + vg * c
            dx[11] = r
            dx[12] = (m22 * vr * r - d11 * ur + tau_u + tw0) / m11
            dx[13] = (-m11 * ur * r - d22 * vr + tw1) / m22
            dx[14] = ((m11 - m22) * ur * vr - d33 * r + tau_r + tw2) / m33
            dx[15] = xs[18]
            dx[16] = xs[19]
            dx[17] = xs[20]
            dx[18] = -w0sq * xs[15] - two_lam_w0 * xs[18] + K_w * w0
            dx[19] = -w0sq * xs[16] - two_lam_w0 * xs[19] + K_w * w1
            dx[20] = -w0sq * xs[17] - two_lam_w0 * xs[20] + K_w * w2
            dx[21] = -xs[21] * inv_T + sg0 * w3
            dx[22] = -xs[22] * inv_T + sg1 * w4
            dx[23] = -xs[23] * inv_T + sg2 * w5
            if stage == 0:
                for i in range(24):
                    acc[i] = dx[i]
            elif stage == 3:
                for i in range(24):
                    x[i] = x[i] + (hs / 6.0) * (acc[i] + dx[i])
            else:
                for i in range(24):
                    acc[i] = acc[i] + 2.0 * dx[i]
        for i in range(24):
            if not np.isfinite(x[i]):
                return k + 1
    return -1


def hand_fused(loop, T, U, X0, params=None):
    """Run the hand-fused kernel; ``(X, Y, stop)`` with ``X`` ``(n, 24)``, ``Y`` ``(n, 33)`` row-major.

    Parameters
    ----------
    loop : control.InterconnectedSystem
        ``build_loop("ft-eso-los", ...)`` with the scenario's options (checked).
    T : ndarray
        Uniform time grid; one RK4 step per interval.
    U : ndarray
        ``(8, len(T))`` inputs.
    X0 : ndarray
        Initial state (24,).
    params : dict, optional
        Overrides, as ``simulate`` takes them.

    Returns
    -------
    tuple
        ``(X, Y, stop)``: stop is -1 or the sample of a non-finite value.
    """
    q, p1, q1, path = pack(loop, params)
    T = np.ascontiguousarray(T, dtype=float)
    Ur = np.ascontiguousarray(np.asarray(U, dtype=float).T)
    x = np.array(X0, dtype=float)
    X = np.empty((T.size, 24))
    Y = np.empty((T.size, 33))
    stop = run_hand(T, Ur, x, q, p1, q1, float(T[1] - T[0]), X, Y, *path)
    return X, Y, stop
