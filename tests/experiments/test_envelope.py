"""The force envelope: the "held" criterion (stop.criterion: held) in real runs — a push beyond the
static limit stops on saturation at that limit, a source stopping short of a joint limit stops the
run, the criterion fills only what the scenario leaves at its defaults —, the bisection's steps, a
tiny envelope run through the script (Dask, 2 workers), its report's sentences, its figures (the
held-force map of the differences from holding still, the polar slices' labels clear of the markers)
and hostile arguments of the script."""

import json
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from kernel_drake.apps import force_envelope
from kernel_drake.experiments import envelope, envelope_report
from kernel_drake.experiments.envelope import Bisection
from kernel_drake.kinematics import capacity
from kernel_drake.kinematics.pose import angle_between, angle_between_one
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.pushes import push_magnitude_N
from kernel_drake.systems.watchdog import CRITERIA, StopConfig
from kernel_drake.viz.plots import DPI

from helpers import DIAGRAMS, overlapping_texts, run_script

BASE = DIAGRAMS / "paper_frontal_push.yaml"
RAMP = ["duration_s=0.8", "pushes[0].start_s=0.1", "pushes[0].rise_s=0.6", "pushes[0].hold_s=0.1",
        "pushes[0].fall_s=0.0", "stop.criterion=held", "servo.force_feedforward=last_link"]  # fmt: skip


def test_a_push_beyond_the_static_limit_stops_on_saturation_at_that_limit():
    scenario = load_scenario(BASE, overrides=[*RAMP, "kernel.rate_rad_per_s=[0.0]"])
    arm = load_arm(**scenario.arm.model_arguments())
    q0 = np.asarray(scenario.arm.q0_rad)
    static = capacity.static_limit_N(arm, q0, [-1.0, 0.0, 0.0], scenario.pushes[0].point_m)
    scenario.pushes[0].peak_N = 1.3 * static
    run = simulate(scenario)
    stop = run.summary()["stats"]["stopped_early"]
    assert stop and stop["criterion"] == "saturation", stop
    force = push_magnitude_N(scenario.pushes[0], stop["at_s"])
    assert force == pytest.approx(static, rel=0.05), f"stopped at {force:.2f} N, static limit {static:.2f} N"
    # below the limit the same ramp is held, the tool within the criterion throughout
    scenario.pushes[0].peak_N = 0.9 * static
    summary = simulate(scenario).summary()
    assert summary["stats"]["stopped_early"] is None, summary["stats"]["stopped_early"]
    assert summary["deviation"]["orientation_rad"]["max"] <= CRITERIA["held"]["max_deviation_rad"]


def test_a_source_that_stops_short_of_a_joint_limit_ends_a_held_run():
    scenario = load_scenario(BASE)
    arm = load_arm(**scenario.arm.model_arguments())
    # q7 starts 0.05 rad under its upper limit and moves up at the calibrated rate: 0.02 rad to the margin
    q0 = [*scenario.arm.q0_rad[:6], float(arm.q_upper_rad[6] - 0.05)]
    overrides = ["duration_s=0.5", "pushes=[]", "kernel.period_s=0.0", "kernel.limit_margin_rad=0.03",
                 f"arm.q0_rad={q0}"]  # fmt: skip
    held = simulate(load_scenario(BASE, overrides=[*overrides, "stop.criterion=held"]))
    stop = held.summary()["stats"]["stopped_early"]
    assert stop and stop["criterion"] == "source_hold", stop
    assert stop["at_s"] == pytest.approx(0.02 / scenario.kernel.rate_rad_per_s[0], abs=0.01)
    free = simulate(load_scenario(BASE, overrides=overrides)).summary()
    assert free["stats"]["stopped_early"] is None and "joint position limit" in free["kernel"]["status"]


def test_the_named_criterion_fills_only_what_the_scenario_leaves_at_its_defaults():
    assert StopConfig().resolved() == StopConfig(), "off by default"
    resolved = StopConfig(criterion="held", max_deviation_rad=0.01).resolved()
    assert resolved.max_deviation_rad == 0.01
    assert (resolved.max_deviation_m, resolved.max_saturation_s, resolved.source_holds) == (0.002, 0.01, True)


def test_the_scalar_angle_is_the_arrays_angle():
    rng = np.random.default_rng(1)
    for _ in range(200):
        a, b = rng.normal(size=(2, 4))
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        if rng.random() < 0.5:
            b = a + 1e-4 * rng.normal(size=4)
            b /= np.linalg.norm(b)
        assert angle_between_one(a, b) == pytest.approx(float(angle_between(a, b)), abs=1e-12)


