"""Closed-form solvers: the paper's weighted eq. 15 and its damped extension.

Two formulations of the same answer:

* `ClosedForm` (``closed-form``, the default) works in an orthonormal basis ``Z`` of the null
  space of ``J_R``: ``qdot = q0 + Z y``, ``q0 = J_R^+ xdot_R``,
  ``y = argmin ||A y - b||^2 + lambda^2 ||y||^2`` with ``A = Q J_C Z``,
  ``b = Q (zdot - J_C q0)``. Since ``q0`` lies in the row space of ``J_R`` it is orthogonal to
  ``Z y``, so ``||qdot||^2 = ||q0||^2 + ||y||^2``: with ``q0`` fixed by the constraint, this ``y``
  gives EXACTLY the minimiser of the damped problem, and with ``lambda = 0`` its minimum-norm
  minimiser (eq. 15). It calls LAPACK directly (an SVD of ``J_R``, a QR least-squares solve for
  ``y``): at 14 joints, 6 + 30 rows that takes 32 us against 43 us for the same algorithm
  through ``np.linalg.svd`` and ``np.linalg.lstsq`` (whose SVD-based solve alone costs 19 us
  where ``dgels`` costs 4 us).
* `ClosedFormPinv` (``closed-form-pinv``, the reference) evaluates the formula literally with
  pseudoinverses: ``qdot = J_R^+ xdot_R + [Q J_C N]^+_lambda Q (zdot - J_C J_R^+ xdot_R)`` with
  ``N = I - J_R^+ J_R``, where ``C^+_lambda = C' (C C' + lambda^2 I)^-1`` is the damped
  pseudoinverse (``C^+`` when ``lambda = 0``). Because ``C = Q J_C N`` only acts on the null space,
  ``C^+_lambda`` is ``Z (A'A + lambda^2 I)^-1 A'``, i.e. the same ``y`` as above.

Neither can honour hard inequalities (bounds, ``G qdot <= h``): by default both refuse a
problem that has any (status UNSUPPORTED, zero ``qdot``, a message naming the solvers that can);
with ``ignore_inequalities=True`` they solve the problem without them and say so in the message.

Tolerances (constructor options, shared by both):

* ``rank_tol`` (1e-10): ``J_R`` has full row rank when
  ``sigma_min > rank_tol * max(1, sigma_max)``. Below that, ``J_R^+ xdot_R`` cannot even meet the
  constraint to working accuracy (its residual grows like ``eps / rank_tol``), so the primary task
  is solved in damped least squares, ``J_R' (J_R J_R' + mu^2 I)^-1 xdot_R`` with
  ``mu = max(lambda, singular_damping * max(1, sigma_max))`` (``singular_damping`` = 1e-3), and the
  secondary tasks in the numerical null space (the right singular vectors whose singular values
  are at or below the tolerance); the status is DAMPED.
* ``rcond`` (1e-10): with ``lambda = 0``, singular values of ``A`` (or ``C``) at or below
  ``rcond * ||Q J_C||_F`` are treated as zero. ``A`` is a product, its entries carry errors of
  about 1e-16 ``||Q J_C||``: numpy's default cutoff (``eps * max(k, n)`` times ``A``'s own largest
  singular value) keeps such round-off singular values and inverts them into answers of size
  1e14, and when the secondary rows barely reach the null space ``A`` is round-off through and
  through, so no cutoff relative to ``A`` itself is safe. 1e-10 of the secondary rows' own size
  leaves a margin of 1e6 over round-off while still inverting every genuine, if tiny, gain; it
  is what keeps eq. 15 defined at algorithmic singularities. With ``lambda > 0`` no cutoff is
  applied: the damped filter ``sigma / (sigma^2 + lambda^2)`` is bounded and the answer exact.

Singularity robustness (`ClosedForm` options, all off by default):

* ``adaptive_damping`` (``lambda_max``, 0 = off) and ``singular_region`` (``eps``, 0.05):
  damping of the primary task that rises only near a kinematic singularity of ``J_R``
  (Nakamura & Hanafusa 1986, Maciejewski & Klein 1988): with ``sigma_min`` the smallest
  singular value of ``J_R``, ``lambda^2 = (1 - (sigma_min / eps)^2) lambda_max^2`` when
  ``sigma_min < eps``, else 0. Away from the region the answer is the plain one (the same code
  path). Inside it the primary task is solved in damped least squares,
  ``q0 = J_R' (J_R J_R' + lambda^2 I)^-1 xdot_R`` (so ``||q0|| <= ||xdot_R|| / (2 lambda)``,
  and ``J_R qdot = xdot_R`` holds only in least squares: the primary residual says by how
  much), the secondary tasks in the exact null space of ``J_R``; status DAMPED, the message
  gives ``sigma_min`` and ``lambda``. ``lambda`` is continuous in ``sigma_min`` (0 at ``eps``).
* ``robust`` (False): the singularity-robust task-priority scheme of S. Chiaverini,
  "Singularity-robust task-priority redundancy resolution for real-time kinematic control of
  robot manipulators", IEEE Trans. Robotics and Automation 13(3):398-410, 1997. Chiaverini's
  form is ``qdot = J_R^# xdot_R + (I - J_R^+ J_R) J_C^# xdot_C``: the secondary task is inverted
  on its own, with a damped inverse ``#``, and only then projected into the null space of
  ``J_R``; it drops both ``(J_C N)^+`` (whose singular values vanish at an algorithmic
  singularity, where a secondary row falls into the row space of ``J_R``) and the
  compensation ``- J_C J_R^+ xdot_R``. Weighted, here:
  ``qdot = q0 + N (Q J_C)^+_mu Q zdot`` with ``mu = max(damping, sr_damping)`` (``sr_damping``
  0: the undamped pseudoinverse with the ``rcond`` cutoff). With ``sr_compensation=True`` the
  compensation is kept: ``qdot = q0 + N (Q J_C)^+_mu Q (zdot - J_C q0)``. Either way
  ``||qdot - q0|| <= ||(Q J_C)^+_mu|| ||b||`` does not depend on how close ``Q J_C N`` is to
  losing rank: qdot stays bounded through algorithmic singularities, at the price of the
  secondary task's exactness. It equals eq. 15 exactly when the secondary rows are orthogonal
  to the primary ones (``J_C J_R' = 0``: then ``N (Q J_C)^+ = (Q J_C N)^+`` and ``J_C q0 = 0``)
  and ``mu = 0``; otherwise even far from any singularity it misses a secondary task that
  eq. 15 meets exactly (its secondary residual is larger, never its primary one).
"""

