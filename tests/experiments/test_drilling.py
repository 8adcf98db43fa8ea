"""Drilling (issue 18): the cutting law per layer, the feed in SF_p0, a short drilling run through
the real diagram, the feed's drift against T, and hostile drilling sections."""

import copy
import dataclasses
import json
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake.experiments.drilling import drill_metrics, drill_profile, feed_drift, method_and_hardware
from kernel_drake.kinematics.force_aware import tool_wrench_W
from kernel_drake.kinematics.kernel_law import HoldReason
from kernel_drake.kinematics.sensibility import jacobian
from kernel_drake.robot.arm import PAPER_START_Q_RAD, load_arm
from kernel_drake.sim.builder import build_diagram, simulate
from kernel_drake.sim.scenario import ScenarioError, loads_scenario
from kernel_drake.systems.drilling import F_REF_M_PER_REV, MATERIALS, CuttingLaw, DrillingConfig, LayerConfig
from kernel_drake.systems.feed_source import ForceAwareFeedSource, feed_direction

from hostile import BASE, check_mutated, hostile

STACK = """
drilling:
  layers:
    - {thickness_m: 0.001, material: cortical}
    - {thickness_m: 0.001, material: cancellous}
    - {thickness_m: 0.001, material: cortical}
  feed_m_per_s: 0.002
  standoff_m: 0.0002
  overtravel_m: 0.001
  feed_start_s: 0.1
"""


def drill_scenario(*, duration_s: float = 2.2, rate: float = 0.05, overrides=()):
    text = f"name: drill_test\nduration_s: {duration_s}\nkernel: {{rate_rad_per_s: [{rate}], period_s: 0.01}}\n"
    return loads_scenario(text + STACK, overrides=overrides)


@pytest.fixture(scope="module")
def arm():
    return load_arm()


def drilled(s, *, rel: float):
    """Simulate the drill scenario `s` and check what every drill run shows: it runs to the end, each
    layer's thrust is the law's within `rel`, the axis holds (lateral < 0.5 mm, tilt < 5 mrad), and
    it breaks through with a plunge under 2 mm. Returns (run, profile, metrics)."""
    run = simulate(s)
    assert not run.stats["stopped_early"], run.stats
    profile = drill_profile(run, s)
    m = drill_metrics(profile, s)
    for layer in m["layers"]:
        assert layer["thrust_N"] == pytest.approx(layer["law_thrust_N"], rel=rel), layer
    assert m["max_lateral_mm"] < 0.5 and m["max_tilt_mrad"] < 5.0, m
    assert m["breakthrough_s"] is not None and m["plunge_mm"] < 2.0, m
    return run, profile, m


def test_the_cutting_law_gives_each_materials_thrust_and_torque_by_its_formula():
    config = DrillingConfig(layers=[LayerConfig(0.002, "cortical"), LayerConfig(0.004, "cancellous"),
                                    LayerConfig(0.002, "explicit", 5000.0, 1e8, 0.2)])  # fmt: skip
    law = CuttingLaw(config)
    D, a, f = config.diameter_m, config.feed_exponent, 0.06e-3  # 1 mm/s at 1000 rpm
    constants = [MATERIALS["cortical"], MATERIALS["cancellous"], (5000.0, 1e8, 0.2)]
    for (k, u, _), h in zip(constants, (0.0015, 0.004, 0.0075)):  # the point wholly inside each layer
        assert law.shares(h).sum() == pytest.approx(1.0)
        assert law.thrust_N(f, h) == pytest.approx(k * D * (f / F_REF_M_PER_REV) ** a, rel=1e-12)
        assert law.torque_Nm(f, h) == pytest.approx(u * f * D**2 / 8, rel=1e-12)
    # The module's table: cortical ~29.4 N and 11.7 N·mm, cancellous ~5.0 N and 2.3 N·mm.
    assert law.thrust_N(f, 0.0015) == pytest.approx(29.44, abs=0.01)
    assert 1e3 * law.torque_Nm(f, 0.004) == pytest.approx(2.34, abs=0.01)
    # Entry: the point engages over its height; beyond the stack nothing is cut.
    assert law.shares(0.5 * law.h_p)[0] == pytest.approx(0.5)
    assert law.thrust_N(f, 0.008 + law.h_p + 1e-6) == 0.0
    # The front's implicit step balances the contact force and the law.
    step = law.front_step_m(0.0015 + 1e-4, 0.0015, 1e6, 1e-3)
    assert 1e6 * (1e-4 - step) == pytest.approx(law.thrust_N(step / (1e-3 * law.rev_per_s), 0.0015 + step), rel=1e-6)


