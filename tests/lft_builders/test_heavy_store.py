"""Heavy-store model plumbing: the public beam helpers it uses and the stiffness tuner.

Independent references: Hermite/linear interpolation is exact at the nodes (unit DOF vectors give
unit values there) and reproduces a cubic exactly; the tuner is checked by re-solving the
eigenproblem at its output.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from lft_builders.cases import heavy_store as hs
from lft_builders.structure.beam import goland_wing


def test_point_operator_and_sample_are_exact_at_nodes_and_for_cubics():
    wing = goland_wing(n_elements=4)
    L = wing.planform.semi_span_m / 4
    G, idx = wing.point_operator(2 * L)  # node 2 (start of element 2)
    u = np.zeros(15)
    u[idx] = np.arange(1.0, 7.0)
    np.testing.assert_allclose(G @ u[idx], [1.0, 2.0, 3.0], atol=1e-12)  # the node's own w, w', phi
    # a cubic plunge w = y^3 with w' = 3 y^2 at the nodes is reproduced exactly between them
    y_n = wing.nodes_m[1:]
    phi = np.zeros(12)
    phi[0::3], phi[1::3] = y_n**3, 3 * y_n**2
    ys = np.linspace(0.0, wing.planform.semi_span_m, 17)
    w, dw, ph = wing.sample(phi[:, None], ys)
    np.testing.assert_allclose(w[0], ys**3, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(dw[0], 3 * ys**2, rtol=1e-12, atol=1e-12)
    assert np.all(ph == 0.0)
    # the old private names still work and agree
    G2, idx2 = wing._point_operator(2 * L)
    np.testing.assert_array_equal(G, G2)
    np.testing.assert_array_equal(idx, idx2)


def test_beam_helpers_reject_bad_input():
    wing = goland_wing(n_elements=4)
    with pytest.raises(ValueError, match="y_m must lie"):
        wing.point_operator(7.0)
    with pytest.raises(ValueError, match="12 rows"):
        wing.sample(np.eye(5), [0.0])
    with pytest.raises(ValueError, match="outside"):
        wing.sample(np.eye(12), [-1.0])


def test_tuner_hits_targets_from_a_perturbed_start():
    p0 = replace(hs.HeavyStoreParameters(), ei_root_nm2=0.8 * hs.EI_ROOT_NM2,
                 gj_root_nm2=1.15 * hs.GJ_ROOT_NM2, pylon_pitch_stiffness_nmprad=1.3e7)
    p, f = hs.tune_stiffnesses(p0)
    m = hs.heavy_store_wing(params=p)
    np.testing.assert_allclose(m.frequencies_hz(), hs.TARGET_FREQUENCIES_HZ, rtol=1e-5)
    assert m.mode_kinds == list(hs.MODE_KINDS)
    assert p.ei_root_nm2 == pytest.approx(hs.EI_ROOT_NM2, rel=2e-3)
