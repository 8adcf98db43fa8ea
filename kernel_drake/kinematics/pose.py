"""The tool pose error against a reference pose: one computation, accurate at small angles.

For a tool pose X = X_WT and the reference X_ref = X_W,ref (both in the world frame W):

* the Euler parameters e = (e0, e1, e2, e3): the unit quaternion of R_refᵀ·R_WT (the rotation
  from the reference to the current tool frame, expressed in the reference frame), e0 ≥ 0;
* the angle θ = 2·atan2(|(e1, e2, e3)|, e0) (rad), exact down to the smallest angles, where
  arccos(e0) loses all precision;
* the rotation vector in W, θ·axis rotated into W: the angular part of the error that the
  Jacobian [L; A] (expressed in W) maps joint steps to;
* the position error p_WT − p_W,ref (m, W).

`angle_between` gives the angle between two orientations from their Euler parameters (arrays of
them, one per row) in the same way; `angle_between_one` is the same for one pair, in scalars.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydrake.math import RigidTransform


class PoseError(NamedTuple):
    """The error of a pose against a reference (see the module docstring)."""

    angle_rad: float
    euler_parameters: np.ndarray  # (4,) e0 ≥ 0, then the vector part, in the reference frame
    position_m: np.ndarray  # (3,) p_WT − p_W,ref, in W
    rotation_W: np.ndarray  # (3,) the rotation vector θ·axis, in W


def pose_error(X_ref: RigidTransform, X: RigidTransform) -> PoseError:
    """The error of the pose X against the reference pose X_ref."""
    R_ref = X_ref.rotation()
    angle, e, sin_half = orientation_error(R_ref.inverse(), X)
    # θ·axis = e[1:]·θ/sin(θ/2); the ratio tends to 2 as θ → 0.
    scale = angle / sin_half if sin_half > 0.0 else 2.0
    rotation_W = R_ref.matrix() @ (scale * e[1:])
    return PoseError(angle, e, X.translation() - X_ref.translation(), rotation_W)


def orientation_error(R_ref_inverse, X: RigidTransform) -> tuple[float, np.ndarray, float]:
    """(θ rad, e, sin(θ/2)) of the pose X against a reference of rotation R_ref, given as
    R_refᵀ (`RotationMatrix.inverse()`): the angle and Euler parameters of `pose_error`, the same
    arithmetic (for a caller that takes R_refᵀ once for many poses)."""
    e = R_ref_inverse.multiply(X.rotation()).ToQuaternion().wxyz()
    if e[0] < 0:
        e = -e
    sin_half = math.hypot(e[1], e[2], e[3])
    return 2.0 * math.atan2(sin_half, e[0]), e, sin_half


def error_vector_W(X_ref: RigidTransform, X: RigidTransform) -> np.ndarray:
    """e (6): [rotation vector (rad), position error (m)], both in W: the error the Jacobian
    [L; A] in W maps joint steps to (Newton steps, task-space feedback)."""
    error = pose_error(X_ref, X)
    return np.concatenate([error.rotation_W, error.position_m])


def angle_between(e_a: np.ndarray, e_b: np.ndarray) -> np.ndarray:
    """Angle (rad) of the rotation between orientations given as Euler parameters (…×4 arrays):
    2·atan2(|vector part|, |scalar part|) of conj(e_a)·e_b, per row."""
    w_a, v_a = e_a[..., :1], e_a[..., 1:]
    w_b, v_b = e_b[..., :1], e_b[..., 1:]
    scalar = np.sum(e_a * e_b, axis=-1)
    vector = w_a * v_b - w_b * v_a - np.cross(v_a, v_b)
    return 2.0 * np.arctan2(np.linalg.norm(vector, axis=-1), np.abs(scalar))


def angle_between_one(a, b) -> float:
    """`angle_between` of two single Euler-parameter 4-vectors, in scalar arithmetic (the watchdog
    checks it at every integrator step; numpy's cross on 3-vectors costs ~20 µs there)."""
    wa, xa, ya, za = a
    wb, xb, yb, zb = b
    x = wa * xb - wb * xa - (ya * zb - za * yb)
    y = wa * yb - wb * ya - (za * xb - xa * zb)
    z = wa * zb - wb * za - (xa * yb - ya * xb)
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(wa * wb + xa * xb + ya * yb + za * zb))
