"""Independent numpy re-verification of mu bounds.

Upper bound (Fan, Tits & Doyle (1991)): ``mu(M) <= beta`` whenever structured scalings exist with::

    A := M^H D_c M + j (G M - M^H G^H),     beta^2 D_r - A  >= 0,   D_r > 0.

:func:`certified_upper` computes, in float64, the smallest such ``beta`` for given scalings (the
largest generalised eigenvalue of the pencil ``(A, D_r)``), inflates ``beta^2`` by the relative
factor :data:`UPPER_INFLATION` (1e-9, i.e. about 5e-10 on beta; MATLAB ``mussv`` uses 5e-7 on
beta) and confirms it by a Cholesky factorisation of ``beta^2 D_r - A``. If that factorisation
fails the inflation is raised tenfold, up to 1e-5, before the certificate is refused. Bounds that
an optimiser or SDP solver *claims* are never reported: only these recomputed values.

Lower bound: a perturbation ``delta`` with the structure, such that ``I - M delta`` is singular to
rounding (``sigma_min(I - M delta) <= LOWER_RTOL * (1 + ||M|| ||delta||)``), gives
``mu(M) >= 1 / ||delta||`` (:func:`verify_lower`).
"""

from __future__ import annotations

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.prescale import exact_scale, max_exponent
from mulft.bounds.scalings import scaling_basis

__all__ = ["verify_upper", "verify_lower", "certified_upper", "check_matrix", "UPPER_INFLATION",
           "certified_upper_stack", "verify_upper_stack"]

#: relative inflation of the certified beta^2 (the reported upper bound is sqrt of it)
UPPER_INFLATION = 1e-9
#: relative tolerance on sigma_min(I - M delta) accepted as "singular"
LOWER_RTOL = 1e-10


def check_matrix(M, structure: BlockStructure) -> np.ndarray:
    """Validate ``M`` against ``structure``; return it as a complex ndarray.

    Parameters
    ----------
    M : array_like
        The matrix.
    structure : BlockStructure
        The block structure it must fit.
    """
    if not isinstance(structure, BlockStructure):
        raise TypeError(f"structure must be a BlockStructure, got {type(structure).__name__}")
    if len(structure) == 0:
        raise ValueError("structure has no blocks")
    try:
        M = np.asarray(M, dtype=complex)
    except (TypeError, ValueError):
        raise TypeError("M must be a numeric matrix") from None
    want = structure.shape[::-1]
    if M.ndim != 2 or M.shape != want:
        raise ValueError(
            f"M must have shape {want} (structure.shape reversed: Delta is {structure.shape}), "
            f"got {M.shape}"
        )
    if not np.all(np.isfinite(M)):
        raise ValueError("M contains NaN or inf")
    return M


def _split_d(D, basis):
    if isinstance(D, (tuple, list)):
        if len(D) != 2:
            raise ValueError("D must be a matrix or a pair (D_r, D_c)")
        D_r, D_c = (np.asarray(a, dtype=complex) for a in D)
    else:
        D_r = np.asarray(D, dtype=complex)
        if basis.nw != basis.nz:
            raise ValueError("non-square structure: pass D as a pair (D_r, D_c)")
        D_c = D_r
    if D_r.shape != (basis.nw, basis.nw) or D_c.shape != (basis.nz, basis.nz):
        raise ValueError(
            f"D_r must be {basis.nw}x{basis.nw} and D_c {basis.nz}x{basis.nz}, "
            f"got {D_r.shape} and {D_c.shape}"
        )
    return D_r, D_c


def _in_structure(D_r, D_c, G, basis, rtol=1e-10) -> bool:
    """True when (D_r, D_c, G) lie in the scaling sets (up to relative rtol)."""
    x = basis.project_d(D_r, D_c)
    scale = max(np.abs(D_r).max(), np.abs(D_c).max(), 1e-300)
    if np.abs(basis.D_r(x) - D_r).max() > rtol * scale or np.abs(basis.D_c(x) - D_c).max() > rtol * scale:
        return False
    if G is not None and np.any(G != 0):
        y = basis.project_g(G)
        gs = max(np.abs(G).max(), 1e-300)
        if np.abs(basis.G(y) - G).max() > rtol * max(gs, scale):
            return False
    return True


