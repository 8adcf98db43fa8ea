"""Which pushes can the arm hold? The force-compensation envelope: per push direction, the static
prediction (torques g(q) − J_pᵀF within the effort limits, at q0 and at the best posture along
the self-motion manifold) and the largest peak push the simulated arm holds (`stop.criterion:
held`), found by bisection on pushes[0].peak_N on the study engine (Dask), for several methods of
generating the self-motion, on the 7- and the 8-joint arm.

Writes into --out (default out/envelope/): envelope.json (`rows`: arm, method, direction,
static_q0_N, static_climb_N, static_best_N, held_N, stop_reason, the trials), envelope.md (the
numbers and the goals), figures/ (equal-area maps of the held force per method, polar slices in the paper's three
push planes with the static prediction) and points/ (every trial, reused by a rerun). --out is written
as a whole (staged beside it and swapped in at the end, the previous trials carried over; absent,
empty or one this command wrote), so an interrupted search leaves the previous outputs as they were. --quick:
9 directions on the sphere plus the paper's three. Each search bisects until its bracket is
--resolution (0.2 %) of its held peak wide (or 0.05 N), at most --steps trials.

Every trial runs the arm's scenario file (7: diagrams/paper_frontal_push.yaml, 8:
diagrams/arm8_frontal_push.yaml, or FILE) with the envelope's overrides: the push a ramp along the
direction, `stop.criterion: held`, `servo.force_feedforward: last_link` (the push's torque on the
last joint fed forward too; with the paper's sensor_frame the last joint deflects by the servo's
stiffness and the criterion fails well below the torque limit), then each --set PATH=VALUE.
Bad input exits 2 with one line, an output that cannot be written 4.
"""

import argparse
import os
import time
from pathlib import Path

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    add_quick_argument,
    add_set_argument,
    check_cluster_arguments,
    count,
    json_result,
    positive_seconds,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.experiments.envelope_methods import METHODS, Settings
from kernel_drake.outputs import MARKER, OutputDirectory, write_file, write_json
from kernel_drake.sim.scenario import ScenarioError, loads_scenario

envelope = lazy("kernel_drake.experiments.envelope")
envelope_report = lazy("kernel_drake.experiments.envelope_report")
builder = lazy("kernel_drake.sim.builder")
runner = lazy("kernel_drake.studies.runner")
store_ = lazy("kernel_drake.studies.store")
recording = lazy("kernel_drake.viz.recording")

ARMS = {"7": DIAGRAMS_DIR / "paper_frontal_push.yaml", "8": DIAGRAMS_DIR / "arm8_frontal_push.yaml"}
BASE_OVERRIDES = ("servo.force_feedforward=last_link",)
MAX_DIRECTIONS = 1000
RECORDED = "force_aware"  # the method whose best hold is recorded (HTML)
KEPT = ("points",)  # the trials, carried over into the next run's outputs
QUICK_DIRECTIONS = 9  # + the paper's three


def fraction(text: str) -> float:
    """The argparse type of `--resolution`: a number in (0, 0.5)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a fraction, got {text[:40]!r}") from None
    if not 0 < value < 0.5:
        raise argparse.ArgumentTypeError(f"must be in (0, 0.5), got {text[:40]!r}")
    return value


def method_list(text: str) -> list[str]:
    """The argparse type of `--methods`: a comma list of envelope methods, without repeats; a bad or empty list is an
    argument error."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    known = list(METHODS)
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"{text[:60]!r}: methods are a comma list of {', '.join(known)}")
    return list(dict.fromkeys(names))


def arm_path(name: str) -> tuple[str, Path]:
    """(label, scenario file) of --arm 7, 8 or a scenario FILE."""
    if name in ARMS:
        return name, ARMS[name]
    path = Path(name)
    if not path.is_file():
        raise ScenarioError(f"--arm {name[:80]}: neither 7, 8 nor a scenario file")
    return path.stem, path


