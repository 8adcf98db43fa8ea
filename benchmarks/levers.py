"""Arrangements measured and not kept, so that the measurement can be repeated (section 9 of
`python -m benchmarks`); none is reachable from a scenario file.

* `held_pushes_parts(period_s)`: the push held per servo sample, the plant's force list in abstract
  state written by a periodic update (each push at its exact mean over the sample: the impulse of
  every sample is exact) and served by a state output port, so no Python runs at the derivative
  evaluations. Measured against the continuous push on the paper push scenarios.
* `discrete_plant_parts(time_step_s, approximation)`: a discrete MultibodyPlant at the servo period
  (SAP or TAMSI), in our diagram and in the all-C++ reference, against the continuous plant under
  RK2; accuracy against RK5 at accuracy 1e-10 with the continuous plant.
* `EXACT_CORRECTIONS`: the sampled servo's law as one discrete `AffineSystem` of period T, eq. (7)
  solved exactly over each sample with its forcing held (ζ⁺ = e^{A_z T} ζ + ∫₀ᵀ e^{A_z s} ds·f), so
  z is no continuous state and the servo is 7 systems instead of 15; against the design's servo (z
  integrated by the scenario's RK2) and against RK5.

Each is a `kernel_drake.sim.builder.Parts` value, which `build_diagram` and `simulate` take
(`parts=...`); the discrete plant's configuration (`Parts.plant_config`) also goes to
`benchmarks.reference.build_reference`.
"""

from __future__ import annotations

import copy
import functools
import itertools

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import AffineSystem, Demultiplexer, Multiplexer
from scipy.linalg import expm

from benchmarks import reference
from benchmarks.accuracy import REFERENCE_INTEGRATOR, deviations
from benchmarks.profiling import timed_side_by_side
from kernel_drake.experiments import paper
from kernel_drake.sim.builder import DEFAULT_PARTS, Parts, build_diagram, make_simulator, simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems import pushes, servo
from kernel_drake.systems.servo import ServoModelTerms

PUSH_SCENARIOS = ("paper_frontal_push", "paper_push_below", "paper_push_left")
APPROXIMATIONS = ("sap", "tamsi")


def mean_magnitude_N(push, t0: float, t1: float) -> float:
    """Mean magnitude (N) of a push over [t0, t1]: exact (the trapezoid is linear between its
    corners, and a linear piece's mean is its value at its midpoint)."""
    full = push.start_s + push.rise_s
    corners = [c for c in (push.start_s, full, full + push.hold_s, full + push.hold_s + push.fall_s) if t0 < c < t1]
    edges = [t0, *corners, t1]
    pieces = itertools.pairwise(edges)
    return sum((b - a) * pushes.push_magnitude_N(push, 0.5 * (a + b)) for a, b in pieces) / (t1 - t0)


class HeldPushSource(pushes.PushSource):
    """PushSource whose `spatial_forces` is held per sample of `period_s` (abstract state)."""

    def __init__(self, arm, push_configs, *, period_s: float):
        self._period_s = period_s
        super().__init__(arm, push_configs)

    def _declare_spatial_forces(self) -> None:
        self._held = self.DeclareAbstractState(AbstractValue.Make(self._held_from(0.0)))
        self.DeclareStateOutputPort("spatial_forces", self._held)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=self._period_s, offset_sec=0.0, update=self._hold)

    def _held_from(self, t: float) -> list:
        forces = []
        for (push, u), point in zip(self._pushes, self._points):
            force = pushes.ExternallyAppliedSpatialForce()
            force.body_index, force.p_BoBq_B = self._body_index, point
            force.F_Bq_W = pushes.SpatialForce(self._zero, mean_magnitude_N(push, t, t + self._period_s) * u)
            forces.append(force)
        return forces

    def _hold(self, context, state):
        state.get_mutable_abstract_state(self._held).set_value(self._held_from(context.get_time()))


