"""Drake expressions as systems: `memoryless(u, outputs)`, y = f(u[, t]) in C++, no Python per call."""

from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.primitives import SymbolicVectorSystem


def memoryless(u, outputs, *, time=None) -> SymbolicVectorSystem:
    """y = outputs(u, t) as a Drake SymbolicVectorSystem (C++, evaluated when its output is read),
    for the input variables `u`, the expressions `outputs` of them and, if given, of the `time`
    variable. One dummy continuous state of zero derivative: Drake asks every leaf of a continuous
    diagram for derivatives, and a SymbolicVectorSystem without dynamics refuses."""
    dummy = MakeVectorVariable(1, "unused")
    extra = {} if time is None else {"time": time}
    return SymbolicVectorSystem(state=dummy, input=u, dynamics=[0.0 * dummy[0]], output=list(outputs), **extra)