from __future__ import annotations

import abc

import numpy as np
from scipy.linalg import lapack

from coopik.problem import Array, Solution, SolveStatus, TaskProblem
from coopik.solvers._common import failed, finish, unsupported, weighted_rows

RANK_TOL = 1e-10
"""Default ``rank_tol``: J_R has full row rank when ``sigma_min > rank_tol max(1, sigma_max)``."""
RCOND = 1e-10
"""Default ``rcond``: secondary gains at or below ``rcond ||Q J_C||_F`` count as zero."""
SINGULAR_DAMPING = 1e-3
"""Default ``singular_damping``: ``mu / max(1, sigma_max)`` for a rank-deficient J_R."""
SINGULAR_REGION = 0.05
"""Default ``singular_region``: the adaptive damping acts while ``sigma_min(J_R)`` is below it."""
_QR_MIN_RCOND = 1e-6
"""The QR least-squares answer is used when LAPACK's estimate of R's reciprocal condition
number is above this and R's smallest singular value is well above the cutoff: then it is the
SVD answer, only cheaper. Otherwise the SVD decides which directions to keep."""
REFUSAL = (
    "closed-form ignores inequalities: use a qp:* or *-direct solver, or ignore_inequalities=True"
)
"""The message of a closed form's UNSUPPORTED solution to a problem with inequalities."""
IGNORED = "inequalities ignored (ignore_inequalities=True): the answer may violate them"
"""The note a closed form adds when it solved a problem without its inequalities."""
_NEAR_SINGULAR = 1e-6
"""A secondary gain below this fraction of the largest is reported as an algorithmic singularity."""


