"""Coarse finite-element cross-check of the IAM-TVMS single-pair stiffness (the fine one: bench/fe_mesh_stiffness.py)."""
import numpy as np
import pytest

pytest.importorskip("skfem")

from cemg.stiffness import GearPair, ToothModel, Crack, pair_stiffness_along_path  # noqa: E402
from cemg.stiffness import fe  # noqa: E402
from cemg.stiffness.coupling import coupling_model, features, fe_coupling_samples  # noqa: E402

PAIR = GearPair()
S = np.array([-0.0020, -0.0004, 0.0011])        # single-tooth contact zone: near its start, middle, end
F = 39.14                                      # '25 lb' load


@pytest.fixture(scope="module")
def gear_compliance():
    b = fe.hertz_half_width(PAIR, S, F)
    return fe.fe_tooth_compliance(PAIR.gear, PAIR.contact_radius_gear(S), b, None, None, refine=0.7)


@pytest.mark.parametrize("level", [0.0, 60.0])
def test_fe_single_pair_stiffness_within_10_percent(gear_compliance, level):
    b = fe.hertz_half_width(PAIR, S, F)
    tm = ToothModel(PAIR.pinion, crack=Crack(level)) if level else None
    cp = fe.fe_tooth_compliance(PAIR.pinion, PAIR.contact_radius_pinion(S), b, tm, None, refine=0.7)
    k_fe = 1.0 / (cp + gear_compliance + 1.0 / (np.pi * PAIR.pinion.E * PAIR.pinion.face_width))
    k_an = pair_stiffness_along_path(S, level, PAIR, mesh_force=F)["k"]
    assert np.all(np.abs(k_an / k_fe - 1) < 0.10), (k_an, k_fe)


def test_fe_crack_faces_close_under_the_load(gear_compliance):
    """The contact load on the flank above the mouth of the 60 % crack (which starts at the base circle) presses
    the crack shut: a free slit lets its faces interpenetrate (an unphysical, far too compliant tooth, 17-34 %
    off); with frictionless contact of the faces no gap closes below zero and the FE loss of pair stiffness is
    a few percent, as the analytical model gives."""
    g = PAIR.pinion
    tm = ToothModel(g, crack=Crack(60.0))
    crack = fe.crack_segment_global(g, tm)
    s, F_ = -0.0004, F
    r = float(PAIR.contact_radius_pinion(s))
    b = float(fe.hertz_half_width(PAIR, np.array([s]), F_)[0])
    pt, d = fe.contact_on_tooth(g, r)
    gm = fe.build_gear_mesh(g, None, fe.default_size(g, [pt], b / 3.0, 0.7, crack), crack)
    model = fe.GearFE(g, gm)
    f = model.hertz_load(pt, d, b)
    minus, plus, _ = model._crack_contact_rows()
    n = gm.crack_normal

    def gaps(u):
        return (u[plus] - u[minus]) @ n

    u_free = model.solve(f)
    u_con = model.solve_contact(f)
    assert gaps(u_free).min() < -1e-10                  # the free slit closes through itself
    assert gaps(u_con).min() > -1e-4 * np.abs(gaps(u_free)).max()
    assert np.any(model.contact_active) and not np.all(model.contact_active)
    assert f @ u_con < f @ u_free
    # pair stiffness loss at this contact position, FE with contact against the analytical model
    c0 = fe.fe_tooth_compliance(g, np.array([r]), np.array([b]), None, None, refine=0.7)[0]
    i = int(np.argmin(np.abs(S - s)))
    ca = 1.0 / (np.pi * g.E * g.face_width)
    loss_fe = 1 - (c0 + gear_compliance[i] + ca) / (f @ u_con + gear_compliance[i] + ca)
    an = pair_stiffness_along_path(np.array([s, s]), 0.0, PAIR, mesh_force=F)["k"][0]
    loss_an = 1 - pair_stiffness_along_path(np.array([s]), 60.0, PAIR, mesh_force=F)["k"][0] / an
    assert 0.0 < loss_fe < 0.05 and 0.0 < loss_an < 0.05


def test_fe_coupling_coefficients_reproduce_fe():
    g = PAIR.pinion
    r, C = fe_coupling_samples(g, n_pos=4, n_side=None, refine=0.7)
    cm = coupling_model(g)
    fr = features(g, r)
    pred = cm.c_plus(fr[:, None, :], fr[None, :, :])
    assert np.max(np.abs(pred / C - 1)) < 0.05
    assert np.all(C > 0)           # a load on the neighbour deflects the tooth the same way
