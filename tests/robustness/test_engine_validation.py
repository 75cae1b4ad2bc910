"""Bad input to the engine and the structural / flutter front end: a clear error naming the culprit."""

import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.flutter.pk import pk_method
from lft_builders.modal import ModalModel
from mulft.blocks import BlockStructure, ComplexScalar
from mulft.mu import mu
from mulft.stability import robust_stability

S2 = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
M2 = np.array([[0.5, 0.2], [0.1, 0.3]])


# --- BlockStructure.from_blk -----------------------------------------------------------------
@pytest.mark.parametrize("blk, exc, match", [
    ([["a", "b"]], TypeError, r"blk must be an N x 2 array of integers, got \[\['a', 'b'\]\]"),
    ([[1.5, 0]], ValueError, r"blk entries must be integers, got \[\[1.5, 0.0\]\]"),
    ([[1, 0, 0]], ValueError, r"blk must be an N x 2 integer array .* got shape \(1, 3\)"),
    ([], ValueError, r"got shape \(0,\)"),
    ([[0, 0]], ValueError, r"blk row \[0, 0\]: zero-size block"),
])
def test_from_blk_rejects(blk, exc, match):
    with pytest.raises(exc, match=match):
        BlockStructure.from_blk(blk)


# --- mu options ---------------------------------------------------------------------------------
@pytest.mark.parametrize("warm, exc, match", [
    ([1, 2], TypeError, r"warm_start must be a dict .* got list"),
    ({"D": np.eye(2)}, ValueError, r"warm_start has unknown key\(s\) \['D'\]"),
    ({"D_r": np.eye(3)}, ValueError, r"warm_start\['D_r'\] must have shape \(2, 2\) .* got \(3, 3\)"),
    ({"D_r": np.eye(2), "D_c": np.eye(2), "G": np.full((2, 2), np.nan)}, ValueError,
     r"warm_start\['G'\] contains NaN or inf"),
    ({"b": "abc"}, ValueError, r"warm_start\['b'\] must be a numeric array of shape \(2,\), got str"),
    ({"w": np.ones(2)}, ValueError, r"warm_start gives 'w' without 'b'"),
])
def test_malformed_warm_start(warm, exc, match):
    with pytest.raises(exc, match=match):
        mu(M2, S2, warm_start=warm)


def test_warm_start_of_an_earlier_call_is_accepted():
    r = mu(M2, S2)
    assert mu(M2 * 1.01, S2, warm_start=r.warm).converged
    assert mu(M2, S2, warm_start={"b": np.ones(2)}).converged  # w defaults to b


@pytest.mark.parametrize("restarts", [-1, 2.5, True, "4"])
def test_restarts_must_be_a_non_negative_integer(restarts):
    with pytest.raises(ValueError, match=f"restarts must be a non-negative integer, got {restarts!r}"):
        mu(M2, S2, restarts=restarts)


# --- robust_stability frequency grid ------------------------------------------------------------
SYS = (np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[0.0]]),
       BlockStructure([ComplexScalar("a")]))


@pytest.mark.parametrize("omega, exc, match", [
    ([], ValueError, r"omega must be None \(default grid\) or a non-empty 1-D array .* got shape \(0,\)"),
    ([[1.0, 2.0]], ValueError, r"got shape \(1, 2\)"),
    ([1.0, np.nan], ValueError, r"omega must hold finite frequencies >= 0 \(rad/s\), got nan"),
    ([-1.0], ValueError, r"got -1.0"),
    ("fast", TypeError, r"omega must be an array of frequencies \(rad/s\), got str"),
])
def test_robust_stability_rejects_a_bad_grid(omega, exc, match):
    with pytest.raises(exc, match=match):
        robust_stability(SYS, omega=omega)


# --- ModalModel ---------------------------------------------------------------------------------
@pytest.mark.parametrize("args, kw, exc, match", [
    ((np.zeros((0, 0)), np.zeros((0, 0))), {}, ValueError,
     r"mass matrix M must have at least one mode, got shape \(0, 0\)"),
    ((np.eye(2) * (1 + 1j), np.eye(2)), {}, TypeError,
     r"mass matrix M must be real, got complex entries \(max \|imag\| = 1\)"),
    ((np.eye(2), np.eye(2) * (1 + 0.02j)), {}, TypeError, r"stiffness matrix K must be real"),
    ((np.eye(2), np.eye(2), np.diag([0.1, -0.2])), {}, ValueError,
     r"damping matrix C must be positive semi-definite \(no negative damping\), smallest eigenvalue -0.2"),
    ((np.eye(2), np.eye(2)), {"damping_g": -0.01}, ValueError, r"damping_g must be finite and >= 0"),
    ((np.eye(2), np.eye(2)), {"damping_zeta": [0.01, -0.1]}, ValueError, r"damping_zeta must be finite and >= 0"),
    (([["a"]], [[1.0]]), {}, TypeError, r"mass matrix M must be a real numeric matrix"),
])
def test_modal_model_rejects(args, kw, exc, match):
    with pytest.raises(exc, match=match):
        ModalModel(*args, **kw)


def test_modal_model_accepts_complex_dtype_with_zero_imaginary_part():
    mm = ModalModel(np.eye(2) + 0j, np.diag([4.0, 9.0]) + 0j)
    assert mm.M.dtype == float and mm.n_modes == 2


# --- p-k options --------------------------------------------------------------------------------
def _pk_inputs():
    mm = ModalModel(np.eye(2), np.diag([4.0, 25.0]))
    k = np.array([0.0, 0.5, 1.0])
    Q = np.zeros((3, 2, 2), complex) + 0.01 * np.eye(2)
    return mm, GAFTable(k, Q, 1.0)


@pytest.mark.parametrize("kw, match", [
    ({"max_iter": 0}, r"pk_method: max_iter must be an integer >= 1, got 0"),
    ({"max_iter": 2.5}, r"max_iter must be an integer >= 1, got 2.5"),
    ({"tol": -1e-7}, r"pk_method: tol must be a finite number >= 0, got -1e-07"),
    ({"tol": float("nan")}, r"tol must be a finite number >= 0, got nan"),
])
def test_pk_method_options(kw, match):
    mm, tab = _pk_inputs()
    with pytest.raises(ValueError, match=match):
        pk_method(mm, tab, [1.0, 2.0], rho_kgm3=1.0, **kw)


def test_pk_method_one_iteration_is_flagged_not_converged():
    mm, tab = _pk_inputs()
    res = pk_method(mm, tab, [1.0, 2.0], rho_kgm3=1.0, max_iter=1, refine=False)
    assert res.notes["not_converged"] > 0 and not np.all(res.converged)