class _ClosedFormBase(abc.ABC):
    """Options, the primary-rank decision and the error handling shared by both closed forms.

    `ignore_inequalities`: solve a problem with inequalities without them (noted in the
    message) instead of refusing it (UNSUPPORTED).
    """

    name: str

    def __init__(
        self,
        rank_tol: float = RANK_TOL,
        rcond: float = RCOND,
        singular_damping: float = SINGULAR_DAMPING,
        ignore_inequalities: bool = False,
    ) -> None:
        for option, value in (
            ("rank_tol", rank_tol),
            ("rcond", rcond),
            ("singular_damping", singular_damping),
        ):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{option} must be a finite number > 0, got {value}")
        self.rank_tol = float(rank_tol)
        self.rcond = float(rcond)
        self.singular_damping = float(singular_damping)
        self.ignore_inequalities = bool(ignore_inequalities)

    def solve(self, problem: TaskProblem) -> Solution:
        """Solve one step; a LAPACK failure gives a FAILED solution, never an exception, and
        inequalities an UNSUPPORTED one unless `ignore_inequalities`."""
        ignored = problem.has_inequalities
        if ignored and not self.ignore_inequalities:
            return unsupported(problem, self.name, REFUSAL)
        try:
            # J_R as given, not equilibrated: its singular values decide the rank and the
            # adaptive damping in the task's own units; the verdict (`finish`) catches an
            # answer that row scaling spoiled
            qdot, status, message = self._solve(problem)
        except np.linalg.LinAlgError as error:
            return failed(problem, self.name, f"linear algebra failure: {error}")
        if ignored:
            message = "; ".join(part for part in (message, IGNORED) if part)
            problem = problem.without_inequalities()  # not judged on what it was told to ignore
        return finish(problem, qdot, status, message, self.name)

    @abc.abstractmethod
    def _solve(self, problem: TaskProblem) -> tuple[Array, SolveStatus, str]:
        """``(qdot, status, message)`` for `problem`; may raise LinAlgError."""

    def _primary_rank(self, s: Array) -> tuple[int, float, float]:
        """``(numerical rank, tolerance, mu)`` of ``J_R`` from its singular values `s`.

        The rank equals the number of rows exactly when ``J_R`` has full row rank; `mu` is the
        damping of the primary task used otherwise.
        """
        scale = max(1.0, float(s[0])) if s.size else 1.0
        tol = self.rank_tol * scale
        return int(np.count_nonzero(s > tol)), tol, self.singular_damping * scale

    def _cutoff(self, WJ: Array) -> float:
        """The absolute singular-value cutoff for the secondary gains: ``rcond ||Q J_C||_F``."""
        return self.rcond * float(np.linalg.norm(WJ))

    @staticmethod
    def _damped_message(s: Array, m: int, rank: int, tol: float, mu: float) -> str:
        """The DAMPED message: how singular ``J_R`` is and how the step was solved."""
        sigma_min = float(s[-1]) if s.size == m else 0.0
        return (
            f"J_R is rank-deficient: sigma_min = {sigma_min:.3e} <= {tol:.1e} "
            f"(numerical rank {rank} of {m}); primary task in damped least squares "
            f"(mu = {mu:.1e}), secondary tasks in its numerical null space"
        )


