"""Disturbance models for closed-loop simulation of system (5).

A disturbance model draws the realisation ``w_k`` in ``W_k`` that the simulator adds to
``x_{k+1} = A_k x_k + B_k u_k + w_k``. Every model is a small configuration object with a
``name`` and a JSON-serialisable ``to_dict()`` that goes into the run record; all randomness
comes from the :class:`numpy.random.Generator` the simulator passes in, so a run is
reproducible from its recorded seed.

Models
------
:class:`Uniform`
    Uniform in ``W_k`` (exact; see its Notes for the degenerate cases).
:class:`Vertices`
    A vertex of ``W_k`` chosen uniformly at random ("bang-bang").
:class:`WorstCase`
    The vertex of ``W_k`` that pushes the state hardest toward the binding constraint of the
    current decision's certificate.
:class:`TruncatedGaussian`
    A Gaussian conditioned on ``W_k`` (rejection sampling).
:class:`Fixed`
    A given sequence (used for common random numbers across methods).
:class:`CallableModel` (alias ``Callable``)
    A user function.
"""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Callable as _CallableT
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selftrig.errors import DimensionMismatchError, InvalidInputError
from selftrig.tolerance import DEFAULT_TOL

if TYPE_CHECKING:
    from selftrig.control.base import Decision
    from selftrig.sets import Polytope
    from selftrig.systems import Problem

__all__ = [
    "Callable",
    "CallableModel",
    "DisturbanceContext",
    "DisturbanceModel",
    "Fixed",
    "TruncatedGaussian",
    "Uniform",
    "Vertices",
    "WorstCase",
    "disturbance_from_name",
]

logger = logging.getLogger(__name__)

# Largest affine-hull dimension for which Uniform triangulates (Delaunay's simplex count grows
# like m^{ceil(d/2)}); above it Uniform falls back to rejection, then hit-and-run.
_MAX_TRIANGULATION_DIM = 6
# Boxes up to this dimension get their 2^n corners in closed form.
_MAX_BOX_CORNER_DIM = 16
# Rejection candidates drawn per vectorised batch.
_REJECTION_BATCH = 512


@dataclass(frozen=True)
class DisturbanceContext:
    """What a state-dependent disturbance model may look at.

    Attributes
    ----------
    k : int
        The current time step (``w_k`` is being drawn).
    x : ndarray, shape (nx,)
        The current state x_k.
    decision : Decision or None
        The decision in force at k (taken at the last sampling instant k_i <= k).
    problem : Problem or None
        The problem being simulated (dynamics and constraint sets).
    sets : sequence of Polytope or None
        The sets whose H-representation rows the certificate's ``binding_row`` indexes
        (``X*_0..X*_N`` of the controller's tube when known, else ``problem.X``).
    """

    k: int
    x: NDArray[np.float64]
    decision: Decision | None = None
    problem: Problem | None = None
    sets: Sequence[Polytope] | None = None


@runtime_checkable
class DisturbanceModel(Protocol):
    """A rule that draws ``w_k`` in ``W_k``."""

    name: str

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return ``w_k`` (shape (nx,)) for time ``k`` and disturbance set ``W``.

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; only state-dependent models read it.

        Returns
        -------
        ndarray, shape (nx,)
            The disturbance ``w_k``, a point of ``W``.
        """
        ...

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-serialisable description (name and parameters)."""
        ...


# --------------------------------------------------------------------------------------------
# Geometry of a disturbance set, computed once per Polytope object and cached by the model.
# --------------------------------------------------------------------------------------------


def _dedup_sorted(V: NDArray[np.float64], scale: float) -> NDArray[np.float64]:
    # Sorting makes the vertex order (and hence every random choice among vertices) independent
    # of the vertex-enumeration backend's output order.
    V = V[np.lexsort(V.T[::-1])]
    keep: list[NDArray[np.float64]] = []
    for v in V:
        if not any(np.max(np.abs(v - q)) <= 1e-12 * scale for q in keep):
            keep.append(v)
    return np.array(keep, dtype=np.float64).reshape(len(keep), V.shape[1])


