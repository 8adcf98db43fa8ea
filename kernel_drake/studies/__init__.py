"""Studies: a base scenario swept over axes, its points, their store and the Dask runner."""
