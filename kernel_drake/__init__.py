"""kernel_drake: null-space ("kernel") trajectories that hold a redundant arm's tool pose while
it is pushed, as a Drake systems diagram (Vassileva, Boiadjiev et al., "Force Compensating
Trajectories for Redundant Robots: Experimental Results")."""

__version__ = "0.1.0"
