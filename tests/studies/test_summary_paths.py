"""The summary paths an evaluation declares are the paths its summary has, so a study file's
metrics can be checked before any point runs: a real run's `Run.summary()`, a real start
prediction and a real contact task's row (a study point over a `task:` field), each held to its
evaluation's patterns both ways; a misspelt metric is refused with the closest paths."""

import numpy as np
import pytest

from kernel_drake import load_scenario, simulate
from kernel_drake.experiments.contact import CONTACT
from kernel_drake.experiments.study_evaluations import PLANNED_ERRORS, STUDY_EVALUATIONS
from kernel_drake.sim.overrides import parse_path
from kernel_drake.studies.evaluations import SIMULATE, Evaluation, _matches, path_problem
from kernel_drake.studies.points import expand, metric, run_point
from kernel_drake.studies.spec import StudyError, load_study

from helpers import DIAGRAMS


def leaf_paths(node, prefix=()) -> list[tuple]:
    """Every path to a leaf of a summary (a list of numbers is one leaf, reached by index)."""
    if isinstance(node, dict):
        return [p for key, value in node.items() for p in leaf_paths(value, (*prefix, key))]
    if isinstance(node, list) and node and not isinstance(node[0], dict | list):
        return [(*prefix, 0)]
    return [prefix]


def assert_declared_both_ways(summary: dict, evaluation: Evaluation):
    leaves = leaf_paths(summary)
    undeclared = [p for p in leaves if not any(_matches(list(p), pattern) for pattern in evaluation.summary_paths)]
    assert undeclared == [], "summary paths the evaluation does not declare"
    unused = [pattern for pattern in evaluation.summary_paths if not any(_matches(list(p), pattern) for p in leaves)]
    assert unused == [], "declared paths no summary has"


def test_a_runs_summary_has_exactly_the_declared_paths():
    scenario = load_scenario(DIAGRAMS / "paper_frontal_push.yaml")
    scenario.duration_s = 0.3
    summary = simulate(scenario).summary()
    assert_declared_both_ways(summary, SIMULATE)
    for headline in SIMULATE.headline_metrics:
        assert path_problem(SIMULATE, parse_path(headline), headline) is None


def test_a_start_predictions_summary_has_exactly_the_declared_paths():
    scenario = load_scenario(DIAGRAMS / "paper_single_kernel.yaml")
    summary, arrays = PLANNED_ERRORS.function(scenario)
    assert arrays is None and np.isfinite(summary["predicted"]["orientation_error_3_trajectories_rad"])
    assert_declared_both_ways(summary, PLANNED_ERRORS)


def test_a_study_point_over_a_task_field_evaluates_the_contact_row(tmp_path):
    study = tmp_path / "press.yaml"
    study.write_text(f"name: press\nbase: {DIAGRAMS / 'contact_press.yaml'}\nevaluate: contact\n"
                     "axes: [{field: 'task.phases[0].force_N', values: [15.0]}]\nmetrics: [row.ss_error_pct]\n")  # fmt: skip
    (point,) = expand(load_study(study, STUDY_EVALUATIONS), STUDY_EVALUATIONS)
    result = run_point(point.task)["record"]
    assert result["status"] == "ok", result["reason"]
    assert_declared_both_ways(result["summary"], CONTACT)
    assert 0 <= metric(result["summary"], "row.ss_error_pct") < 1.0  # the press holds 15 N, then 40 N
    with pytest.raises(StudyError, match=r"metrics\[0\]: 'row.ss_eror_pct' is not in the summary of evaluate: contact"):
        study.write_text(study.read_text().replace("row.ss_error_pct", "row.ss_eror_pct"))
        load_study(study, STUDY_EVALUATIONS)


@pytest.mark.parametrize("path", ["torque_Nm.peak_abs[3]", "torque_Nm.peak_abs", "kernel.desired_joint_travel_rad.joint7",
                                  "stats.stopped_early.reason", "measured.position_error_mm.max_abs_xyz[2]"])  # fmt: skip
def test_paths_into_lists_and_named_groups_are_summary_paths(path):
    assert path_problem(SIMULATE, parse_path(path), path) is None


@pytest.mark.parametrize(("path", "closest"), [("tracking_eror_rad.rms", "tracking_error_rad.rms"),
                                               ("deviation.orientation_rad.mx", "deviation.orientation_rad.max"),
                                               ("torque_Nm.saturated[0]", None), ("stats", None)])  # fmt: skip
def test_a_path_no_summary_has_is_refused_with_the_closest(path, closest):
    problem = path_problem(SIMULATE, parse_path(path), path)
    assert problem is not None and problem.startswith(repr(path))
    assert (closest is None) or repr(closest) in problem


def test_a_study_with_a_misspelt_metric_is_one_error_naming_the_field(tmp_path):
    study = tmp_path / "tiny.yaml"
    study.write_text(f"name: tiny\nbase: {DIAGRAMS / 'paper_frontal_push.yaml'}\n"
                     "axes: [{field: kernel.anchor, values: [planned]}]\nmetrics: [deviation.orientaton_rad.max]\n")  # fmt: skip
    with pytest.raises(StudyError) as error:
        load_study(study)
    assert str(error.value).startswith(f"{study}: metrics[0]: 'deviation.orientaton_rad.max' is not in the summary")
    assert "did you mean 'deviation.orientation_rad.max'" in str(error.value)
