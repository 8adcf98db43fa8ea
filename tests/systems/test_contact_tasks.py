"""The contact tasks beyond the press, on Drake's contact physics: a layered block (a 10× stiffness
change at a depth, diagrams/contact_layers.yaml) and a plate that gives way (breakthrough,
diagrams/contact_breakthrough.yaml), a slide while pressing (diagrams/contact_slide.yaml), the press under the paper's frontal push
(diagrams/contact_press_pushed.yaml)."""

import numpy as np
import pytest

from kernel_drake.sim.builder import build_diagram, run_built, simulate
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario
from kernel_drake.systems.force_task import normal_force_N
from tests.helpers import DIAGRAMS

LAYERS = DIAGRAMS / "contact_layers.yaml"
BREAKTHROUGH = DIAGRAMS / "contact_breakthrough.yaml"
SLIDE = DIAGRAMS / "contact_slide.yaml"
PUSHED = DIAGRAMS / "contact_press_pushed.yaml"


def normal_force_and_depth(scenario, run):
    """F_n = −a_W·f (ContactResults, N) and the tip's depth below the first body's face (m)."""
    body, radius = scenario.contact.bodies[0], scenario.contact.tool_tip.radius_m
    a_W = -np.asarray(body.X_WB.rotation().matrix()[:, 2])
    F_n = -run.extra_logs["contact_force_W"] @ a_W
    depth = np.array([radius - body.signed_distance_m(p) for p in run.tool_position_m["measured"]])
    return F_n, depth


def test_layers_are_stacked_boxes_with_their_own_properties():
    scenario = load_scenario(LAYERS)
    _, handles = build_diagram(scenario)
    inspector = handles.arm.scene_graph.model_inspector()
    stiffness = {}
    for g in inspector.GetAllGeometryIds():
        props = inspector.GetProximityProperties(g)
        if props is not None:
            stiffness[inspector.GetName(g).split("::")[-1]] = props.GetProperty("material", "point_contact_stiffness")
    assert stiffness == {"plate_layer0": 1e4, "plate_layer1": 1e5, "tool_tip": 1e8}, stiffness
    top, below = scenario.contact.bodies[0].pieces()[:2]
    gap = np.linalg.norm(top[1].translation() - below[1].translation())
    assert gap == pytest.approx(0.5 * (0.002 + 0.008)), "the layers touch, layer 0 at the +z face"


def test_normal_force_stays_within_five_percent_across_the_stiffness_change():
    """After the first hold (soft layer) the ramp to 25 N takes the tip past the layer's 2 mm; the
    adaptive force law with its force guard keeps the force within 5 % of the desired (measured: 2.95 %;
    3.6 % at the crossing without the guard)."""
    scenario = load_scenario(LAYERS)
    run = simulate(scenario)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    F_n, depth = normal_force_and_depth(scenario, run)
    t_c, F_d = run.extra_logs["task"][-1, 0], run.extra_logs["task"][:, 1]
    phase = scenario.task.phases[0]
    window = run.t_s >= t_c + phase.ramp_s + phase.hold_s
    thickness = scenario.contact.bodies[0].layers[0].thickness_m
    assert depth[window].min() < thickness < depth[window].max(), "the tip crosses into the stiff layer"
    error = np.abs(F_n[window] - F_d[window]) / F_d[window]
    assert error.max() <= 0.05, f"largest force error {100 * error.max():.2f} % across the change"


@pytest.mark.parametrize(
    ("old", "new", "field", "reason"),
    [
        ("thickness_m: 0.002", "thickness_m: 0.003", "contact.bodies[0].layers", "sum to 0.011"),
        ("thickness_m: 0.002", "thickness_m: -0.002", "contact.bodies[0].layers[0].thickness_m", "must be positive"),
        ("force_law: adaptive", "force_law: adaptiv", "task.force_law", "did you mean 'adaptive'"),
        ("force_law: adaptive", "loss_fraction: 1.5", "task.loss_fraction", "below 1"),
        ("force_guard_N: 0.5", "force_guard_N: -0.5", "task.force_guard_N", "must not be negative"),
        ("force_guard_N: 0.5", "force_guard_N: .nan", "task.force_guard_N", "must be finite"),
        ("force_law: adaptive", "force_law: explicit", "task.force_guard_N", "needs task.force_law: adaptive"),
        ("1.0e4,", ".nan,", "contact.bodies[0].layers[0].material.point_stiffness_N_per_m", "must be finite"),
    ],
)
def test_bad_layers_are_one_error_line(old, new, field, reason):
    text = LAYERS.read_text().replace(old, new, 1)
    with pytest.raises(ScenarioError) as caught:
        loads_scenario(text, source="layers.yaml")
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"layers.yaml: {field}"), message
    assert reason in message, message


