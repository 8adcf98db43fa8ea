"""Several signals logged by one Drake logger: a Multiplexer of their ports into one `LogVectorOutput`.

Every logger of a diagram is one more leaf system with a periodic publish event, which every
integrator step asks for its next event time and every time or state change notifies; the signals
a run logs at the same period share one logger instead. `SignalLogger` is one signal's view of it,
with the methods of Drake's logger that a run's code uses (`FindLog`, `FindMutableLog`), and its
log (`SignalLog`) the rows of that signal: the same sample times and values as a logger of its own.
"""

from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, Multiplexer


class SignalLog:
    """One signal's rows of a shared `VectorLog`: `sample_times()` (s), `data()` (its rows, one
    column per sample), `num_samples()`, and `Clear()` (which clears the shared log)."""

    def __init__(self, log, rows: slice):
        self._log, self._rows = log, rows

    def sample_times(self):
        """The sample times (s), shared by every signal of the logger."""
        return self._log.sample_times()

    def data(self):
        """This signal's values, one column per sample (a copy of its rows of the shared log)."""
        return self._log.data()[self._rows]

    def num_samples(self) -> int:
        """The number of samples logged."""
        return self._log.num_samples()

    def Clear(self) -> None:
        """Clear the shared log (every signal of the logger)."""
        self._log.Clear()


class SignalLogger:
    """One signal of a shared logger (`log_together`): `FindLog(context)` and `FindMutableLog(context)`
    give its `SignalLog` in a root context, as Drake's `VectorLogSink` gives its log."""

    def __init__(self, sink, rows: slice):
        self.sink, self._rows = sink, rows

    def FindLog(self, root_context) -> SignalLog:
        """This signal's log in `root_context`."""
        return SignalLog(self.sink.FindLog(root_context), self._rows)

    def FindMutableLog(self, root_context) -> SignalLog:
        """This signal's mutable log in `root_context`."""
        return SignalLog(self.sink.FindMutableLog(root_context), self._rows)


def log_together(builder: DiagramBuilder, ports: dict[str, OutputPort], *, period_s: float, name: str) -> dict:
    """The output `ports` (by signal name) logged every `period_s` by one logger named `name` (its
    Multiplexer `name + ".signals"`); returns a `SignalLogger` per signal name."""
    sizes = [port.size() for port in ports.values()]
    signals = builder.AddNamedSystem(f"{name}.signals", Multiplexer(sizes))
    for i, port in enumerate(ports.values()):
        builder.Connect(port, signals.get_input_port(i))
    sink = LogVectorOutput(signals.get_output_port(), builder, publish_period=period_s)
    sink.set_name(name)
    loggers, start = {}, 0
    for signal, size in zip(ports, sizes):
        loggers[signal] = SignalLogger(sink, slice(start, start + size))
        start += size
    return loggers
