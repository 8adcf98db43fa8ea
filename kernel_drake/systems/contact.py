"""The contact world: bodies the tool can touch, and the tool's tip, with Drake's contact properties.

A scenario's `contact:` section (off without bodies; the paper's scenarios have none) places boxes
(a plate, a block, a wall) welded to the world at a pose in W — or a block of `layers` (stacked boxes of different
materials, the paper's "variable density") — each with collision geometry whose
`ProximityProperties` carry

* the point-contact stiffness k (N/m) and Hunt–Crossley dissipation d (s/m)
  (`AddContactMaterial`), and Coulomb friction (`CoulombFriction`, static ≥ dynamic);
* optionally a hydroelastic modulus E (Pa) with a mesh resolution hint
  (`AddCompliantHydroelasticProperties`), for the plant's `contact_model: hydroelastic`.

The tool gets a tip sphere (`tool_tip`: radius, offset in the tool frame, its own material) on the
body the tool frame is fixed to. With point contact Drake combines the two sides' materials in
series: k = k₁k₂/(k₁ + k₂), d = (k₂d₁ + k₁d₂)/(k₁ + k₂); the normal force at penetration x is
f = k·x·(1 + d·ẋ) (Hunt–Crossley, the continuous plant and the TAMSI/lagged/similar approximations)
or f = k·(x + τ·ẋ) (SAP's linear Kelvin–Voigt law, τ = Drake's `relaxation_time`), so at rest
f = k·x for every solver (`combined_point_stiffness_N_per_m`; tests/systems/test_contact.py checks it).

`add_contact_world(plant, tool_frame, config)` registers all of it before the plant is finalized
(`kernel_drake.robot.arm.add_arm`'s `scene`); `check_contact_world` checks the bodies against the
arm at its start (none may hold the base, the tip may not start inside one).
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint, SpatialInertia
from pydrake.systems.framework import EventStatus, LeafSystem

from kernel_drake.config import scenario_error
from kernel_drake.systems.contact_config import ContactBody as ContactBody
from kernel_drake.systems.contact_config import ContactConfig, ContactMaterial
from kernel_drake.systems.contact_config import ToolTip as ToolTip

BODY_COLOR = np.array([0.55, 0.6, 0.7, 0.6])
TIP_COLOR = np.array([0.9, 0.2, 0.2, 1.0])


def combined_point_stiffness_N_per_m(a: ContactMaterial, b: ContactMaterial) -> float:
    """Drake's point-contact stiffness of a pair: the two sides in series, k₁k₂/(k₁ + k₂)."""
    k1, k2 = a.point_stiffness_N_per_m, b.point_stiffness_N_per_m
    return k1 * k2 / (k1 + k2)


def tip_pose(config: ContactConfig) -> RigidTransform:
    """X_TG: the tip sphere's pose in the tool frame."""
    return RigidTransform(np.asarray(config.tool_tip.offset_m, float))


def add_breakable_body(plant, body: ContactBody) -> tuple:
    """A breakable body (before Finalize): a rigid box of `breakaway_mass_kg` in its own model instance
    (named after it) on a `PrismaticJoint` "NAME_slide" from its seat in W (the body's pose) along its
    −z axis (into it, the way the tool presses), over [0, `breakaway_travel_m`] with
    `breakaway_damping_N_s_per_m`; returns (the body, X_WB) — its geometry goes on it at X_BG = X_WB⁻¹·X_WG.
    The joint is held (locked, `Breakaway.hold`) until the body gives way."""
    instance = plant.AddModelInstance(f"contact_{body.name}")
    inertia = SpatialInertia.SolidBoxWithMass(body.breakaway_mass_kg, *body.size_m)
    rigid = plant.AddRigidBody(body.name, instance, inertia)
    seat = plant.AddFrame(FixedOffsetFrame(f"{body.name}_seat", plant.world_frame(), body.X_WB))
    plant.AddJoint(PrismaticJoint(f"{body.name}_slide", seat, rigid.body_frame(), [0.0, 0.0, -1.0],
                                  0.0, body.breakaway_travel_m, body.breakaway_damping_N_s_per_m))  # fmt: skip
    return rigid, body.X_WB


