"""Shared by the tests: file locations, subspace projectors, the kernel checks."""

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
