"""The weight of the bodies beyond the force sensor, in the sensor frame, in closed form.

The tare of `kernel_drake.systems.force_sensor.ForceSensorModel` removes G_S, the weight of the
bodies beyond the sensor weld about the origin of the sensor frame S, expressed in S (torque N·m,
force N):

    G_S = [m·c_S × g_S;  m·g_S]

with m their mass, c_S their composite centre of mass in S and g_S gravity in S (Drake's spatial
inertia about So in S times the spatial acceleration [0; g_S]). When the only joint beyond the
weld that is not itself a weld is one revolute joint of the arm's chain (the paper's arm: the
sensor between the 6th and the 7th body, joint 7 beyond it), every outboard body is rigid either
with S or with that joint's child, so m·c_S turns with the joint angle θ about a fixed axis
through a fixed point: m·c_S(θ) = a + cos θ·b + sin θ·d, exactly. `OutboardWeight.of` identifies
a, b and d from Drake's composite spatial inertia at three angles and checks the closed form
against it at three more; G_S is then K(θ)·g_S, one 6×3 matrix affine in (cos θ, sin θ), with no
multibody computation at each sample. Other subtrees (none for which the form holds) keep Drake's
composite spatial inertia (`of` returns None).
"""

import math

import numpy as np

ANGLES_RAD = (0.0, 0.5 * math.pi, math.pi)  # where the closed form is identified
CHECK_ANGLES_RAD = (0.3, -1.7, 2.9)  # where it is checked against Drake's composite inertia
CHECK_RELATIVE = 1e-12  # the largest relative difference accepted at the checks


def _skew(v) -> np.ndarray:
    """The matrix [v]× with [v]×·u = v × u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _first_moments(plant, context, frame_S, bodies, joint, angles) -> tuple[float, np.ndarray]:
    """(m, rows of m·c_S at each angle of `joint`), from Drake's composite spatial inertia about So in S."""
    rows, mass = [], 0.0
    for angle in angles:
        joint.set_angle(context, angle)
        M = plant.CalcSpatialInertia(context, frame_S, bodies)
        mass = M.get_mass()
        rows.append(mass * M.get_com())
    return mass, np.array(rows)


class OutboardWeight:
    """G_S(θ, g_S) = K(θ)·g_S (6: torque N·m, force N, about So in S), K(θ) = K0 + cos θ·K1 + sin θ·K2,
    as one product [K0 K1 K2]·[g_S; cos θ·g_S; sin θ·g_S]; `index` is θ's position in the arm's q
    (None: no joint beyond the weld, K constant)."""

    def __init__(self, mass_kg: float, moments: np.ndarray, index: int | None, scale: float = 1.0):
        a, b, d = moments
        self.index, self._moments, self._mass_kg = index, moments, mass_kg
        K0 = np.vstack([_skew(a), mass_kg * np.eye(3)])
        K1, K2 = (np.vstack([_skew(v), np.zeros((3, 3))]) for v in (b, d))
        self._K0 = scale * K0
        self._K = scale * np.hstack([K0, K1, K2])

    def scaled(self, scale: float) -> "OutboardWeight":
        """The same weight for g_S given as `scale`·u: G_S(θ, scale·u) as a function of u."""
        return OutboardWeight(self._mass_kg, self._moments, self.index, scale)

    @staticmethod
    def of(arm, frame_S, bodies, sensor_joint) -> "OutboardWeight | None":
        """The closed form for the outboard `bodies` (indices) of `arm`'s plant beyond `sensor_joint`,
        about So in `frame_S`, at the plant's default parameters; None if it does not hold."""
        plant = arm.plant
        inside = set(bodies)
        joints = [plant.get_joint(j) for j in plant.GetJointIndices()]
        beyond = [j for j in joints if j.child_body().index() in inside and j.index() != sensor_joint.index()]
        moving = [j for j in beyond if j.num_positions() > 0]
        context = plant.CreateDefaultContext()
        if not moving:  # every outboard body rigid with S
            M = plant.CalcSpatialInertia(context, frame_S, bodies)
            return OutboardWeight(M.get_mass(), np.array([M.get_mass() * M.get_com(), np.zeros(3), np.zeros(3)]), None)
        chain = [j.index() for j in arm.joints]
        if len(moving) > 1 or moving[0].type_name() != "revolute" or moving[0].index() not in chain:
            return None
        joint = moving[0]
        mass, f = _first_moments(plant, context, frame_S, bodies, joint, ANGLES_RAD)
        basis = np.array([[1.0, math.cos(t), math.sin(t)] for t in ANGLES_RAD])
        weight = OutboardWeight(mass, np.linalg.solve(basis, f), chain.index(joint.index()))
        _, expected = _first_moments(plant, context, frame_S, bodies, joint, CHECK_ANGLES_RAD)
        a, b, d = weight._moments
        for angle, row in zip(CHECK_ANGLES_RAD, expected):
            got = a + math.cos(angle) * b + math.sin(angle) * d
            if np.max(np.abs(got - row)) > CHECK_RELATIVE * max(1.0, np.max(np.abs(row))):
                return None
        return weight

    def __call__(self, g_S, q) -> np.ndarray:
        """G_S at the arm's configuration q (rad; only θ is read) for gravity g_S (m/s², in S)."""
        if self.index is None:
            return self._K0 @ g_S
        theta = q[self.index]
        c, s = math.cos(theta), math.sin(theta)
        g0, g1, g2 = g_S.tolist()
        return self._K @ np.array((g0, g1, g2, c * g0, c * g1, c * g2, s * g0, s * g1, s * g2))


def gravity_axis(arm) -> tuple[int, float] | None:
    """(v, k) when the first joint of the arm's chain is revolute on an anchored body with its axis
    parallel to gravity (g_W = k·a_W, a_W the unit axis): then g_S = k·(the angular rows of column v
    of S's spatial Jacobian in S, which are a_W in S); None otherwise."""
    plant, joint = arm.plant, arm.joints[0]
    if joint.type_name() != "revolute" or not plant.IsAnchored(joint.parent_body()):
        return None
    context = plant.CreateDefaultContext()
    a_W = joint.frame_on_parent().CalcRotationMatrixInWorld(context).matrix() @ joint.revolute_axis()
    g_W = plant.gravity_field().gravity_vector()
    k = float(g_W @ a_W)
    if np.linalg.norm(g_W - k * a_W) > CHECK_RELATIVE * max(1.0, np.linalg.norm(g_W)):
        return None
    return joint.velocity_start(), k