def test_the_feed_moves_the_tool_point_along_its_axis_without_turning_it(arm):
    q = np.array(PAPER_START_Q_RAD)
    axis = arm.tool_pose(q).rotation().matrix()[:, 0]
    G = feed_direction(arm, q, axis)
    J = jacobian(arm, q)
    assert np.abs(J[:3] @ G).max() < 1e-12, "L·G = 0: no rotation"
    assert np.abs(J[3:] @ G - axis).max() < 1e-12, "A·G = a: along the tool axis, unit rate"
    # The source's first segment, feeding from t = 0: the feed plus, at ω = 0, nothing else
    # (L·q̇ = 0, A·q̇ = v·a); with ω ≠ 0 the self-motion adds J·D·ω = 0.
    for rate in (0.0, 0.05):
        s = drill_scenario(rate=rate, overrides=["drilling.feed_start_s=0.0"])
        diagram, handles = build_diagram(s)
        anchor = handles.source.anchor(handles.source.GetMyContextFromRoot(diagram.CreateDefaultContext()))
        v = s.drilling.feed_m_per_s
        assert np.abs(J[:3] @ anchor.qdot_rad_per_s).max() < 1e-12
        assert np.abs(J[3:] @ anchor.qdot_rad_per_s - v * axis).max() < 1e-12
        self_motion = anchor.qdot_rad_per_s - v * G
        assert abs(self_motion[6] - rate) < 1e-12, "beside the feed, q7 follows the kernel law's rate"


@pytest.mark.slow
def test_a_short_drilling_run_holds_the_axis_and_the_thrust_follows_the_layers():
    s = drill_scenario()
    run, profile, m = drilled(s, rel=0.02)
    assert m["max_thrust_N"] > 30.0, "tens of newtons in cortical bone"
    # The tip leaves the last layer at the breakthrough; the point's cone follows over h_p.
    out = m["breakthrough_s"] + CuttingLaw(s.drilling).h_p / s.drilling.feed_m_per_s + 0.05
    assert profile["thrust_N"][profile["t_s"] > out].max() < 0.5, "no thrust once the point is through"
    # The monitors follow the moving reference: the theoretical pose error is the feed's drift only.
    assert np.linalg.norm(run.position_error_m["theoretical"], axis=1).max() < 1e-5
    assert np.linalg.norm(run.tool_position_m["theoretical"][-1] - run.tool_position_m["theoretical"][0]) > 2.5e-3
    assert method_and_hardware(s) == ("test", "ideal")
    # The torque margin: 1 − the largest |τ_j| / effort limit_j, its smallest while feeding.
    effort = np.asarray(load_arm(**s.arm.model_arguments()).effort_limit_Nm)
    feeding = profile["t_s"] >= s.drilling.feed_start_s
    k = len(profile["t_s"])
    expected = 1.0 - (np.abs(run.tau_Nm[:k][feeding]) / effort).max()
    assert m["min_torque_margin"] == pytest.approx(expected, rel=1e-12) and 0.0 < expected < 1.0, m


def test_a_short_drilling_run_on_realistic_hardware_reads_the_encoders_and_holds_the_axis():
    s = drill_scenario(overrides=["hardware={profile: realistic, seed: 0}", "kernel.anchor=projected"])
    diagram, handles = build_diagram(s)
    assert {"encoders", "friction", "drives", "sensor"} <= set(handles.hardware.systems)
    # The feed source (projected anchors) reads the joints as the encoders count them.
    context = diagram.CreateDefaultContext()
    q = np.array(PAPER_START_Q_RAD) + 1e-6 * np.arange(1, 8)
    handles.plant.SetPositions(handles.plant.GetMyMutableContextFromRoot(context), q)
    q_read = handles.source.GetInputPort("q_measured").Eval(handles.source.GetMyContextFromRoot(context))
    step_rad = 2 * np.pi / np.asarray(handles.hardware.config.encoders.counts_per_revolution)
    assert np.allclose(q_read, np.round(q / step_rad) * step_rad, rtol=0, atol=1e-15), "counts"
    assert not np.array_equal(q_read, q)
    # The thrust follows the layers; within 5 % of the law at the commanded feed (ideal: 2 %): these
    # 1 mm layers are barely longer than the drill's point (0.75 mm), so their middle half is still
    # in the entry transient, which the tip's lag behind the command (~0.2 mm: friction) shifts.
    drilled(s, rel=0.05)
    assert method_and_hardware(s) == ("test", "realistic")


