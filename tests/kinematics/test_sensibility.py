"""The sensibility library (paper section 2, eq. 3) on the shipped 7-DOF arm."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kernel_drake.kinematics.postures import regular
from kernel_drake.kinematics.sensibility import (
    SingularConfigurationError,
    continue_direction,
    kernel_direction_from_jacobian,
    kernel_svd,
    sensibility,
)
from kernel_drake.robot.arm import PAPER_START_Q_RAD, load_arm

from helpers import KERNEL_TOL, assert_kernel_of_system_3


@pytest.fixture(scope="module")
def arm():
    return load_arm()


def test_kernel_of_system_3_at_200_random_configurations(arm):
    for q in regular(arm, 250, seed=7):
        s = sensibility(arm, q)
        assert s.dim_sf0 == arm.n - 6, f"dim SF_0 = {s.dim_sf0} at q = {q}"
        assert not s.is_singular
        assert_kernel_of_system_3(s, q)
        D = s.kernel_direction([arm.n - 1])
        assert np.allclose(D, kernel_direction_from_jacobian(s.jacobian, [arm.n - 1]), atol=1e-8)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7))
def test_each_fibration_has_the_property_its_docstring_claims(arm, unit):
    q = arm.q_lower_rad + (np.asarray(unit) + 1.0) / 2.0 * (arm.q_upper_rad - arm.q_lower_rad)
    s = sensibility(arm, q)
    if s.sigma_min < 1e-3:
        return
    n = arm.n
    dims = [b.shape[1] for b in (s.sf0, s.sf_p0, s.sf_r0, s.sf_pr)]
    assert dims == [n - 6, 3, 3, 0], dims
    for basis in (s.sf0, s.sf_p0, s.sf_r0, s.sf_pr):
        assert np.allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-9)
    # sf_p0: keeps the orientation, moves the position (A injective), orthogonal to sf0.
    assert np.linalg.norm(s.L @ s.sf_p0) <= 1e-9
    assert np.linalg.svd(s.A @ s.sf_p0, compute_uv=False).min() > 1e-6
    assert np.linalg.norm(s.sf0.T @ s.sf_p0) <= 1e-9
    # sf_r0: keeps the position, moves the orientation (L injective), orthogonal to sf0.
    assert np.linalg.norm(s.A @ s.sf_r0) <= 1e-9
    assert np.linalg.svd(s.L @ s.sf_r0, compute_uv=False).min() > 1e-6
    assert np.linalg.norm(s.sf0.T @ s.sf_r0) <= 1e-9
    # Together they span the joint space (a direct sum).
    assert np.linalg.matrix_rank(np.hstack([s.sf0, s.sf_p0, s.sf_r0, s.sf_pr]), tol=1e-8) == n


def test_a_singular_configuration_raises_the_kernel_dimension_and_says_so(arm):
    # Joints 4 and 6 coaxial (q5 = 0) and the wrist in the arm's plane (q4 = q6 = 0).
    q = np.array([0.0, 0.35, 0.7, 0.0, 0.0, 0.0, 0.3])
    s = sensibility(arm, q)
    assert s.dim_sf0 == 2 and s.is_singular
    assert s.sigma_min < 1e-12
    for k in s.sf0.T:
        assert np.linalg.norm(s.A @ k) <= KERNEL_TOL and np.linalg.norm(s.L @ k) <= KERNEL_TOL
    # The four fibrations still partition the space: sf_pr is no longer empty.
    dims = [b.shape[1] for b in (s.sf0, s.sf_p0, s.sf_r0, s.sf_pr)]
    assert dims == [2, 2, 2, 1], dims
    assert np.linalg.norm(s.A @ s.sf_pr) > 1e-6 and np.linalg.norm(s.L @ s.sf_pr) > 1e-6
    with pytest.raises(SingularConfigurationError, match="singular"):
        s.kernel_direction([6])
    with pytest.raises(SingularConfigurationError):
        kernel_direction_from_jacobian(s.jacobian, [6])


def test_joints_4_and_6_coaxial_alone_keep_rank_6(arm):
    s = sensibility(arm, np.array([0.0, 0.35, 0.7, 0.4, 0.0, 0.65, 0.3]))
    assert s.dim_sf0 == 1 and not s.is_singular and s.sigma_min > 1e-3


def test_A_and_L_match_finite_differences_of_forward_kinematics(arm):
    h = 1e-6
    for q in regular(arm, 20, seed=3):
        s = sensibility(arm, q)
        X0 = arm.tool_pose(q)
        for j in range(arm.n):
            dq = np.zeros(arm.n)
            dq[j] = h
            Xp, Xm = arm.tool_pose(q + dq), arm.tool_pose(q - dq)
            dp = (Xp.translation() - Xm.translation()) / (2 * h)
            assert np.allclose(s.A[:, j], dp, atol=1e-7), f"A column {j} at q = {q}"
            # Small rotation vector of R(q + h e_j) R(q - h e_j)^T, in W.
            dR = Xp.rotation().multiply(Xm.rotation().inverse())
            aa = dR.ToAngleAxis()
            dtheta = aa.axis() * aa.angle() / (2 * h)
            assert np.allclose(s.L[:, j], dtheta, atol=1e-7), f"L column {j} at q = {q}"
        assert np.allclose(X0.translation(), arm.tool_pose(q).translation())


def test_kernel_motion_keeps_the_tool_pose_to_second_order(arm):
    q = np.asarray(PAPER_START_Q_RAD)
    D = sensibility(arm, q).kernel_direction([6]).ravel()
    X0 = arm.tool_pose(q)
    for step in (1e-2, 1e-3):
        X = arm.tool_pose(q + step * D)
        dp = np.linalg.norm(X.translation() - X0.translation())
        dth = X0.rotation().inverse().multiply(X.rotation()).ToAngleAxis().angle()
        assert dp < 2.0 * step**2 and dth < 5.0 * step**2, (step, dp, dth)


def test_the_kernel_shows_the_pairing_the_paper_reports(arm):
    s = sensibility(arm, PAPER_START_Q_RAD)
    k = s.kernel_direction([6]).ravel()
    print("kernel direction at the paper's start configuration (q7 at unit rate):", np.round(k, 4))
    assert abs(k[0]) < 0.05, "q1 almost does not move"
    assert k[1] * k[2] < 0, "q2 and q3 move in opposite directions"
    assert min(abs(k[3]), abs(k[5])) > 0.2, "q4 moves with q6"
    assert abs(k[4]) > 0.5, "q5 moves with q7"
    # q5 and q7 have parallel axes here (q6 small): they turn in opposite senses.
    assert k[4] * k[6] < 0


def test_sensibility_ellipsoid_bounds_the_image_of_the_epsilon_ball(arm):
    s = sensibility(arm, PAPER_START_Q_RAD)
    eps = 0.01
    semi, directions = s.ellipsoid(eps)
    assert np.allclose(semi, eps * np.linalg.svd(s.A, compute_uv=False), rtol=1e-9)
    assert np.allclose(directions.T @ directions, np.eye(3), atol=1e-9)
    rng = np.random.default_rng(0)
    for _ in range(100):
        dq = rng.normal(size=arm.n)
        dq *= eps / np.linalg.norm(dq)
        dR = s.A @ dq
        # The image lies inside the ellipsoid: sum (dR . u_i / a_i)^2 <= 1.
        assert np.sum((directions.T @ dR / semi) ** 2) <= 1.0 + 1e-9
    semi_r, _ = s.ellipsoid(eps, "orientation")
    assert np.allclose(semi_r, eps * np.linalg.svd(s.L, compute_uv=False), rtol=1e-9)


def test_continuity_rule_never_flips_along_a_re_anchored_path(arm):
    q = np.asarray(PAPER_START_Q_RAD, float)
    previous_D = None
    for _ in range(60):
        D = continue_direction(sensibility(arm, q).kernel_direction([6]), previous_D)
        if previous_D is not None:
            assert float(D[:, 0] @ previous_D[:, 0]) > 0.0
        previous_D = D
        q = q + 0.02 * D[:, 0]


def test_turning_point_of_the_independent_joint_is_an_error_not_a_silent_reversal():
    D_prev = np.array([[1.0], [5.0], [1.0]])
    with pytest.raises(SingularConfigurationError, match="reversed"):
        continue_direction(np.array([[1.0], [-5.0], [1.0]]), D_prev)


def test_two_independent_parameters_for_n_minus_6_equal_2():
    rng = np.random.default_rng(1)
    for _ in range(50):
        J = rng.normal(size=(6, 8))
        D = kernel_direction_from_jacobian(J, [6, 7])
        assert np.linalg.norm(J @ D) <= 1e-9
        assert np.allclose(D[[6, 7]], np.eye(2))
        basis = kernel_svd(J)
        assert basis.shape == (8, 2)
        # Same subspace as the SVD route.
        Q, _ = np.linalg.qr(D)
        assert np.linalg.norm(Q @ Q.T - basis @ basis.T) <= 1e-8
