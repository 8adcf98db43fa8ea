"""What stops a run early (the `kernel-drake` commands then exit 3, with the run's outputs up to that moment).

Checked at every integrator step by a `Simulator` monitor (`Watchdog`), in this order:

1. the state blew up: non-finite, or an entry beyond `BLOW_UP_LIMIT` (rad, rad/s);
2. a joint left its position range by more than `stop.joint_range_margin_rad` (a continuous
   MultibodyPlant does not enforce joint limits, so a push the servo cannot hold carries the arm
   past them) — on by default;
3. a joint moved faster than `stop.velocity_limit_factor` × its velocity limit — on by default;
4. the measured tool pose left the tolerance the scenario states: orientation error above
   `stop.max_orientation_error_rad` or position error above `stop.max_position_error_m`, against
   the start pose, or its deviation from the theoretical pose (q_d through the model) above
   `stop.max_deviation_rad` / `stop.max_deviation_m` (0: no tolerance, the default; the
   "held" criterion of a force envelope);
5. a joint's torque stayed saturated (at its effort limit) longer than `stop.max_saturation_s`
   (0: never stops, the default);
6. with `stop.source_holds`, the trajectory source held its self-motion or stopped short of a
   joint limit (its anchor's status is not "moving": `kernel_drake.kinematics.kernel_law.HoldReason`);
7. the run took longer than `stop.max_wall_time_s` of wall time.

At each step, 1-3 are one comparison of the whole continuous state against per-entry bounds (the
nearest doubles inside the blow-up limit, the joint ranges and velocity limits on a continuous
plant's q and v); the checks themselves, which say which one failed, run only when it fails. Of
4-6 only those the configuration turns on run.

**Named criteria** (`stop.criterion`): ``held``, the force envelope's (`kernel_drake.experiments.envelope`):
the tool held its pose under the push — deviation from the theoretical pose ≤ 5 mrad and ≤ 2 mm,
no torque saturation longer than 10 ms, no hold or limit stop of the source (`CRITERIA`). A named
criterion fills in each of its fields the scenario leaves at its default (0, false); a field the
scenario sets keeps its value. `StopConfig.resolved()` is what the run checks.

The first met ends the run (`EventStatus.ReachedTermination`) with one line saying what, when and
why; `Watchdog.stop` holds it ({"at_s", "began_s", "reason", "criterion"}: `began_s` is when the
condition that ended the run began, the start of the saturation's stretch, else `at_s`).
"""

import time

import numpy as np
from pydrake.systems.framework import EventStatus

from kernel_drake.kinematics.kernel_law import Anchor, HoldReason
from kernel_drake.kinematics.pose import angle_between_one
from kernel_drake.systems.stop_config import BLOW_UP_LIMIT, StopConfig
from kernel_drake.systems.stop_config import CRITERIA as CRITERIA
from kernel_drake.systems.stop_config import HELD_DEVIATION_M as HELD_DEVIATION_M
from kernel_drake.systems.stop_config import HELD_DEVIATION_RAD as HELD_DEVIATION_RAD
from kernel_drake.systems.stop_config import HELD_SATURATION_S as HELD_SATURATION_S
from kernel_drake.systems.stop_config import MAX_WALL_TIME_S as MAX_WALL_TIME_S

_SUCCEEDED = EventStatus.Succeeded()  # what a step that meets no criterion returns (the simulator copies it)


def _continuous_leaves(system) -> list:
    """The leaf systems of `system` that have continuous states, in the order of its continuous
    state vector (a diagram's is its subsystems' in turn)."""
    if system.num_continuous_states() == 0:
        return []
    if not hasattr(system, "GetSystems"):
        return [system]
    return [leaf for child in system.GetSystems() for leaf in _continuous_leaves(child)]


def _state_offset(diagram, plant) -> int:
    """Where the plant's [q, v] starts in the diagram's continuous state (subsystems in order)."""
    offset = 0
    for system in diagram.GetSystems():
        if system is plant:
            return offset
        offset += system.num_continuous_states()
    raise ValueError("the plant is not in the diagram")