def _failed(peak, failure, onset=None):
    return {"peak_N": peak, "held": False, "criterion": "saturation", "reason": "r", "failure_N": failure,
            "onset_N": failure if onset is None else onset}  # fmt: skip


def _held(peak):
    return {"peak_N": peak, "held": True, "criterion": "", "reason": "", "failure_N": np.inf, "onset_N": np.inf}


def test_bisection_brackets_from_the_static_prediction_and_the_onset_force():
    search = Bisection(static_N=80.0, lead_N=0.3)
    assert search.next_peak_N() == pytest.approx(100.0)  # 1.25 × static
    search.trials.append(_failed(100.0, 81.0, onset=79.5))  # saturated from 79.5 N, stopped at 81 N
    assert search.bracket_N() == [0.0, 81.0], "the failure force bounds the bracket"
    step = envelope.GUIDE * 0.002
    under = (79.5 - 0.3) * (1 - step)
    assert search.next_peak_N() == pytest.approx(under), "just under the estimate: the onset less the servo's lead"
    search.trials.append(_held(under))
    above = under * (1 + 2 * step)
    assert search.next_peak_N() == pytest.approx(above), "just over it: a failure there closes the bracket"
    search.trials.append(_held(above))
    assert search.next_peak_N() == pytest.approx(above * (1 + 2 * step)), "held: it creeps up toward the onset"
    search.trials.append(_failed(above * (1 + 2 * step), above * (1 + 2 * step)))
    assert search.converged(0.002, 0.05) and search.held_N == pytest.approx(above)
    assert search.stop_reason().startswith("saturation")
    deviation = Bisection(static_N=80.0, trials=[_failed(100.0, 79.0)])  # a deviation: onset = failure
    deviation.trials.append(_held(deviation.next_peak_N()))
    assert deviation.converged(0.002, 0.05), "two trials"
    rising = Bisection(static_N=10.0)
    rising.trials.append(_held(12.5))
    assert rising.next_peak_N() == pytest.approx(25.0), "nothing failed yet: the peak doubles"
    assert rising.stop_reason().startswith("held at every peak")
    fixed_time = Bisection(static_N=80.0, ramp_bound=False, trials=[_failed(100.0, 81.0), _held(0.97 * 81.0)])
    assert fixed_time.next_peak_N() == pytest.approx(0.5 * (0.97 * 81.0 + 100.0)), "ramps in a fixed time: peaks only"


def test_an_onset_that_misleads_falls_back_to_the_descent_and_the_bisection():
    search = Bisection(static_N=80.0, trials=[_failed(100.0, 81.0, onset=79.5)])
    first = search.next_peak_N()
    search.trials.append(_failed(first, 60.0, onset=59.0))  # the limit fell during the trial: below the onset
    assert search.next_peak_N() == pytest.approx(min(59.0 * (1 - envelope.GUIDE * 0.002), 0.996 * 60.0))
    search.trials.append(_held(50.0))
    assert search.next_peak_N() == pytest.approx(0.5 * (50.0 + 60.0)), "no more guesses: the midpoint"


@pytest.mark.parametrize("first_factor", [0.5, 0.9, 1.0, 1.25, 3.0])
def test_the_bisection_ends_on_a_bracket_of_0_2_percent_whatever_the_first_trial(first_factor, monkeypatch):
    # A quasi-static ramp against a limit of 93.7 N: a trial holds up to it and fails at it.
    monkeypatch.setattr(envelope, "FIRST_FACTOR", first_factor)
    for ramp_bound in (True, False) if first_factor <= 1.25 else (True,):
        search, limit_N = Bisection(static_N=90.0, ramp_bound=ramp_bound), 93.7
        while not search.converged(0.002, 0.05) and len(search.trials) < 30:
            peak = search.next_peak_N()
            held = peak <= limit_N
            search.trials.append({"peak_N": peak, "held": held, "criterion": "" if held else "saturation",
                                  "reason": "", "failure_N": np.inf if held else limit_N})  # fmt: skip
        lo, hi = search.bracket_N()
        assert lo <= limit_N <= hi and hi - lo <= 0.002 * lo, (first_factor, ramp_bound, search.trials)
        assert len(search.trials) <= 14, (first_factor, ramp_bound, len(search.trials))


def test_a_moving_methods_search_starts_at_what_it_can_reach():
    rows = envelope.searches([_case()], ["hold_still", "force_aware", "planned"], [("x", [-1.0, 0.0, 0.0])])
    first = {r.method: r.bisection.next_peak_N() for r in rows}
    assert first == {"hold_still": pytest.approx(1.25 * 100.0), "force_aware": pytest.approx(1.05 * 110.0),
                     "planned": pytest.approx(1.05 * 140.0)}  # fmt: skip


