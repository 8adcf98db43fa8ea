"""Drilling runs measured: the tool's axis and lateral position against depth, the thrust and the
torque, the breakthrough of the last layer and the plunge after it; the feed's drift against T.

From a `kernel_drake.sim.results.Run` of a scenario with a `drilling` section (`drill_profile`):

* depth (m): the tool point's depth below the block's surface, along the hole's axis a_W (the
  tool's x axis at the start); the commanded depth is `DrillingConfig.commanded_depth_m` − standoff;
* tilt (rad): the angle between the tool's x axis and a_W, from the measured Euler parameters
  e of R_refᵀR_WT: tilt = 2·asin(√(e2² + e3²));
* lateral (m): the measured tool point's distance from the hole's axis, |e_p − (e_p·a)a|, e_p the
  position error against the moving reference X_ref(t) (its axial part is the lead over the command);
* breakthrough: the first sample at which the cutting front reaches the stack's bottom;
* plunge (m): the largest lead of the tip over the commanded depth after the breakthrough
  (negative: it stays behind the command); jump (m): the tip's advance beyond the commanded
  advance in the `JUMP_WINDOW_S` after the breakthrough (the lag under thrust released at once);
  overshoot (m): the deepest tip depth beyond the feed's final commanded depth;
* torque margin: 1 − the largest |τ_j| / effort limit_j over the joints, its smallest while feeding
  (`min_torque_margin`): how much of the weakest joint's torque the drilling leaves in reserve.

`drill_point` is the "drill" evaluation (`DRILL`, a study point: `kernel_drake.studies.scenario_set`):
one run, its profile and its figures.

`feed_drift` measures the feed's orientation drift (the theoretical orientation error: q_d through
the model, against R_ref) for re-anchoring periods T, the source alone (no plant: planned anchors
do not read it).
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from kernel_drake.kinematics.kernel_law import LinearKernelLaw
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.studies.evaluations import Evaluation
from kernel_drake.systems.drilling import COLUMNS, CuttingLaw
from kernel_drake.systems.feed_source import make_feed_source
from kernel_drake.systems.monitor import OrientationErrorMonitor

_COL = {name: i for i, name in enumerate(COLUMNS)}
HARDWARE_DEFAULT = "ideal"
JUMP_WINDOW_S = 0.5


def method_and_hardware(scenario) -> tuple[str, str]:
    """(method, hardware) of a drilling scenario: the hardware profile
    (`hardware.profile`, "ideal" without one) and the name without "drill_" and "_<hardware>"."""
    hardware = getattr(getattr(scenario, "hardware", None), "profile", HARDWARE_DEFAULT) or HARDWARE_DEFAULT
    method = scenario.name.removeprefix("drill_").removesuffix(f"_{hardware}")
    return method, hardware


def drill_profile(run, scenario) -> dict:
    """Arrays over the run's log samples (SI units): t_s, depth_m, commanded_m, front_m, thrust_N,
    torque_Nm, tilt_rad, lateral_m, lead_m (tip depth − commanded depth), torque_margin (1 − the
    largest |τ_j| / effort limit_j over the joints: the arm's reserve)."""
    d, log = scenario.drilling, run.extra_logs["drilling"]
    k = min(len(run.t_s), len(log))
    t = run.t_s[:k]
    arm = load_arm(**scenario.arm.model_arguments())
    X_ref = arm.tool_pose(run.q_rad[0])
    axis = X_ref.rotation().matrix()[:, 0]
    e = run.euler_parameters["measured"][:k]
    e_p = run.position_error_m["measured"][:k]
    axial = e_p @ axis
    commanded = np.array([d.commanded_depth_m(float(ti)) for ti in t]) - d.standoff_m
    return {
        "t_s": t,
        "depth_m": log[:k, _COL["depth_m"]],
        "commanded_m": commanded,
        "front_m": log[:k, _COL["front_m"]],
        "thrust_N": log[:k, _COL["thrust_N"]],
        "torque_Nm": log[:k, _COL["torque_Nm"]],
        "tilt_rad": 2.0 * np.arcsin(np.clip(np.hypot(e[:, 2], e[:, 3]), 0.0, 1.0)),
        "lateral_m": np.linalg.norm(e_p - axial[:, None] * axis, axis=1),
        "lead_m": log[:k, _COL["depth_m"]] - commanded,
        "torque_margin": 1.0 - (np.abs(run.tau_Nm[:k]) / np.asarray(arm.effort_limit_Nm, float)).max(axis=1),
    }


def _layer_thrusts(profile, scenario) -> list[dict]:
    """Per layer: the mean thrust while the front is in its middle half (None: the front never got there),
    and the law's thrust at the commanded feed there (N)."""
    d, law = scenario.drilling, CuttingLaw(scenario.drilling)
    f_cmd = d.feed_m_per_s / law.rev_per_s
    rows = []
    for i, (top, bottom) in enumerate(zip(law.top_m, law.bottom_m)):
        mid = (profile["front_m"] >= top + law.h_p + 0.25 * (bottom - top - law.h_p)) & (
            profile["front_m"] <= bottom - 0.25 * (bottom - top - law.h_p)
        )
        measured = float(profile["thrust_N"][mid].mean()) if mid.any() else None  # the front never got there
        law_N = law.thrust_N(f_cmd, 0.5 * (top + bottom + law.h_p))
        rows.append({"layer": i, "material": d.layers[i].material, "thrust_N": measured, "law_thrust_N": law_N})
    return rows


def _largest(values, scale: float = 1.0) -> float | None:
    """scale × the largest of `values`; None when there are none (a run that stopped before the feed)."""
    return scale * float(values.max()) if values.size else None


def _smallest(values) -> float | None:
    """The smallest of `values`; None when there are none."""
    return float(values.min()) if values.size else None


def drill_metrics(profile, scenario) -> dict:
    """The figures of one run (units in the names; the module docstring defines them); a figure the run
    did not reach (it stopped before the feed started, or before the breakthrough) is None."""
    d = scenario.drilling
    feeding = profile["t_s"] >= d.feed_start_s
    through = np.flatnonzero(profile["front_m"] >= d.stack_m)
    row = {
        "max_lateral_mm": _largest(profile["lateral_m"][feeding], 1e3),
        "max_tilt_mrad": _largest(profile["tilt_rad"][feeding], 1e3),
        "max_thrust_N": _largest(profile["thrust_N"]),
        "max_torque_Nmm": _largest(profile["torque_Nm"], 1e3),
        "max_lag_mm": _largest(-profile["lead_m"][feeding], 1e3),
        "min_torque_margin": _smallest(profile["torque_margin"][feeding]),
        "breakthrough_s": None,
        "plunge_mm": None,
        "jump_mm": None,
        "overshoot_mm": None,
        "layers": _layer_thrusts(profile, scenario),
    }
    if through.size:
        i = int(through[0])
        row["breakthrough_s"] = float(profile["t_s"][i])
        lead = profile["lead_m"]
        row["plunge_mm"] = 1e3 * float(lead[i:].max())
        window = (profile["t_s"] >= profile["t_s"][i]) & (profile["t_s"] <= profile["t_s"][i] + JUMP_WINDOW_S)
        row["jump_mm"] = 1e3 * float((lead[window] - lead[i]).max())
    final = d.stack_m + d.overtravel_m
    if profile["commanded_m"].size and profile["commanded_m"][-1] >= final - 1e-12:
        row["overshoot_mm"] = 1e3 * float(profile["depth_m"].max() - final)
    return row


def drill_point(scenario, *, logs: bool = False) -> tuple[dict, dict]:
    """The "drill" evaluation of a drilling scenario: ({"metrics": `drill_metrics`, "wall_s": the
    simulation's wall time, "stats": {"stopped_early": …}}, {"profile": `drill_profile`, "run": the Run});
    `logs` is the evaluation's signature (the run comes back whatever it says: the recording replays it)."""
    start = time.perf_counter()
    run = simulate(scenario)
    wall_s = time.perf_counter() - start
    profile = drill_profile(run, scenario)
    summary = {"metrics": drill_metrics(profile, scenario), "wall_s": wall_s,
               "stats": {"stopped_early": run.stats.get("stopped_early")}}  # fmt: skip
    return summary, {"profile": profile, "run": run}


DRILL = Evaluation("drill", drill_point, ("metrics.max_lateral_mm", "metrics.max_tilt_mrad", "metrics.plunge_mm"))


def feed_drift(scenario, periods_s, *, rate_rad_per_s=None) -> list[dict]:
    """For each re-anchoring period T (planned anchors, the feed source alone): the largest
    theoretical orientation error (rad) and position error (m) against the moving reference over
    the scenario's duration; `rate_rad_per_s` replaces the kernel rates (e.g. [0.0]: the feed alone)."""
    arm = load_arm(**scenario.arm.model_arguments())
    independent = scenario.kernel.independent_indices(arm)
    q0 = scenario.arm.start_q(arm, independent)
    k = scenario.kernel
    law = LinearKernelLaw(arm, independent, k.rate_rad_per_s if rate_rad_per_s is None else rate_rad_per_s,
                          min_singular_value=k.min_singular_value, limit_margin_rad=k.limit_margin_rad)  # fmt: skip
    X_ref = arm.tool_pose(q0)
    rows = []
    for period in periods_s:
        s = _with_kernel(scenario, period_s=period, anchor="planned", method="kernel")
        builder = DiagramBuilder()
        source = builder.AddSystem(make_feed_source(s, law, q0=q0, X_ref=X_ref))
        builder.Connect(
            builder.AddSystem(ConstantVectorSource(q0)).get_output_port(), source.GetInputPort("q_measured")
        )
        monitor = builder.AddSystem(OrientationErrorMonitor(arm, X_ref, reference_at=source.feed.reference))
        builder.Connect(source.GetOutputPort("x_desired"), monitor.get_input_port())
        log = LogVectorOutput(monitor.GetOutputPort("pose_error"), builder, publish_period=scenario.log_period_s)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.AdvanceTo(scenario.duration_s)
        data = log.FindLog(simulator.get_context()).data().T
        rows.append({"period_s": period, "max_orientation_rad": float(data[:, 0].max()),
                     "max_position_m": float(np.linalg.norm(data[:, 5:8], axis=1).max())})  # fmt: skip
    return rows


def _with_kernel(scenario, **fields):
    import copy

    s = copy.deepcopy(scenario)
    for name, value in fields.items():
        setattr(s.kernel, name, value)
    return s
