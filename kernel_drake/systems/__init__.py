"""The Drake systems of the diagram: trajectory sources (kernel, pseudo-inverse, feed, force-aware),
the servo with corrections, the force sensor, pushes, the monitor, the watchdog and drilling resistance."""
