"""Staged mixed-mu upper bound: closed forms, Osborne D, D-G LMI (Dinkelbach); all re-certified.

Every stage proposes scalings; :func:`mulft.bounds.certificates.certified_upper` recomputes the bound they
certify on the *original* M in float64 and only that number is kept. Stages:

1. ``sigma``: ``sigma_max(M)`` with ``D = I, G = 0`` (always valid, MATLAB's saturation value).
2. ``exact``: one full block -> ``sigma_max(M)``; one repeated complex scalar -> ``rho(M)`` (the
   eigenvector scaling ``D = V^-H V^-1`` certifies it when M is diagonalisable); one repeated real
   scalar -> ``max |real eigenvalue|`` (exact by ``det(I - delta M) = 0 <=> 1/delta in spec(M)``;
   no finite scalings certify it in general, so ``D, G`` are ``None``).
3. ``osborne``: block Osborne balancing (:func:`mulft.bounds.scalings.osborne`).
4. ``descent``: smoothed L-BFGS descent on ``lambda_max`` of the pencil over D (as ``C^2``) and
   G (:func:`mulft.bounds.descent.dg_descent`), on the balanced matrix below; the fast D-G bound
   (used alone when ``lmi=False``) and the warm start of large LMIs (:func:`lmi_is_large`);
   skipped for small LMIs, where the Dinkelbach iteration alone is cheaper.
5. ``lmi``: Dinkelbach iteration (own structured barrier solver ``solver="ipm"``, falling back
   to Clarabel; or Clarabel throughout with ``solver="clarabel"``) on the D-G GEVP
   (:func:`mulft.bounds.lmi.dinkelbach`) on the balanced, normalised ``M~ = S_c M S_r^-1 / s``
   (``S = D_start^(1/2)``), started from the best scalings so far or from a warm start; the
   result is mapped back (``D = S D~ S``, ``G = s S_r G~ S_c``). After a descent warm start on
   a large LMI the iteration stops once a step gains less than ``tol`` on ``beta^2``.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.certificates import certified_upper, certified_upper_stack
from mulft.bounds.descent import dg_descent
from mulft.bounds.lmi import dinkelbach, dinkelbach_ipm
from mulft.bounds.lmi_batch import dinkelbach_batch
from mulft.bounds.lmi_dense import dense_is_small
from mulft.bounds.scalings import osborne, osborne_stack, scaling_basis

__all__ = ["upper_bound_stages", "lmi_is_large", "dg_upper_batch"]


class _Best:
    def __init__(self):
        self.beta = np.inf
        self.D_r = self.D_c = self.G = None
        self.method = "none"
        self.log = []

    def offer(self, beta, scal, method):
        self.log.append((method, float(beta)))
        if beta < self.beta:
            self.beta = float(beta)
            if scal is None:
                self.D_r = self.D_c = self.G = None
            else:
                self.D_r, self.D_c, self.G = scal
            self.method = method
            return True
        return False


def _real_eig_bound(M):
    lam = np.linalg.eigvals(M)
    scale = max(np.abs(lam).max(), 1e-300)
    real = lam[np.abs(lam.imag) <= 1e-8 * scale]
    if real.size == 0:
        return 0.0, None
    k = int(np.argmax(np.abs(real)))
    return float(abs(real[k])), real[k]


def exact_upper(M, structure: BlockStructure):
    """Closed-form mu for single-block structures: (value, (D_r, D_c, G) or None, name) or None."""
    if len(structure) != 1:
        return None
    b = structure.blocks[0]
    n = M.shape[0]
    if b.kind == "full":
        beta, scal = certified_upper(M, structure, np.eye(M.shape[1]), np.eye(n))
        return beta, scal, "exact:sigma_max"
    if b.kind == "complex":
        lam, V = np.linalg.eig(M)
        rho = float(np.abs(lam).max())
        try:
            if np.linalg.cond(V) < 1e8:
                Vi = np.linalg.inv(V)
                D = Vi.conj().T @ Vi
                D = D / np.trace(D).real * n
                beta, scal = certified_upper(M, structure, D)
                if beta <= rho * (1 + 1e-6):
                    return beta, scal, "exact:spectral_radius"
        except np.linalg.LinAlgError:
            pass
        return rho * (1 + 1e-12), None, "exact:spectral_radius"
    # one repeated real scalar: max |real eigenvalue|; keep near-real eigenvalues (conservative)
    lam = np.linalg.eigvals(M)
    scale = max(np.abs(lam).max(), 1e-300)
    near = lam[np.abs(lam.imag) <= 1e-7 * scale]
    val = float(np.abs(near).max()) * (1 + 1e-12) if near.size else 0.0
    return val, None, "exact:real_eigenvalue"


def lmi_is_large(structure: BlockStructure) -> bool:
    """True when the D-G LMI has many parameters per row of Delta (large repeated blocks).

    The barrier solver's Newton step costs ``O(m^2 n + m^3)`` for ``m`` scaling parameters and
    ``n`` rows; with only 1x1 (or small repeated) blocks ``m <= 2 n`` and the LMI is cheap, with a
    ``k x k`` repeated real block ``m`` grows like ``2 k^2``.

    Parameters
    ----------
    structure : BlockStructure
        The block structure.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar, ComplexScalar
    >>> lmi_is_large(BlockStructure([RealScalar("a"), ComplexScalar("b")]))
    False
    >>> lmi_is_large(BlockStructure([RealScalar("q", 20), ComplexScalar("b")]))
    True
    """
    basis = scaling_basis(structure)
    return basis.n_d + basis.n_g > 4 * basis.nw + 40


def _lmi_stop_rtol(tol: float, large_warm: bool) -> float:
    """Relative gain on ``lambda = beta^2`` below which the Dinkelbach iteration stops.

    Large LMIs warm-started by the descent: ``tol`` (a step that gains less than ``tol`` cannot
    change the convergence verdict). Otherwise ``1e-4 tol`` clipped to ``[1e-8, 1e-3]``: 1e-8 at
    the default ``tol = 1e-4`` (the optimal D-G bound to ~1e-9), coarser only when asked for.
    """
    if large_warm:
        return max(float(tol), 1e-8)
    return float(np.clip(1e-4 * float(tol), 1e-8, 1e-3))


def upper_bound_stages(
    M,
    structure: BlockStructure,
    *,
    lmi: bool = True,
    warm: dict | None = None,
    deadline: float | None = None,
    lower: float = 0.0,
    tol: float = 1e-4,
    solver: str = "ipm",
    descent: bool | None = None,
):
    """Run the upper-bound stages. Returns a dict (beta, D_r, D_c, G, method, status, timings, log).

    ``descent=None`` (default) runs the descent stage only where it pays: when the LMI is skipped
    (``lmi=False``) or large (:func:`lmi_is_large`). On small LMIs (1x1 and small repeated blocks)
    the barrier Dinkelbach iteration from the Osborne scalings is several times cheaper than the
    descent alone. For large LMIs the descent result warm-starts the Dinkelbach iteration, which
    then stops as soon as one SDP improves ``lambda = beta^2`` by less than ``tol`` (the polish
    cannot change the convergence verdict by more than that); ``extra["lmi_stop"]`` says why the
    LMI stopped and ``method`` which stage produced the bound.

    Parameters
    ----------
    M : ndarray
        The matrix.
    structure : BlockStructure
        The block structure.
    lmi : bool
        Run the D-G LMI stage.
    warm : dict, optional
        Scalings of a previous call (warm start).
    deadline : float, optional
        ``time.perf_counter()`` value after which no new stage starts.
    lower : float
        A known lower bound (stops the stages once the gap is within ``tol``).
    tol : float
        Relative gap target.
    solver : {'ipm', 'clarabel'}
        SDP solver of the LMI stage.
    descent : bool, optional
        Run the descent stage (None: where it pays, see above).
    """
    basis = scaling_basis(structure)
    large = lmi_is_large(structure)
    if descent is None:
        descent = (not lmi) or large
    best = _Best()
    timings = {}
    status = "ok"
    t0 = time.perf_counter()
    nw, nz = structure.shape
    best.offer(*certified_upper(M, structure, np.eye(nw), np.eye(nz)), "sigma_max")
    ex = exact_upper(M, structure)
    timings["upper_exact"] = time.perf_counter() - t0
    if ex is not None:
        best.offer(ex[0], ex[1], ex[2])
        if ex[1] is None or ex[2] != "exact:spectral_radius" or best.beta <= ex[0]:
            return _pack(best, status, timings, extra={"exact": True})
    # Osborne
    t1 = time.perf_counter()
    d = osborne(M, structure)
    Dr = np.zeros((nw, nw))
    Dc = np.zeros((nz, nz))
    for i in range(len(structure)):
        rs, cs = structure.row_slice(i), structure.col_slice(i)
        Dr[rs, rs] = d[i] * np.eye(rs.stop - rs.start)
        Dc[cs, cs] = d[i] * np.eye(cs.stop - cs.start)
    best.offer(*certified_upper(M, structure, Dr, Dc), "osborne")
    lmi_done = warm is not None and bool(warm.get("lmi_done"))
    if warm is not None and warm.get("D_r") is not None:
        try:
            best.offer(*certified_upper(M, structure, warm["D_r"], warm["D_c"], warm.get("G")),
                       "lmi_batch" if lmi_done else "warm")
        except (ValueError, np.linalg.LinAlgError):
            pass
    timings["upper_osborne"] = time.perf_counter() - t1
    if lmi_done:  # scalings of this very matrix's LMI (dg_upper_batch), re-certified above
        return _pack(best, status, timings, extra={"lmi_stop": "batched"})
    if best.beta <= (1 + tol) * lower or best.beta == 0 or not (lmi or descent):
        return _pack(best, status, timings)
    # descent and LMI on the balanced, normalised matrix
    x_start = basis.project_d(best.D_r, best.D_c)
    Sr, Sc = basis.block_sqrt(x_start)
    Sri, Sci = basis.block_sqrt(x_start, inverse=True)
    Ms = Sc @ M @ Sri
    s = float(np.linalg.norm(Ms, 2))
    if s == 0 or not np.isfinite(s):
        return _pack(best, status, timings)
    Ms = Ms / s
    G0 = best.G if best.G is not None else np.zeros((nw, nz))
    x0, y0 = basis.x_identity, basis.project_g(Sri @ G0 @ Sci / s)

    def back(x, y):
        Drt, Dct, Gt = basis.D_r(x), basis.D_c(x), basis.G(y)
        return certified_upper(M, structure, Sr @ Drt @ Sr, Sc @ Dct @ Sc, s * (Sr @ Gt @ Sc))

    extra = {}
    warm_started = False
    if descent:
        t2 = time.perf_counter()
        try:
            des = dg_descent(Ms, structure, x0, y0, deadline=deadline)
            if np.isfinite(des["lam"]) and best.offer(*back(des["x"], des["y"]), "descent"):
                x0, y0 = des["x"], des["y"]  # the LMI starts from the descent only if it helped
                warm_started = True
            extra["n_eval_descent"] = des["n_eval"]
        except Exception as exc:  # noqa: BLE001 - a flagged result, never a traceback
            status = "descent_failed: " + solver_failure(exc)
        timings["upper_descent"] = time.perf_counter() - t2
    if not lmi or best.beta <= (1 + tol) * lower:
        return _pack(best, status, timings, extra=extra)
    t2 = time.perf_counter()
    if solver == "ipm":
        try:
            res = dinkelbach_ipm(Ms, structure, x0, y0, deadline=deadline,
                                 gap_tol0=1e-6 if warm_started else 1e-4,
                                 stop_rtol=_lmi_stop_rtol(tol, large and warm_started))
        except Exception as exc:  # noqa: BLE001 - a flagged result, never a traceback
            res = {"x": x0, "y": y0, "lam": np.inf, "n_sdp": 0, "n_newton": 0, "stop": "exception",
                   "status": "solver_failed: " + solver_failure(exc)}
        if res["status"].startswith("solver_failed"):
            extra["lmi_failure"] = "ipm " + res["status"]
            # fall back to Clarabel from the best point reached
            res2 = _clarabel(Ms, structure, res["x"], res["y"], deadline)
            if res2["lam"] <= res["lam"]:
                res = res2
            elif res2["status"] != "ok":
                res["status"] += "; clarabel fallback " + res2["status"]
    else:
        res = _clarabel(Ms, structure, x0, y0, deadline)
    best.offer(*back(res["x"], res["y"]), "lmi")
    timings["upper_lmi"] = time.perf_counter() - t2
    if res["status"] != "ok" and res["status"] != "max_iter":
        status = res["status"]
    extra["n_sdp"] = res["n_sdp"]
    extra["lmi_stop"] = res.get("stop", res["status"])
    extra["n_newton"] = res.get("n_newton", 0)
    return _pack(best, status, timings, extra=extra)


#: exceptions a numerical solver may raise on hard data (anything else is also flagged, with a warning)
_NUMERICAL = (np.linalg.LinAlgError, ValueError, FloatingPointError, ArithmeticError, RuntimeError)


def solver_failure(exc: BaseException) -> str:
    """``"<ExceptionClass>: <message>"`` for a result's status; warns unless ``exc`` is numerical.

    A solver failure becomes a flagged result (the bounds of the other stages stay certified), but
    an exception that looks like a programming error (``TypeError``, ``AttributeError``, ...) is
    also reported as a ``RuntimeWarning`` so that it is not silent.

    Parameters
    ----------
    exc : BaseException
        The caught exception.
    """
    text = f"{type(exc).__name__}: {exc}"
    if not isinstance(exc, _NUMERICAL):
        warnings.warn(f"mu upper-bound solver raised {text}; result flagged", RuntimeWarning,
                      stacklevel=3)
    return text


def _clarabel(Ms, structure, x0, y0, deadline):
    try:
        return dinkelbach(Ms, structure, x0, y0, deadline=deadline)
    except Exception as exc:  # noqa: BLE001 - a flagged result, never a traceback
        return {"x": x0, "y": y0, "lam": np.inf, "n_sdp": 0, "n_newton": 0, "stop": "exception",
                "status": "solver_failed: " + solver_failure(exc)}


def _pack(best, status, timings, extra=None):
    out = {
        "beta": best.beta,
        "D_r": best.D_r,
        "D_c": best.D_c,
        "G": best.G,
        "method": best.method,
        "status": status,
        "timings": timings,
        "log": best.log,
    }
    if extra:
        out.update(extra)
    return out


def dg_upper_batch(Ms, structure: BlockStructure, *, tol: float = 1e-4):
    """Certified D-G upper bounds of many matrices with one structure, LMIs solved in lockstep.

    For each matrix the stages of :func:`upper_bound_stages` without a warm start (``sigma_max``,
    Osborne, the D-G LMI from the better of the two on the balanced matrix), with the Dinkelbach
    iterations of all matrices run together (:func:`mulft.bounds.lmi_batch.dinkelbach_batch`).
    Every matrix starts from its own Osborne scalings, so its bound does not depend on the others.
    The bounds are recomputed and confirmed in float64 by
    :func:`mulft.bounds.certificates.certified_upper`, as in the one-matrix path.

    Parameters
    ----------
    Ms : ndarray (k, nz, nw)
        The matrices.
    structure : BlockStructure
        Their block structure: more than one block, small enough for
        :func:`mulft.bounds.lmi_dense.dense_is_small` (else ``ValueError``).
    tol : float
        Relative gap target (sets the LMI stopping rule as in :func:`upper_bound_stages`).

    Returns
    -------
    list of dict
        Per matrix ``beta`` (certified), ``D_r``, ``D_c``, ``G``, ``method``, ``n_sdp`` and
        ``n_newton``; pass ``dict(D_r=..., D_c=..., G=..., lmi_done=True)`` as ``warm_start`` of
        :func:`mulft.mu` to reuse the certificate for that matrix.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar, ComplexScalar
    >>> st = BlockStructure([RealScalar("a"), ComplexScalar("b")])
    >>> Ms = np.array([[[1.0, 2.0], [0.5, 1.0j]], [[0.2, 1.0], [1.0, 0.3]]], complex)
    >>> [round(r["beta"], 6) for r in dg_upper_batch(Ms, st)] == [
    ...     round(upper_bound_stages(M, st)["beta"], 6) for M in Ms]
    True
    """
    if len(structure) < 2 or not dense_is_small(structure):
        raise ValueError("dg_upper_batch needs a structure of at least two blocks with a small LMI")
    basis = scaling_basis(structure)
    nw, nz = structure.shape
    Ms = np.asarray(Ms, complex)
    k = Ms.shape[0]
    rsz, csz = np.diff(structure.row_offsets), np.diff(structure.col_offsets)
    eye_r, eye_c = np.broadcast_to(np.eye(nw), (k, nw, nw)), np.broadcast_to(np.eye(nz), (k, nz, nz))
    beta, scal = certified_upper_stack(Ms, structure, eye_r, eye_c)
    d = osborne_stack(Ms, structure)
    dr, dc = np.repeat(d, rsz, axis=1), np.repeat(d, csz, axis=1)
    b_os, scal_os = certified_upper_stack(Ms, structure, _diag_stack(dr), _diag_stack(dc))
    method = np.array(["sigma_max"] * k, dtype=object)
    use_os = b_os < beta
    beta = np.where(use_os, b_os, beta)
    scal = tuple(np.where(use_os[:, None, None], a, b) for a, b in zip(scal_os, scal))
    method[use_os] = "osborne"
    n_sdp, n_newton = np.zeros(k, int), np.zeros(k, int)
    # the LMI on the balanced, normalised matrix (start D diagonal: sigma_max or Osborne)
    sr = np.sqrt(np.where(use_os[:, None], dr, 1.0))
    sc = np.sqrt(np.where(use_os[:, None], dc, 1.0))
    Mb = sc[:, :, None] * Ms / sr[:, None, :]
    s = np.linalg.norm(Mb, 2, axis=(1, 2))
    todo = np.nonzero((beta > 0) & np.isfinite(beta) & (s > 0) & np.isfinite(s))[0]
    if todo.size:
        res = dinkelbach_batch(Mb[todo] / s[todo, None, None], structure,
                               np.tile(basis.x_identity, (todo.size, 1)), np.zeros((todo.size, basis.n_g)),
                               stop_rtol=_lmi_stop_rtol(tol, False))
        Drt, Dct = basis.stack_d(np.stack([r["x"] for r in res]))
        Gt = basis.stack_g(np.stack([r["y"] for r in res]).reshape(todo.size, basis.n_g))
        srt, sct, st = sr[todo], sc[todo], s[todo]
        b_lmi, scal_lmi = certified_upper_stack(
            Ms[todo], structure, srt[:, :, None] * Drt * srt[:, None, :],
            sct[:, :, None] * Dct * sct[:, None, :], st[:, None, None] * (srt[:, :, None] * Gt * sct[:, None, :]))
        better = b_lmi < beta[todo]
        for j in np.nonzero(better)[0]:
            i = todo[j]
            beta[i] = b_lmi[j]
            for a, b in zip(scal, scal_lmi):
                a[i] = b[j]
            method[i] = "lmi"
        n_sdp[todo] = [r["n_sdp"] for r in res]
        n_newton[todo] = [r["n_newton"] for r in res]
    return [{"beta": float(beta[i]), "D_r": scal[0][i], "D_c": scal[1][i], "G": scal[2][i],
             "method": str(method[i]), "n_sdp": int(n_sdp[i]), "n_newton": int(n_newton[i])}
            for i in range(k)]


def _diag_stack(v):
    out = np.zeros(v.shape + v.shape[-1:], complex)
    idx = np.arange(v.shape[-1])
    out[:, idx, idx] = v
    return out