class ClosedForm(_ClosedFormBase):
    """``closed-form``: eq. 15 (or its damped extension) in a null-space basis, via LAPACK.

    When the cost's Hessian is well conditioned (damping, or secondary rows covering every
    joint) the unique minimiser comes from two small Cholesky factorisations (`_range_space`).
    Otherwise, per step: one SVD of ``J_R`` (rank, ``J_R^+`` and the null-space basis at once)
    and one QR least-squares solve for ``y``; an SVD of ``A`` only when ``A`` is ill-conditioned
    or wide. Options ``adaptive_damping`` / ``singular_region`` (kinematic singularities) and
    ``robust`` / ``sr_damping`` / ``sr_compensation`` (algorithmic singularities, Chiaverini
    1997) are described with `adaptive_lambda` and in the module docstring; all are off by
    default. See the module docstring for the tolerances.
    """

    name = "closed-form"

    def __init__(
        self,
        rank_tol: float = RANK_TOL,
        rcond: float = RCOND,
        singular_damping: float = SINGULAR_DAMPING,
        ignore_inequalities: bool = False,
        adaptive_damping: float = 0.0,
        singular_region: float = SINGULAR_REGION,
        robust: bool = False,
        sr_damping: float = 0.0,
        sr_compensation: bool = False,
    ) -> None:
        super().__init__(rank_tol, rcond, singular_damping, ignore_inequalities)
        for option, value in (("adaptive_damping", adaptive_damping), ("sr_damping", sr_damping)):
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{option} must be a finite number >= 0, got {value}")
        if not (np.isfinite(singular_region) and singular_region > 0):
            raise ValueError(f"singular_region must be a finite number > 0, got {singular_region}")
        self.adaptive_damping = float(adaptive_damping)
        self.singular_region = float(singular_region)
        self.robust = bool(robust)
        self.sr_damping = float(sr_damping)
        self.sr_compensation = bool(sr_compensation)

    def adaptive_lambda(self, sigma_min: float) -> float:
        """The primary task's damping for a smallest singular value `sigma_min` of ``J_R``:
        ``lambda_max sqrt(1 - (sigma_min / eps)^2)`` inside the singular region, else 0."""
        eps = self.singular_region
        if self.adaptive_damping == 0 or sigma_min >= eps:
            return 0.0
        return self.adaptive_damping * float(np.sqrt(1.0 - (max(sigma_min, 0.0) / eps) ** 2))

    def _solve(self, problem: TaskProblem) -> tuple[Array, SolveStatus, str]:
        J, xdot, lam = problem.J_R, problem.xdot_R, problem.damping
        m = J.shape[0]
        if not self.robust and (
            self.adaptive_damping == 0
            or _sigma_min(np.linalg.svd(J, compute_uv=False), m) >= self.singular_region
        ):
            qdot = _range_space(problem)
            if qdot is not None:
                return qdot, SolveStatus.SOLVED, ""
        u, s, vt, info = lapack.dgesdd(J, compute_uv=1, full_matrices=1)
        if info != 0:
            raise np.linalg.LinAlgError(f"SVD of J_R did not converge (dgesdd info {info})")
        rank, tol, mu = self._primary_rank(s)
        r = s.size
        sigma_min = _sigma_min(s, m)
        adaptive = self.adaptive_lambda(sigma_min)
        if rank == m and adaptive == 0:
            q0 = vt[:r].T @ ((u.T @ xdot) / s)
            status, message = SolveStatus.SOLVED, ""
        else:
            if rank == m:
                mu = adaptive
                message = (
                    f"J_R near a kinematic singularity: sigma_min = {sigma_min:.3e} < "
                    f"singular_region {self.singular_region:.1e}; primary task in damped least "
                    f"squares (lambda = {mu:.3e})"
                )
            else:
                mu = max(lam, mu, adaptive)
                message = self._damped_message(s, m, rank, tol, mu)
            q0 = vt[:r].T @ (s / (s * s + mu * mu) * (u[:, :r].T @ xdot))
            status = SolveStatus.DAMPED
        Z = vt[rank:].T
        WJ, Wz = weighted_rows(problem)
        if self.robust:
            b = Wz - WJ @ q0 if self.sr_compensation else Wz
            x, note = _regularised_lstsq(WJ, b, max(lam, self.sr_damping), self._cutoff(WJ))
            # Q J_C's own gains, not those in the null space: a singularity of J_C itself
            note = note.replace("secondary tasks near an algorithmic singularity", "secondary")
            note = note.replace("in the null space of J_R", "of Q J_C (singularity-robust)")
            return q0 + Z @ (Z.T @ x), status, "; ".join(p for p in (message, note) if p)
        y, note = _regularised_lstsq(WJ @ Z, Wz - WJ @ q0, lam, self._cutoff(WJ))
        return q0 + Z @ y, status, "; ".join(part for part in (message, note) if part)


