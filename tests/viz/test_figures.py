"""The figures, checked by what they draw: the paper's numbers as reference marks (Figs. 5, 6, 8,
11, 14), the q − q_d panel (Figs. 7, 13), the q1-q3 zoom (Figs. 3, 4), the applied push in the
sensor frame dashed beside the reading (Figs. 10, 12, 15), no push parts without a push, legends
off the data, any run's figure set, and the methods compared with distinct styles and overlaps named."""

from types import SimpleNamespace

import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.text import Text

from kernel_drake.experiments import paper, paper_figures
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.viz import method_plots, plots

from helpers import overlapping_texts

DURATION_S = 1.0


def short_run(name: str, *, push: bool = True):
    """The paper's experiment `name`, 1 s long, its push early (0.1-0.8 s), anchors every 0.4 s."""
    scenario = load_scenario(paper.scenario_path(name))
    scenario.duration_s = DURATION_S
    if scenario.kernel.period_s:
        scenario.kernel.period_s = 0.4
    for p in scenario.pushes:
        p.start_s, p.rise_s, p.hold_s, p.fall_s = 0.1, 0.1, 0.5, 0.1
    if not push:
        scenario.pushes = []
    return simulate(scenario)


@pytest.fixture(scope="module")
def runs():
    return {name: short_run(name) for name in paper.EXPERIMENTS}


@pytest.fixture(scope="module")
def paper_figs(runs):
    return paper_figures.figures(runs)


@pytest.fixture(scope="module")
def unpushed():
    return short_run("paper_push_left", push=False)


def marks(fig) -> list[float]:
    return [line.get_ydata()[0] for ax in fig.axes for line in ax.get_lines() if line.get_gid() == "mark"]


def panel(fig, ylabel_start: str):
    found = [ax for ax in fig.axes if ax.get_ylabel().startswith(ylabel_start)]
    assert len(found) == 1, [ax.get_ylabel() for ax in fig.axes]
    return found[0]


def texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def assert_png(path):
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 500, path.name
    assert image.std() > 0.05, f"{path.name} is blank"


def assert_legends_off_the_data(fig):
    """No point of any drawn line lies inside a legend, and no legend overlaps a data panel."""
    fig.draw_without_rendering()
    renderer = fig._get_renderer()
    legends = [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)]
    assert legends, "the figure has a legend"
    for legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in fig.axes:
            if not ax.axison:
                continue  # the empty cell that holds a legend
            assert not box.overlaps(ax.bbox), f"a legend overlaps the panel {ax.get_ylabel()!r}"
            for line in ax.get_lines():
                xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
                xy = xy[np.isfinite(xy).all(axis=1)]
                inside = (xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1)
                assert not inside.any(), f"a legend covers {line.get_label()!r}"


def test_the_reference_marks_carry_the_papers_numbers(paper_figs):
    assert sorted(marks(paper_figs["fig05_theoretical_orientation_error.png"])) == [0.0454, 0.1846]
    fig6 = marks(paper_figs["fig06_theoretical_position_error.png"])
    assert sorted(abs(v) for v in fig6) == [4.21, 4.43, 7.263]
    fig8 = paper_figs["fig08_orientation_frontal.png"]
    assert marks(fig8) == [pytest.approx(17.1)]  # mrad
    assert [line.get_gid() for line in panel(fig8, "deviation").get_lines()].count("mark") == 1
    assert marks(paper_figs["fig11_orientation_below.png"]) == [0.087]
    assert marks(paper_figs["fig14_orientation_left.png"]) == [pytest.approx(4.5)]
    for name, fig in paper_figs.items():
        for ax in fig.axes:  # every mark inside its panel's range: visible beside our data
            for line in ax.get_lines():
                if line.get_gid() == "mark":
                    low, high = ax.get_ylim()
                    assert low <= line.get_ydata()[0] <= high, name
    numbers = {n.paper for n in paper.PAPER_NUMBERS}
    assert {0.1846, 0.0454, 7.263, 4.43, 4.21, 0.0171} <= numbers, "the marks are PAPER_NUMBERS"


