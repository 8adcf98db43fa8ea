"""The contact tasks measured (docs/contact.md): a contact scenario's run reduced to its profile (the
normal force against the desired, the tangential and orientation deviation, the torque margins) and
to one row of figures (`METRICS`), what `kernel-drake contact` tabulates.

The normal force is the ground truth, the plant's ContactResults at the tool (`contact_force_W`),
against the surface's normal −a_W (a_W the first body's −z axis, the tool's approach direction).
The windows are the force task's (`kernel_drake.systems.force_task`): from the contact instant t_c,
each phase ramps then holds; a hold's *end window* is its last `END_WINDOW_S`; a run whose force is
lost (a breakthrough) counts only the phases that end before the loss.
"""

import time

import numpy as np

from kernel_drake.imports import lazy
from kernel_drake.outputs import write_file
from kernel_drake.studies.evaluations import Evaluation

builder = lazy("kernel_drake.sim.builder")  # a study file names the evaluation before any point runs
contact_viz = lazy("kernel_drake.viz.contact")
recording = lazy("kernel_drake.viz.recording")

END_WINDOW_S = 0.2  # the steady-state window at the end of each hold
LOWPASS_S = 0.05  # the moving mean of the sensor against the contact results (a reading's usual low-pass)
SETTLING_BAND = 0.02  # settling: the last exit from ±2 % of the phase's force
HARDWARE_DEFAULT = "ideal"
# one row's figures, in contact.json's order (None where the scenario has no such thing)
METRICS = ("ss_error_pct", "overshoot_pct", "settling_s", "contact_losses", "tangential_mm", "orientation_mrad",
           "min_torque_margin", "lunge_mm", "sensor_vs_contact_pct", "sensor_vs_contact_lowpass_pct", "force_rms_pct",
           "force_max_error_pct")  # fmt: skip


def method_and_hardware(scenario) -> tuple[str, str]:
    """(method, hardware): the trajectory source's method and law with the force law, e.g.
    "kernel/linear/explicit", or the conventional controller (`task.method`: "impedance",
    "parallel"); the hardware profile ("ideal" without one)."""
    hardware = scenario.hardware.profile or HARDWARE_DEFAULT
    if scenario.task.method != "kernel":
        return scenario.task.method, hardware
    return f"{scenario.kernel.method}/{scenario.kernel.law}/{scenario.task.force_law}", hardware


def surface_normal_W(scenario) -> np.ndarray:
    """a_W: the first body's −z axis (the direction the tool presses in)."""
    return -np.asarray(scenario.contact.bodies[0].X_WB.rotation().matrix()[:, 2])


def contact_profile(run, scenario, source, arm) -> dict:
    """Arrays over the run's log samples (SI units): t_s, force_N (normal, ContactResults),
    desired_N, sensor_error and contact_S_N (|sensor − contact| and |contact|, N, in S, the sensor's
    reading less the task's tare (`task.tare_s`); with
    their `LOWPASS_S` moving means), tangential_m (the tool point from the
    commanded path point, across the normal), orientation_rad, torque_margin (per joint:
    1 − |τ|/τ_max); and t_c_s, lost_s, broke_s (−1: none)."""
    a_W, task = surface_normal_W(scenario), run.extra_logs["task"]
    t_c = float(task[-1, 0])
    error = run.tool_position_m["measured"] - np.array([source.path_point_W(t, t_c) for t in run.t_s])
    truth_S = run.extra_logs["contact_wrench_S"][:, 3:]
    sensed_S = run.wrench_sensor[:, 3:] - task[:, 6:9]  # the reading less the task's tare (zeros without one)
    breakaway = run.extra_logs.get("breakaway")
    return {
        "t_s": run.t_s,
        "force_N": -run.extra_logs["contact_force_W"] @ a_W,
        "desired_N": task[:, 1],
        "sensor_error": np.linalg.norm(sensed_S - truth_S, axis=1),
        "contact_S_N": np.linalg.norm(truth_S, axis=1),
        "sensor_error_lowpass": np.linalg.norm(moving_mean(sensed_S - truth_S, run.t_s), axis=1),
        "contact_S_lowpass_N": np.linalg.norm(moving_mean(truth_S, run.t_s), axis=1),
        "tangential_m": np.linalg.norm(error - np.outer(error @ a_W, a_W), axis=1),
        "orientation_rad": run.orientation_error_rad["measured"],
        "torque_margin": 1.0 - np.abs(run.tau_Nm) / arm.effort_limit_Nm,
        "advance_m": run.tool_position_m["measured"] @ a_W,
        "t_c_s": t_c,
        "lost_s": float(task[-1, 2]),
        "broke_s": float(breakaway[-1].min()) if breakaway is not None and (breakaway[-1] >= 0).any() else -1.0,
    }


