"""The static force limit (`kernel_drake.kinematics.capacity`) against pycapacity's force polytope, and the
self-motion samples it searches: on the manifold, within the joint limits, better than or equal to q0."""

import numpy as np
import pytest
from pycapacity.algorithms import vertex_to_hspace
from pycapacity.robot import force_polytope

from kernel_drake.kinematics import capacity
from kernel_drake.kinematics.pose import error_vector_W
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.studies.points import sphere_directions

from helpers import DIAGRAMS

ARMS = {"7": "paper_frontal_push.yaml", "8": "arm8_frontal_push.yaml"}
POINT_M = [0.1, 0.0, 0.0]  # the pushes' default point on the last link


def _arm(name):
    path = DIAGRAMS / ARMS[name]
    scenario = load_scenario(path)
    arm = load_arm(**scenario.arm.model_arguments())
    return arm, scenario.arm.start(arm), scenario.kernel.independent_indices(arm)


def _polytope_extent_N(arm, q, directions):
    """pycapacity: the polytope of forces f the arm exerts, J_pᵀ f in [−τ_max − g, τ_max − g]
    (torque bounds shifted by gravity), and its extent along −d (a push F·d is resisted by f = −F·d):
    the ray from the origin against the polytope's half-spaces H f ≤ b."""
    J, g, tau = capacity.push_jacobian_W(arm, q, POINT_M), arm.gravity_torque_Nm(q), arm.effort_limit_Nm
    polytope = force_polytope(J, tau - g, -tau - g)
    H, b = vertex_to_hspace(polytope.vertices)
    rays = H @ (-directions.T)  # facets × directions
    with np.errstate(divide="ignore"):
        return np.where(rays > 1e-12, b / rays, np.inf).min(axis=0)


@pytest.mark.parametrize("name", ARMS)
def test_static_limit_equals_pycapacity_polytope_extent(name):
    arm, q0, _ = _arm(name)
    directions = np.array([*sphere_directions(120), [-1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    ours = capacity.static_limits_N(arm, q0, directions, POINT_M)
    theirs = _polytope_extent_N(arm, q0, directions)
    assert np.isfinite(ours).all() and (ours > 0).all(), f"{name}-joint arm: limits {ours.min()}..{ours.max()} N"
    relative = np.abs(ours - theirs) / theirs
    assert relative.max() <= 1e-6, (
        f"{name}-joint arm: worst relative difference {relative.max():.3g} at {directions[relative.argmax()]}"
    )
    # One limit by hand: at F* one joint is exactly at its effort limit, none beyond.
    d = directions[0]
    tau = arm.gravity_torque_Nm(q0) - capacity.push_jacobian_W(arm, q0, POINT_M).T @ d * ours[0]
    margin = arm.effort_limit_Nm - np.abs(tau)
    assert margin.min() == pytest.approx(0.0, abs=1e-9) and (margin >= -1e-9).all(), margin


def test_static_limit_is_zero_when_gravity_alone_exceeds_a_limit():
    arm, q0, _ = _arm("7")
    g = arm.gravity_torque_Nm(q0)
    J = capacity.push_jacobian_W(arm, q0, POINT_M)
    weak = np.abs(g) * 0.5 + 1e-3  # every joint weaker than gravity's torque needs
    assert capacity.limits_from_terms(J, g, weak, np.eye(3)).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("name", ARMS)
def test_self_motion_samples_hold_the_tool_pose_within_the_limits(name):
    arm, q0, independent = _arm(name)
    options = {"step_rad": 0.1, "max_steps": 8} if name == "8" else {}
    motion = capacity.self_motion_postures(arm, q0, independent, **options)
    assert motion.postures_rad.shape[1] == arm.n and motion.offsets_rad.shape[1] == len(independent)
    assert np.allclose(motion.postures_rad[motion.start], q0)
    X_ref = arm.tool_pose(q0)
    worst = max(np.linalg.norm(error_vector_W(X_ref, arm.tool_pose(q))) for q in motion.postures_rad)
    assert worst <= capacity.MAX_POSE_ERROR, f"a sample is {worst:.3g} off the tool pose"
    inside = (motion.postures_rad >= arm.q_lower_rad) & (motion.postures_rad <= arm.q_upper_rad)
    assert inside.all(), "a sample is beyond a joint limit"
    span = np.ptp(motion.offsets_rad, axis=0)
    assert (span >= 0.5).all(), f"the walk covered only {span} rad of the independent joints"
    directions = np.array(sphere_directions(20))
    envelope = capacity.best_postures(arm, motion, directions, POINT_M)
    assert (envelope.best_N >= envelope.at_q0_N).all()
    again = [capacity.static_limit_N(arm, q, d, POINT_M) for q, d in zip(envelope.best_q_rad, directions)]
    assert np.allclose(again, envelope.best_N)


def test_the_climb_from_q0_stops_where_both_curve_neighbours_are_lower():
    arm, q0, independent = _arm("7")
    motion = capacity.self_motion_postures(arm, q0, independent)
    directions = np.array([*sphere_directions(30), [-1.0, 0, 0]])
    envelope = capacity.best_postures(arm, motion, directions, POINT_M)
    assert (envelope.climb_N >= envelope.at_q0_N).all() and (envelope.climb_N <= envelope.best_N).all()
    # By hand on the curve (samples in walk order): from q0 step to the larger neighbour while it rises.
    for k, d in enumerate(directions):
        limits = [capacity.static_limit_N(arm, q, d, POINT_M) for q in motion.postures_rad]
        at = motion.start
        while True:
            side = [i for i in (at - 1, at + 1) if 0 <= i < len(limits)]
            up = max(side, key=lambda i: limits[i])
            if limits[up] <= limits[at]:
                break
            at = up
        assert envelope.climb_N[k] == pytest.approx(limits[at], rel=1e-12), (k, d)
        assert np.allclose(envelope.climb_q_rad[k], motion.postures_rad[at])
        assert envelope.climb_offset_rad[k] == pytest.approx(abs(motion.offsets_rad[at, 0]))
        assert all(limits[i] <= limits[at] for i in (at - 1, at + 1) if 0 <= i < len(limits)), "a local maximum"


def test_on_the_8_joint_grid_the_climb_is_a_local_maximum_of_its_eight_neighbours():
    arm, q0, independent = _arm("8")
    motion = capacity.self_motion_postures(arm, q0, independent, step_rad=0.1, max_steps=8)
    neighbours = motion.neighbours()
    inner = neighbours[motion.start]
    assert (inner >= 0).sum() == 8, f"q0 has {(inner >= 0).sum()} grid neighbours"
    directions = np.array(sphere_directions(20))
    envelope = capacity.best_postures(arm, motion, directions, POINT_M)
    assert (envelope.climb_N >= envelope.at_q0_N).all() and (envelope.climb_N <= envelope.best_N).all()
    for k, d in enumerate(directions):
        at = int(np.argmin(np.abs(motion.postures_rad - envelope.climb_q_rad[k]).sum(axis=1)))
        around = [capacity.static_limit_N(arm, motion.postures_rad[i], d, POINT_M) for i in neighbours[at] if i >= 0]
        assert max(around) <= envelope.climb_N[k], (k, max(around), envelope.climb_N[k])