def test_fig9_states_the_papers_position_deviation_per_axis(paper_figs):
    titles = [ax.get_title(loc="left") for ax in paper_figs["fig09_tool_position_frontal.png"].axes]
    assert any("the paper's: 1-2 mm" in t for t in titles) and any("the paper's: about 4 mm" in t for t in titles)


def test_figs_7_and_13_have_a_q_minus_q_d_panel(paper_figs, runs):
    for file, name in (("fig07_measured_joints_frontal.png", "paper_frontal_push"),
                       ("fig13_measured_joints_below.png", "paper_push_below")):  # fmt: skip
        run, ax = runs[name], panel(paper_figs[file], "q − q_d")
        lines = [line for line in ax.get_lines() if line.get_gid() != "anchor"]
        assert len(lines) == 7
        for j, line in enumerate(lines):
            np.testing.assert_allclose(line.get_ydata(), run.tracking_error_rad[:, j] * 1e3)
        assert lines[6].get_linewidth() > lines[0].get_linewidth(), "q7 (and q5) drawn wide"
        assert lines[4].get_linewidth() > lines[0].get_linewidth()
    below = runs["paper_push_below"].tracking_error_rad
    assert np.abs(below[:, 6]).max() > 3 * np.abs(below[:, 4]).max(), "the push deflects q7, q5 does not follow"


def test_figs_3_and_4_zoom_q1_to_q3(paper_figs, runs):
    for file, name in (("fig03_desired_kernel_trajectories_1.png", "paper_single_kernel"),
                       ("fig04_desired_kernel_trajectories_3.png", "paper_three_kernels")):  # fmt: skip
        fig, q_d = paper_figs[file], runs[name].q_d_rad
        zoom = [ax for ax in fig.axes if ax.get_title().startswith("zoom")]
        assert len(zoom) == 1 and zoom[0].get_title() == "zoom: q1–q3 [mrad]"
        lines = [line for line in zoom[0].get_lines() if line.get_gid() != "anchor"]
        assert [line.get_label() for line in lines] == ["q1", "q2", "q3"]
        for j, line in enumerate(lines):
            np.testing.assert_allclose(line.get_ydata(), (q_d[:, j] - q_d[0, j]) * 1e3)
        assert not [ax for ax in fig.axes if ax.get_ylabel().startswith("q − q_d")], "no q − q_d: desired only"


@pytest.mark.parametrize("file,name", [("fig10_force_frontal.png", "paper_frontal_push"),
                                       ("fig12_force_below.png", "paper_push_below"),
                                       ("fig15_force_left.png", "paper_push_left")])  # fmt: skip
def test_sensor_figures_draw_the_applied_push_in_S_dashed_beside_the_reading(paper_figs, runs, file, name):
    fig, run = paper_figs[file], runs[name]
    for ylabel, columns in (("force", (3, 4, 5)), ("torque", (0, 1, 2))):
        ax = panel(fig, ylabel)
        applied = [line for line in ax.get_lines() if line.get_gid() == "applied"]
        reading = [line for line in ax.get_lines() if line.get_gid() not in ("applied", "anchor")]
        assert len(applied) == len(reading) == 3
        for line, c in zip(applied, columns):
            assert line.get_linestyle() == "--"
            np.testing.assert_allclose(line.get_ydata(), run.applied_wrench_S[:, c])
        for line, c in zip(reading, columns):
            np.testing.assert_allclose(line.get_ydata(), run.wrench_sensor[:, c])
    force = np.abs(run.applied_wrench_S[:, 3:]).max()
    assert force > 5.0 and np.abs(run.wrench_sensor[:, 3:] - run.applied_wrench_S[:, 3:]).max() < 0.05 * force
    assert any("turns with the wrist" in t for t in texts(fig))


def test_figures_without_a_push_have_no_push_parts(paper_figs, unpushed):
    for file in ("fig03", "fig04", "fig05", "fig06"):
        fig = next(f for name, f in paper_figs.items() if name.startswith(file))
        assert not [t for t in texts(fig) if "push" in t], file
    assert any("push (10 N, 0.1-0.8 s)" in t for t in texts(paper_figs["fig08_orientation_frontal.png"]))
    figs = plots.figures(unpushed)
    for fig in figs.values():
        assert not [a for a in fig.findobj() if a.get_gid() in ("applied", "push")]
        assert [t for t in texts(fig) if "push" in t] == [fig.get_suptitle()], "only the title's '(no push)'"
        assert fig.get_suptitle().endswith("(no push)")


