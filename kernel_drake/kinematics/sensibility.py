"""Sensibility kinematics of the paper's section 2 and eq. (3).

For a configuration q (rad) of an n-joint arm:

* ``A`` (3×n, m/rad): the position homomorphism τ_p, δR = A δq (eq. 1): the Jacobian of the
  tool point's position in the world frame W.
* ``L`` (3×n, rad/rad): the orientation homomorphism τ_r, δθ = L δq (eq. 2): the tool's
  angular-velocity Jacobian, expressed in W.
* The eigen-decompositions of AᵀA and LᵀL (eigenvalues ascending, orthonormal eigenvectors):
  the eigenvectors with non-zero eigenvalue are the pre-images of the sensibility directions;
  the image of an ε-ball of joint deviations is the sensibility ellipsoid with semi-axes ε√λ.
* The four fibrations, as orthonormal column bases (see `Sensibility` for the definitions).
* The kernel direction of system (3) for chosen independent joints (the paper's "linear law
  on q7"), and a continuity rule so that a re-anchored trajectory never flips.

Rank tolerance: a singular value σ of A (of L, of the stacked 6×n Jacobian) counts as zero when
σ ≤ rtol·σ_max of that matrix; for the Gram matrices that is λ ≤ rtol²·λ_max. The default
rtol = 1e-6 is well above the ~1e-8 floor that ``eigh`` of a Gram matrix resolves and well
below the smallest singular value of any configuration the paper's experiments visit (≳ 0.05).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from pydrake.multibody.tree import JacobianWrtVariable
from scipy.linalg.lapack import dgesdd, dgesv

from kernel_drake.config import InputError

DEFAULT_RTOL = 1e-6
HADAMARD_RTOL = 1e-10


class SingularConfigurationError(InputError):
    """The kernel of system (3) is not of dimension n − 6 (or the chosen joints cannot drive it)."""


@dataclass(frozen=True)
class GramEigen:
    """Eigen-decomposition of a Gram matrix MᵀM (M = A or L): values ascending, vectors as columns."""

    values: np.ndarray
    vectors: np.ndarray
    rank: int

    @property
    def kernel(self) -> np.ndarray:
        """Orthonormal basis of Ker M (the zero-eigenvalue eigenvectors), n×(n − rank)."""
        return self.vectors[:, : self.vectors.shape[1] - self.rank]

    @property
    def image_preimages(self) -> np.ndarray:
        """Orthonormal basis of the row space of M (pre-images of the sensibility directions)."""
        return self.vectors[:, self.vectors.shape[1] - self.rank :]


def _gram_eigen(M: np.ndarray, rtol: float) -> GramEigen:
    values, vectors = np.linalg.eigh(M.T @ M)
    values = np.clip(values, 0.0, None)
    rank = int(np.count_nonzero(values > (rtol**2) * max(values[-1], np.finfo(float).tiny)))
    return GramEigen(values, vectors, rank)


def _null_space_within(basis: np.ndarray, M: np.ndarray, scale: float, rtol: float) -> np.ndarray:
    """Orthonormal basis of {basis·c : M·basis·c = 0}, by the eigenvectors of (M basis)ᵀ(M basis)."""
    if basis.shape[1] == 0:
        return basis
    B = M @ basis
    values, vectors = np.linalg.eigh(B.T @ B)
    zero = values <= (rtol * scale) ** 2
    return basis @ vectors[:, zero]


def _complement_within(basis: np.ndarray, sub: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the part of span(basis) orthogonal to span(sub) (sub ⊂ span(basis))."""
    if basis.shape[1] == 0:
        return basis
    if sub.shape[1] == 0:
        return basis
    coords = scipy.linalg.null_space(sub.T @ basis, rcond=1e-8)
    return basis @ coords