def _pencil(M, D_c, G):
    A = M.conj().T @ D_c @ M
    if G is not None:
        GM = G @ M
        A = A + 1j * (GM - GM.conj().T)
    return 0.5 * (A + A.conj().T)


def _chol_ok(X) -> bool:
    try:
        np.linalg.cholesky(0.5 * (X + X.conj().T))
        return True
    except np.linalg.LinAlgError:
        return False


def certified_upper(M, structure: BlockStructure, D_r, D_c=None, G=None, *, project: bool = True):
    """The float64-certified upper bound of given scalings.

    Parameters
    ----------
    M : ndarray (nz, nw)
    structure : BlockStructure
    D_r, D_c : ndarray
        Scalings (``D_c`` defaults to ``D_r`` for square structures).
    G : ndarray (nw, nz) or None
    project : bool
        Project the scalings onto the structure first (removes rounding off the blocks).

    Returns
    -------
    beta : float
        Certified bound (``inf`` when no certificate: D not positive definite, non-finite data).
    (D_r, D_c, G) : the (projected) scalings that certify it.
    """
    basis = scaling_basis(structure)
    D_c = D_r if D_c is None else D_c
    D_r = np.asarray(D_r, dtype=complex)
    D_c = np.asarray(D_c, dtype=complex)
    if G is None:
        G = np.zeros((basis.nw, basis.nz), dtype=complex)
    G = np.asarray(G, dtype=complex)
    if project:
        x = basis.project_d(D_r, D_c)
        D_r, D_c = basis.D_r(x), basis.D_c(x)
        G = basis.G(basis.project_g(G))
    scal = (D_r, D_c, G)
    if not (np.all(np.isfinite(D_r)) and np.all(np.isfinite(D_c)) and np.all(np.isfinite(G))):
        return np.inf, scal
    if not np.any(M):
        return 0.0, scal
    A = _pencil(M, D_c, G)
    B = 0.5 * (D_r + D_r.conj().T)
    try:
        L = np.linalg.cholesky(B)
    except np.linalg.LinAlgError:
        return np.inf, scal
    Li = np.linalg.inv(L)  # not scipy's trsm: its threaded build stalls on a busy machine
    C = Li @ A @ Li.conj().T
    lam = float(np.linalg.eigvalsh(0.5 * (C + C.conj().T))[-1])
    # absolute floor: rounding level of the pencil
    floor = 64 * np.finfo(float).eps * (np.linalg.norm(C, 2) + 1e-300)
    lam = max(lam, floor)
    f = UPPER_INFLATION
    while f <= 1e-5 * 1.0001:
        b2 = lam * (1 + f)
        if _chol_ok(b2 * B - A):
            return float(np.sqrt(b2)), scal
        f *= 10
    return np.inf, scal


def verify_upper(M, structure: BlockStructure, D, G, beta) -> bool:
    """Check an upper-bound certificate independently: ``mu(M) <= beta``?

    Checks that ``D`` (a matrix, or a pair ``(D_r, D_c)`` for non-square structures) and ``G`` lie
    in the scaling sets of ``structure``, that ``D_r`` is positive definite, and that
    ``beta^2 D_r - M^H D_c M - j (G M - M^H G^H)`` has a Cholesky factorisation.

    Parameters
    ----------
    M : array_like
        The matrix.
    structure : BlockStructure
        The block structure.
    D : ndarray or (ndarray, ndarray)
        The D scaling (or ``(D_r, D_c)``).
    G : ndarray or None
        The G scaling (None: zero).
    beta : float
        The claimed upper bound.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, ComplexFull
    >>> s = BlockStructure([ComplexFull("f", 2, 2)])
    >>> M = np.array([[2.0, 2.0], [-1.0, -1.0]])
    >>> verify_upper(M, s, np.eye(2), None, 3.1623), verify_upper(M, s, np.eye(2), None, 3.16)
    (True, False)
    """
    M = check_matrix(M, structure)
    basis = scaling_basis(structure)
    D_r, D_c = _split_d(D, basis)
    if G is not None:
        G = np.asarray(G, dtype=complex)
        if G.shape != (basis.nw, basis.nz):
            raise ValueError(f"G must be {basis.nw}x{basis.nz}, got {G.shape}")
    beta = float(beta)
    if not np.isfinite(beta) or beta < 0:
        return False
    if not _in_structure(D_r, D_c, G, basis):
        return False
    if not _chol_ok(D_r):
        return False
    if beta == 0:
        return not np.any(M)
    # the same inequality times 2^(-2e-f) (exact): normalised M and D keep every product in range
    e, f = max_exponent(M), max(max_exponent(D_r), max_exponent(D_c))
    M, beta = exact_scale(M, -e), float(np.ldexp(beta, -e))
    D_r, D_c = exact_scale(D_r, -f), exact_scale(D_c, -f)
    G = None if G is None else exact_scale(G, -e - f)
    A = _pencil(M, D_c, G)
    return _chol_ok(beta**2 * D_r - A)


