"""Scenario -> Diagram -> Run: the scenario and its overrides, the diagram builder, the hardware
wiring, and a run's logs and summary."""
