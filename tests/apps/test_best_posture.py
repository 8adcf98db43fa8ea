"""Pre-positioning: `kernel-drake best-posture` and `arm.start_at: best_for_force`."""

import numpy as np
import pytest

from kernel_drake.apps import best_posture
from kernel_drake.kinematics import capacity
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario

from helpers import DIAGRAMS

EIGHT = DIAGRAMS / "arm8_frontal_push.yaml"
UP_N = [0.0, 0.0, 100.0]


def test_the_command_prints_the_best_posture_and_its_limit_against_q0s(capsys):
    assert best_posture.main([str(EIGHT), "--force", *map(str, UP_N)]) == 0
    out = capsys.readouterr().out
    assert "static limit 106.9 N" in out and "× q0's" in out and "best_for_force" in out, out


@pytest.mark.parametrize("args, words", [(["--force", "0", "0", "0"], "--force"), (["--force", "1", "2"], "--force"),
                                         (["--force", "0", "0", "1", "--margin", "0.5"], "--margin")])  # fmt: skip
def test_bad_arguments_exit_2_with_one_line(capsys, args, words):
    try:
        code = best_posture.main([str(EIGHT), *args])
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "\n" not in err, err


def test_a_scenario_starts_at_the_best_posture_for_its_force():
    plain = load_scenario(EIGHT)
    best = load_scenario(EIGHT, overrides=("arm.start_at=best_for_force", f"arm.start_force_N={UP_N}"))
    _, at_q0 = build_diagram(plain)
    _, moved = build_diagram(best)
    arm, d = moved.arm, np.array(UP_N) / 100.0
    assert np.allclose(at_q0.q0, plain.arm.q0_rad) and not np.allclose(moved.q0, at_q0.q0)
    assert np.allclose(moved.X_ref.GetAsMatrix4(), at_q0.X_ref.GetAsMatrix4(), atol=1e-6), "the same tool pose"
    before, after = (capacity.static_limit_N(arm, q, d, [0.1, 0.0, 0.0]) for q in (at_q0.q0, moved.q0))
    assert after > 2.0 * before, (before, after)


@pytest.mark.parametrize("arm, words", [
    ("{start_at: best_for_force}", "arm.start_force_N"),
    ("{start_at: best_for_force, start_force_N: [0, 0, 0]}", "arm.start_force_N: best_for_force needs a nonzero"),
    ("{start_force_N: [0, 0, 1]}", "arm.start_force_N: only with arm.start_at"),
    ("{start_at: sideways}", "arm.start_at"),
])  # fmt: skip
def test_hostile_start_fields_are_one_line_errors(arm, words):
    with pytest.raises(ScenarioError) as error:
        build_diagram(loads_scenario(f"duration_s: 0.1\narm: {arm}\n", source="bad.yaml"))
    message = str(error.value)
    assert message.startswith("bad.yaml: ") and words in message and "\n" not in message, message