def test_the_force_aware_feed_takes_its_self_motion_from_the_measured_wrench(arm):
    s = drill_scenario(duration_s=0.3, overrides=["kernel.law=force_aware", "drilling.feed_start_s=0.0"])
    _, handles = build_diagram(s)
    source = handles.source
    assert isinstance(source, ForceAwareFeedSource)
    q = np.array(PAPER_START_Q_RAD)
    axis = arm.tool_pose(q).rotation().matrix()[:, 0]
    context = source.CreateDefaultContext()
    v, G, D = s.drilling.feed_m_per_s, feed_direction(arm, q, axis), source.direction(context)
    assert np.abs(source.anchor(context).qdot_rad_per_s - v * G).max() < 1e-15, "the first segment: the feed alone"
    source.GetInputPort("q_measured").FixValue(context, q)
    law = source._law
    for force_N in (30.0, 150.0):  # the drill's thrust leaves the margin comfortable; 150 N along x does not
        wrench = np.array([0, 0, 0, force_N, 0, 0])
        source.GetInputPort("wrench_sensor").FixValue(context, wrench)
        omega = source._self_motion_rates(q, D, context)
        F_T = tool_wrench_W(law.arm, q, wrench)
        # from the first segment's self-motion (at rest: the feed alone), within the law's rate change
        assert np.array_equal(omega, law.rates(q, D, F_T, s.kernel.period_s, np.zeros(law.m)))
        assert np.abs(omega).max() <= s.kernel.force_aware.max_rate_change_rad_per_s2 * s.kernel.period_s + 1e-15
        assert (np.abs(omega).max() > 0.0) == (law.margin(q, F_T) < s.kernel.force_aware.comfortable_margin), omega
    # In the diagram the sensor's wrench reaches the source (every anchor reads it) and the run ends.
    run = simulate(s)
    assert not run.stats["stopped_early"] and run.extra_logs["drilling"][-1, 2] > 10.0, run.stats
    assert method_and_hardware(s) == ("test", "ideal")


def test_a_push_and_the_drill_reach_the_plant_through_one_multiplexer():
    s = drill_scenario(duration_s=0.3, overrides=["pushes=[{direction: below, peak_N: 10.0, start_s: 0.0, "
                                                  "rise_s: 0.05, hold_s: 1.0}]", "drilling.standoff_m=0.0",
                                                  "drilling.feed_start_s=0.0"])  # fmt: skip
    diagram, _ = build_diagram(s)
    assert diagram.HasSubsystemNamed("spatial_forces") and diagram.HasSubsystemNamed("drilling")
    run = simulate(s)
    thrust = run.extra_logs["drilling"][:, 2]
    assert thrust[-1] > 10.0, "the drill cuts from the surface at once"
    assert np.linalg.norm(run.push_W_N[-1]) == pytest.approx(10.0)
    # The sensor reads both: the push (+z) and the thrust (against the feed, about −x).
    assert np.linalg.norm(run.wrench_sensor[-1, 3:]) > 12.0


def test_the_feeds_orientation_drift_falls_with_the_re_anchoring_period():
    s = drill_scenario(duration_s=3.0)
    for rates in ([0.0], None):
        rows = feed_drift(s, (0.1, 0.05, 0.01), rate_rad_per_s=rates)
        drift = [r["max_orientation_rad"] for r in rows]
        assert drift[0] > drift[1] > drift[2] > 0.0, drift
        assert drift[0] / drift[2] == pytest.approx(10.0, rel=0.2), "Euler: the drift ∝ T"


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("drilling: {layers: [{thickness_m: 0.0}]}", "drilling.layers[0].thickness_m"),
        ("drilling: {layers: [{thickness_m: .nan}]}", "drilling.layers[0].thickness_m"),
        ("drilling: {layers: [{material: granite}]}", "drilling.layers[0].material"),
        ("drilling: {layers: [{material: cortical, lateral_fraction: 0.3}]}", "drilling.layers[0].lateral_fraction"),
        ("drilling: {layers: [{material: explicit}]}", "drilling.layers[0].thrust_coefficient_N_per_m"),
        ("drilling: {layers: [{}], diameter_m: -1.0}", "drilling.diameter_m"),
        ("drilling: {layers: [{}], spindle_rpm: .inf}", "drilling.spindle_rpm"),
        ("drilling: {layers: [{}], feed_m_per_s: 1.0}", "drilling.feed_m_per_s"),
        ("drilling: {layers: [{}], point_angle_deg: 10}", "drilling.point_angle_deg"),
        ("drilling: {layers: [{}], diameter_m: 1e-300}", "drilling.diameter_m"),
        ("drilling: {layers: [{}], feed_exponent: 0.01}", "drilling.feed_exponent"),
        ("drilling: {layers: [{}], lateral_direction: [1, 2]}", "drilling.lateral_direction"),
        ("drilling: {layers: [{}], standoff_m: 1.0}", "drilling.standoff_m"),
        ("drilling: {layers: [{}], bit: 3}", "drilling"),
        ("drilling: {layers: [{}]}\nkernel: {period_s: 0.0}", "kernel.period_s"),
        ("drilling: {layers: [{}]}\nkernel: {period_s: 0.01, manifold_iterations: 1}", "kernel.manifold_iterations"),
    ],
)
def test_a_bad_drilling_section_is_one_line_naming_its_field(text, field):
    text = text if "kernel" in text else "kernel: {period_s: 0.01}\n" + text
    with pytest.raises(ScenarioError) as error:
        loads_scenario(text, source="s.yaml")
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"s.yaml: {field}"), message