def _case():
    static = SimpleNamespace(at_q0_N=[100.0], climb_N=[110.0], best_N=[140.0])
    return SimpleNamespace(name="7", independent=[6], static=static)


def test_every_trial_of_a_search_rises_at_one_rate():
    from kernel_drake.experiments.envelope import METHODS, Settings

    settings = Settings()
    assert settings.moving_ramp_s == 3.0 and settings.ramp_s == 0.6
    for method, m in METHODS.items():
        (row,) = envelope.searches([_case()], [method], [("x", [-1.0, 0.0, 0.0])])
        rates = set()
        for peak in (50.0, 100.0, 137.5):
            fields = dict(o.split("=", 1) for o in row.trial(peak, settings))
            rise = float(fields["pushes[0].rise_s"])
            assert float(fields["duration_s"]) == pytest.approx(0.1 + rise + 0.1), (method, fields)
            rates.add(round(peak / rise, 9))
        assert rates == {round(100.0 / (3.0 if m.moves else 0.6), 9)}, (method, rates)
    same = Settings(moving_ramp_s=None)
    assert all(same.ramp_for(method) == 0.6 for method in METHODS)


@pytest.mark.slow
def test_a_tiny_envelope_run(tmp_path):
    out = tmp_path / "envelope"
    args = ["--arm", "7", "--directions", "0", "--methods", "hold_still", "--steps", "3", "--workers", "2"]
    result = run_script("force_envelope", *args, "--out", out, timeout=300)
    assert result.returncode == 0, result.stderr
    rows = json.loads((out / "envelope.json").read_text())["rows"]
    assert [r["direction_label"] for r in rows] == ["frontal", "below", "left"]
    for r in rows:
        assert set(r) >= {"arm", "method", "direction", "static_q0_N", "static_climb_N", "static_best_N", "held_N",
                          "stop_reason"}  # fmt: skip
        assert r["static_q0_N"] <= r["static_climb_N"] <= r["static_best_N"], r
        assert r["held_N"] == pytest.approx(r["static_q0_N"], rel=0.10), r
        assert r["static_best_N"] >= r["static_q0_N"] and r["stop_reason"].startswith("saturation"), r
    text = (out / "envelope.md").read_text()
    assert "| 7 | hold_still | 3 |" in text and "in 100% of 3 directions" in text, text
    assert "## Static limits per arm" in text and "static climb N (median)" in text, text
    assert {p.name for p in (out / "figures").glob("*.png")} == {"held_map_7.png", "polar_7.png"}
    trials = json.loads((out / "envelope.json").read_text())["timing"]["trials"]
    # every search's trials after its first continue a saved context of its first (one push history)
    continued = sum(t["continued_from_s"] > 0.0 for r in rows for t in r["trials"])
    assert continued == trials - 3 and all(r["trials"][0]["continued_from_s"] == 0.0 for r in rows), rows
    words = f"{trials} trials ran, {continued} of them continued from a saved context of their search"
    assert f"{words} in " in text and "on disk" not in text and "None" not in text, text
    assert "searches: 3/3 searches (100 %)" in result.stdout and f"3 searches: {words}\n" in result.stdout
    last = result.stdout.rstrip().splitlines()[-1]
    assert last.startswith(f"3 searches, {words} in "), last
    assert last.endswith(f"; wrote {out}/ (envelope.json, envelope.md, figures/: held_map_7.png, polar_7.png)"), last
    again = run_script("force_envelope", *args, "--out", out, timeout=300)  # every trial is on disk
    reread = json.loads((out / "envelope.json").read_text())["rows"]
    assert [[{**t, "continued_from_s": None} for t in r["trials"]] for r in rows] == [r["trials"] for r in reread]
    assert [{**r, "trials": None} for r in rows] == [{**r, "trials": None} for r in reread]
    assert f"{trials} trials, all reused from disk in " in (out / "envelope.md").read_text()
    assert f"3 searches: {trials} trials, all reused from disk\n" in again.stdout