class ExactCorrectionsServo(Diagram):
    """The sampled servo (gravity compensation, sensor-frame feedforward, r = 1, M3 = 0: the paper's)
    with state s = [ζ, τ] updated every T by one AffineSystem from u = [x, x_d, q̈_d, −τ_g, −J_Fᵀ F]:
    ζ⁺ = Φ ζ + Γ·[0; K·V], τ⁺ = Ī K1 (z − Δq) + Ī K2 (ż − Δq̇) + Ī q̈_d − τ_g − J_Fᵀ F (eq. 8 from
    the ζ of the sample). Outputs `z` (ζ after the sample: the value at the next one), `tau`, `saturated`."""

    def __init__(self, arm, gains, *, period_s, gravity_compensation=True, force_feedforward="sensor_frame",
                 null_space_stiffness_ratio=1.0, kernel_basis=None, damping_feedforward=False):  # fmt: skip
        super().__init__()
        if not (period_s > 0 and gravity_compensation and force_feedforward == "sensor_frame"
                and null_space_stiffness_ratio == 1 and gains.M3 == 0 and not damping_feedforward):  # fmt: skip
            raise ValueError("the exact-corrections lever covers the paper's servo only")
        n, builder = arm.n, DiagramBuilder()
        inputs = builder.AddNamedSystem("inputs", Multiplexer([2 * n, 2 * n, n, n, n]))
        for i, name in enumerate(("x_measured", "x_desired", "a_desired")):
            builder.ExportInput(inputs.get_input_port(i), name)
        builder.Connect(servo.add_gravity_compensation(builder, arm), inputs.get_input_port(3))
        model = builder.AddNamedSystem("model_terms", ServoModelTerms(
            arm, gains, force_feedforward=force_feedforward, null_space_stiffness_ratio=1.0))  # fmt: skip
        builder.ConnectInput("x_measured", model.GetInputPort("x_measured"))
        builder.ExportInput(model.GetInputPort("wrench_sensor"), "wrench_sensor")
        builder.Connect(model.GetOutputPort("tau_model"), inputs.get_input_port(4))
        self._A, self._B = self._law(gains, n, period_s)
        self._n, size = n, 3 * n
        self._affine = builder.AddNamedSystem("law", AffineSystem(
            self._A, self._B, np.zeros(size), np.eye(size), np.zeros((size, 7 * n)), np.zeros(size), period_s))  # fmt: skip
        builder.Connect(inputs.get_output_port(), self._affine.get_input_port())
        split = builder.AddNamedSystem("split", Demultiplexer([2 * n, n]))
        builder.Connect(self._affine.get_output_port(), split.get_input_port())
        builder.ExportOutput(split.get_output_port(0), "z")
        servo.add_saturation(builder, split.get_output_port(1), arm.effort_limit_Nm)
        builder.BuildInto(self)

    @staticmethod
    def _law(gains, n: int, T: float):
        """(A, B) of s⁺ = A s + B u, s = [ζ, τ], u = [x, x_d, q̈_d, −τ_g, −J_Fᵀ F]."""
        eye = np.eye(n)
        A_z, KV = gains.correction_matrices()
        M = expm(np.block([[A_z, np.eye(2 * n)], [np.zeros((2 * n, 4 * n))]]) * T)
        Phi, Gamma = M[: 2 * n, : 2 * n], M[: 2 * n, 2 * n :]
        E = np.hstack([np.eye(2 * n), -np.eye(2 * n), np.zeros((2 * n, 3 * n))])  # e = E u
        PD = gains.pd_matrix()
        A, B = np.zeros((3 * n, 3 * n)), np.zeros((3 * n, 7 * n))
        A[: 2 * n, : 2 * n], B[: 2 * n] = Phi, Gamma @ KV @ E
        A[2 * n :, : 2 * n], B[2 * n :] = PD, -PD @ E
        B[2 * n :, 4 * n :] = np.hstack([np.diag(gains.inertia), eye, eye])
        return A, B

    def python_parts(self) -> list:
        return servo.python_parts(self)

    def latch(self, context) -> None:
        """τ from the law at the start (ζ = 0), as the sample at t = 0 will."""
        affine_context = self.GetMutableSubsystemContext(self._affine, context)
        s = affine_context.get_discrete_state_vector().CopyToVector()
        s[2 * self._n :] = (self._A @ s + self._B @ self._affine.get_input_port().Eval(affine_context))[2 * self._n :]
        affine_context.SetDiscreteState(s)


EXACT_CORRECTIONS = Parts(servo=ExactCorrectionsServo)
"""The design's diagram with `ExactCorrectionsServo` as its servo."""


def held_pushes_parts(period_s: float) -> Parts:
    """The design's diagram with its pushes held per sample of `period_s` (`HeldPushSource`)."""
    return Parts(push_source=functools.partial(HeldPushSource, period_s=period_s))


def discrete_plant_parts(time_step_s: float, approximation: str) -> Parts:
    """The design's diagram with a discrete plant of `time_step_s` and the discrete contact
    approximation `approximation` ("sap", "tamsi", ...)."""
    config = MultibodyPlantConfig(time_step=time_step_s, discrete_contact_approximation=approximation)
    return Parts(plant_config=config)