def test_the_figure_set_of_any_run(tmp_path, runs, unpushed):
    pushed = runs["paper_push_left"]
    for run, title in ((pushed, None), (unpushed, "my run")):
        paths = plots.figure_set(run, tmp_path / (title or run.name), title=title)
        assert [p.name for p in paths] == list(plots.FILES)
        for path in paths:
            assert_png(path)
    figs = plots.figures(pushed)
    for fig in figs.values():
        assert fig.get_suptitle().startswith("paper_push_left — ") and "Fig." not in fig.get_suptitle()
        assert not [t for t in texts(fig) if t.startswith("Simulated:")], "no paper footnote"
    assert any(line.get_gid() == "push" for line in figs["orientation.png"].findobj()), "|push| area"
    panel(figs["joints.png"], "q − q_d")
    panel(figs["orientation.png"], "deviation")
    tool = figs["tool_position.png"]
    np.testing.assert_allclose(
        panel(tool, "y").get_lines()[0].get_ydata(), pushed.position_error_m["measured"][:, 1] * 1e3
    )
    assert len([a for a in figs["sensor_wrench.png"].findobj() if a.get_gid() == "applied"]) == 6


def test_legends_do_not_cover_data(paper_figs, runs, unpushed):
    for fig in [*paper_figs.values(), *plots.figures(unpushed).values()]:
        assert_legends_off_the_data(fig)


def differences(fig) -> list:
    return [line for ax in fig.axes for line in ax.get_lines() if line.get_gid() == "difference"]


def test_each_overlay_of_measured_on_theoretical_has_a_difference_panel(paper_figs, runs):
    frontal, below = runs["paper_frontal_push"], runs["paper_push_below"]
    for fig, run in ((paper_figs["fig09_tool_position_frontal.png"], frontal),
                     (plots.figures(below)["tool_position.png"], below)):  # fmt: skip
        ax = panel(fig, "measured − theoretical")
        difference = run.deviation()[1]
        assert np.abs(difference).max() < 1e-3, "micrometres: the panel is in µm"
        assert ax.get_ylabel() == "measured − theoretical [µm]"
        lines = differences(fig)
        assert len(lines) == 3 and all(line.axes is ax for line in lines)
        for i, line in enumerate(lines):
            np.testing.assert_allclose(line.get_ydata(), difference[:, i] * 1e6)
        low, high = ax.get_ylim()
        assert high - low < 5 * 1e6 * np.ptp(difference), "the panel is scaled to the difference"
    for file, run in (("fig08_orientation_frontal.png", frontal), ("fig11_orientation_below.png", below)):
        (line,) = differences(paper_figs[file])
        floor = line.get_ydata().min()  # a log-scale panel draws zero at a floor
        np.testing.assert_allclose(line.get_ydata(), np.maximum(run.deviation()[0] * 1e3, floor))
    assert len(differences(paper_figs["fig07_measured_joints_frontal.png"])) == 7, "q − q_d"


def time_panels(fig) -> list:
    return [ax for ax in fig.axes if ax.axison and ax.get_label() != "twin" and ax.get_xlabel() != "depth"]


def test_the_push_window_is_shaded_on_every_time_plot(paper_figs, runs, unpushed):
    run = runs["paper_frontal_push"]
    start, end = plots.push_window(run)
    assert (start, end) == pytest.approx((0.1, 0.8), abs=2e-3)
    pushed_figs = [fig for name, fig in paper_figs.items() if not name.startswith(("fig03", "fig04", "fig05", "fig06"))]
    for fig in [*pushed_figs, *plots.figures(run).values()]:
        for ax in time_panels(fig):
            has_area = any(a.get_gid() == "push" for a in ax.figure.findobj()) and ax.get_ylabel().startswith("dev")
            bands = [p for p in ax.patches if p.get_gid() == "push_window"]
            assert has_area or len(bands) == 1, (fig.get_suptitle(), ax.get_ylabel())
        assert "push window" in texts(fig) or any(t.startswith("|push|") for t in texts(fig))
    for fig in plots.figures(unpushed).values():
        assert not [a for a in fig.findobj() if a.get_gid() == "push_window"]


