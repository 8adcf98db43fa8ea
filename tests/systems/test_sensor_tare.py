"""The sensor's tare in closed form (`kernel_drake.systems.sensor_tare`) against Drake's composite
spatial inertia of the bodies beyond the sensor times gravity in S, at many configurations; the
subtrees where the form does not hold keep Drake's product."""

import importlib.metadata

import numpy as np
import pytest
from pydrake.multibody.math import SpatialAcceleration
from pydrake.multibody.tree import JacobianWrtVariable

from kernel_drake.robot.arm import load_arm
from kernel_drake.systems.force_sensor import ForceSensorModel
from kernel_drake.systems.sensor_tare import OutboardWeight, gravity_axis

PANDA = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"


def _drake_weight_S(arm, q) -> np.ndarray:
    """G_S the way Drake gives it: the outboard bodies' spatial inertia about So in S times [0; g_S]."""
    plant, context, S = arm.plant, arm.context, arm.sensor_frame
    plant.SetPositions(context, *arm.instance_args, q)
    outboard = [b.index() for b in arm.bodies_outboard_of_sensor()]
    M = plant.CalcSpatialInertia(context, S, outboard)
    g_S = S.CalcRotationMatrixInWorld(context).inverse() @ plant.gravity_field().gravity_vector()
    return (M * SpatialAcceleration(np.zeros(3), g_S)).get_coeffs()


def _configurations(arm, count=40, seed=0):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, arm.n))


def _panda(between):
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data (the third-party Panda) is not installed")
    return load_arm(PANDA, tool_frame="panda_hand_tcp", sensor_between=between)


def test_the_paper_arms_tare_in_closed_form_is_drakes_product():
    """The paper's arm (joint 7 beyond the sensor): the closed form, with g_S from R_SW or from the
    Jacobian's first column (joint 1 is along gravity), within 1e-12 of Drake's product."""
    arm = load_arm()
    sensor = ForceSensorModel(arm, period_s=1e-3)
    weight = OutboardWeight.of(arm, arm.sensor_frame, [b.index() for b in arm.bodies_outboard_of_sensor()],
                               arm.sensor_joint)  # fmt: skip
    assert weight is not None and arm.joints[weight.index].name() == "joint7"
    column, k = gravity_axis(arm)
    assert column == 0 and k == pytest.approx(-9.81)
    by_axis = weight.scaled(k)
    plant, S = arm.plant, arm.sensor_frame
    for q in _configurations(arm):
        expected = _drake_weight_S(arm, q)
        J = plant.CalcJacobianSpatialVelocity(arm.context, JacobianWrtVariable.kV, S, np.zeros(3),
                                              plant.world_frame(), S)  # fmt: skip
        assert np.max(np.abs(sensor.weight_S(q) - expected)) <= 1e-12
        assert np.max(np.abs(by_axis(J[:3, column], q) - expected)) <= 1e-12


def test_a_panda_tare_with_welded_hand_beyond_joint_7_is_in_closed_form():
    """The Panda with the sensor between links 6 and 7: joint 7 and the welded flange, hand and
    fingers beyond it; the closed form holds and is Drake's product."""
    arm = _panda(["panda_link6", "panda_link7"])
    sensor = ForceSensorModel(arm, period_s=1e-3)
    assert sensor._weight is not None and sensor._weight.index == 6
    for q in _configurations(arm, seed=1):
        assert np.max(np.abs(sensor.weight_S(q) - _drake_weight_S(arm, q))) <= 1e-12


def test_two_joints_beyond_the_sensor_keep_drakes_product():
    """Two moving joints beyond the sensor (between links 5 and 6): no closed form, the sensor's tare
    is Drake's product itself."""
    arm = _panda(["panda_link5", "panda_link6"])
    outboard = [b.index() for b in arm.bodies_outboard_of_sensor()]
    assert OutboardWeight.of(arm, arm.sensor_frame, outboard, arm.sensor_joint) is None
    sensor = ForceSensorModel(arm, period_s=1e-3)
    for q in _configurations(arm, count=10, seed=2):
        np.testing.assert_array_equal(sensor.weight_S(q), _drake_weight_S(arm, q))
