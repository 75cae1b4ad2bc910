"""Fuel ranges across a drain-segment boundary: one physical piece per segment, interior worst case."""

import numpy as np
import pytest

from lft_builders.cases.heavy_store.model import heavy_store_wing
from lft_builders.study.fuel_pieces import drain_pieces, fuel_piece_models, segment_bounds


def test_segments_and_pieces():
    assert segment_bounds() == {"middle": (1300.0, 2600.0), "aft": (650.0, 1300.0), "forward": (0.0, 650.0)}
    assert drain_pieces(1100, 1500) == [(1100.0, 1300.0, "aft"), (1300.0, 1500.0, "middle")]
    assert drain_pieces(500, 1400) == [(500.0, 650.0, "forward"), (650.0, 1300.0, "aft"),
                                       (1300.0, 1400.0, "middle")]
    assert drain_pieces(1800, 2200) == [(1800.0, 2200.0, "middle")]
    for bad in ((1500, 1100), (-1, 100), (2000, 2700), (1000, 1000)):
        with pytest.raises(ValueError, match="fuel range"):
            drain_pieces(*bad)


def test_piece_models_are_the_physical_mass_at_every_fuel():
    """Each piece's affine mass equals the exact FE mass of the tank's real drain state (projected
    on the row's modes) at both ends and inside; one slope over the whole range does not."""
    m = heavy_store_wing(1300.0)
    pieces = fuel_piece_models(m, 1100.0, 1500.0, 1300.0)
    assert [(p.lower, p.upper, p.nominal, seg) for _, p, seg in pieces] == \
        [(1100.0, 1300.0, 1300.0, "aft"), (1300.0, 1500.0, 1300.0, "middle")]
    for base, par, _ in pieces:
        assert np.allclose(base.C, m.modal.C)  # same pylon damping in every piece
        for x in np.linspace(par.lower, par.upper, 5):
            exact = m.modal_in_basis(x).M
            assert np.max(np.abs(base.M + (x - par.nominal) * par.dM - exact)) < 1e-12
    # the single aft slope used over [1100, 1500] misses the middle compartment's mass path
    aft = pieces[0][1].dM
    wrong = m.modal.M + 200.0 * aft
    assert np.max(np.abs(wrong - m.modal_in_basis(1500.0).M)) > 1e-3


@pytest.fixture(scope="module")
def fef_case():
    from pathlib import Path

    from lft_builders.study.context import StudyContext
    from lft_builders.study.spec import load_study

    ctx = StudyContext(load_study(Path(__file__).resolve().parents[2] / "examples" / "heavy_store.toml"))
    return ctx, ctx.case(1300.0)


def _flutter_mach(ctx, case, modal):
    from lft_builders.flutter.solvers import p_method

    res = p_method(modal, case.rfa(), machs=ctx.machs(case, 81), altitude_m=ctx.altitude())
    return np.inf if res.flutter is None else res.flutter.speed_mps / ctx.condition().speed_of_sound_mps


@pytest.mark.slow
def test_interior_worst_case_at_the_fef_kink(fef_case):
    """1300 +- 200 lb (g 0, stiffness -10 %): the physical flutter Mach is lowest at the FEF kink,
    inside the range; the single aft slope's corner (an overfilled aft compartment at 1500 lb, a
    state the tank cannot have) gives a lower, unphysical value; the pieces' corners hit the kink."""
    ctx, case = fef_case
    m = case.model

    def perturbed(M):
        return m.modal.with_changes(M=0.5 * (M + M.T), K=0.9 * m.modal.K)

    grid = np.linspace(1100.0, 1500.0, 9)
    phys = np.array([_flutter_mach(ctx, case, perturbed(m.modal_in_basis(f).M)) for f in grid])
    i = int(np.argmin(phys))
    assert grid[i] == 1300.0 and phys[i] < phys[0] - 0.02 and phys[i] < phys[-1] - 0.02
    aft = m.fuel_mass_sensitivity("aft")
    single = _flutter_mach(ctx, case, perturbed(m.modal.M + 200.0 * aft))
    assert single < phys.min() - 0.005  # one slope over the kink: a too-low, unphysical "lowest"
    corners = [_flutter_mach(ctx, case, perturbed(base.M + (x - p.nominal) * p.dM))
               for base, p, _ in fuel_piece_models(m, 1100.0, 1500.0, 1300.0) for x in (p.lower, p.upper)]
    assert min(corners) == pytest.approx(phys.min(), abs=1e-9)