def test_breakthrough_stops_the_feed_within_two_millimetres():
    """The plate (a body on a prismatic joint, held) breaks at 30 N on the ramp to 40 N: the hold goes,
    the tip pushes it off (the contact force is gone within 10 ms: the plate's 0.1 kg takes the
    contact's push and separates) and it travels on along its joint, within its range; the task senses the loss
    of force at its next anchor and stops feeding: the tool moves ≤ 2 mm past the point where the plate
    gave way (measured: 0.057 mm; 4.6 mm by the run's end without the loss detection), no joint of the
    arm leaves its range."""
    scenario = load_scenario(BREAKTHROUGH)
    run = simulate(scenario)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    F_n, _ = normal_force_and_depth(scenario, run)
    broke_s, lost_s = run.extra_logs["breakaway"][-1, 0], run.extra_logs["task"][-1, 2]
    assert broke_s > 0, "the plate gave way"
    assert broke_s <= lost_s <= broke_s + scenario.kernel.period_s + 1e-9, (broke_s, lost_s)
    before = run.t_s < broke_s
    assert F_n[before].max() <= 30.0 + 1.0, "it held up to its breakaway force"
    after = run.t_s > broke_s + 0.01
    assert np.abs(F_n[after]).max() < 1e-9, "no contact force once it has been pushed off"
    travel_m = run.extra_logs["breakaway_state"][:, 0]
    assert np.abs(travel_m[before]).max() < 1e-12, "held on its joint until it broke"
    body = scenario.contact.bodies[0]
    assert 1e-3 < travel_m[-1] <= body.breakaway_travel_m + 1e-6, "it gave way along its joint, within its travel"
    a_W = -np.asarray(body.X_WB.rotation().matrix()[:, 2])
    advance = run.tool_position_m["measured"] @ a_W
    at_break = advance[np.searchsorted(run.t_s, broke_s)]
    lunge_mm = 1e3 * (advance[run.t_s >= broke_s].max() - at_break)
    assert lunge_mm <= 2.0, f"the tool moved {lunge_mm:.3f} mm past the break"
    _, handles = build_diagram(scenario)
    arm = handles.arm
    assert ((run.q_rad >= arm.q_lower_rad) & (run.q_rad <= arm.q_upper_rad)).all(), "a joint left its range"


def test_a_breakable_plate_holds_below_its_breakaway_force():
    """The same plate pressed with 20 N (below its 30 N) holds: its joint stays at 0 while the force
    settles on the desired, it does not break, the force is not lost. The plate is a body of the
    plant on a prismatic joint ("plate_slide", along its −z axis, the arm's positions first)."""
    scenario = load_scenario(BREAKTHROUGH, overrides=["duration_s=0.7"])
    diagram, handles = build_diagram(scenario)
    joint = handles.extra["breakaway"].joints[0]
    assert joint.name() == "plate_slide" and joint.type_name() == "prismatic", joint.type_name()
    assert joint.position_start() == handles.arm.n and handles.plant.num_positions() == handles.arm.n + 1
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    F_n, _ = normal_force_and_depth(scenario, run)
    assert abs(F_n[-1] - 20.0) < 0.5 and F_n.max() < 25.0, (F_n[-1], F_n.max())
    assert run.extra_logs["breakaway"][-1, 0] == -1.0 and run.extra_logs["task"][-1, 2] == -1.0
    assert np.abs(run.extra_logs["breakaway_state"]).max() < 1e-12, "the plate moved while held"


def test_a_breakable_body_needs_the_discrete_plant():
    scenario = load_scenario(BREAKTHROUGH, overrides=["plant.time_step=0"])
    with pytest.raises(ScenarioError) as error:
        build_diagram(scenario)
    message = str(error.value)
    assert "contact.bodies[0].breakaway_force_N" in message and "discrete" in message and "\n" not in message


def tangential_path_error_m(scenario, run, source) -> np.ndarray:
    """The tool point's distance from the slide's commanded point, across the surface normal (m)."""
    t_c = run.extra_logs["task"][-1, 0]
    a_W = -np.asarray(scenario.contact.bodies[0].X_WB.rotation().matrix()[:, 2])
    error = run.tool_position_m["measured"] - np.array([source.path_point_W(t, t_c) for t in run.t_s])
    return np.linalg.norm(error - np.outer(error @ a_W, a_W), axis=1)