def test_a_goal_outside_the_data_does_not_set_the_scale():
    fig = Figure()
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0], [0.0, 0.003])  # a 3 µm plunge, in mm
    far = plots.goal_line(ax, 2.0, "goal: plunge ≤ 2 mm")
    assert ax.get_ylim()[1] < 0.01 and far.get_gid() == "goal" and "2 mm" in far.get_text()
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0], [0.0, 3.0])
    near = plots.goal_line(ax, 2.0, "goal")
    assert near.get_ydata()[0] == 2.0 and ax.get_ylim()[1] < 3.5


def test_no_two_texts_of_a_figure_overlap(paper_figs, runs, unpushed):
    figs = {**paper_figs, **{f"run {k}": f for k, f in plots.figures(runs["paper_frontal_push"]).items()}}
    figs.update({f"unpushed {k}": f for k, f in plots.figures(unpushed).items()})
    methods = ["paper_a", "paper_b", "online_a", "online_b", "online_c", "online_d", "pseudoinverse_a", "hold_still"]
    figs["methods"] = method_plots.methods_figure("frontal", fake_runs(methods), methods)
    left = runs["paper_push_left"]
    figs["online"] = method_plots.online_stability_figure({"periodic": [(5, left), (50, left)], "online": [(5, left)]})
    figs["singular"] = method_plots.singular_push_figure(
        left, name="paper_push_left", kernel={"status": "held", "held_from_s": 0.5}, min_singular_value=0.01,
        v_limit_rad_per_s=np.full(7, 3.0),
    )  # fmt: skip
    crowded = {name: pairs for name, fig in figs.items() if (pairs := overlapping_texts(fig))}
    assert not crowded, crowded


def fake_runs(methods, push="frontal"):
    t = np.linspace(0.0, 3.0, 301)
    runs = {}
    for i, method in enumerate(methods):
        error = 1e-5 * (1 + i) * (1 + np.sin(3 * t + i) ** 2)
        runs[(method, push)] = SimpleNamespace(t_s=t, orientation_error_rad={"measured": error})
    same = runs[("online_b", push)].orientation_error_rad["measured"]
    runs[("online_c", push)].orientation_error_rad["measured"] = same * 1.02  # coincides
    return runs


def test_the_methods_plot_gives_every_method_its_own_style_and_names_overlaps(tmp_path):
    methods = ["paper_a", "paper_b", "online_a", "online_b", "online_c", "online_d", "pseudoinverse_a", "hold_still"]
    runs = fake_runs(methods)
    fig = method_plots.methods_figure("frontal", runs, methods)
    lines = {line.get_label().split()[0]: line for ax in fig.axes for line in ax.get_lines()}
    assert set(lines) == set(methods)
    styles = {m: (line.get_color(), line.get_linestyle(), line.get_marker()) for m, line in lines.items()}
    assert len(set(styles.values())) == len(methods), "no two methods look alike"
    assert styles["online_a"][0] == styles["online_d"][0] != styles["paper_a"][0], "one colour per family"
    assert len({styles[m][1] for m in ("online_a", "online_b", "online_c", "online_d")}) == 4, "a style per variant"
    overlapping = sorted(m for m, line in lines.items() if "[overlap A]" in line.get_label())
    assert overlapping == ["online_b", "online_c"]
    assert all(len(ax.get_lines()) <= method_plots.MAX_LINES_PER_PANEL for ax in fig.axes)
    assert_legends_off_the_data(fig)
    assert_png(method_plots.methods_orientation(tmp_path / "orientation_frontal.png", "frontal", runs, methods))


def test_plots_documents_every_figure_function():
    modules = {"figure_set": plots, "methods_orientation": method_plots, "online_stability": method_plots,
               "singular_push": method_plots}  # fmt: skip
    names = ("joints_figure", "orientation_figure", "position_error_figure", "tool_position_figure", "sensor_figure",
             "figure_set", "methods_orientation", "online_stability", "singular_push", "save")  # fmt: skip
    for name in names:
        assert callable(getattr(modules.get(name, plots), name)), name
        assert f"`{name}(" in plots.__doc__ or f"`{name}`" in plots.__doc__, name