def _sigma_min(s: Array, m: int) -> float:
    """The smallest singular value of an ``m``-row matrix with singular values `s`."""
    return float(s[-1]) if s.size == m and m else 0.0


_RANGE_SPACE_MIN_RCOND = 1e-10
"""The range-space path is taken only while LAPACK's estimates of the reciprocal condition
numbers of ``H`` and of ``J_R H^-1 J_R'`` are above this; otherwise the SVD path decides (a rank
loss of ``J_R``, or secondary rows that leave part of its null space nearly free)."""


def _range_space(problem: TaskProblem) -> Array | None:
    """The problem's unique minimiser by the range-space method, when ``H`` is well conditioned.

    ``H = J_C' Q^2 J_C + lambda^2 I``. When it is positive definite the minimiser is unique (it
    is then eq. 15's answer, or the damped one): with ``H = L L'`` and ``S = J_R H^-1 J_R'`` the
    KKT conditions give ``S mu = xdot_R - J_R H^-1 g`` and ``qdot = H^-1 (g + J_R' mu)``,
    ``g = J_C' Q^2 zdot``: two small Cholesky factorisations instead of an SVD and a QR. Returns
    None when either factor is ill-conditioned (see `_RANGE_SPACE_MIN_RCOND`) or fails.
    """
    J, xdot, lam = problem.J_R, problem.xdot_R, problem.damping
    WJ, Wz = weighted_rows(problem)
    n = J.shape[1]
    H = WJ.T @ WJ
    H.flat[:: n + 1] += lam * lam
    L, info = lapack.dpotrf(H, lower=1, clean=1)
    if info != 0 or not _well_conditioned(L, H):
        return None
    Y, _ = lapack.dtrtrs(L, J.T, lower=1)  # L^-1 J_R'
    u, _ = lapack.dtrtrs(L, WJ.T @ Wz, lower=1)  # L^-1 g
    S = Y.T @ Y
    Ls, info = lapack.dpotrf(S, lower=1, clean=1)
    if info != 0 or not _well_conditioned(Ls, S):
        return None
    mu, _ = lapack.dpotrs(Ls, xdot - Y.T @ u, lower=1)
    qdot, info = lapack.dtrtrs(L, u + Y @ mu, lower=1, trans=1)
    return qdot if info == 0 else None


def _well_conditioned(L: Array, M: Array) -> bool:
    """Whether the matrix `M` with Cholesky factor `L` has ``rcond > _RANGE_SPACE_MIN_RCOND``."""
    rcond, info = lapack.dpocon(L, float(np.abs(M).sum(axis=0).max()), uplo="L")
    return info == 0 and rcond > _RANGE_SPACE_MIN_RCOND


def _regularised_lstsq(A: Array, b: Array, lam: float, cutoff: float) -> tuple[Array, str]:
    """``argmin ||A y - b||^2 + lam^2 ||y||^2`` (the minimum-norm one when ``lam = 0``).

    Returns ``y`` and a note when ``A`` is near an algorithmic singularity. Tall or damped
    problems go through QR (``dgels`` on ``A``, or on ``[A; lam I]`` when damped, which is exact
    and better conditioned than the normal equations). The SVD is used when ``A`` is wide, or
    when the QR's triangular factor is ill-conditioned or may have a singular value near the
    absolute `cutoff` (applied when ``lam = 0``: singular values at or below it count as zero).
    """
    k, p = A.shape
    if p == 0 or k == 0:
        return np.zeros(p), ""
    if lam > 0 or k >= p:
        if lam > 0:
            M = np.empty((k + p, p))
            M[:k] = A
            M[k:] = 0.0
            M[k:].flat[:: p + 1] = lam
            rhs = np.zeros(k + p)
            rhs[:k] = b
        else:
            M, rhs = A, b
        lqr, x, info = lapack.dgels(M, rhs[:, None])
        if info == 0:
            rc, info = lapack.dtrcon(lqr[:p])
            # sigma_min(A) >~ rc ||A||_F / p^1.5: far enough above the cutoff to be kept
            if (
                info == 0
                and rc > _QR_MIN_RCOND
                and (lam > 0 or rc * np.linalg.norm(A) > 10 * p**1.5 * cutoff)
            ):
                return x[:p, 0], ""
    u, s, vt, info = lapack.dgesdd(A, compute_uv=1, full_matrices=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"SVD of Q J_C Z did not converge (dgesdd info {info})")
    f, dropped = _filter(s, lam, cutoff)
    return vt.T @ (f * (u.T @ b)), _singularity_note(s, dropped, cutoff)