def verify_lower(M, structure: BlockStructure, delta, lower=None) -> bool:
    """Check a lower-bound perturbation: structured, and ``I - M delta`` singular to rounding.

    ``sigma_min(I - M delta) <= 1e-10 * (1 + ||M|| ||delta||)`` is accepted as singular. When
    ``lower`` is given, also checks ``||delta|| = 1/lower`` (relative 1e-9).

    Parameters
    ----------
    M : array_like
        The matrix.
    structure : BlockStructure
        The block structure.
    delta : ndarray
        The candidate perturbation.
    lower : float, optional
        The claimed lower bound (checks ``||delta|| = 1/lower``).

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, ComplexScalar
    >>> s = BlockStructure([ComplexScalar("a", 2)])
    >>> M = np.array([[0.0, 1.0], [4.0, 0.0]])      # eigenvalues +-2
    >>> verify_lower(M, s, 0.5 * np.eye(2), 2.0), verify_lower(M, s, 0.4 * np.eye(2))
    (True, False)
    """
    M = check_matrix(M, structure)
    delta = np.asarray(delta)
    if delta.shape != structure.shape or not np.all(np.isfinite(delta)):
        return False
    if not structure.is_admissible(delta, radius=np.inf):
        return False
    nrm = float(np.max(structure.block_norms(delta)))
    if nrm == 0:
        return False
    e = max_exponent(M)  # M delta = (2^-e M)(2^e delta) exactly; ||M|| from the normalised M
    X = np.eye(M.shape[0]) - M @ delta
    try:
        smin = np.linalg.svd(X, compute_uv=False)[-1]
        m_norm = np.linalg.norm(exact_scale(M, -e), 2)
    except np.linalg.LinAlgError:
        return False
    if not np.isfinite(smin) or smin > LOWER_RTOL * (1 + float(np.ldexp(m_norm * nrm, e))):
        return False
    if lower is not None and abs(1.0 / nrm - float(lower)) > 1e-9 * float(lower):
        return False
    return True


def _herm(X):
    return 0.5 * (X + np.swapaxes(X.conj(), -1, -2))


def _chol_ok_stack(X) -> np.ndarray:
    """Per-matrix Cholesky success of a stack of Hermitian matrices (one stacked call when all pass)."""
    X = _herm(X)
    try:
        np.linalg.cholesky(X)
        return np.ones(X.shape[0], bool)
    except np.linalg.LinAlgError:
        return np.array([_chol_ok(x) for x in X], bool)