def moving_mean(x, t_s, span_s: float = LOWPASS_S) -> np.ndarray:
    """The centred moving mean of the rows of x over `span_s` (samples t_s, evenly spaced), per column;
    the first and last half-span use what they have."""
    k = max(1, round(span_s / (t_s[1] - t_s[0]))) if len(t_s) > 1 else 1
    kernel = np.ones(k)
    counts = np.convolve(np.ones(len(x)), kernel, mode="same")
    return np.column_stack([np.convolve(column, kernel, mode="same") / counts for column in np.asarray(x).T])


def phase_windows(scenario, profile) -> list[dict]:
    """Each phase's {force_N, previous_N, ramp_end_s, end_s}, those that end before a loss of force."""
    windows, start, previous = [], profile["t_c_s"], 0.0
    limit = profile["lost_s"] if profile["lost_s"] >= 0 else np.inf
    for phase in scenario.task.phases:
        ramp_end, end = start + phase.ramp_s, start + phase.ramp_s + phase.hold_s
        if end <= limit and profile["t_c_s"] >= 0:
            windows.append({"force_N": phase.force_N, "previous_N": previous, "ramp_end_s": ramp_end, "end_s": end})
        start, previous = end, phase.force_N
    return windows


def _hold_figures(profile, windows) -> dict:
    """The steady-state error, overshoot and settling (each the worst over the holds), and the
    sensor against the contact results in the end windows (each sample, and their `LOWPASS_S` moving
    means centred at least half a span inside the window)."""
    t, F = profile["t_s"], profile["force_N"]
    ss, over, settle, sensor, lowpass = [], [], [], [], []
    for w in windows:
        hold = (t >= w["ramp_end_s"]) & (t < w["end_s"])
        end = (t >= w["end_s"] - END_WINDOW_S) & (t < w["end_s"])
        if not end.any() or w["end_s"] - w["ramp_end_s"] < END_WINDOW_S:
            continue
        F_d = w["force_N"]
        ss.append(100 * np.abs(F[end] - F_d).max() / F_d)
        height = abs(F_d - w["previous_N"]) or F_d
        over.append(100 * max(0.0, np.sign(F_d - w["previous_N"] or 1) * (F[hold] - F_d).max()) / height)
        outside = np.flatnonzero(np.abs(F[hold] - F_d) > SETTLING_BAND * F_d)
        settle.append(float(t[hold][outside[-1]] - w["ramp_end_s"]) if outside.size else 0.0)
        truth = profile["contact_S_N"][end]
        sensor.append(100 * (profile["sensor_error"][end] / np.maximum(truth, 1e-9)).max())
        inner = (t >= w["end_s"] - END_WINDOW_S + LOWPASS_S / 2) & (t < w["end_s"] - LOWPASS_S / 2)  # means within
        smooth = np.maximum(profile["contact_S_lowpass_N"][inner], 1e-9)
        lowpass.append(100 * (profile["sensor_error_lowpass"][inner] / smooth).max())
    worst = lambda values: float(max(values)) if values else None  # noqa: E731
    return {"ss_error_pct": worst(ss), "overshoot_pct": worst(over), "settling_s": worst(settle),
            "sensor_vs_contact_pct": worst(sensor), "sensor_vs_contact_lowpass_pct": worst(lowpass)}  # fmt: skip


def _contact_losses(scenario, profile, windows) -> int:
    """How often the normal force fell below the contact threshold while pressing (from the first
    phase's ramp end to the last window's end)."""
    if not windows:
        return 0
    t = profile["t_s"]
    pressing = (t >= windows[0]["ramp_end_s"]) & (t < windows[-1]["end_s"])
    below = profile["force_N"][pressing] < scenario.task.contact_threshold_N
    return int(np.count_nonzero(np.diff(below.astype(int)) == 1) + int(below[:1].any()))


def _slide_rms_pct(scenario, profile):
    """The normal force's RMS error over the slide (% of the slide's desired force), None without one."""
    slide, t = scenario.task.slide, profile["t_s"]
    if not slide.enabled or profile["t_c_s"] < 0:
        return None
    start = profile["t_c_s"] + slide.start_s
    window = (t >= start) & (t <= start + slide.duration_s)
    F_d = profile["desired_N"][window]
    return float(100 * np.sqrt(np.mean((profile["force_N"][window] - F_d) ** 2)) / F_d.mean())