class _Geometry:
    """Vertices, affine hull and (lazily) a volume-weighted triangulation of a polytope."""

    def __init__(self, W: Polytope) -> None:
        self.W = W  # keeps the polytope alive so the id() cache key cannot be reused
        self.dim = int(W.dim)
        self.A = np.asarray(W.A, dtype=np.float64)
        self.b = np.asarray(W.b, dtype=np.float64)
        self.box = self._as_box()
        self._simplices: NDArray[np.intp] | None = None
        self._cum_volume: NDArray[np.float64] | None = None
        self._triangulation_failed = False

    # The V-representation is enumerated only when a method needs it (a box never does).
    @cached_property
    def V(self) -> NDArray[np.float64]:
        if self.box is not None and self.dim <= _MAX_BOX_CORNER_DIM:
            # Exact corners: enumerated vertices of a box can be off by an ulp (outside W).
            lower, upper = self.box
            V = np.array(list(itertools.product(*zip(lower, upper, strict=True))),
                         dtype=np.float64)
        else:
            V = np.asarray(self.W.vertices(), dtype=np.float64).reshape(-1, self.dim)
        if V.shape[0] == 0:
            raise InvalidInputError("the disturbance set `W` has no vertices (is it empty?)")
        return _dedup_sorted(V, self.scale_of(V))

    @staticmethod
    def scale_of(V: NDArray[np.float64]) -> float:
        return 1.0 + float(np.max(np.abs(V)))

    @cached_property
    def center(self) -> NDArray[np.float64]:
        return np.asarray(self.V.mean(axis=0), dtype=np.float64)

    @cached_property
    def basis(self) -> NDArray[np.float64]:
        """Orthonormal basis (nx, r) of the affine hull's direction space, by SVD."""
        if self.V.shape[0] == 1:
            return np.zeros((self.dim, 0))
        _, s, Vt = np.linalg.svd(self.V - self.center, full_matrices=False)
        r = int(np.sum(s > 1e-10 * self.scale_of(self.V)))
        return np.asarray(Vt[:r].T.copy(), dtype=np.float64)

    @property
    def r(self) -> int:
        return int(self.basis.shape[1])

    @cached_property
    def Y(self) -> NDArray[np.float64]:
        """Vertices in hull coordinates, shape (m, r)."""
        return np.asarray((self.V - self.center) @ self.basis, dtype=np.float64)

    def _as_box(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """Return (lower, upper) if the H-rep is an axis-aligned box, else None."""
        A, b = self.A, self.b
        if A.shape[0] == 0:
            return None
        nz = np.abs(A) > 1e-12
        if not np.all(nz.sum(axis=1) == 1):
            return None
        lower = np.full(self.dim, -np.inf)
        upper = np.full(self.dim, np.inf)
        for row, bi in zip(A, b, strict=True):
            i = int(np.flatnonzero(np.abs(row) > 1e-12)[0])
            a = row[i]
            if a > 0:
                upper[i] = min(upper[i], bi / a)
            else:
                lower[i] = max(lower[i], bi / a)
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            return None
        # Rounding can leave a degenerate coordinate with lower > upper by ~1e-16.
        upper = np.maximum(upper, lower)
        return lower, upper

    def inside(self, w: NDArray[np.float64]) -> bool:
        """Membership with a round-off slack ``100 * zero * (1 + |b|)`` (1e-8), not ``feas``."""
        slack = DEFAULT_TOL.zero * (1.0 + np.abs(self.b)) * 100.0
        return bool(np.all(self.A @ w <= self.b + slack))

    def inside_many(self, pts: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Row-wise :meth:`inside` for points of shape (n, dim)."""
        slack = DEFAULT_TOL.zero * (1.0 + np.abs(self.b)) * 100.0
        return np.asarray(np.all(pts @ self.A.T <= self.b + slack, axis=1))

    def to_world(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(self.center + self.basis @ y, dtype=np.float64)

    def triangulation(self) -> tuple[NDArray[np.intp], NDArray[np.float64]] | None:
        """Return (simplices, cumulative normalised volumes) in hull coordinates, or None."""
        if self._simplices is not None and self._cum_volume is not None:
            return self._simplices, self._cum_volume
        if self._triangulation_failed or self.r < 2 or self.r > _MAX_TRIANGULATION_DIM:
            return None
        from scipy.spatial import Delaunay, QhullError

        try:
            tri = Delaunay(self.Y)
        except QhullError as exc:
            logger.debug("Delaunay triangulation of W failed (%s); using rejection", exc)
            self._triangulation_failed = True
            return None
        simplices = np.asarray(tri.simplices, dtype=np.intp)
        P = self.Y[simplices]  # (s, r+1, r)
        vol = np.abs(np.linalg.det(P[:, 1:, :] - P[:, :1, :])) / math.factorial(self.r)
        total = float(vol.sum())
        if not total > 0:
            self._triangulation_failed = True
            return None
        self._simplices = simplices
        self._cum_volume = np.cumsum(vol) / total
        return self._simplices, self._cum_volume


class _GeometryCache:
    """Per-model cache of :class:`_Geometry` keyed by the (immutable) Polytope object."""

    def __init__(self) -> None:
        self._store: dict[int, _Geometry] = {}

    def get(self, W: Polytope) -> _Geometry:
        g = self._store.get(id(W))
        if g is None or g.W is not W:
            g = _Geometry(W)
            self._store[id(W)] = g
        return g


def _random_vertex(g: _Geometry, rng: np.random.Generator) -> NDArray[np.float64]:
    return g.V[int(rng.integers(g.V.shape[0]))].copy()


# --------------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------------


class Uniform:
    """Uniform distribution on ``W_k``.

    Parameters
    ----------
    max_tries : int
        Bound on the rejection-sampling attempts before falling back to hit-and-run.
    hit_and_run_steps : int or None
        Chain length per sample of the hit-and-run fallback (default ``50 + 10 r``).

    Notes
    -----
    The distribution is the normalised Lebesgue measure of ``W_k`` *within its affine hull*,
    so a lower-dimensional ``W`` (a segment in the plane, a flat box) is sampled uniformly in
    its own dimension and ``W = {w}`` always returns ``w``. Methods, tried in order:

    1. axis-aligned box (read off the H-rep): independent uniforms per coordinate, exact;
    2. affine-hull dimension 1: uniform on the segment, exact;
    3. affine-hull dimension 2..6: volume-weighted Delaunay triangulation of the vertices,
       a simplex chosen with probability proportional to its volume, then Dirichlet(1, ..., 1)
       barycentric coordinates; exact;
    4. rejection from the bounding box in hull coordinates (exact) with ``max_tries`` tries;
    5. hit-and-run restarted from the vertex centroid for every sample (approximately
       uniform; logged at INFO level the first time it is used).

    Cost: one vertex enumeration and triangulation per distinct set (cached), then O(r) per
    sample for methods 1-3. Needs the V-representation of ``W`` (enumerated on first use).
    """

    name = "uniform"

    def __init__(self, *, max_tries: int = 10_000, hit_and_run_steps: int | None = None) -> None:
        if int(max_tries) != max_tries or max_tries < 1:
            raise InvalidInputError(f"`max_tries` must be an integer >= 1; got {max_tries!r}")
        if hit_and_run_steps is not None and (int(hit_and_run_steps) != hit_and_run_steps
                                              or hit_and_run_steps < 1):
            raise InvalidInputError(
                f"`hit_and_run_steps` must be an integer >= 1 or None; got {hit_and_run_steps!r}"
            )
        self.max_tries = int(max_tries)
        self.hit_and_run_steps = None if hit_and_run_steps is None else int(hit_and_run_steps)
        self._cache = _GeometryCache()
        self._warned_hit_and_run = False

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return a uniform sample of ``W`` (see the class Notes for the method).

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; not used.

        Returns
        -------
        ndarray, shape (nx,)
            A point of ``W``, uniformly distributed on its relative interior.
        """
        g = self._cache.get(W)
        if g.box is not None:
            lower, upper = g.box
            return np.asarray(lower + (upper - lower) * rng.random(g.dim), dtype=np.float64)
        if g.r == 0:
            return g.center.copy()
        if g.r == 1:
            lo, hi = float(g.Y.min()), float(g.Y.max())
            return g.to_world(np.array([lo + (hi - lo) * rng.random()]))
        tri = g.triangulation()
        if tri is not None:
            simplices, cum = tri
            s = min(int(np.searchsorted(cum, rng.random(), side="right")), len(cum) - 1)
            lam = rng.dirichlet(np.ones(g.r + 1))
            return g.to_world(lam @ g.Y[simplices[s]])
        lo, hi = g.Y.min(axis=0), g.Y.max(axis=0)
        tries = 0
        while tries < self.max_tries:
            # Candidates are drawn in batches and the first accepted one is returned: the
            # accepted point is still the first success of an i.i.d. sequence, hence uniform.
            n = min(self.max_tries - tries, _REJECTION_BATCH)
            Yc = lo + (hi - lo) * rng.random((n, g.r))
            Wc = g.center + Yc @ g.basis.T
            ok = np.flatnonzero(g.inside_many(Wc))
            if ok.size:
                return np.asarray(Wc[ok[0]], dtype=np.float64)
            tries += n
        return self._hit_and_run(g, rng)

    def _hit_and_run(self, g: _Geometry, rng: np.random.Generator) -> NDArray[np.float64]:
        if not self._warned_hit_and_run:
            logger.info("Uniform: rejection failed after %d tries; using hit-and-run "
                        "(approximately uniform)", self.max_tries)
            self._warned_hit_and_run = True
        steps = self.hit_and_run_steps or 50 + 10 * g.r
        w = g.center.copy()
        for _ in range(steps):
            d = g.basis @ rng.standard_normal(g.r)
            d /= np.linalg.norm(d)
            ad = g.A @ d
            slack = g.b - g.A @ w
            pos, neg = ad > 1e-12, ad < -1e-12
            t_hi = float(np.min(slack[pos] / ad[pos])) if np.any(pos) else 0.0
            t_lo = float(np.max(slack[neg] / ad[neg])) if np.any(neg) else 0.0
            t_hi, t_lo = max(t_hi, 0.0), min(t_lo, 0.0)
            w = w + (t_lo + (t_hi - t_lo) * rng.random()) * d
        return w

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": "uniform", ...}``."""
        return {"name": self.name, "max_tries": self.max_tries,
                "hit_and_run_steps": self.hit_and_run_steps}


class Vertices:
    """A vertex of ``W_k`` chosen uniformly at random ("bang-bang" disturbance).

    Notes
    -----
    Vertices are enumerated once per set (cached), de-duplicated and sorted
    lexicographically so the draw does not depend on the enumeration backend's order.
    """

    name = "vertices"

    def __init__(self) -> None:
        self._cache = _GeometryCache()

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return a random vertex of ``W``.

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; not used.

        Returns
        -------
        ndarray, shape (nx,)
            A vertex of ``W``, each with equal probability.
        """
        return _random_vertex(self._cache.get(W), rng)

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": "vertices"}``."""
        return {"name": self.name}


class WorstCase:
    """The vertex of ``W_k`` that pushes hardest toward the certificate's binding constraint.

    Notes
    -----
    Let the current decision's certificate name the state constraint ``a' x <= b`` (row
    ``binding_row`` of ``sets[j]``, ``j = binding_step``). The disturbance ``w_k`` enters
    ``x_j`` through ``Phi(j, k+1) = A_{j-1} ... A_{k+1}`` (identity when ``j = k + 1``), so the
    model returns ``argmax_{v in vert(W_k)} a' Phi(j, k+1) v``: the greedy (one-step) worst
    case, which for ``j = k + 1`` is the vertex maximising ``a' w``. It is not the game-
    theoretic worst case over the whole hold. Ties (e.g. a facet normal parallel to a box
    edge) are broken uniformly at random. It falls back to a random vertex when there is no
    certificate, the binding constraint is an input constraint (no disturbance can move it),
    ``j <= k`` (the binding step is already past) or the row is out of range.
    """

    name = "worst-case"

    def __init__(self) -> None:
        self._cache = _GeometryCache()

    def direction(self, k: int, context: DisturbanceContext | None) -> NDArray[np.float64] | None:
        """Return ``Phi(j, k+1)' a`` for the binding constraint, or None if not applicable.

        Parameters
        ----------
        k : int
            The time step whose disturbance is drawn.
        context : DisturbanceContext or None
            The decision in force; its certificate's ``binding_step`` j and ``binding_row``
            name the constraint ``a' x <= b`` of ``context.sets[j]`` (or ``problem.X[j]``).

        Returns
        -------
        ndarray of shape (nx,) or None
            The direction in which ``w_k`` moves ``a' x_j``; None without a certificate, for
            an input constraint, or when ``j`` is not after ``k``.
        """
        if context is None or context.decision is None or context.decision.certificate is None:
            return None
        cert = context.decision.certificate
        if cert.binding_kind != "state":
            return None
        j = int(cert.binding_step)
        sets = context.sets
        if sets is None and context.problem is not None:
            sets = context.problem.X
        if sets is None or j <= k or j >= len(sets):
            return None
        A_rows = np.asarray(sets[j].A, dtype=np.float64)
        if not 0 <= cert.binding_row < A_rows.shape[0]:
            return None
        d = A_rows[cert.binding_row].copy()
        if context.problem is not None:
            N = context.problem.N
            for i in range(j - 1, k, -1):  # d' Phi = a' A_{j-1} ... A_{k+1}
                d = context.problem.A[min(i, N - 1)].T @ d
        return np.asarray(d, dtype=np.float64)

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return the maximising vertex (see Notes), or a random vertex as the fallback.

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; its certificate names the binding
            constraint (a random vertex without it).

        Returns
        -------
        ndarray, shape (nx,)
            The vertex of ``W`` that maximises ``a' Phi(j, k+1) w`` (ties broken at random).
        """
        g = self._cache.get(W)
        d = self.direction(k, context)
        if d is None or not np.any(np.abs(d) > 1e-12):
            return _random_vertex(g, rng)
        values = g.V @ d
        best = float(values.max())
        ties = np.flatnonzero(values >= best - 1e-9 * (1.0 + abs(best)))
        return g.V[int(ties[rng.integers(ties.size)])].copy()

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": "worst-case"}``."""
        return {"name": self.name}


class TruncatedGaussian:
    """A Gaussian ``N(mean, diag(sigma^2))`` conditioned on ``W_k`` (rejection sampling).

    Parameters
    ----------
    sigma : float or array_like, shape (nx,)
        Standard deviation(s), > 0.
    mean : array_like, shape (nx,), optional
        The mean; default the centroid of the vertices of ``W_k`` (inside ``W_k``).
    max_tries : int
        Rejection attempts per sample before :class:`~selftrig.errors.InvalidInputError`.

    Notes
    -----
    For a lower-dimensional ``W`` the Gaussian is first projected orthogonally onto the
    affine hull of ``W`` (otherwise it would never hit the set). Exact conditioning by
    rejection: the acceptance rate is ``P(w in W)``, so a ``sigma`` much larger than ``W``
    makes sampling slow and finally raises.
    """

    name = "gaussian"

    def __init__(self, sigma: ArrayLike, *, mean: ArrayLike | None = None,
                 max_tries: int = 10_000) -> None:
        s = np.array(sigma, dtype=np.float64).reshape(-1)
        if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise InvalidInputError(f"`sigma` must be finite and > 0; got {sigma!r}")
        self.sigma = s
        self.mean = None if mean is None else np.array(mean, dtype=np.float64).reshape(-1)
        if self.mean is not None and not np.all(np.isfinite(self.mean)):
            raise InvalidInputError("`mean` contains NaN or inf")
        if int(max_tries) != max_tries or max_tries < 1:
            raise InvalidInputError(f"`max_tries` must be an integer >= 1; got {max_tries!r}")
        self.max_tries = int(max_tries)
        self._cache = _GeometryCache()

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return a sample of the Gaussian conditioned on ``W``.

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; not used.

        Returns
        -------
        ndarray, shape (nx,)
            A point of ``W`` (rejection sampling from ``N(mean, diag(sigma^2))`` projected on
            the affine hull of ``W``).
        """
        g = self._cache.get(W)
        if self.sigma.size not in (1, g.dim):
            raise DimensionMismatchError(
                f"`sigma` must be a scalar or have length {g.dim}; got {self.sigma.size}"
            )
        mean = g.center if self.mean is None else self.mean
        if mean.size != g.dim:
            raise DimensionMismatchError(f"`mean` must have length {g.dim}; got {mean.size}")
        if g.r == 0:
            return g.center.copy()
        P = g.basis @ g.basis.T
        for _ in range(self.max_tries):
            z = mean + self.sigma * rng.standard_normal(g.dim)
            w = g.center + P @ (z - g.center)
            if g.inside(w):
                return np.asarray(w, dtype=np.float64)
        raise InvalidInputError(
            f"TruncatedGaussian: no sample inside W_{k} after {self.max_tries} tries; `sigma` "
            f"({self.sigma.tolist()}) is too large or `mean` too far from W"
        )

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": "gaussian", "sigma": ..., "mean": ...}``."""
        return {"name": self.name, "sigma": self.sigma.tolist(),
                "mean": None if self.mean is None else self.mean.tolist(),
                "max_tries": self.max_tries}


class Fixed:
    """A given disturbance sequence ``w_0, w_1, ...`` (common random numbers, replays).

    Parameters
    ----------
    sequence : array_like, shape (L, nx)
        ``sequence[k]`` is returned at time k; asking for ``k >= L`` raises.
    source : dict, optional
        Provenance recorded in :meth:`to_dict` (e.g. the model and seed it was drawn from).

    Notes
    -----
    The model ignores ``W_k`` and the generator; the simulator checks ``w_k in W_k``.
    """

    name = "fixed"

    def __init__(self, sequence: ArrayLike, *, source: dict[str, Any] | None = None) -> None:
        seq = np.array(sequence, dtype=np.float64)
        if seq.ndim == 1:
            seq = seq.reshape(-1, 1)
        if seq.ndim != 2:
            raise DimensionMismatchError(
                f"`sequence` must have shape (L, nx); got {np.shape(sequence)}"
            )
        if not np.all(np.isfinite(seq)):
            raise InvalidInputError("`sequence` contains NaN or inf")
        seq.setflags(write=False)
        self.sequence = seq
        self.source = dict(source) if source is not None else None

    def __len__(self) -> int:
        """Return the length L of the sequence."""
        return int(self.sequence.shape[0])

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return ``sequence[k]``.

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; not used.

        Returns
        -------
        ndarray, shape (nx,)
            A copy of ``sequence[k]`` (not checked here; :func:`simulate` rejects a point
            outside ``W`` unless ``check_disturbance=False``).
        """
        if not 0 <= k < len(self):
            raise InvalidInputError(
                f"Fixed disturbance `sequence` has length {len(self)}; step k = {k} is beyond it"
            )
        return self.sequence[k].copy()

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": "fixed", "sequence": [[...], ...], "source": ...}``."""
        return {"name": self.name, "sequence": self.sequence.tolist(), "source": self.source}


class CallableModel:
    """A user function ``fn(k, W, rng, context) -> w``.

    Parameters
    ----------
    fn : callable
        Must use only ``rng`` for randomness (reproducibility from the seed).
    name : str
        Label for the record.
    params : dict, optional
        JSON-serialisable parameters recorded in :meth:`to_dict`.
    """

    def __init__(self, fn: _CallableT[..., ArrayLike], *, name: str = "callable",
                 params: dict[str, Any] | None = None) -> None:
        if not callable(fn):
            raise InvalidInputError(f"`fn` must be callable; got {type(fn).__name__}")
        self.fn = fn
        self.name = str(name)
        self.params = dict(params) if params is not None else {}

    def sample(self, k: int, W: Polytope, rng: np.random.Generator,
               context: DisturbanceContext | None = None) -> NDArray[np.float64]:
        """Return ``fn(k, W, rng, context)`` as a float vector.

        Parameters
        ----------
        k : int
            The time step whose disturbance ``w_k`` is drawn.
        W : Polytope
            The disturbance set W_k (its geometry is computed once per object and cached).
        rng : numpy.random.Generator
            The only source of randomness (a run is reproducible from its seed).
        context : DisturbanceContext, optional
            The state and decision in force at ``k``; passed on to ``fn``.

        Returns
        -------
        ndarray, shape (nx,)
            ``fn(k, W, rng, context)`` flattened to a float vector.
        """
        return np.asarray(self.fn(k, W, rng, context), dtype=np.float64).reshape(-1)

    def to_dict(self) -> dict[str, Any]:
        """Return ``{"name": ..., "callable": qualified name, "params": ...}``."""
        fn_name = getattr(self.fn, "__qualname__", type(self.fn).__name__)
        return {"name": self.name, "callable": f"{getattr(self.fn, '__module__', '?')}.{fn_name}",
                "params": self.params}


Callable = CallableModel

_FACTORIES: dict[str, tuple[type, frozenset[str]]] = {
    "uniform": (Uniform, frozenset({"max_tries", "hit_and_run_steps"})),
    "vertices": (Vertices, frozenset()),
    "worst-case": (WorstCase, frozenset()),
    "gaussian": (TruncatedGaussian, frozenset({"sigma", "mean", "max_tries"})),
}
_ALIASES = {"bang-bang": "vertices", "worst_case": "worst-case", "worstcase": "worst-case",
            "truncated-gaussian": "gaussian", "truncated_gaussian": "gaussian"}


def disturbance_from_name(name: str, **params: Any) -> DisturbanceModel:
    """Build a disturbance model from its name (CLI and problem files).

    Parameters
    ----------
    name : str
        ``"uniform"``, ``"vertices"`` (alias ``"bang-bang"``), ``"worst-case"`` or
        ``"gaussian"`` (alias ``"truncated-gaussian"``; requires ``sigma``).
    **params
        Constructor parameters of that model; unknown names raise.

    Raises
    ------
    InvalidInputError
        Unknown model name or parameter, or a missing required parameter.
    """
    key = _ALIASES.get(str(name).lower(), str(name).lower())
    if key not in _FACTORIES:
        raise InvalidInputError(
            f"unknown disturbance model `name` {name!r}; expected one of {sorted(_FACTORIES)}"
        )
    cls, allowed = _FACTORIES[key]
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise InvalidInputError(
            f"unknown parameter(s) {unknown} for disturbance model {key!r}; "
            f"allowed: {sorted(allowed)}"
        )
    if key == "gaussian":
        if "sigma" not in params:
            raise InvalidInputError("disturbance model 'gaussian' requires the parameter `sigma`")
        sigma = params.pop("sigma")
        return TruncatedGaussian(sigma, **params)
    model: DisturbanceModel = cls(**params)
    return model
