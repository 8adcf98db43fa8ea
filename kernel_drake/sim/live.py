"""A scenario simulated live in Meshcat: the push set by hand with sliders, the kernel law switched on
and off, the tool's deviation shown as it happens.

`build_live(scenario, meshcat)` builds the scenario's diagram with the push replaced by a
`kernel_drake.systems.live_push.LivePushSource` (its sliders: azimuth, elevation, magnitude) and
adds to the page's control panel

* the switch ``kernel law (1/0)``: a 0/1 slider; 1 runs the scenario's kernel law, 0
  holds the arm still where it is (`KernelTrajectorySource.set_self_motion`, taken at once);
* two read-outs, sliders the run moves itself: ``deviation (mm)`` (the tool point's) and
  ``deviation (mrad)`` (the tool's orientation), the measured tool pose against the theoretical one (the desired
  joints through the model), as a run's deviation: what the push does to the pose.

`LiveRun.advance(dt_s)` reads the switch, advances the simulator by dt_s (at the scenario's
real-time rate, `Simulator.set_target_realtime_rate`: 1 by default, the arm moves as fast as it
would), empties the diagram's logs (a live run keeps no history, however long it runs) and updates
the read-outs; a test calls it with `Meshcat.SetSliderValue` in between, as a
hand on the page would move the sliders. The run has no end of its own: its caller stops it, or
the scenario's `stop` rules do (a blow-up, a joint pushed out of its range: `LiveRunStopped`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator

from kernel_drake.config import attached, scenario_error
from kernel_drake.robot.arm import quiet_continuous_joint_limits
from kernel_drake.sim.builder import Handles, Parts, build_diagram, make_simulator, with_breakaway
from kernel_drake.sim.scenario import Scenario
from kernel_drake.systems.live_push import LivePushSource
from kernel_drake.systems.pushes import PushConfig
from kernel_drake.systems.watchdog import Watchdog
from kernel_drake.viz.recording import BODY_PAD_M, frame_camera
from kernel_drake.viz.recording_scene import create_floor

SWITCH = "kernel law (1/0)"  # labels of about 16 characters: what the control panel shows
POSITION_READOUT, ORIENTATION_READOUT = "deviation (mm)", "deviation (mrad)"
READOUT_MAX = 1000.0  # mm and mrad: a read-out holds values up to this
READOUT_STEP = 0.001
MIN_MAX_PUSH_N = 20.0  # the magnitude slider reaches at least this, or twice the scenario's peak push
FRAME_S = 1.0 / 30.0  # simulated time between read-out updates in `run_live`


class LiveRunStopped(Exception):
    """The live run stopped: a rule of the scenario's `stop` section (`kernel_drake.systems.watchdog`:
    a blow-up, a joint beyond its range or velocity limit, ...; not the wall-time budget) or a failure
    inside Drake; the message says when and why, in one line."""


@dataclass(frozen=True)
class Deviation:
    """The measured tool pose against the theoretical one: |Δp| (mm) and the rotation angle (mrad)."""

    position_mm: float
    orientation_mrad: float


def max_push_N(scenario: Scenario) -> float:
    """The magnitude slider's range: twice the scenario's largest peak push, at least `MIN_MAX_PUSH_N`."""
    return max([MIN_MAX_PUSH_N, *(2.0 * p.peak_N for p in scenario.pushes)])


def _live_scenario(scenario: Scenario) -> Scenario:
    """The scenario with one push (its first, or a default one at the default point): the live push
    acts where that one does (its point in the last link), with the sliders' direction and magnitude."""
    if scenario.pushes:
        return scenario
    live = dataclasses.replace(scenario, pushes=[PushConfig(peak_N=0.0)])
    live.source = scenario.source
    return live


@dataclass
class LiveRun:
    """A live simulation: the diagram, its handles, the simulator and the page (`meshcat`)."""

    scenario: Scenario
    handles: Handles
    simulator: Simulator
    meshcat: object
    push: LivePushSource
    watchdog: Watchdog
    law_on: bool = True

    def deviation(self) -> Deviation:
        """The tool's deviation now: the measured pose against the theoretical one (q_d through the
        model), as a run's `deviation` (what the push does, not the kernel law's own drift)."""
        root = self.simulator.get_context()
        plant, source, arm = self.handles.plant, self.handles.source, self.handles.arm
        q_d, _ = source.desired(source.GetMyContextFromRoot(root))
        X_d = arm.tool_pose(q_d)
        X = arm.tool_pose(plant.GetPositions(plant.GetMyContextFromRoot(root), *arm.instance_args))
        p_mm = 1e3 * float(np.linalg.norm(X.translation() - X_d.translation()))
        angle = X_d.rotation().inverse().multiply(X.rotation()).ToAngleAxis().angle()
        return Deviation(p_mm, 1e3 * float(abs(angle)))

    def self_motion_rates(self) -> np.ndarray:
        """q̇_d of the source's current segment (rad/s): zero while the law is switched off."""
        source = self.handles.source
        return source.anchor(source.GetMyContextFromRoot(self.simulator.get_context())).qdot_rad_per_s

    def _read_switch(self) -> None:
        """The switch as the page has it; a change re-anchors the kernel source at once."""
        on = self.meshcat.GetSliderValue(SWITCH) >= 0.5
        if on != self.law_on:
            source = self.handles.source
            source.set_self_motion(source.GetMyMutableContextFromRoot(self.simulator.get_mutable_context()), on)
            self.law_on = on

    def advance(self, dt_s: float) -> Deviation:
        """Read the switch, simulate dt_s more (at the real-time rate) and update the read-outs."""
        self._read_switch()
        t = self.simulator.get_context().get_time()
        try:
            with quiet_continuous_joint_limits():
                self.simulator.AdvanceTo(t + dt_s)
        except RuntimeError as error:
            first = (str(error).strip().splitlines() or ["unknown error"])[0]
            at_s = self.simulator.get_context().get_time()
            raise LiveRunStopped(f"the simulation failed at t = {at_s:.4g} s: {first}") from None
        if self.watchdog.stop:
            raise LiveRunStopped(self.watchdog.stop["reason"])
        root = self.simulator.get_mutable_context()
        for logger in self.handles.loggers.values():  # a live run keeps no history: its memory stays flat
            logger.FindMutableLog(root).Clear()
        deviation = self.deviation()
        self.meshcat.SetSliderValue(POSITION_READOUT, min(deviation.position_mm, READOUT_MAX))
        self.meshcat.SetSliderValue(ORIENTATION_READOUT, min(deviation.orientation_mrad, READOUT_MAX))
        return deviation