class Watchdog:
    """The simulator monitor of the module docstring, for a diagram built by `build_diagram`; one
    per simulator (it keeps views of the first root context it watches: `_bind`)."""

    def __init__(self, diagram, handles, config: StopConfig):
        config = config.resolved()
        self._diagram, self._config = diagram, config
        arm = handles.arm
        self._arm, self._n, self._names = arm, arm.n, arm.joint_names
        self._discrete = arm.plant.time_step() > 0
        self._q = 0 if self._discrete else _state_offset(diagram, arm.plant)
        margin = config.joint_range_margin_rad
        self._lower, self._upper = arm.q_lower_rad - margin, arm.q_upper_rad + margin
        self._v_max = config.velocity_limit_factor * arm.v_limit_rad_per_s
        self._X_ref = handles.X_ref
        self._pose = config.max_orientation_error_rad > 0 or config.max_position_error_m > 0
        self._monitor = handles.monitors["measured"]
        self._theoretical = handles.monitors["theoretical"]
        self._deviation = config.max_deviation_rad > 0 or config.max_deviation_m > 0
        self._servo, self._source = handles.servo, handles.source
        self._saturated_since = None  # when the current stretch of saturation began (s)
        self._deadline = np.inf
        self.stop: dict = {}
        self._low, self._high = self._state_bounds(diagram.num_continuous_states())
        self._leaves = _continuous_leaves(diagram)
        self._root, self._views = None, None  # the watched root context and views of its leaves' states
        wanted = (self._pose, self._deviation, config.max_saturation_s > 0, config.source_holds)
        checks = (self._tool, self._deviated, self._saturation, self._source_held)
        self._checks = [check for check, on in zip(checks, wanted) if on]

    def _state_bounds(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """Per entry of the diagram's continuous state, the closed interval [low, high] within which
        checks 1-3 all pass: |x| < BLOW_UP_LIMIT (the nearest doubles inside it) and, for the plant's
        q and v on a continuous plant, the joint ranges and velocity limits that are on; one
        comparison of the whole state per step, the checks themselves only when it fails."""
        low, high = np.full(size, np.nextafter(-BLOW_UP_LIMIT, 0.0)), np.full(size, np.nextafter(BLOW_UP_LIMIT, 0.0))
        if self._discrete:  # the plant's state is not in the continuous state: checks 2-3 run at each step
            return low, high
        q, v = slice(self._q, self._q + self._n), slice(self._q + self._n, self._q + 2 * self._n)
        if self._config.joint_ranges:
            low[q], high[q] = np.maximum(low[q], self._lower), np.minimum(high[q], self._upper)
        if self._config.velocity_limits:
            low[v], high[v] = np.maximum(low[v], -self._v_max), np.minimum(high[v], self._v_max)
        return low, high

    def memory(self) -> float | None:
        """What the watchdog carries from step to step (when the current stretch of saturation
        began, s; None: none), for `recall` when a run continues from a saved context."""
        return self._saturated_since

    def recall(self, memory: float | None) -> None:
        """Continue from a saved context whose run's watchdog had `memory` (`memory()`), not stopped."""
        self._saturated_since, self.stop = memory, {}

    def start(self) -> None:
        """Start the wall-time budget (call just before the simulation advances)."""
        self._deadline = time.perf_counter() + self._config.max_wall_time_s

    def _bind(self, root_context) -> None:
        """Keep `root_context` and numpy views of its leaves' continuous states (their storage is
        written in place while a simulator runs), so each step reads the state without pybind calls;
        None where a leaf's state is not one `BasicVector` (the whole state is then copied each step)."""
        vectors = [leaf.GetMyContextFromRoot(root_context).get_continuous_state_vector() for leaf in self._leaves]
        self._root = root_context
        basic = vectors and all(hasattr(v, "get_value") for v in vectors)
        self._views = [v.get_value() for v in vectors] if basic else None

    def _state(self, root_context) -> np.ndarray:
        """The whole continuous state of `root_context` (a copy)."""
        if root_context is not self._root:
            self._bind(root_context)
        if self._views is None:
            return root_context.get_continuous_state_vector().CopyToVector()
        return np.concatenate(self._views)

    def __call__(self, root_context):
        x = self._state(root_context)
        within = np.logical_and.reduce((self._low <= x) & (x <= self._high))  # checks 1-3 pass (NaN fails)
        if not within or self._discrete:
            reason = self._blown_up(x) or self._limits(self._plant_state(root_context, x))
        else:
            reason = None
        for check in self._checks:  # 4-6, those the configuration turns on
            reason = reason or check(root_context)
        reason = reason or self._wall_time()
        if reason is None:
            return _SUCCEEDED
        criterion, text = reason
        t = root_context.get_time()
        began = self._saturated_since if criterion == "saturation" else t
        self.stop = {"at_s": t, "began_s": began, "criterion": criterion, "reason": f"at t = {t:.4g} s {text}"}
        return EventStatus.ReachedTermination(self._diagram, self.stop["reason"])

    def _blown_up(self, x):
        # At every step: ufunc reductions (ndarray.all/max are Python-level wrappers); NaN fails `<`.
        if np.logical_and.reduce(np.abs(x) < BLOW_UP_LIMIT):
            return None
        what = "a non-finite state" if not np.isfinite(x).all() else f"a state entry of {np.abs(x).max():.3g}"
        return "blew_up", (f"the simulation blew up ({what}): the closed loop is unstable for these gains, "
                           "pushes and integrator step")  # fmt: skip

    def _plant_state(self, root_context, x):
        """The arm's [q, v]: from the continuous state `x`, or a discrete plant's own state."""
        if self._discrete:
            plant = self._arm.plant
            return plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(root_context), self._arm.model_instance)
        return x[self._q : self._q + 2 * self._n]

    def _limits(self, x):
        n, c = self._n, self._config
        q, v = x[:n], x[n : 2 * n]
        if c.joint_ranges and np.logical_or.reduce((q < self._lower) | (q > self._upper)):
            j = int(np.argmax(np.maximum(self._lower - q, q - self._upper)))
            return "joint_range", (f"{self._names[j]} left its position range ({q[j]:.4g} rad, range "
                                   f"[{self._arm.q_lower_rad[j]:.4g}, {self._arm.q_upper_rad[j]:.4g}]): the arm was "
                                   "pushed beyond what it can hold")  # fmt: skip
        if c.velocity_limits and np.logical_or.reduce(np.abs(v) > self._v_max):
            j = int(np.argmax(np.abs(v) / self._v_max))
            return "velocity_limit", (f"{self._names[j]} moved at {abs(v[j]):.4g} rad/s, above "
                                      f"{c.velocity_limit_factor:g} × its velocity limit "
                                      f"{self._arm.v_limit_rad_per_s[j]:.4g} rad/s")  # fmt: skip
        return None

    def _tool(self, root_context):
        if not self._pose:
            return None
        error = self._monitor.GetOutputPort("pose_error").Eval(self._monitor.GetMyContextFromRoot(root_context))
        c = self._config
        if c.max_orientation_error_rad and error[0] > c.max_orientation_error_rad:
            return "orientation_tolerance", (f"the tool's orientation error reached {error[0]:.4g} rad, beyond "
                                             f"stop.max_orientation_error_rad = {c.max_orientation_error_rad:g}")  # fmt: skip
        distance = float(np.linalg.norm(error[5:8]))
        if c.max_position_error_m and distance > c.max_position_error_m:
            return "position_tolerance", (f"the tool's position error reached {distance:.4g} m, beyond "
                                          f"stop.max_position_error_m = {c.max_position_error_m:g}")  # fmt: skip
        return None

    def _deviated(self, root_context):
        """The measured tool pose against the theoretical one (the deviation of the paper's figures)."""
        if not self._deviation:
            return None
        m, t = (monitor.GetOutputPort("pose_error").Eval(monitor.GetMyContextFromRoot(root_context))
                for monitor in (self._monitor, self._theoretical))  # fmt: skip
        c = self._config
        angle = angle_between_one(t[1:5], m[1:5])
        if c.max_deviation_rad and angle > c.max_deviation_rad:
            return "orientation_deviation", (f"the tool's orientation deviated {angle:.4g} rad from the theoretical "
                                             f"one, beyond stop.max_deviation_rad = {c.max_deviation_rad:g}")  # fmt: skip
        distance = float(np.linalg.norm(m[5:8] - t[5:8]))
        if c.max_deviation_m and distance > c.max_deviation_m:
            return "position_deviation", (f"the tool point deviated {distance:.4g} m from the theoretical one, "
                                          f"beyond stop.max_deviation_m = {c.max_deviation_m:g}")  # fmt: skip
        return None

    def _saturation(self, root_context):
        """A joint's torque saturated for longer than stop.max_saturation_s (this stretch of saturation)."""
        limit = self._config.max_saturation_s
        if not limit:
            return None
        saturated = self._servo.GetOutputPort("saturated").Eval(self._servo.GetMyContextFromRoot(root_context))
        t = root_context.get_time()
        if not saturated.any():
            self._saturated_since = None
            return None
        if self._saturated_since is None:
            self._saturated_since = t
        if t - self._saturated_since <= limit:
            return None
        names = ", ".join(name for name, s in zip(self._names, saturated) if s)
        return "saturation", (f"the torque of {names} stayed at its effort limit for {t - self._saturated_since:.4g} s, "
                              f"beyond stop.max_saturation_s = {limit:g}")  # fmt: skip

    def _source_held(self, root_context):
        """With stop.source_holds: the trajectory source held its self-motion or stopped at a limit."""
        if not self._config.source_holds:
            return None
        packed = self._source.GetOutputPort("anchor").Eval(self._source.GetMyContextFromRoot(root_context))
        status = Anchor.packed_status_at(packed, self._n, root_context.get_time())
        if status == HoldReason.MOVING:
            return None
        return "source_hold", f"the trajectory source {status.text} (stop.source_holds)"

    def _wall_time(self):
        if time.perf_counter() <= self._deadline:
            return None
        return (
            "wall_time",
            f"the run exceeded its wall-time budget stop.max_wall_time_s = {self._config.max_wall_time_s:g} s",
        )