@dataclass(frozen=True)
class Sensibility:
    """The sensibility of the arm at one configuration (all vectors in joint space, rad).

    Fibrations (our reading of the paper's four sets; orthonormal column bases):

    * ``sf0``  = Ker A ∩ Ker L: joint motions that move neither position nor orientation
      (the kernel of system (3)); dim n − 6 at a non-singular configuration.
    * ``sf_p0`` = Ker L ⊖ sf0 (the part of Ker L orthogonal to sf0): keeps the orientation and
      moves the position, A is injective on it; dim = dim Ker L − dim sf0 (3 for n = 7).
    * ``sf_r0`` = Ker A ⊖ sf0: keeps the position and moves the orientation, L is injective on
      it; dim = dim Ker A − dim sf0 (3 for n = 7).
    * ``sf_pr`` = (Ker A + Ker L)^⊥ = Row A ∩ Row L: every non-zero vector moves both, and it is
      orthogonal to both kernels; dim = n − (dim Ker A + dim Ker L − dim sf0) (0 for n = 7 at a
      non-singular configuration, since there dim Ker A + dim Ker L − dim sf0 = 7).

    R^n = sf0 ⊕ sf_p0 ⊕ sf_r0 ⊕ sf_pr (a direct sum; sf0 and sf_pr are orthogonal to everything
    else, sf_p0 and sf_r0 are not orthogonal to each other in general). The literal reading —
    Row A ∩ Ker L, Ker A ∩ Row L, Row A ∩ Row L — gives {0} for all but sf0 at a generic
    configuration of a 7-joint arm (3 + 4 < 7 + 1), so it cannot partition the space.
    """

    q: np.ndarray
    A: np.ndarray
    L: np.ndarray
    eig_A: GramEigen
    eig_L: GramEigen
    sf0: np.ndarray
    sf_p0: np.ndarray
    sf_r0: np.ndarray
    sf_pr: np.ndarray
    jacobian_singular_values: np.ndarray
    rtol: float

    @property
    def n(self) -> int:
        return self.A.shape[1]

    @property
    def jacobian(self) -> np.ndarray:
        """The stacked 6×n Jacobian [L; A] (Drake's spatial-velocity order: angular, then linear)."""
        return np.vstack([self.L, self.A])

    @property
    def dim_sf0(self) -> int:
        return self.sf0.shape[1]

    @property
    def is_singular(self) -> bool:
        """True where the kernel is larger than n − 6 (the stacked Jacobian has rank < 6)."""
        return self.dim_sf0 > self.n - min(6, self.n)

    @property
    def sigma_min(self) -> float:
        """Smallest of the six singular values of [L; A] (SI units; 0 at a singular configuration)."""
        return float(self.jacobian_singular_values[min(6, self.n) - 1])

    def ellipsoid(self, epsilon_rad: float, which: str = "position"):
        """Sensibility ellipsoid of an ε-ball of joint deviations.

        Returns (semi_axes, directions): semi-axes ε√λ (m for "position", rad for
        "orientation"), largest first, and the unit directions in W as columns (3×rank).
        """
        eig, M = {"position": (self.eig_A, self.A), "orientation": (self.eig_L, self.L)}[which]
        pre = eig.image_preimages[:, ::-1]
        lam = eig.values[eig.values.size - eig.rank :][::-1]
        semi = epsilon_rad * np.sqrt(lam)
        directions = (M @ pre) / np.sqrt(lam)
        return semi, directions

    def kernel_direction(self, independent: Sequence[int]) -> np.ndarray:
        """Kernel direction(s) for the chosen independent joints: D (n×m) with D[independent] = I.

        q̇ = D·ω moves the joints `independent` at rates ω and the others so that the tool pose
        stays put (to first order). Raises SingularConfigurationError when dim sf0 ≠ m.
        """
        independent = list(independent)
        if self.dim_sf0 != len(independent):
            raise SingularConfigurationError(
                f"kernel dimension is {self.dim_sf0} at q = {np.round(self.q, 4).tolist()} "
                f"(expected {len(independent)}, the number of independent joints"
                + (": the configuration is singular)" if self.is_singular else ")")
            )
        return _normalize(self.sf0, independent, self.q)


def sensibility(arm, q, *, rtol: float = DEFAULT_RTOL) -> Sensibility:
    """A, L, their eigen-decompositions and the four fibrations at configuration q (rad)."""
    q = np.asarray(q, dtype=float)
    J = jacobian(arm, q)
    L, A = J[:3], J[3:]
    eig_A = _gram_eigen(A, rtol)
    eig_L = _gram_eigen(L, rtol)
    ker_A, ker_L = eig_A.kernel, eig_L.kernel
    sigma_L = np.sqrt(eig_L.values[-1])
    sf0 = _null_space_within(ker_A, L, sigma_L, rtol)
    sf_p0 = _complement_within(ker_L, sf0)
    sf_r0 = _complement_within(ker_A, sf0)
    both = np.hstack([ker_A, ker_L])
    sf_pr = scipy.linalg.null_space(both.T, rcond=1e-8) if both.shape[1] else np.eye(q.size)
    sv = np.linalg.svd(J, compute_uv=False)
    return Sensibility(q, A, L, eig_A, eig_L, sf0, sf_p0, sf_r0, sf_pr, sv, rtol)


_ORIGIN = np.zeros(3)


_KV = JacobianWrtVariable.kV


def jacobian(arm, q) -> np.ndarray:
    """The tool's 6×n spatial-velocity Jacobian [L; A] in the world frame, at q (rad)."""
    plant, context, W = arm.plant, arm.context, arm.world_frame
    plant.SetPositions(context, *arm.instance_args, q)
    J = plant.CalcJacobianSpatialVelocity(context, _KV, arm.tool_frame, _ORIGIN, W, W)
    return J[:, : arm.n] if arm.instance_args else J


