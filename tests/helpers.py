"""Shared by the tests: file locations, subspace projectors, the kernel checks."""

import contextlib
import os
import resource
from pathlib import Path

import numpy as np

from kernel_drake.sensibility import kernel_svd

KERNEL_TOL = 1e-10
ROOT = Path(__file__).resolve().parent.parent  # the checkout: tests run from any directory
DIAGRAMS = ROOT / "diagrams"
SCRIPTS = ROOT / "scripts"


def projector(basis):
    """Orthogonal projector on the span of an orthonormal basis (columns)."""
    return basis @ basis.T


def assert_kernel_of_system_3(s, q):
    """Every SF_0 column is in Ker A ∩ Ker L (≤ 1e-10) and the eigenvector route (AᵀA, LᵀL)
    spans the same subspace as the SVD of the stacked Jacobian."""
    for k in s.sf0.T:
        assert np.linalg.norm(s.A @ k) <= KERNEL_TOL, f"|A k| at q = {q}"
        assert np.linalg.norm(s.L @ k) <= KERNEL_TOL, f"|L k| at q = {q}"
    by_svd = kernel_svd(s.jacobian)
    assert by_svd.shape == s.sf0.shape
    assert np.linalg.norm(projector(by_svd) - projector(s.sf0)) <= 1e-8, f"routes differ at q = {q}"


MEMORY_BUDGET_BYTES = 2 * 1024**3


@contextlib.contextmanager
def memory_budget(extra_bytes: int = MEMORY_BUDGET_BYTES):
    """Within the block, this process may grow its address space by at most `extra_bytes`
    (RLIMIT_AS, soft limit; restored after): an input that makes us allocate more fails here with
    a MemoryError instead of swapping the machine."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as f:
        in_use = int(f.read().split()[0]) * resource.getpagesize()
    limit = in_use + extra_bytes if hard == resource.RLIM_INFINITY else min(hard, in_use + extra_bytes)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextlib.contextmanager
def working_directory(path):
    """Run the block in `path` (contextlib.chdir is Python 3.11+)."""
    previous = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(previous)
