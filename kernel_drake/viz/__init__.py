"""Figures (PNG) and standalone 3-D recordings (Meshcat HTML) drawn from a run's arrays."""