DRILL_BASE = {**copy.deepcopy(BASE), "drilling": {"layers": [{"thickness_m": 0.001}], "standoff_m": 0.0}}
DRILL_FIELDS = [("drilling", key) for key in ("layers", "diameter_m", "point_angle_deg", "spindle_rpm", "feed_m_per_s",
                                               "feed_exponent", "standoff_m", "overtravel_m", "feed_start_s",
                                               "contact_stiffness_N_per_m", "lateral_direction")]  # fmt: skip
DRILL_FIELDS += [("drilling", "layers", 0, key) for key in ("thickness_m", "material", "thrust_coefficient_N_per_m",
                                                             "specific_energy_J_per_m3", "lateral_fraction")]  # fmt: skip


@pytest.mark.slow
@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(DRILL_FIELDS), hostile), min_size=1, max_size=3))
def test_hostile_drilling_values_run_or_fail_in_one_line(tmp_path_factory, mutations):
    check_mutated(DRILL_BASE, mutations, tmp_path_factory.mktemp("hostile_drill"))


@pytest.mark.slow
def test_the_drill_app_writes_its_table_json_figures_and_recording(tmp_path, capsys):
    from kernel_drake.apps import drill
    from kernel_drake.data import DIAGRAMS_DIR

    from helpers import recording_blobs

    thin = "drilling.layers=[{thickness_m: 0.001}, {thickness_m: 0.001, material: cancellous}, {thickness_m: 0.001}]"
    out = tmp_path / "drill"
    paths = [DIAGRAMS_DIR / "drill_kernel_realistic.yaml", DIAGRAMS_DIR / "drill_kernel.yaml"]
    summary = drill.run(out_dir=out, paths=paths, overrides=[thin, "drilling.feed_m_per_s=0.002", "duration_s=2.5"])
    rows = json.loads((out / "drill.json").read_text())["rows"]
    assert [(r["method"], r["hardware"]) for r in rows] == [("kernel", "ideal"), ("kernel", "realistic")], "ideal first"
    for row, returned in zip(rows, summary["rows"]):
        assert {"method", "hardware", "max_lateral_mm", "max_tilt_mrad", "plunge_mm", "max_thrust_N"} <= set(row)
        assert row["max_thrust_N"] == returned["max_thrust_N"] > 30.0
    text = (out / "drill.md").read_text()
    assert not re.search(r"\d\.0*[1-9]\d{4}", text) and "none" not in text, "rounded numbers, whole sentences"
    progress = capsys.readouterr().out
    assert re.search(r"^\[1/2\] drill_kernel_realistic: [\d.]+ s; about [\d.]+ s left \(lateral ", progress, re.M)
    assert re.search(r"^\[2/2\] drill_kernel: .*plunge -?\d\.\d+ mm\)$", progress, re.M), progress
    assert progress.rstrip().splitlines()[-1].startswith(f"wrote {out}/: drill.json, drill.md, drill_breakthrough.png")
    assert "## Goals" in text and "(realistic hardware: kernel," in text and "(ideal hardware: kernel," in text
    for name in ("drill_forces", "drill_deviation", "drill_breakthrough"):
        for suffix in ("", "_realistic"):
            assert (out / f"{name}{suffix}.png").stat().st_size > 10_000, name + suffix
    assert (out / "drill_drift.png").stat().st_size > 10_000
    blobs = b"".join(recording_blobs((out / "drill_kernel.html").read_text()))
    for path in (b"block/layer0/far", b"block/layer2/near", b"/bit", b"push"):
        assert path in blobs, path


def test_a_feed_stopped_for_good_stays_stopped_with_its_reason():
    _, handles = build_diagram(drill_scenario())
    source = handles.source
    context = source.CreateDefaultContext()
    a = source.anchor(context)
    stopped = dataclasses.replace(a, qdot_rad_per_s=np.zeros_like(a.qdot_rad_per_s), status=HoldReason.SINGULAR,
                                  t_stop_s=0.0)  # fmt: skip
    context.get_mutable_discrete_state(source._anchor).SetFromVector(stopped.to_vector())
    context.SetTime(0.5)
    assert source._next_anchor(context) is None, "a singular stop is not relabelled a joint-limit stop"