def bench_held_pushes(*, reps: int, log=print) -> list:
    """Per paper push scenario: how far the held push moves the results from the continuous push's,
    and the CPU time of both (side by side)."""
    rows = []
    for name in PUSH_SCENARIOS:
        scenario = load_scenario(paper.scenario_path(name))
        parts = held_pushes_parts(scenario.servo.period_s)
        continuous, held = simulate(scenario), simulate(scenario, parts=parts)
        built = {"continuous": build_diagram(scenario), "held": build_diagram(scenario, parts=parts)}
        makes = {k: functools.partial(make_simulator, scenario, *b) for k, b in built.items()}
        timing = timed_side_by_side(makes, scenario.duration_s, reps)
        deviation = deviations(held, continuous)
        angle_continuous, angle_held = continuous.deviation()[0], held.deviation()[0]
        deviation["max_abs_d_deviation_rad"] = float(abs(angle_held - angle_continuous).max())
        rows.append({"scenario": name, **deviation, **{f"cpu_s_{k}": t["cpu_s_median"] for k, t in timing.items()}})
        log(f"  held push, {name}: max |Δ orientation error| {deviation['max_abs_d_orientation_error_rad']:.1e} rad, "
            f"CPU {timing['held']['cpu_s_median']:.3f} s against {timing['continuous']['cpu_s_median']:.3f} s")  # fmt: skip
    return rows


def bench_discrete_plant(*, reps: int, log=print) -> list:
    """The frontal push with a continuous plant (RK2) and with a discrete one (each approximation):
    CPU times of ours and of the C++ reference without the push, side by side, and the accuracy
    against RK5 (1e-10) with the continuous plant."""
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    truth_scenario = copy.deepcopy(scenario)
    truth_scenario.simulator = REFERENCE_INTEGRATOR
    truth = simulate(truth_scenario)
    rows = []
    for approximation in (None, *APPROXIMATIONS):
        parts = DEFAULT_PARTS if approximation is None else discrete_plant_parts(0.001, approximation)
        run = simulate(scenario, parts=parts)
        ours = build_diagram(scenario, parts=parts)
        ref = reference.build_reference(
            scenario, reference.desired_trajectory(run), push=False, plant_config=parts.plant_config
        )
        makes = {
            "ours": functools.partial(make_simulator, scenario, *ours),
            "reference": functools.partial(reference.make_reference_simulator, scenario, ref),
        }
        timing = timed_side_by_side(makes, scenario.duration_s, reps)
        plant = "continuous, runge_kutta2 1 ms" if approximation is None else f"discrete 1 ms, {approximation}"
        rows.append(
            {"plant": plant, **deviations(run, truth), **{f"cpu_s_{k}": t["cpu_s_median"] for k, t in timing.items()}}
        )
        log(f"  {plant}: max |Δq| {rows[-1]['max_abs_dq_rad']:.1e} rad against RK5, CPU ours "
            f"{rows[-1]['cpu_s_ours']:.3f} s, reference {rows[-1]['cpu_s_reference']:.3f} s")  # fmt: skip
    return rows


def bench_exact_corrections(*, reps: int, log=print) -> list:
    """The frontal push with the design's servo (z continuous) and with `ExactCorrectionsServo`:
    how far each is from the design's run and from RK5 (1e-10, the design's servo), and their wall
    and CPU times side by side."""
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    truth_scenario = copy.deepcopy(scenario)
    truth_scenario.simulator = REFERENCE_INTEGRATOR
    truth, design = simulate(truth_scenario), simulate(scenario)
    arrangements = {"continuous z": DEFAULT_PARTS, "z exact per sample": EXACT_CORRECTIONS}
    runs = {"continuous z": design, "z exact per sample": simulate(scenario, parts=EXACT_CORRECTIONS)}
    built = {label: build_diagram(scenario, parts=parts) for label, parts in arrangements.items()}
    makes = {k: functools.partial(make_simulator, scenario, *b) for k, b in built.items()}
    timing = timed_side_by_side(makes, scenario.duration_s, reps)
    rows = []
    for label, run in runs.items():
        rows.append({"servo": label, "max_abs_dq_from_continuous_z_rad": deviations(run, design)["max_abs_dq_rad"],
                     **deviations(run, truth), "wall_s": timing[label]["wall_s_median"],
                     "cpu_s": timing[label]["cpu_s_median"]})  # fmt: skip
        log(f"  {label}: max |Δq| {rows[-1]['max_abs_dq_from_continuous_z_rad']:.1e} rad from continuous z, "
            f"{rows[-1]['max_abs_dq_rad']:.1e} rad against RK5, wall {rows[-1]['wall_s']:.3f} s")  # fmt: skip
    return rows