def main(argv=None, prog: str = "force_envelope") -> int:
    """The `kernel-drake force-envelope` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    add_out_argument(parser, "out/envelope")
    parser.add_argument("--arm", action="append", help="7, 8 or a scenario FILE (repeatable; default 7 and 8)")
    parser.add_argument("--directions", type=count(0, MAX_DIRECTIONS, "directions"),
                        help="directions spread on the sphere, besides the paper's three (default 100)")  # fmt: skip
    parser.add_argument("--methods", type=method_list, help="comma list (default: all available)")
    parser.add_argument("--steps", type=count(1, 30, "steps"), default=Settings.steps,
                        help=f"at most this many trials per direction (default {Settings.steps})")  # fmt: skip
    parser.add_argument("--resolution", type=fraction, default=Settings.resolution,
                        help="a search stops on a bracket of at most this fraction of its held peak (default "
                             f"{Settings.resolution:g}) or {Settings.floor_N:g} N")  # fmt: skip
    parser.add_argument("--ramp", type=positive_seconds, default=Settings.ramp_s,
                        help="the time the push takes to reach the static limit at q0; every trial of a search "
                             f"rises at that rate to its peak (s, default {Settings.ramp_s:g})")  # fmt: skip
    parser.add_argument("--moving-ramp", type=positive_seconds, default=Settings.moving_ramp_s,
                        help="the same for the methods whose posture moves with the push (s, default "
                             f"{Settings.moving_ramp_s:g}; the same as --ramp for the same ramp as the others)")  # fmt: skip
    add_set_argument(parser, scope="of every trial's scenario, after the envelope's own")
    add_cluster_arguments(parser)
    add_quick_argument(parser, what=f"{QUICK_DIRECTIONS} + 3 directions (both arms unless --arm)")
    add_json_argument(parser, what="envelope.json's content; the progress goes to stderr")
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    arms = args.arm or ["7", "8"]
    n = args.directions if args.directions is not None else (QUICK_DIRECTIONS if args.quick else 100)
    settings = Settings(ramp_s=args.ramp, steps=args.steps, moving_ramp_s=args.moving_ramp,
                                 resolution=args.resolution)  # fmt: skip
    methods = args.methods or list(METHODS)

    def body() -> int:
        json_result(args.json, lambda: run(out=Path(args.out), arms=arms, directions=n, methods=methods,
                    settings=settings, extra=(*BASE_OVERRIDES, *args.set), workers=args.workers,
                    scheduler=args.scheduler))  # fmt: skip
        return 0

    return run_guarded(prog, body)


def record_best(rows, settings, extra, path) -> dict:
    """Record the force-aware law's trial at its held peak in the direction where that peak is the
    largest multiple of the start posture's static limit; returns what was recorded."""
    mine = [r for r in rows if r.method == RECORDED and r.bisection.held_N > 0]
    if not mine:
        return {"file": None, "why": "the force-aware law held no push"}
    best = max(mine, key=lambda r: r.bisection.held_N / max(r.case.static.at_q0_N[r.index], 1e-9))
    overrides = best.trial(best.bisection.held_N, settings, extra)
    scenario = loads_scenario(best.case.text, source=best.case.path, overrides=overrides)
    run_ = builder.run_built(scenario, *builder.build_diagram(scenario))
    recording.write_recording(path, run_, scenario, recording.quiet_meshcat())
    static = float(best.case.static.at_q0_N[best.index])
    return {"file": f"figures/{path.name}", "arm": best.case.name, "direction_label": best.label,
            "direction": best.vector, "peak_N": best.bisection.held_N, "static_q0_N": static,
            "ratio_to_static_q0": best.bisection.held_N / static if static else None,
            "stopped_early": run_.summary()["stats"]["stopped_early"]}  # fmt: skip


def run(*, out: Path, arms, directions: int, methods, settings, extra=BASE_OVERRIDES, workers=None, scheduler=None,
        log=print) -> dict:  # fmt: skip
    """The envelope (module docstring); returns envelope.json's content."""
    target = OutputDirectory(out, carry=KEPT).check()  # absent, empty or ours, never a file or a link
    labelled = envelope.directions(directions)
    vectors = [v for _, v in labelled]
    cases = [envelope.ArmCase.load(label, path, vectors) for label, path in map(arm_path, arms)]
    rows = envelope.searches(cases, methods, labelled, settings)
    envelope.check_trials(rows, settings, extra)
    load_start, start = os.getloadavg(), time.perf_counter()
    with (
        runner.cluster_client(workers=workers, scheduler=scheduler, dashboard_address=None) as client,
        target as staging,
    ):
        store = store_.StudyStore(staging).open()
        ran, reused, continued = envelope.run_searches(client, store, rows, settings, extra=extra, log=log)
        n_workers = len(client.scheduler_info()["workers"])
        timing = {"wall_s": time.perf_counter() - start, "trials": sum(len(r.bisection.trials) for r in rows), "ran": ran, "reused": reused, "continued": continued, "workers": n_workers,
                  "cpus": os.cpu_count(), "load_start": [round(x, 2) for x in load_start],
                  "load_end": [round(x, 2) for x in os.getloadavg()]}  # fmt: skip
        records = [envelope.row_record(r) for r in rows]
        data = {"rows": records, "methods": {m: METHODS[m].description for m in methods},
                "arms": {c.name: c.path for c in cases}, "settings": vars(settings) | {"overrides": list(extra)},
                "timing": timing}  # fmt: skip
        (staging / "figures").mkdir()
        envelope_report.write_figures(records, cases, methods, staging / "figures")
        if RECORDED in methods:
            data["recording"] = record_best(rows, settings, extra, staging / "figures" / f"{RECORDED}_hold.html")
        write_json(staging / "envelope.json", data)
        text = envelope_report.markdown(records, methods=methods, timing=timing, settings=data["settings"],
                                        recording=data.get("recording"))  # fmt: skip
        write_file(staging / "envelope.md", lambda p: p.write_text(text))
        figures = sorted(p.name for p in (staging / "figures").iterdir() if p.name != MARKER)
    log(f"{len(records)} searches, {envelope_report.trials_sentence(timing['trials'], ran, reused, continued)}"
        f" in {timing['wall_s']:.0f} s; "
        f"wrote {out}/ (envelope.json, envelope.md, figures/: {', '.join(figures)})")  # fmt: skip
    return data
