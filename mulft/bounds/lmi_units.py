"""Entry/unit description of the D-G LMI basis: the structured Newton systems of the barrier
solver of :mod:`mulft.bounds.lmi_ipm`.

The D-G upper bound of Fan, Tits & Doyle (1991) is an LMI in the scalings ``D`` and ``G``; this
module describes how each scaling entry enters it, so that the Newton gradient and Hessian of a
log-barrier method are gathered from one matrix ``Z`` instead of summed parameter by parameter.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from mulft.blocks import BlockStructure
from mulft.bounds.scalings import scaling_basis

__all__ = ["LMIUnits", "lmi_units", "KRON_MIN"]

KRON_MIN = 4  # repeated blocks at least this large get the Kronecker Hessian


# ---------------------------------------------------------------------------------------------
# Own barrier (path-following) solver for the Dinkelbach SDP, exploiting the structure of the
# LMI basis. With V = [I_nw, M^H] every basis matrix is K = V Phi V^H with a sparse Phi, so the
# Newton gradient tr(Y K_p) and Hessian tr(Y K_p Y K_q) (Y = S^-1) only need Z = V^H Y V.
# The scalings of repeated scalar blocks are handled through their complex *entries*: entry
# (a, b) of a D block enters Phi at two places ((r_a, r_b) with weight lam, (nw+c_a, nw+c_b)
# with -1), of a G block at (r_a, nw+c_b) with -j and (nw+c_a, r_b) with +j. The Hessian over
# entries is four gathers of Z, and the real Hessian over the Hermitian-basis parameters is
# T H_entries T^T with a sparse T (two non-zeros per row): O(n_entries^2), no per-parameter loop.
# Full-block scalings and t ("special" parameters, few) get their Hessian rows from Z Phi_f Z.
# ---------------------------------------------------------------------------------------------
class LMIUnits:
    """Entry/unit description of the LMI basis for one structure.

    Parameters
    ----------
    structure : BlockStructure
        The block structure whose D-G scaling basis is described.
    """

    def __init__(self, structure: BlockStructure):
        basis = scaling_basis(structure)
        nw, nd, ng = basis.nw, basis.n_d, basis.n_g
        self.m = nd + ng + 1
        u1, v1, u2, v2, is_d = [], [], [], [], []
        t_rows, t_cols, t_vals = [], [], []
        special = []  # (param, u, v, phi_is_er, h)
        groups = []  # large repeated blocks: (first entry, k, u offsets, v offsets, is_d)
        e = 0
        g_of_block = dict(basis.g_blocks)
        for i, sl in basis.d_blocks:
            b = structure.blocks[i]
            rs, cs = structure.row_slice(i), structure.col_slice(i)
            if b.is_scalar:
                k = b.rows
                parts = [(sl, True, basis.Er[sl][:, rs, rs])]
                if i in g_of_block:
                    gs = g_of_block[i]
                    parts.append((gs, False, basis.EG[gs][:, rs, cs]))
                for psl, isd, E in parts:
                    off = 0 if isd else nd
                    e0 = e
                    if k >= KRON_MIN:
                        if isd:
                            uo = (rs.start, nw + cs.start)
                            vo = (rs.start, nw + cs.start)
                        else:
                            uo = (rs.start, nw + cs.start)
                            vo = (nw + cs.start, rs.start)
                        groups.append((e0, k, uo, vo, isd, i))
                    for a in range(k):
                        for c in range(k):
                            if isd:
                                u1.append(rs.start + a), v1.append(rs.start + c)
                                u2.append(nw + cs.start + a), v2.append(nw + cs.start + c)
                            else:
                                u1.append(rs.start + a), v1.append(nw + cs.start + c)
                                u2.append(nw + cs.start + a), v2.append(rs.start + c)
                            is_d.append(isd)
                            e += 1
                    Ef = E.reshape(E.shape[0], k * k)
                    pr, ec = np.nonzero(Ef)
                    t_rows.extend(off + psl.start + pr), t_cols.extend(e0 + ec), t_vals.extend(Ef[pr, ec])
            else:
                p = sl.start
                uu = list(range(rs.start, rs.stop)) + [nw + j for j in range(cs.start, cs.stop)]
                ph_er = [True] * b.rows + [False] * b.cols
                hh = [1.0] * b.rows + [-1.0] * b.cols
                special.append((p, np.array(uu), np.array(uu), np.array(ph_er), np.array(hh)))
        self.n_e = e
        self.groups = groups
        in_big = np.zeros(e, bool)
        for e0, k, _, _, _, _ in groups:
            in_big[e0 : e0 + k * k] = True
        self.small = np.nonzero(~in_big)[0]
        self.big = np.nonzero(in_big)[0]
        self.u1, self.v1 = np.array(u1, int), np.array(v1, int)
        self.u2, self.v2 = np.array(u2, int), np.array(v2, int)
        self.is_d = np.array(is_d, bool)
        self.T = sp.csr_matrix((np.array(t_vals, complex), (np.array(t_rows, int), np.array(t_cols, int))),
                               shape=(self.m, self.n_e))
        # t: K_t = I
        special.append((nd + ng, np.arange(nw), np.arange(nw), np.zeros(nw, bool), np.ones(nw)))
        self.special = special
        self.trace_row = np.einsum("pii->p", basis.Er).real
        # small PSD blocks of D (size >= 2) and scalar positivity constraints
        self.psd_blocks = []
        self.kron_psd = []  # large PSD blocks of D: barrier Hessian added in the entry space
        self.pos_params = []
        for i, sl in basis.d_blocks:
            b = structure.blocks[i]
            if b.is_scalar and b.rows > 1:
                rs = structure.row_slice(i)
                if b.rows >= KRON_MIN:
                    e0 = [g[0] for g in groups if g[5] == i and g[4]][0]
                    self.kron_psd.append((sl, basis.Er[sl][:, rs, rs], e0))
                else:
                    self.psd_blocks.append((sl, basis.Er[sl][:, rs, rs]))
            else:
                self.pos_params.append(sl.start)
        self.pos_params = np.array(self.pos_params, int)

    def phis(self, lam):
        return np.where(self.is_d, lam, -1j), np.where(self.is_d, -1.0, 1j)

    def functional(self, Zw, f1, f2, lam, special=None):
        """``[tr(W K_p)]_p`` for all parameters, from ``Zw = V^H W V``."""
        ent = f1 * Zw[self.v1, self.u1] + f2 * Zw[self.v2, self.u2]
        out = np.real(self.T @ ent) if self.n_e else np.zeros(self.m)
        out = np.asarray(out, float).copy()
        for p, u, v, er, h in self.special if special is None else special:
            ph = np.where(er, lam * h, h)
            out[p] += float(np.real(np.sum(ph * Zw[v, u])))
        return out

    def _gather(self, Z, f1, f2, R, C):
        uu, vv, ff = (self.u1, self.u2), (self.v1, self.v2), (f1, f2)
        out = np.zeros((R.size, C.size), complex)
        for a in range(2):
            for b in range(2):
                # H[s,t] += f_a[s] f_b[t] Z[v_b[t], u_a[s]] Z[v_a[s], u_b[t]]
                Zab = Z[vv[a][R][:, None], uu[b][C][None, :]]
                Zba = Z[vv[b][C][None, :], uu[a][R][:, None]]
                out += (ff[a][R][:, None] * ff[b][C][None, :]) * (Zab * Zba)
        return out

    def hessian(self, Z, f1, f2, lam, special=None, psd_inv=()):
        """``[tr(Y K_p Y K_q)]_pq`` from ``Z = V^H Y V``."""
        m = self.m
        H = np.zeros((m, m))
        if self.n_e:
            He = np.empty((self.n_e, self.n_e), complex)
            al = np.arange(self.n_e)
            if self.small.size:
                He[self.small, :] = self._gather(Z, f1, f2, self.small, al)
                if self.big.size:
                    He[np.ix_(self.big, self.small)] = self._gather(Z, f1, f2, self.big, self.small)
            fa = {True: (lam, -1.0), False: (-1j, 1j)}
            for e0, kg, ug, vg, dg, _ in self.groups:
                for e1, kh, uh, vh, dh, _ in self.groups:
                    blk = np.zeros((kg, kg, kh, kh), complex)
                    for a in range(2):
                        for b in range(2):
                            # He[(i,j),(k,l)] += f_a f_b Z[vh_b + l, ug_a + i] Z[vg_a + j, uh_b + k]
                            A = Z[vh[b] : vh[b] + kh, ug[a] : ug[a] + kg]
                            B = Z[vg[a] : vg[a] + kg, uh[b] : uh[b] + kh]
                            blk += (fa[dg][a] * fa[dh][b]) * (A.T[:, None, None, :] * B[None, :, :, None])
                    He[e0 : e0 + kg * kg, e1 : e1 + kh * kh] = blk.reshape(kg * kg, kh * kh)
            for e0, Yb in psd_inv:  # -log det(D_b - eps I): tr(Yb E_ij Yb E_kl) = Yb_li Yb_jk
                kb = Yb.shape[0]
                He[e0 : e0 + kb * kb, e0 : e0 + kb * kb] += (
                    Yb.T[:, None, None, :] * Yb[None, :, :, None]).reshape(kb * kb, kb * kb)
            # H = Re(T He T^T) (T sparse, <= 2 non-zeros per row; contiguous operands for speed)
            W = self.T @ He
            H = np.ascontiguousarray(np.real(self.T @ np.ascontiguousarray(W.T)).T)
        special = self.special if special is None else special
        for p, u, v, er, h in special:
            ph = np.where(er, lam * h, h)
            Zf = (Z[:, u] * ph) @ Z[v, :]
            row = self.functional(Zf, f1, f2, lam, special)
            H[p, :] = row
            H[:, p] = row
        return H


@lru_cache(maxsize=32)
def lmi_units(structure: BlockStructure) -> LMIUnits:
    """The (cached) :class:`LMIUnits` of ``structure``.

    Parameters
    ----------
    structure : BlockStructure
        The block structure.
    """
    return LMIUnits(structure)
