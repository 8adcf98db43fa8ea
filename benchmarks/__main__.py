"""Benchmark the full diagram against an all-C++ Drake diagram doing the same physical job, in one run.

Writes benchmark.json and benchmark.md into --out (default out/benchmark/):

1. every paper scenario (kernel_drake.experiments.paper.EXPERIMENTS): build time, median simulation wall and
   CPU time (one warm-up, then 5 timed runs interleaved with the references'; 2 with --quick),
   real-time factor, integrator steps and derivative evaluations, and the Python calls per
   simulated second of each of our Python systems (counted with cProfile in a separate, untimed
   run; the two monitors split by instance);
2. beside each, a reference diagram of Drake C++ systems (benchmarks.reference): the same plant,
   PidController (kp = Ī·ω², kd = Ī·2ζω from ServoGains.from_rule) + InverseDynamics gravity
   compensation summed by an Adder, a ZeroOrderHold at the servo period on the torque, tracking our
   run's logged x_desired from a TrajectorySource (first-order hold), same integrator, same start;
   the push comes from our Python PushSource (Drake has no C++ time-varying spatial-force source),
   so the reference is also timed without the push (pure C++), a third time with a C++
   ZeroOrderHold sampling the plant's reaction forces at the sensor period (the physics a force
   sensor needs, without Python) and a fourth time with our Python ForceSensorModel in it (the
   least a diagram keeping that sensor costs); ours / reference per scenario; and, for two
   scenarios, where our wall time goes, by entry point (benchmarks.profiling);
3. the cost of one kernel update from Python (Jacobian + 6×6 solve), the Jacobian alone, one
   re-anchoring's direction (LinearKernelLaw.direction: + σ_min and the checks) and the
   SVD/eigen-based sensibility() for contrast, in µs over random configurations;
4. the end-to-end wall time of `python -m kernel_drake reproduce --out <tmp>` (a subprocess);
5. how the cost grows with the re-anchoring rate (frontal push; period 1, 0.1, 0.01, 0.001 s;
   planned and measured anchors) and with the number of joints n (procedural serial arms of 7, 8,
   9, 12 joints from kernel_drake.robot.serial_arm: kernel update µs and a 1 s scenario), with fits;
6. accuracy beside speed: the frontal push under our default integrator, explicit Euler and RK3
   (fixed 1 ms) against RK5 at accuracy 1e-10;
7. studies (kernel_drake.studies.spec): a 40-point study on 2 Dask workers against the same points run
   one after another (scaling efficiency), and the per-point overhead of the study machinery;
8. a study point against a bare simulate() of its scenario, and the goals (benchmarks.goals:
   ours within 2.5x the reference, Python calls per simulated second, the study point), first in the report;
9. arrangements measured and not kept (benchmarks.levers): the push held per servo sample, a discrete
   plant (SAP, TAMSI), eq. (7) solved exactly per sample;
10. an ideal and a realistic-hardware run side by side (benchmarks.hardware);
11. a 5 s contact scenario against a 5 s paper push scenario (benchmarks.contact).

--quick takes 2 timed runs instead of 5, one instead of 3 in the scaling runs and fewer random
configurations (about 10 minutes with --no-reproduce on two cores shared with other work, the
studies on Dask the longest section); the full run takes longer. Nothing else should run on the
machine meanwhile: timings are wall times (benchmark.md gives the load).
The measurements are benchmarks.benchmark, the report benchmarks.report.
"""

import sys
from pathlib import Path

from benchmarks import benchmark
from benchmarks import report as benchmark_report
from kernel_drake.apps.cli import ArgumentParser, add_out_argument, add_quick_argument, run_guarded
from kernel_drake.outputs import OutputDirectory, write_file, write_json
from kernel_drake.robot.arm import quiet_continuous_joint_limits

QUICK = "2 timed runs instead of 5 and fewer samples: about 10 minutes on two cores"  # docs/performance.md: 10.5


def main(argv=None, prog: str = "python -m benchmarks") -> int:
    parser = ArgumentParser(prog=prog, description=__doc__)
    add_quick_argument(parser, what=QUICK)
    add_out_argument(parser, "out/benchmark")
    parser.add_argument(
        "--profile-only",
        action="store_true",
        help="only the per-system profile (benchmarks.system_profile) of PROFILED, into system_profile.md/.json",
    )
    parser.add_argument("--no-reproduce", action="store_true", help="skip timing python -m kernel_drake reproduce")
    args = parser.parse_args(argv)

    def body() -> int:
        if args.profile_only:
            return _profile_only(args)
        with quiet_continuous_joint_limits():  # Drake warns at every timed simulator's first step
            result = benchmark.run(quick=args.quick, reproduce=not args.no_reproduce)
        text = benchmark_report.markdown(result)
        json_path, md_path = benchmark_report.write(result, args.out, text)
        print(f"\n{text}\nwrote {json_path} and {md_path} in {result['meta']['wall_s']:.0f} s")
        return 0

    return run_guarded(prog, body)


def _profile_only(args) -> int:
    """Write the per-system profile of the profiled scenarios into --out."""
    with quiet_continuous_joint_limits():
        profiles = benchmark.bench_system_profiles(reps=2 if args.quick else 3, log=print)
    text = benchmark_report.system_profile_section(profiles) + "\n"
    out = Path(args.out)
    with OutputDirectory(out) as staging:
        write_json(staging / "system_profile.json", profiles)
        write_file(staging / "system_profile.md", lambda p: p.write_text(text))
    print(f"\n{text}\nwrote {out / 'system_profile.json'} and {out / 'system_profile.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