def _force_max_error_pct(scenario, profile, windows):
    """The largest |F − F_d|/F_d (%) from the end of the first phase to the end of the last window
    (a layered block's goal: across the stiffness change); None without a layered body or with
    fewer than two phases."""
    if len(windows) < 2 or not any(body.layers for body in scenario.contact.bodies):
        return None
    t = profile["t_s"]
    span = (t >= windows[0]["end_s"]) & (t < windows[-1]["end_s"])
    F_d = profile["desired_N"][span]
    return float(100 * (np.abs(profile["force_N"][span] - F_d) / F_d).max())


def contact_metrics(scenario, profile) -> dict:
    """The row of `METRICS` of a contact run's profile (module docstring)."""
    windows = phase_windows(scenario, profile)
    t, after = profile["t_s"], profile["t_s"] >= max(profile["t_c_s"], 0.0)
    lunge = None
    if profile["broke_s"] >= 0:
        advance = profile["advance_m"]
        lunge = float(1e3 * (advance[t >= profile["broke_s"]].max() - advance[np.searchsorted(t, profile["broke_s"])]))
    return {
        **_hold_figures(profile, windows),
        "contact_losses": _contact_losses(scenario, profile, windows),
        "tangential_mm": float(1e3 * profile["tangential_m"][after].max()),
        "orientation_mrad": float(1e3 * profile["orientation_rad"].max()),
        "min_torque_margin": float(profile["torque_margin"].min()),
        "lunge_mm": lunge,
        "force_rms_pct": _slide_rms_pct(scenario, profile),
        "force_max_error_pct": _force_max_error_pct(scenario, profile, windows),
    }


def measure_contact(scenario) -> dict:
    """Simulate a contact scenario: {scenario, method, hardware, METRICS..., wall_s, stopped_early (its
    reason)}, the run's stop record (under "stop": None, or criterion, reason, at_s) and its profile
    (under "profile", for the figures)."""
    diagram, handles = builder.build_diagram(scenario)
    start = time.perf_counter()
    run = builder.run_built(scenario, diagram, handles)
    wall_s = time.perf_counter() - start
    profile = contact_profile(run, scenario, handles.source, handles.arm)
    method, hardware = method_and_hardware(scenario)
    stopped = run.stats.get("stopped_early")
    return {"scenario": scenario.name, "method": method, "hardware": hardware, **contact_metrics(scenario, profile),
            "wall_s": wall_s, "stopped_early": stopped["reason"] if stopped else None, "profile": profile,
            "stop": stopped}  # fmt: skip


def contact_point(scenario, *, logs: bool = False) -> tuple[dict, dict]:
    """The "contact" evaluation (a study point: `kernel_drake.studies.scenario_set`): ({"row": the
    row of `measure_contact` without its profile, "stats": {"stopped_early": …}}, {"profile": …})."""
    measured = measure_contact(scenario)
    profile = measured.pop("profile")
    return {"row": measured, "stats": {"stopped_early": measured.pop("stop")}}, {"profile": profile}


CONTACT = Evaluation(
    "contact",
    contact_point,
    tuple(f"row.{name}" for name in METRICS),
    summary_paths=(
        *(f"row.{name}" for name in ("scenario", "method", "hardware", *METRICS, "wall_s", "stopped_early")),
        "stats.*",
    ),
)


def record_contact(scenario, path, *, path_scale: float | None = None) -> None:
    """A live recording of the scenario (a second simulation with Meshcat attached, as standalone
    HTML at `path`): the arm, the contact bodies and the tool's tip, the push arrow and Drake's
    `ContactVisualizer` drawing the contact forces (`kernel_drake.viz.recording.add_visualization`);
    then the ghost of the start posture and the tool path, its deviation from the commanded path
    magnified `path_scale` times (default `kernel_drake.viz.contact.CONTACT_PATH_SCALE`), with a
    caption saying so."""
    path_scale = contact_viz.CONTACT_PATH_SCALE if path_scale is None else path_scale
    meshcat = recording.quiet_meshcat()
    diagram, handles = builder.build_diagram(scenario, meshcat)
    meshcat.StartRecording(frames_per_second=recording.FRAMES_PER_SECOND)
    run = builder.run_built(scenario, diagram, handles)
    meshcat.StopRecording()
    contact_viz.draw_start_ghost(meshcat, scenario.arm.model_arguments(), run.q_rad[0])
    t_c = float(run.extra_logs["task"][-1, 0])
    commanded = np.array([handles.source.path_point_W(t, t_c) for t in run.t_s])
    contact_viz.draw_magnified_path(meshcat, run.tool_position_m["measured"], commanded, surface_normal_W(scenario),
                                    path_scale)  # fmt: skip
    meshcat.PublishRecording()
    html = contact_viz.contact_caption(meshcat.StaticHtml(), scenario.name, scale=path_scale,
                                       contact_m_per_N=1 / recording.CONTACT_N_PER_M)  # fmt: skip
    write_file(path, lambda p: p.write_text(html))