def jacobian_metrics(J: np.ndarray, rtol: float = DEFAULT_RTOL):
    """(σ_min of the 6×n Jacobian, dim SF_0 = n − rank J) from one SVD (LAPACK dgesdd directly:
    ~5 µs against ~8 µs for numpy.linalg.svd)."""
    s = dgesdd(J, compute_uv=0)[1]
    n = J.shape[1]
    return float(s[min(6, n) - 1]), n - int(np.count_nonzero(s > rtol * s[0]))


def kernel_svd(J: np.ndarray, rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Ker [L; A] by the SVD of the stacked 6×n Jacobian (the cross-check of the eigen route)."""
    _, s, vt = np.linalg.svd(J)
    rank = int(np.count_nonzero(s > rtol * s[0]))
    return vt[rank:].T


def kernel_direction_from_jacobian(J: np.ndarray, independent: Sequence[int]) -> np.ndarray:
    """D (n×m), D[independent] = I, J·D = 0, for a 6×n Jacobian J of full row rank.

    The fast route for re-anchoring: one LU solve J_dep·D_dep = −J_ind (LAPACK dgesv: no SVD,
    no eigen-decomposition). Raises SingularConfigurationError when J has rank < 6 or the chosen
    joints cannot drive the kernel.
    """
    return _solver(J.shape[1], tuple(independent))(J, check=True)


@functools.lru_cache(maxsize=64)
def _solver(n: int, independent: tuple) -> KernelSolver:
    return KernelSolver(n, independent)


class KernelSolver:
    """The kernel direction D (n×m, D[independent] = I) of 6×n Jacobians by one LU solve
    (LAPACK dgesv, ~1 µs for 6×6 against ~4 µs for numpy.linalg.solve), with the index
    bookkeeping done once: the hot path of re-anchoring.

    With `check` (the default of `kernel_direction_from_jacobian`) it also refuses a nearly
    singular J_dep: |det J_dep|, from the LU factors, against the product of its column norms
    (Hadamard's bound) is scale-free, 1 for orthogonal columns and 0 when J_dep is singular;
    LU pivots alone miss the rank-5 case, where J_ind stays in the range of J_dep and the solve
    returns a finite, wrong answer. Without it only an exactly singular J_dep raises: for
    callers that check J's smallest singular value themselves (the kernel source).
    """

    def __init__(self, n: int, independent: Sequence[int]):
        independent = list(independent)
        dependent = [j for j in range(n) if j not in independent]
        trailing = independent == list(range(n - len(independent), n))
        # Trailing independent joints (the usual choice) are plain slices, cheaper than gathers.
        self._dependent = slice(0, n - len(independent)) if trailing else np.asarray(dependent)
        self._independent = slice(n - len(independent), n) if trailing else np.asarray(independent)
        self._D = np.zeros((n, len(independent)))
        self._D[independent, np.arange(len(independent))] = 1.0

    def __call__(self, J: np.ndarray, *, check: bool = False) -> np.ndarray:
        J_dep = J[:, self._dependent]
        lu, _, D_dep, info = dgesv(J_dep, -J[:, self._independent])
        if info != 0 or (check and abs(lu.diagonal().prod()) <= HADAMARD_RTOL * np.sqrt((J_dep * J_dep).sum(0).prod())):
            raise SingularConfigurationError(
                "the dependent joints' 6×6 Jacobian is singular: the configuration is singular or "
                "the independent joints do not move along the kernel"
            )
        D = self._D.copy()
        D[self._dependent] = D_dep
        return D


def _normalize(basis: np.ndarray, independent: list[int], q) -> np.ndarray:
    sub = basis[independent]
    if np.linalg.cond(sub) > 1e8:
        raise SingularConfigurationError(
            f"the independent joints {independent} do not move along the kernel at q = {np.round(q, 4).tolist()}"
        )
    return basis @ np.linalg.inv(sub)


def continue_direction(D_new: np.ndarray, D_previous: np.ndarray | None) -> np.ndarray:
    """Keep the sense of travel of a kernel direction across an anchor.

    D_new is normalized so the independent joints move at +ω; if it points against D_previous
    (the kernel turned so that an independent joint's share changed sign — a turning point of the
    linear law), raise SingularConfigurationError instead of silently reversing the self-motion.
    """
    if D_previous is None:
        return D_new
    for c in range(D_new.shape[1]):
        if float(D_new[:, c] @ D_previous[:, c]) <= 0.0:
            raise SingularConfigurationError(
                "the kernel direction reversed between anchors (turning point of the independent joint)"
            )
    return D_new
