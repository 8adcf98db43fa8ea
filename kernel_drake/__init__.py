"""kernel_drake: null-space ("kernel") trajectories that hold a redundant arm's tool pose while
it is pushed, as a Drake systems diagram (Vassileva, Boiadjiev et al., "Force Compensating
Trajectories for Redundant Robots: Experimental Results").

The public Python API is named here (`__all__`); each name lives in its wing and is imported
when first used, so `import kernel_drake` stays light (pydrake loads with the first diagram)::

    from kernel_drake import load_scenario, simulate

    run = simulate(load_scenario("diagrams/paper_frontal_push.yaml"))
    print(run.summary()["measured"]["orientation_error_rad"]["max"])

The wings, each importing only those below it: `kinematics` (the paper's math), `robot` (an arm
from its model file), `systems` (the Drake systems), `viz` (figures, recordings), `sim`
(Scenario -> Diagram -> Run), `studies` (sweeps on Dask), `experiments`, `apps` (the
`kernel-drake` command).
"""

import importlib

__version__ = "0.1.0"

# name -> the module that defines it
_EXPORTS = {
    "Scenario": "kernel_drake.sim.scenario",
    "ScenarioError": "kernel_drake.config",
    "InputError": "kernel_drake.config",
    "load_scenario": "kernel_drake.sim.scenario",
    "loads_scenario": "kernel_drake.sim.scenario",
    "build_diagram": "kernel_drake.sim.builder",
    "make_simulator": "kernel_drake.sim.builder",
    "run_built": "kernel_drake.sim.builder",
    "simulate": "kernel_drake.sim.builder",
    "Parts": "kernel_drake.sim.builder",
    "Run": "kernel_drake.sim.results",
    "Arm": "kernel_drake.robot.arm",
    "load_arm": "kernel_drake.robot.arm",
    "sensibility": "kernel_drake.kinematics.sensibility",
    "load_study": "kernel_drake.studies.spec",
    "run_study": "kernel_drake.studies.runner",
}
__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    """The public names of `__all__`, imported from their module on first use."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kernel_drake' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
