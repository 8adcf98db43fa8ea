"""The logged signals of one run, their summary, and its logs as named arrays (one .npz file:
`kernel_drake.outputs.write_npz`, read back by `Run.load`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kernel_drake.kinematics.kernel_law import Anchor, HoldReason
from kernel_drake.kinematics.pose import angle_between
from kernel_drake.readback import ReadBackError, read_json, read_npz
from kernel_drake.systems.force_sensor import ideal_reading
from kernel_drake.systems.servo import saturation_flags


def _anchor_times(log: np.ndarray, n: int) -> np.ndarray:
    """The anchor times in a time-ordered log that holds every anchor: where the anchor count
    went up (a hold re-anchors without counting)."""
    columns = Anchor.columns(log, n)
    count = columns["anchor_count"]
    return columns["anchor_time_s"][np.r_[True, np.diff(count) != 0]] if count.size else np.zeros(0)


def _every_anchor(logs: dict, final: np.ndarray) -> np.ndarray:
    """Every anchor a run had, in time order (one row each, at least): the anchor logged at every
    log sample and at every anchor update (just before it), and the final one."""
    times = [logs["anchor"].sample_times()] + ([logs["anchors"].sample_times()] if "anchors" in logs else [])
    rows = [logs["anchor"].data().T] + ([logs["anchors"].data().T] if "anchors" in logs else [])
    order = np.argsort(np.concatenate(times), kind="stable")
    return np.vstack([np.concatenate(rows)[order], final[None, :]])


def _saturated(data: dict, servo) -> np.ndarray:
    """The saturation flags at the log samples: logged, or from the logged law before the saturation
    (`saturation_flags`, the function of the servo's `saturated` output)."""
    if "saturated" in data:
        return data["saturated"]
    return saturation_flags(data["tau_unsaturated"], servo.effort_limit_Nm)


def _final_anchor(source, root_context) -> np.ndarray:
    return source.anchor(source.GetMyContextFromRoot(root_context)).to_vector()


KINDS = ("measured", "theoretical")  # the two monitors: the plant's pose, and q_d's through the model
# The optional systems' logs a Run keeps in `extra_logs`: "drilling" (kernel_drake.systems.drilling.COLUMNS);
# "contact_force_W" (3, N, W) and "contact_wrench_S" (6: torque, force, in S): the plant's contact forces on the tool;
# "task" (9: the contact instant s, -1 before; the desired normal force N; the instant the force was lost,
# s, -1 while it holds; the sensor's tare, 6 in S): kernel_drake.systems.force_task.
# "breakaway" (one per breakable body: the instant it gave way, s, -1 while it holds): kernel_drake.systems.contact;
# "breakaway_state" (two per breakable body: its travel on its prismatic joint, m, and its rate, m/s).
EXTRA_LOGS = ("drilling", "contact_force_W", "contact_wrench_S", "task", "breakaway", "breakaway_state")


def logged_pose_errors(handles, t_s: np.ndarray, x: np.ndarray, x_desired: np.ndarray) -> dict:
    """The monitors' `pose_error` rows at the log samples t_s (s), from the logged plant state
    (measured) and x_desired (theoretical): what logging their outputs would give, bit for bit."""
    n = handles.arm.n
    return {kind: handles.monitors[kind].pose_errors(t_s, rows[:, :n]) for kind, rows in zip(KINDS, (x, x_desired))}


@dataclass
class Run:
    """Logged signals of one simulation; arrays have one row per log sample (time `t_s`).

    Angles rad, angular rates rad/s, torques N·m, forces N, positions m (world frame W unless
    named otherwise); `wrench_sensor` is (torque, force) in the sensor frame.
    """

    name: str
    joint_names: tuple
    t_s: np.ndarray
    q_rad: np.ndarray
    v_rad_per_s: np.ndarray
    q_d_rad: np.ndarray
    v_d_rad_per_s: np.ndarray
    tau_Nm: np.ndarray
    z_rad: np.ndarray
    zdot_rad_per_s: np.ndarray
    saturated: np.ndarray
    wrench_sensor: np.ndarray
    push_W_N: np.ndarray
    kernel_direction: np.ndarray
    anchor_q_rad: np.ndarray
    anchor_time_s: np.ndarray
    anchor_count: np.ndarray
    anchor_status: np.ndarray
    anchor_stop_s: np.ndarray
    sigma_min: np.ndarray
    kernel_dimension: np.ndarray
    orientation_error_rad: dict
    euler_parameters: dict
    position_error_m: dict
    tool_position_m: dict
    anchor_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0))  # every anchor, from the source
    applied_wrench_S: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # the push as S would read it
    extra_logs: dict = field(default_factory=dict)  # optional systems' logs (EXTRA_LOGS)
    stats: dict = field(default_factory=dict)

    @staticmethod
    def from_simulation(scenario, diagram, handles, simulator, stats=None) -> Run:
        """The logs of a finished (or stopped) simulation of `build_diagram(scenario)`."""
        context = simulator.get_context()
        logs = {name: logger.FindLog(context) for name, logger in handles.loggers.items()}
        data = {name: log.data().T.copy() for name, log in logs.items()}
        n = handles.arm.n
        x, xd, z = data["x"], data["x_desired"], data["z"]
        p_ref = handles.X_ref.translation()
        if "feed" in handles.extra:  # the reference moves with a drill's commanded feed
            p_ref = handles.extra["feed"].reference_positions_m(logs["x"].sample_times())
        pose = logged_pose_errors(handles, logs["x"].sample_times(), x, xd)
        integrator = simulator.get_integrator()
        run_stats = {
            "steps": int(integrator.get_num_steps_taken()),
            "derivative_evaluations": int(integrator.get_num_derivative_evaluations()),
            **(stats or {}),
        }
        return Run(
            name=scenario.name,
            joint_names=handles.arm.joint_names,
            t_s=logs["x"].sample_times().copy(),
            q_rad=x[:, :n],
            v_rad_per_s=x[:, n:],
            q_d_rad=xd[:, :n],
            v_d_rad_per_s=xd[:, n:],
            tau_Nm=data["tau"],
            z_rad=z[:, :n],
            zdot_rad_per_s=z[:, n:],
            saturated=_saturated(data, handles.servo),
            wrench_sensor=data["wrench_sensor"],
            push_W_N=data["push_W"],
            kernel_direction=data["kernel_direction"],
            **Anchor.columns(data["anchor"], n),
            orientation_error_rad={k: pose[k][:, 0] for k in KINDS},
            euler_parameters={k: pose[k][:, 1:5] for k in KINDS},
            position_error_m={k: pose[k][:, 5:8] for k in KINDS},
            tool_position_m={k: pose[k][:, 5:8] + p_ref for k in KINDS},
            anchor_times_s=_anchor_times(_every_anchor(logs, _final_anchor(handles.source, context)), n),
            extra_logs={name: data[name] for name in EXTRA_LOGS if name in data},
            applied_wrench_S=ideal_reading(handles.arm, scenario.pushes, logs["x"].sample_times(), x[:, :n]),
            stats=run_stats,
        )

    @property
    def anchor_times(self) -> list[float]:
        """Times (s) at which a kernel trajectory began (the first at 0), as the source took them."""
        return [float(t) for t in self.anchor_times_s]

    def deviation(self):
        """Measured against theoretical tool pose: (angle of R_theoᵀR_meas (rad), p_meas − p_theo (m, W))."""
        angles = angle_between(self.euler_parameters["theoretical"], self.euler_parameters["measured"])
        return angles, self.position_error_m["measured"] - self.position_error_m["theoretical"]

    @property
    def tracking_error_rad(self) -> np.ndarray:
        return self.q_rad - self.q_d_rad

    def oscillation_rad(self, t0_s: float, t1_s: float, width_s: float = 0.2) -> float:
        """Max |tracking error − its moving average over width_s| in [t0_s, t1_s) (rad): the
        oscillating part, without the slow drift of a steady deflection (keep the window away
        from the ends of the run, where the average is cut short)."""
        e = self.tracking_error_rad
        k = round(float(width_s / np.diff(self.t_s).mean())) | 1
        smooth = np.stack([np.convolve(e[:, j], np.ones(k) / k, mode="same") for j in range(e.shape[1])], axis=1)
        window = (self.t_s >= t0_s) & (self.t_s < t1_s)
        return float(np.abs(e - smooth)[window].max())

    def last_anchor(self) -> Anchor:
        """The anchor in force at the last log sample."""
        i = -1
        return Anchor(
            self.anchor_q_rad[i],
            np.zeros(len(self.joint_names)),
            float(self.anchor_time_s[i]),
            int(self.anchor_count[i]),
            HoldReason(int(self.anchor_status[i])),
            float(self.anchor_stop_s[i]),
            float(self.sigma_min[i]),
            int(self.kernel_dimension[i]),
        )

    def _pose_summary(self, kind: str) -> dict:
        angle, dp = self.orientation_error_rad[kind], self.position_error_m[kind]
        return {
            "orientation_error_rad": {"max": float(angle.max()), "final": float(angle[-1])},
            "position_error_mm": {
                "max_abs_xyz": (np.abs(dp).max(axis=0) * 1e3).tolist(),
                "final_xyz": (dp[-1] * 1e3).tolist(),
                "max_norm": float(np.linalg.norm(dp, axis=1).max() * 1e3),
            },
        }

    def _kernel_summary(self) -> dict:
        last = self.last_anchor()
        status = last.status_at(float(self.t_s[-1]))
        held = np.flatnonzero(self.anchor_status != HoldReason.MOVING)
        held_from = float(self.t_s[held[0]]) if held.size else None
        if status != last.status:  # a moving segment reached its joint-limit stop
            held_from = last.t_s + last.t_stop_s
        return {
            "anchors": len(self.anchor_times),
            "anchor_times_s": self.anchor_times,
            "desired_joint_travel_rad": dict(
                zip(self.joint_names, np.abs(self.q_d_rad[-1] - self.q_d_rad[0]).tolist())
            ),
            "status": status.text,
            "held_from_s": held_from,
            "min_singular_value": float(self.sigma_min.min()),
            "kernel_dimensions": sorted({int(d) for d in self.kernel_dimension}),
        }

    def summary(self) -> dict:
        """Max and final errors (measured and theoretical), torques, pushes, anchors; units in names."""
        dev_angle, dev_p = self.deviation()
        return {
            "scenario": self.name,
            "duration_s": float(self.t_s[-1]),
            **{kind: self._pose_summary(kind) for kind in KINDS},
            "deviation": {  # measured against theoretical
                "orientation_rad": {"max": float(dev_angle.max()), "final": float(dev_angle[-1])},
                "position_mm": {
                    "max_abs_xyz": (np.abs(dev_p).max(axis=0) * 1e3).tolist(),
                    "final_xyz": (dev_p[-1] * 1e3).tolist(),
                },
            },
            "tracking_error_rad": {
                "rms": float(np.sqrt(np.mean(self.tracking_error_rad**2))),
                "max_abs": np.abs(self.tracking_error_rad).max(axis=0).tolist(),
            },
            "kernel": self._kernel_summary(),
            "torque_Nm": {
                "peak_abs": np.abs(self.tau_Nm).max(axis=0).tolist(),
                "saturated": bool(self.saturated.any()),
            },
            "push": {"peak_N": float(np.linalg.norm(self.push_W_N, axis=1).max()) if self.push_W_N.size else 0.0},
            "sensor": {"peak_force_N": float(np.linalg.norm(self.wrench_sensor[:, 3:], axis=1).max())},
            "stats": self.stats,
        }

    def arrays(self) -> dict:
        """Every logged array by name (for np.savez)."""
        out = {"t_s": self.t_s}
        for key, value in vars(self).items():
            if isinstance(value, np.ndarray) and key != "t_s":
                out[key] = value
            elif isinstance(value, dict) and key != "stats":
                for kind, array in value.items():
                    out[f"{key}.{kind}"] = array
        out["joint_names"] = np.array(self.joint_names)
        out["name"] = np.array(self.name)
        return out

    @staticmethod
    def load(path) -> Run:
        """A run's logs back from its `logs.npz` (or the directory holding it), for one's own plots;
        `stats` come from the `summary.json` beside it when there is one. Read back as untrusted
        input (`kernel_drake.readback`): a file that is not what `arrays` wrote is a `ReadBackError`."""
        path = Path(path)
        npz = path / "logs.npz" if path.is_dir() else path
        arrays = read_npz(npz)
        fields, grouped = _run_fields(npz, arrays)
        summary = npz.with_name("summary.json")
        stats = read_json(summary, _check_summary)["stats"] if summary.exists() or summary.is_symlink() else {}
        name = str(arrays["name"]) if "name" in arrays else npz.parent.name
        return Run(
            name=name, joint_names=tuple(str(j) for j in arrays["joint_names"]), **fields, **grouped, stats=stats
        )


