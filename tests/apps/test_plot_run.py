"""`kernel-drake plot RUN_DIR`: a run's figures drawn again from its saved logs are the figures the
run drew (pixel for pixel); a folder without logs, or with a logs.npz that is not a run's, is one
line, exit 2, nothing written. (The reproduction's figures: tests/experiments/test_reproduce.py.)"""

import matplotlib.image
import numpy as np
import pytest

from kernel_drake.apps import plot_run, run_scenario

from helpers import DIAGRAMS


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot") / "run"
    run_scenario.run(scenario_path=DIAGRAMS / "paper_frontal_push.yaml", out_dir=out, plots_=True,
                     overrides=["duration_s=0.8"])  # fmt: skip
    return out


def test_the_figures_from_the_saved_logs_are_those_the_run_drew(run_folder, capsys):
    assert plot_run.main([str(run_folder)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {run_folder / 'plots'}/ (4 figures)"
    drawn = sorted(p.name for p in (run_folder / "figures").glob("*.png"))
    assert drawn == sorted(p.name for p in (run_folder / "plots").glob("*.png")) and len(drawn) == 4
    for name in drawn:
        np.testing.assert_array_equal(matplotlib.image.imread(run_folder / "plots" / name),
                                      matplotlib.image.imread(run_folder / "figures" / name), err_msg=name)  # fmt: skip


@pytest.mark.parametrize("case", ["no folder", "no logs", "not a run's logs"])
def test_a_folder_that_holds_no_run_is_one_line_and_nothing_is_written(tmp_path, capsys, case):
    folder = tmp_path / "run"
    if case != "no folder":
        folder.mkdir()
    if case == "not a run's logs":
        np.savez(folder / "logs.npz", q_rad=np.zeros((3, 7)))
    assert plot_run.main([str(folder)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith(f"plot_run: {folder}"), err
    assert not (folder / "plots").exists()