def test_slide_keeps_the_force_and_the_path():
    """15 N while sliding 50 mm at 10 mm/s against μ = 0.5: the normal force's RMS error over the
    slide ≤ 5 % (measured: 4.1 %), the tangential path error ≤ 0.5 mm (measured: 0.08 mm)."""
    scenario = load_scenario(SLIDE)
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    assert (run.anchor_status == 0).all(), "the source moved throughout (no hold, no joint-limit stop)"
    F_n, _ = normal_force_and_depth(scenario, run)
    t_c, F_d = run.extra_logs["task"][-1, 0], run.extra_logs["task"][:, 1]
    slide = scenario.task.slide
    window = (run.t_s >= t_c + slide.start_s) & (run.t_s <= t_c + slide.start_s + slide.duration_s)
    rms = np.sqrt(np.mean((F_n[window] - F_d[window]) ** 2)) / 15.0
    assert rms <= 0.05, f"normal-force RMS error {100 * rms:.2f} % over the slide"
    path_m = tangential_path_error_m(scenario, run, handles.source)[run.t_s >= t_c]
    assert path_m.max() <= 5e-4, f"tangential path error {1e3 * path_m.max():.3f} mm"
    tangent = handles.source.path_point_W(run.t_s[-1], t_c) - handles.source.path_point_W(0.0, t_c)
    assert np.linalg.norm(tangent) == pytest.approx(0.05), "the commanded path is the 50 mm"
    assert run.orientation_error_rad["measured"].max() <= 2e-3


def test_slide_along_the_normal_is_one_error_line():
    text = SLIDE.read_text().replace("direction_W: [0.0, 1.0, 0.0]", "direction_W: [0.98505, -0.14882, -0.08682]")
    with pytest.raises(ScenarioError) as caught:
        build_diagram(loads_scenario(text, source="slide.yaml"))
    message = str(caught.value)
    assert "\n" not in message and message.startswith("slide.yaml: task.slide.direction_W"), message


def test_press_while_pushed_keeps_the_tip_and_the_orientation():
    """The frontal push on link 7 (10 N, across both holds): tangential tip deviation ≤ 0.2 mm
    (measured: 0.035 mm), orientation ≤ 2 mrad (measured: 0.26 mrad). Link 7 is beyond the sensor,
    so the sensor reads the push with the contact; with `task.known_push` the loop takes the
    prescribed push out of the reading, and the *contact* force is the desired within 1 % at each
    hold's end (measured: 0.096 %), the sensed one the desired plus the push's normal part (~10 N)."""
    scenario = load_scenario(PUSHED)
    assert scenario.task.known_push
    run = simulate(scenario)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    F_n, _ = normal_force_and_depth(scenario, run)
    a_W = -np.asarray(scenario.contact.bodies[0].X_WB.rotation().matrix()[:, 2])
    t_c = run.extra_logs["task"][-1, 0]
    p = run.tool_position_m["measured"]
    e = p - p[0]
    tangential = np.linalg.norm(e - np.outer(e @ a_W, a_W), axis=1)[run.t_s >= t_c]
    assert tangential.max() <= 2e-4, f"tangential tip deviation {1e3 * tangential.max():.3f} mm"
    orientation = run.orientation_error_rad["measured"]
    assert orientation.max() <= 2e-3, f"orientation deviation {1e3 * orientation.max():.3f} mrad"
    _, handles = build_diagram(scenario)
    sensed = np.array([normal_force_N(handles.arm, q, w, a_W) for q, w in zip(run.q_rad, run.wrench_sensor)])
    end = t_c
    for phase in scenario.task.phases:
        end += phase.ramp_s + phase.hold_s
        hold = (run.t_s >= end - 0.2) & (run.t_s < end)
        assert np.abs(F_n[hold] - phase.force_N).max() <= 0.01 * phase.force_N, "the contact force is held"
        assert 5.0 < (sensed[hold] - phase.force_N).mean() < 11.0, "the sensor reads the push's normal part too"


def test_press_while_pushed_without_the_known_push_regulates_the_sum():
    """Without `task.known_push` the loop holds the sensed force, push and contact together: the
    contact force falls short of the desired by about the push's normal part (10 N·0.985)."""
    scenario = load_scenario(PUSHED, overrides=["task.known_push=false", "duration_s=1.0",
                                                "task.phases=[{force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}]"])  # fmt: skip
    run = simulate(scenario)
    F_n, _ = normal_force_and_depth(scenario, run)
    end = run.extra_logs["task"][-1, 0] + 0.8
    hold = (run.t_s >= min(end, scenario.duration_s) - 0.15) & (run.t_s < end)
    assert 8.0 < (20.0 - F_n[hold]).mean() < 11.0, f"contact force {F_n[hold].mean():.3f} N"