@pytest.mark.parametrize(
    "args, words",
    [
        (["--directions", "-1"], "--directions"),
        (["--directions", "many"], "--directions"),
        (["--directions", "1001"], "--directions"),
        (["--steps", "0"], "--steps"),
        (["--methods", "teleport"], "--methods"),
        (["--methods", ","], "--methods"),
        (["--ramp", "-1"], "--ramp"),
        (["--ramp", "nan"], "--ramp"),
        (["--moving-ramp", "0"], "--moving-ramp"),
        (["--arm", "9"], "--arm 9"),
        (["--set", "kernel.anchor=sideways"], "kernel.anchor"),
        (["--set", "stop.criterion=gripped"], "stop.criterion"),
        (["--set", "stop.max_saturation_s=-1"], "stop.max_saturation_s"),
        (["--set", "nonsense"], "--set"),
    ],
)
def test_hostile_arguments_exit_2_with_one_line(tmp_path, capsys, args, words):
    code = _main(["--quick", "--out", str(tmp_path / "out"), *args])
    stderr = capsys.readouterr().err
    assert code == 2, (code, stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in stderr, stderr
    assert not (tmp_path / "out").exists(), "nothing written for bad input"


def test_an_output_that_is_not_ours_exits_4(tmp_path, capsys):
    (tmp_path / "taken").write_text("someone's file")
    code = _main(["--quick", "--out", str(tmp_path / "taken")])
    stderr = capsys.readouterr().err
    assert code == 4 and len(stderr.strip().splitlines()) == 1, stderr
    assert (tmp_path / "taken").read_text() == "someone's file"


def _main(argv) -> int:
    """The script's main in this process (no cluster starts for these inputs: they fail before)."""
    try:
        return force_envelope.main(argv)
    except SystemExit as exit_:  # argparse's errors
        return exit_.code


FIGURE_METHODS = ("hold_still", "force_aware", "pseudoinverse")


def figure_rows(labelled, arm="7") -> list[dict]:
    """Envelope rows of three methods in the `labelled` directions: holding still holds 60 + 10 i N in
    direction i, the force-aware law 0.4 N more in the even directions, the pseudo-inverse 1.5 N less."""
    rows = []
    for method, change in zip(FIGURE_METHODS, (lambda i: 0.0, lambda i: 0.4 * (i % 2 == 0), lambda i: -1.5)):
        for i, (label, vector) in enumerate(labelled):
            rows.append({"arm": arm, "method": method, "direction_label": label, "direction": vector,
                         "static_q0_N": 60.0 + 10.0 * i, "held_N": 60.0 + 10.0 * i + change(i)})  # fmt: skip
    return rows


def test_the_held_map_shows_holding_still_and_each_methods_difference_from_it():
    labelled = envelope.directions(9)
    fig = envelope_report.held_map(figure_rows(labelled), "7")
    maps = [ax for ax in fig.axes if ax.name == "mollweide"]
    assert len(maps) == 3 and fig.get_size_inches()[1] * DPI < 1000, "one map per method, compact"
    held = 60.0 + 10.0 * np.arange(len(labelled))
    np.testing.assert_allclose(maps[0].collections[0].get_array(), held)
    expected = {1: 0.4 * (np.arange(len(labelled)) % 2 == 0), 2: np.full(len(labelled), -1.5)}
    for i, difference in expected.items():
        points = maps[i].collections[0]
        np.testing.assert_allclose(points.get_array(), difference, atol=1e-12)
        assert points.get_cmap().name == "RdBu" and points.norm.vmin == -points.norm.vmax == -1.5, "centred on 0"
    assert maps[1].get_title() == "force-aware − holding still: median +0.2 N\n(from +0 to +0.4 N)"
    assert "from -1.5 to -1.5 N" in maps[2].get_title()
    labels = {ax.get_ylabel() for ax in fig.axes if ax.name != "mollweide"}
    assert labels == {"held push force (N)", "held force − holding still's (N)"}, labels
    assert not overlapping_texts(fig)


def test_the_polar_slices_tick_labels_clear_the_markers():
    labelled = envelope.directions(9)
    case = envelope.ArmCase.load("7", BASE, [v for _, v in labelled])
    fig = envelope_report.polar_slices(figure_rows(labelled), case, list(FIGURE_METHODS), samples=36)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    for ax in (a for a in fig.axes if a.name == "polar"):
        marks = np.concatenate([ax.transData.transform(c.get_offsets()) for c in ax.collections])
        assert len(marks), "held markers in every plane"
        for tick in ax.yaxis.get_major_ticks():
            if tick.label1.get_visible() and tick.label1.get_text():
                box = tick.label1.get_window_extent(renderer).expanded(1.2, 1.2)
                assert not box.count_contains(marks), (ax.get_title(), tick.label1.get_text())
    assert not overlapping_texts(fig)
    assert envelope_report.quiet_angle_deg(np.radians([0.0, 90.0, 180.0])) == 270.0