def _filter(s: Array, lam: float, cutoff: float) -> tuple[Array, int]:
    """Filter factors of the (damped) pseudoinverse for singular values `s`, and how many of
    them the `cutoff` dropped: ``s / (s^2 + lam^2)``, or ``1 / s`` above the cutoff if undamped."""
    if lam > 0:
        return s / (s * s + lam * lam), 0
    keep = s > cutoff
    dropped = s.size - int(np.count_nonzero(keep))
    return np.divide(1.0, s, out=np.zeros_like(s), where=keep), dropped


def _singularity_note(s: Array, dropped: int, cutoff: float) -> str:
    """What to tell about the secondary gains `s` (singular values of ``Q J_C Z``)."""
    ratio = float(s[-1] / s[0]) if s[0] > 0 else 0.0
    if ratio >= _NEAR_SINGULAR and not dropped:
        return ""
    note = (
        f"secondary tasks near an algorithmic singularity: smallest/largest gain in the null "
        f"space of J_R = {ratio:.1e}"
    )
    if dropped:
        note += f"; {dropped} of {s.size} directions with gain <= {cutoff:.1e} dropped"
    return note


class ClosedFormPinv(_ClosedFormBase):
    """``closed-form-pinv``: the reference, eq. 15 written literally with two pseudoinverses.

    Slow (it forms ``N`` and three SVDs) but transparent: it is what the other solvers are
    tested against. The damped pseudoinverse ``C' (C C' + lambda^2 I)^-1`` is evaluated through
    the SVD of ``C`` as ``V diag(sigma / (sigma^2 + lambda^2)) U'``, the same matrix without the
    squared condition number of ``C C' + lambda^2 I``. Its message reports a rank-deficient
    ``J_R`` only, not the algorithmic singularities ``closed-form`` notes.
    """

    name = "closed-form-pinv"

    def _solve(self, problem: TaskProblem) -> tuple[Array, SolveStatus, str]:
        J, xdot, lam = problem.J_R, problem.xdot_R, problem.damping
        m, n = J.shape
        s = np.linalg.svd(J, compute_uv=False)
        rank, tol, mu = self._primary_rank(s)
        J_pinv = np.linalg.pinv(J, rcond=tol / s[0] if s[0] > 0 else 1.0)
        if rank == m:
            q0 = J_pinv @ xdot
            status, message = SolveStatus.SOLVED, ""
        else:
            mu = max(lam, mu)
            q0 = J.T @ np.linalg.solve(J @ J.T + mu * mu * np.eye(m), xdot)
            status = SolveStatus.DAMPED
            message = self._damped_message(s, m, rank, tol, mu)
        N = np.eye(n) - J_pinv @ J
        WJ, Wz = weighted_rows(problem)
        secondary = _damped_pinv(WJ @ N, lam, self._cutoff(WJ)) @ (Wz - WJ @ q0)
        # The leading N is redundant in exact arithmetic (the pseudoinverse of C = Q J_C N maps
        # into null(J_R)); numerically, C's round-off singular values (about 1e-16 ||Q J_C||,
        # their vectors in the row space of J_R) are amplified by 1 / lambda^2 in the damped
        # case, and N sends that leak back to zero.
        return q0 + N @ secondary, status, message


def _damped_pinv(C: Array, lam: float, cutoff: float) -> Array:
    """``C' (C C' + lam^2 I)^-1`` for ``lam > 0``, else ``C^+`` without the singular values at
    or below the absolute `cutoff`, both through the SVD of `C`."""
    if C.size == 0:
        return np.zeros(C.shape[::-1])
    u, s, vt = np.linalg.svd(C, full_matrices=False)
    return (vt.T * _filter(s, lam, cutoff)[0]) @ u.T
