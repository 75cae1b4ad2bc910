"""npz / MATLAB .mat import and export."""

import numpy as np
import pytest
import scipy.io

from lft_builders.aero.table import GAFTable
from lft_builders.io import load, save
from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import fit_roger

K = np.linspace(0.0, 1.0, 6)


def _table():
    rng = np.random.default_rng(3)
    Q = rng.standard_normal((2, 6, 3, 3)) + 1j * rng.standard_normal((2, 6, 3, 3))
    return GAFTable(K, Q, 1.25, [0.1, 0.4], names=["a", "bb", "ccc"], source="test")


@pytest.mark.parametrize("ext", [".npz", ".mat"])
def test_roundtrip(tmp_path, ext):
    t = _table()
    save(tmp_path / f"t{ext}", t)
    u = load(tmp_path / f"t{ext}")
    np.testing.assert_array_equal(u.Q, t.Q)
    np.testing.assert_array_equal(u.mach, t.mach)
    assert u.b_ref == 1.25 and u.names == ["a", "bb", "ccc"]
    mm = ModalModel(np.diag([1.0, 2.0]), np.diag([3.0, 8.0]), damping_g=[0.01, 0.02], names=["x", "y"])
    save(tmp_path / f"m{ext}", mm)
    v = load(tmp_path / f"m{ext}")
    np.testing.assert_array_equal(v.K, mm.K)
    np.testing.assert_array_equal(v.damping_g, mm.damping_g)
    assert v.names == ["x", "y"]
    r = fit_roger(t, betas=[0.2, 0.5])
    save(tmp_path / f"r{ext}", r)
    w = load(tmp_path / f"r{ext}")
    np.testing.assert_array_equal(w.coefficients, r.coefficients)
    np.testing.assert_allclose(w.evaluate(0.3, mach=0.2), r.evaluate(0.3, mach=0.2))


def test_mat_written_by_hand(tmp_path):
    """A file as a MATLAB user would write it: struct-free variables with a kind tag."""
    Q = np.ones((1, 6, 2, 2)) * (1 + 2j)
    scipy.io.savemat(tmp_path / "h.mat", {"kind": "GAFTable", "k": K, "Q": Q, "b_ref": 0.5,
                                          "mach": np.array([np.nan]), "names": np.array([], dtype=object)})
    t = load(tmp_path / "h.mat")
    assert t.Q.shape == (1, 6, 2, 2) and not t.has_mach and t.names is None


def test_bad_input(tmp_path):
    with pytest.raises(ValueError, match=r"\.npz or \.mat"):
        save(tmp_path / "x.txt", _table())
    with pytest.raises(TypeError, match="GAFTable, ModalModel or RFA"):
        save(tmp_path / "x.npz", 3)
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "none.npz")
    np.savez(tmp_path / "nokind.npz", a=1)
    with pytest.raises(KeyError, match="kind"):
        load(tmp_path / "nokind.npz")
    np.savez(tmp_path / "partial.npz", kind="GAFTable", k=K)
    with pytest.raises(KeyError, match="field .* missing for a GAFTable"):
        load(tmp_path / "partial.npz")