def frame_view(meshcat, handles: Handles) -> None:
    """The camera on the arm at its start (its body origins, padded) and a floor grid under its base
    (as a recording's: `kernel_drake.viz.recording`)."""
    arm, plant = handles.arm, handles.plant
    plant.SetPositions(arm.context, *arm.instance_args, handles.q0)
    origins = np.array([plant.EvalBodyPoseInWorld(arm.context, body).translation()
                        for body in (plant.get_body(i) for i in plant.GetBodyIndices(arm.model_instance))])  # fmt: skip
    pads = BODY_PAD_M * np.concatenate([np.eye(3), -np.eye(3)])
    frame_camera(meshcat, (origins[:, None, :] + pads[None]).reshape(-1, 3))
    base = arm.base_frame.CalcPoseInWorld(arm.context).translation()
    reach = float(np.linalg.norm(origins[:, :2] - base[:2], axis=1).max())
    create_floor(meshcat, "floor", base, max(0.5, np.ceil((reach + 0.2) / 0.1) * 0.1))


def check_live(scenario: Scenario) -> None:
    """A live run switches a kernel law: not the pseudo-inverse baseline, a drill's feed or a force
    task (their sources have no switch); raises ScenarioError naming the field and the file."""
    with attached(scenario.source):
        if scenario.kernel.method != "kernel":
            raise scenario_error("kernel.method", f"live switches a kernel law, not method {scenario.kernel.method}")
        for section in ("drilling", "task"):
            if getattr(scenario, section).enabled:
                raise scenario_error(section, "live runs a kernel law without a drill's feed or a force task")


def build_live(scenario: Scenario, meshcat, *, realtime_rate: float = 1.0) -> LiveRun:
    """The live simulation of `scenario` in `meshcat` (module docstring), initialised at t = 0;
    `realtime_rate` 0 runs as fast as it can (a test)."""
    scenario = _live_scenario(scenario)
    pushes: list[LivePushSource] = []

    def live_push(arm, configs):
        pushes.append(LivePushSource(arm, meshcat, configs[0].point_m, max_N=max_push_N(scenario)))
        return pushes[0]

    check_live(scenario)
    diagram, handles = build_diagram(scenario, meshcat, parts=Parts(push_source=live_push))
    for name in (SWITCH, POSITION_READOUT, ORIENTATION_READOUT):
        if name in meshcat.GetSliderNames():
            meshcat.DeleteSlider(name)
    frame_view(meshcat, handles)
    meshcat.AddSlider(SWITCH, 0.0, 1.0, 1.0, 1.0)
    meshcat.AddSlider(POSITION_READOUT, 0.0, READOUT_MAX, READOUT_STEP, 0.0)
    meshcat.AddSlider(ORIENTATION_READOUT, 0.0, READOUT_MAX, READOUT_STEP, 0.0)
    simulator = make_simulator(scenario, diagram, handles)
    simulator.set_target_realtime_rate(realtime_rate)
    watchdog = Watchdog(diagram, handles, scenario.stop)  # not started: no wall-time budget
    simulator.set_monitor(with_breakaway(watchdog, handles.extra.get("breakaway")))  # a breakable body gives way
    with quiet_continuous_joint_limits():
        simulator.Initialize()
    return LiveRun(scenario=scenario, handles=handles, simulator=simulator, meshcat=meshcat, push=pushes[0],
                   watchdog=watchdog)  # fmt: skip


def status_line(live: LiveRun, deviation: Deviation) -> str:
    """One line of the run's state: time, push, deviation, the law's switch."""
    push_N = float(np.linalg.norm(live.push.force_W(live.push.GetMyContextFromRoot(live.simulator.get_context()))))
    t = live.simulator.get_context().get_time()
    law = "on" if live.law_on else "off (holding still)"
    return (f"t {t:7.2f} s   push {push_N:5.1f} N   deviation {deviation.position_mm:7.3f} mm "
            f"{deviation.orientation_mrad:7.3f} mrad   kernel law {law}")  # fmt: skip


def run_live(live: LiveRun, *, duration_s: float | None = None, report=None, report_every_s: float = 1.0) -> Deviation:
    """Advance `live` frame by frame (`FRAME_S` of simulated time) until `duration_s` (None: until
    interrupted, Ctrl-C); `report(line)` gets a `status_line` every `report_every_s` simulated
    seconds and at the end. Returns the last deviation."""
    deviation, next_report_s, reported = live.deviation(), report_every_s, False
    while duration_s is None or live.simulator.get_context().get_time() < duration_s - 1e-9:
        t = live.simulator.get_context().get_time()
        step = FRAME_S if duration_s is None else min(FRAME_S, duration_s - t)
        deviation, reported = live.advance(step), False
        if report is not None and t + step >= next_report_s - 1e-9:
            report(status_line(live, deviation))
            next_report_s, reported = next_report_s + report_every_s, True
    if report is not None and not reported:
        report(status_line(live, deviation))
    return deviation