def add_contact_world(plant, tool_frame, config: ContactConfig) -> dict:
    """Register the bodies (on the world body; a breakable one on its own body and prismatic joint,
    `add_breakable_body`) and the tool's tip sphere (on the tool frame's body) with collision geometry
    and their ProximityProperties, and visual geometry, in `plant` (before Finalize, with a
    SceneGraph). Returns {name: GeometryId} of the collision geometries (a layered body's as
    NAME_layerI), "tool_tip" for the tip."""
    ids = {}
    for body in config.bodies:
        on, X_PW = plant.world_body(), RigidTransform()
        if body.breakable:
            on, X_WP = add_breakable_body(plant, body)
            X_PW = X_WP.inverse()
        for i, (name, X_WG, box, material) in enumerate(body.pieces()):
            X_PG = X_PW.multiply(X_WG)
            ids[name] = plant.RegisterCollisionGeometry(on, X_PG, box, name, material.properties())
            color = BODY_COLOR * [1.0 - 0.25 * (i % 2), 1.0 - 0.25 * (i % 2), 1.0, 1.0]
            plant.RegisterVisualGeometry(on, X_PG, box, f"{name}.visual", color)
    tip = config.tool_tip
    X_BG = tool_frame.GetFixedPoseInBodyFrame().multiply(tip_pose(config))
    sphere = Sphere(tip.radius_m)
    ids["tool_tip"] = plant.RegisterCollisionGeometry(tool_frame.body(), X_BG, sphere, "tool_tip",
                                                      tip.material.properties())  # fmt: skip
    plant.RegisterVisualGeometry(tool_frame.body(), X_BG, sphere, "tool_tip.visual", TIP_COLOR)
    return ids


def check_contact_world(config: ContactConfig, *, p_base_W, X_WT_start) -> None:
    """No body holds the arm's base origin `p_base_W`, and the tip sphere (centre at X_WT_start·offset)
    does not start inside one; raises ScenarioError naming the body."""
    p_tip_W = X_WT_start.multiply(np.asarray(config.tool_tip.offset_m, float))
    for i, body in enumerate(config.bodies):
        where = f"contact.bodies[{i}]"
        if body.signed_distance_m(p_base_W) <= 0:
            raise scenario_error(where, f"{body.name!r} holds the arm's base (its surface is inside the base)")
        gap = body.signed_distance_m(p_tip_W) - config.tool_tip.radius_m
        if gap < 0 and not math.isclose(gap, 0.0, abs_tol=1e-12):
            raise scenario_error(where, f"the tool's tip starts {-gap * 1e3:.3g} mm inside {body.name!r}")


class ToolContactWrench(LeafSystem):
    """The plant's contact forces on the tool side of the sensor, the ground truth beside the sensor.

    Input `contact_results` (the plant's ContactResults) and `x` (2n, the plant state); outputs
    `force_W` (3, N: the sum of the contact forces on the bodies beyond the sensor, or on the tool's
    body without one, in W) and `wrench_S` (6: torque N·m about the sensor frame's origin, then
    force N, in S; the layout of `ForceSensorModel`'s reading). Point contacts count by the pair's
    bodies, hydroelastic ones by their surface's geometries (the force on the body of geometry M).
    """

    def __init__(self, arm):
        super().__init__()
        plant = arm.plant
        self._plant, self._context = plant, plant.CreateDefaultContext()
        self._n, self._instance_args = arm.n, arm.instance_args
        self._frame_S = arm.sensor_frame if arm.sensor_frame is not None else arm.tool_frame
        bodies = arm.bodies_outboard_of_sensor() or [arm.last_body]
        self._bodies = {body.index() for body in bodies}
        self._geometries = {g for body in bodies for g in plant.GetCollisionGeometriesForBody(body)}
        self._results_port = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._x_port = self.DeclareVectorInputPort("x", 2 * arm.n)
        self.DeclareVectorOutputPort("force_W", 3, self._calc_force_W)
        self.DeclareVectorOutputPort("wrench_S", 6, self._calc_wrench_S)

    def forces_W(self, results) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """[(p_WC, f_W, m_W)]: each contact's force on the tool side, its point of application and its
        moment about that point (zero for a point contact; a hydroelastic surface's about its centroid), in W."""
        forces, zero = [], np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            sign = (info.bodyB_index() in self._bodies) - (info.bodyA_index() in self._bodies)
            if sign:
                forces.append((np.asarray(info.contact_point()), sign * np.asarray(info.contact_force()), zero))
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            sign = (surface.id_M() in self._geometries) - (surface.id_N() in self._geometries)
            if sign:  # F_Ac_W: on the body of geometry M, at the surface's centroid
                F = info.F_Ac_W()
                forces.append((np.asarray(surface.centroid()), sign * F.translational(), sign * F.rotational()))
        return forces

    def _calc_force_W(self, context, output) -> None:
        forces = self.forces_W(self._results_port.Eval(context))
        output.SetFromVector(sum((f for _, f, _ in forces), np.zeros(3)))

    def _calc_wrench_S(self, context, output) -> None:
        forces = self.forces_W(self._results_port.Eval(context))
        self._plant.SetPositions(self._context, *self._instance_args, self._x_port.Eval(context)[: self._n])
        X_WS = self._frame_S.CalcPoseInWorld(self._context)
        p_WSo, R_SW = X_WS.translation(), X_WS.rotation().inverse().matrix()
        torque_W, force_W = np.zeros(3), np.zeros(3)
        for p_WC, f_W, m_W in forces:
            torque_W += m_W + np.cross(p_WC - p_WSo, f_W)
            force_W += f_W
        output.SetFromVector(np.concatenate([R_SW @ torque_W, R_SW @ force_W]))