def _check_summary(summary) -> None:
    if not isinstance(summary, dict) or not isinstance(summary.get("stats", {}), dict):
        raise TypeError("not a run's summary (a mapping with the mapping stats)")
    summary.setdefault("stats", {})


def _run_fields(npz: Path, arrays: dict) -> tuple[dict, dict]:
    """The arrays of a logs.npz by `Run` field: plain ones, and the grouped ones (``group.kind``)."""
    known = {f.name: f for f in dataclasses.fields(Run)}
    needed = {
        n for n, f in known.items() if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    }
    fields, grouped = {}, {}
    for key, value in arrays.items():
        group = key.split(".", 1)[0]
        if group not in known or group == "stats" or ("." in key) != (known[group].type == "dict"):
            raise ReadBackError(npz, f"holds {key[:60]!r}, no array of a run's logs")
        if key not in ("joint_names", "name") and value.dtype.kind not in "biuf":
            raise ReadBackError(npz, f"{key[:60]} holds {value.dtype} values, not numbers")
        if "." in key:
            grouped.setdefault(group, {})[key.split(".", 1)[1]] = value
        elif key not in ("joint_names", "name"):
            fields[key] = value
    missing = sorted(needed - {"name"} - set(fields) - set(grouped) - ({"joint_names"} & set(arrays)))
    if missing:
        raise ReadBackError(npz, f"misses {', '.join(missing)[:200]}, not a run's logs")
    if arrays["t_s"].ndim != 1 or arrays["joint_names"].ndim != 1 or arrays["joint_names"].dtype.kind != "U":
        raise ReadBackError(npz, "t_s or joint_names is not a list, not a run's logs")
    return fields, grouped