def certified_upper_stack(Ms, structure: BlockStructure, D_r, D_c, G=None):
    """:func:`certified_upper` (with projection) for a stack of matrices and scalings.

    The same float64 computation matrix by matrix (stacked numpy calls); a matrix whose stacked
    factorisation fails is redone by :func:`certified_upper` itself.

    Parameters
    ----------
    Ms : ndarray (k, nz, nw)
        The matrices.
    structure : BlockStructure
        Their block structure.
    D_r, D_c : ndarray (k, nw, nw), (k, nz, nz)
        Scalings.
    G : ndarray (k, nw, nz), optional
        G scalings (zero when None).

    Returns
    -------
    beta : ndarray (k,)
        Certified bounds (``inf`` where nothing is certified).
    (D_r, D_c, G) : the projected scalings, stacked.
    """
    basis = scaling_basis(structure)
    Ms = np.asarray(Ms, complex)
    k = Ms.shape[0]
    D_r, D_c = np.asarray(D_r, complex), np.asarray(D_c, complex)
    G = np.zeros((k, basis.nw, basis.nz), complex) if G is None else np.asarray(G, complex)
    num = (np.einsum("pij,kij->kp", basis.Er.conj(), D_r).real
           + np.einsum("pij,kij->kp", basis.Ec.conj(), D_c).real)
    X = num / (np.einsum("pij,pij->p", basis.Er.conj(), basis.Er).real
               + np.einsum("pij,pij->p", basis.Ec.conj(), basis.Ec).real)
    D_r = np.einsum("kp,pij->kij", X, basis.Er)
    D_c = np.einsum("kp,pij->kij", X, basis.Ec)
    if basis.n_g:
        Y = np.einsum("pij,kij->kp", basis.EG.conj(), G).real / np.einsum(
            "pij,pij->p", basis.EG.conj(), basis.EG).real
        G = np.einsum("kp,pij->kij", Y, basis.EG)
    else:
        G = np.zeros_like(G)
    beta = np.full(k, np.inf)
    finite = (np.isfinite(D_r).all(axis=(1, 2)) & np.isfinite(D_c).all(axis=(1, 2))
              & np.isfinite(G).all(axis=(1, 2)))
    Mh = np.swapaxes(Ms.conj(), 1, 2)
    GM = G @ Ms
    A = _herm(Mh @ D_c @ Ms + 1j * (GM - np.swapaxes(GM.conj(), 1, 2)))
    Bm = _herm(D_r)
    redo = ~finite | ~np.any(Ms, axis=(1, 2))
    try:
        L = np.linalg.cholesky(np.where(redo[:, None, None], np.eye(basis.nw), Bm))
    except np.linalg.LinAlgError:
        L, redo = None, np.ones(k, bool)
    if L is not None:
        Li = np.linalg.inv(L)
        w = np.linalg.eigvalsh(_herm(Li @ A @ np.swapaxes(Li.conj(), 1, 2)))
        lam = np.maximum(w[:, -1], 64 * np.finfo(float).eps * (np.abs(w).max(axis=1) + 1e-300))
        b2 = lam * (1 + UPPER_INFLATION)
        good = _chol_ok_stack(b2[:, None, None] * Bm - A) & ~redo
        beta[good] = np.sqrt(b2[good])
        redo |= ~good
    for i in np.nonzero(redo)[0]:
        beta[i] = certified_upper(Ms[i], structure, D_r[i], D_c[i], G[i], project=False)[0]
    return beta, (D_r, D_c, G)


def verify_upper_stack(Ms, structure: BlockStructure, D_r, D_c, G, beta) -> np.ndarray:
    """:func:`verify_upper` for stacks (same checks, matrix by matrix; stacked Cholesky factors).

    Parameters
    ----------
    Ms : ndarray (k, nz, nw)
        The matrices.
    structure : BlockStructure
        Their block structure.
    D_r, D_c, G : ndarray
        Stacked scalings.
    beta : ndarray (k,)
        The claimed upper bounds.

    Returns
    -------
    ndarray of bool
    """
    basis = scaling_basis(structure)
    beta = np.asarray(beta, float)
    zero = (beta == 0) & ~np.any(Ms, axis=(1, 2))
    ok = np.isfinite(beta) & (beta > 0)
    ok &= np.array([_in_structure(r, c, g, basis) for r, c, g in zip(D_r, D_c, G)], bool)
    ok &= _chol_ok_stack(D_r)
    Mh = np.swapaxes(Ms.conj(), 1, 2)
    GM = G @ Ms
    A = Mh @ D_c @ Ms + 1j * (GM - np.swapaxes(GM.conj(), 1, 2))
    bb = np.where(ok, beta, 1.0) ** 2
    ok &= _chol_ok_stack(bb[:, None, None] * D_r - _herm(A))
    return ok | (zero & _chol_ok_stack(D_r))