class Breakaway(LeafSystem):
    """Bodies that give way (breakthrough): a body with `breakaway_force_N` > 0 is a free body on a
    prismatic joint along its −z axis (`add_breakable_body`), held — its joint locked, Drake's
    `Joint.Lock`, so the constraint's force holds it whatever the tool presses — until the first plant
    step at which the tool's tip presses it with more than that force (the sum of their contact forces
    in ContactResults, their norm); from the next step on the hold is gone for good (`Joint.Unlock`: the
    holding force drops to zero, latched), and the body is pushed ahead by the tip against its inertia
    and the joint's damping, to the end of its travel (the joint's range), as a cortical shell gives
    way when a drill breaks through. `hold` locks the joints at the run's start, `give_way` (called by
    the simulator's monitor after each step) unlocks the broken ones. Needs the discrete plant (a
    locked joint is a constraint of the discrete solver).

    Input `contact_results`; output `broken_at_s` (one per breakable body, in the config's order:
    the instant it broke, s, −1 while it holds); its discrete state, updated every `period_s`.
    """

    def __init__(self, plant, scene_graph, config: ContactConfig, period_s: float):
        super().__init__()
        if plant.time_step() <= 0:
            where = next(i for i, body in enumerate(config.bodies) if body.breakable)
            raise scenario_error(f"contact.bodies[{where}].breakaway_force_N",
                                 "a body that gives way needs the discrete plant (plant.time_step > 0)")  # fmt: skip
        self._plant = plant
        inspector = scene_graph.model_inspector()
        by_name = {inspector.GetName(g).split("::")[-1]: g for g in inspector.GetAllGeometryIds()}
        self._tip = by_name["tool_tip"]
        breakable = [body for body in config.bodies if body.breakable]
        self._thresholds_N = [body.breakaway_force_N for body in breakable]
        self._pieces = [{by_name[name] for name, *_ in body.pieces()} for body in breakable]
        self._joints = [plant.GetJointByName(f"{body.name}_slide") for body in breakable]
        self._results_port = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._broken = self.DeclareDiscreteState(-np.ones(len(breakable)))
        self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._update)
        self.DeclareStateOutputPort("broken_at_s", self._broken)

    @property
    def joints(self) -> list:
        """The breakable bodies' prismatic joints, in the config's order."""
        return list(self._joints)

    def pressing_forces_N(self, results) -> np.ndarray:
        """The norm of the tip's contact force on each breakable body (N)."""
        totals = [np.zeros(3) for _ in self._pieces]
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = {info.point_pair().id_A, info.point_pair().id_B}
            for total, pieces in zip(totals, self._pieces):
                if self._tip in pair and pair & pieces:
                    total += np.asarray(info.contact_force())
        for i in range(results.num_hydroelastic_contacts()):
            surface = results.hydroelastic_contact_info(i).contact_surface()
            pair = {surface.id_M(), surface.id_N()}
            for total, pieces in zip(totals, self._pieces):
                if self._tip in pair and pair & pieces:
                    total += results.hydroelastic_contact_info(i).F_Ac_W().translational()
        return np.array([np.linalg.norm(total) for total in totals])

    def _update(self, context, discrete_state) -> EventStatus:
        broken = context.get_discrete_state(self._broken).get_value().copy()
        forces = self.pressing_forces_N(self._results_port.Eval(context))
        newly = (broken < 0) & (forces > np.asarray(self._thresholds_N))
        broken[newly] = context.get_time()
        discrete_state.get_mutable_vector(self._broken).SetFromVector(broken)
        return EventStatus.Succeeded()

    def hold(self, root_context) -> None:
        """Lock each breakable body's joint (at the run's start, `root_context` the simulator's)."""
        plant_context = self._plant.GetMyMutableContextFromRoot(root_context)
        for joint in self._joints:
            joint.Lock(plant_context)

    def give_way(self, root_context) -> None:
        """Unlock the joint of each body that has broken (the plant's context in `root_context`, the
        simulator's); a body already free stays so."""
        broken = self.GetMyContextFromRoot(root_context).get_discrete_state(self._broken).get_value()
        plant_context = self._plant.GetMyMutableContextFromRoot(root_context)
        for at_s, joint in zip(broken, self._joints):
            if at_s >= 0 and joint.is_locked(plant_context):
                joint.Unlock(plant_context)
