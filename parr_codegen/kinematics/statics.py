"""The virtual-work map between leg forces, the servo's torque and the platform's joint torques, in SI units.

Power balance: f . l' + tau_servo gamma' = tau . omega for every omega, and l' = J omega, so

    tau = J_SI^T f + e_gamma tau_servo,     i.e.   tau = M^T (f1, f2, tau_servo),   M = [J_SI; 0 0 1]

with J_SI in m/rad, forces in N, torques in N m (tau about alpha, beta, gamma). M is also the velocity map
(l1', l2', gamma') = M omega, and det M = det J_ab (expand along its last row): where J's (alpha, beta) block is
singular neither map can be inverted.
"""

from __future__ import annotations

import numpy as np

#: mm/deg -> m/rad
MM_PER_DEG_TO_M_PER_RAD = 180.0 / np.pi / 1000.0


def to_si(J_mm_deg: np.ndarray) -> np.ndarray:
    """J from mm/deg to m/rad."""
    return np.asarray(J_mm_deg, dtype=float) * MM_PER_DEG_TO_M_PER_RAD


def actuation_matrix(J_si: np.ndarray) -> np.ndarray:
    """M = [J_SI; 0 0 1], shape (..., 3, 3)."""
    J = np.asarray(J_si, dtype=float)
    e = np.broadcast_to(np.array([0.0, 0.0, 1.0]), J.shape[:-2] + (1, 3))
    return np.concatenate([J, e], axis=-2)


def joint_torques(J_si: np.ndarray, forces_n: np.ndarray, servo_torque_nm: np.ndarray | float = 0.0) -> np.ndarray:
    """tau = J_SI^T f + e_gamma tau_servo, N m, shape (..., 3): the platform torques the legs and servo exert."""
    tau = np.einsum("...ji,...j->...i", np.asarray(J_si, dtype=float), np.asarray(forces_n, dtype=float))
    return tau + np.asarray(servo_torque_nm, dtype=float)[..., None] * np.array([0.0, 0.0, 1.0])


def actuation_for_torques(J_si: np.ndarray, torques_nm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The inverse: (leg forces (..., 2) in N, servo torque (...) in N m) that exert the joint torques tau.

    Solves M^T (f, tau_servo) = tau; numpy raises LinAlgError at a singular pose (det J_ab = 0)."""
    M = actuation_matrix(J_si)
    x = np.linalg.solve(np.swapaxes(M, -1, -2), np.asarray(torques_nm, dtype=float)[..., None])[..., 0]
    return x[..., :2], x[..., 2]
