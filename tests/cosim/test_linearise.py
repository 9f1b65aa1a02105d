"""The linearised co-simulation (cemg.cosim.linearise, cemg.study.transfer) against independent references:
closed forms of the ERA and of the discrete transfer, the central difference's independence of its kick, and
the time-domain model itself (the master's compiled loop): the load-ripple sidebands in the stator current
at 25 lb and at the rated load, and the electromechanical mode against a ring-down fitted by least squares."""
import math

import numpy as np
import pytest

from cemg.cosim.linearise import ImpulseResponse, SteppedSystem, era, impulse_response
from cemg.cosim.scenario import ScenarioError
from cemg.study import transfer
from cemg.study.case import Case

H = 1e-5
RATED_NM = 60.0   # the default motor's rating at the gear shaft (docs/detectability_map.md)


def test_era_recovers_a_damped_oscillation_and_a_real_pole():
    """Markov parameters of x'' + 2 zeta w x' + w^2 x plus a real pole, sampled exactly: ERA gives back
    f_n = 27.7 Hz, zeta = 0.1 and the real pole's 12 Hz (to 1e-6)."""
    k = np.arange(60000)
    wn, zeta = 2 * np.pi * 27.7, 0.1
    s = complex(-zeta * wn, wn * math.sqrt(1 - zeta ** 2))
    y = np.real(np.exp(s * k * H) * (1 - 2j)) + 0.3 * np.exp(-2 * np.pi * 12.0 * k * H)
    modes = era(y, 3, H, decimate=200)
    osc = [m for m in modes if m.zeta < 0.99][0]
    real = [m for m in modes if m.zeta > 0.99][0]
    assert abs(osc.f_n_hz - 27.7) < 1e-6 * 27.7 and abs(osc.zeta - 0.1) < 1e-6
    assert abs(real.f_n_hz - 12.0) < 1e-6 * 12.0


def test_frequency_response_is_the_z_transform_of_the_markov_parameters():
    """g[k] = a^k (a first-order discrete system): G(f) = exp(-j w h) / (1 - a exp(-j w h)) in closed form."""
    a = 0.999
    r = ImpulseResponse("x.u", ["y"], (a ** np.arange(40000))[:, None], np.zeros((40000, 1)),
                        np.arange(40000) * H, np.zeros(1), H)
    for f in (0.0, 25.0, 310.0):
        z = np.exp(-2j * np.pi * f * H)
        assert abs(r.frequency_response(f, "y")[0] - z / (1 - a * z)) < 1e-9 * abs(z / (1 - a * z))


@pytest.fixture(scope="module")
def drive_25lb():
    return transfer.linearise(Case(gear_torque_Nm=2.825))


@pytest.fixture(scope="module")
def system_25lb():
    sc = transfer.linear_scenario(Case(gear_torque_Nm=2.825), settle_time_s=0.05)
    with SteppedSystem(sc) as system:
        system.settle()
        yield system


def test_central_difference_does_not_depend_on_its_kick(system_25lb):
    """The impulse response with a kick of 10 % and of 2.5 % of the load agree to 1e-5 of their peak: the
    kicks are in the linear range and the difference is not rounding noise. The state comes back: a second
    identification from the same point gives the same bits."""
    a = impulse_response(system_25lb, transfer.LOAD_INPUT, transfer.RECORD, 0.02, 0.2825)
    b = impulse_response(system_25lb, transfer.LOAD_INPUT, transfer.RECORD, 0.02, 0.070625)
    again = impulse_response(system_25lb, transfer.LOAD_INPUT, transfer.RECORD, 0.02, 0.2825)
    assert np.array_equal(a.g, again.g)
    for i in range(len(transfer.RECORD)):
        peak = np.abs(a.g[:, i]).max()
        assert peak > 0
        assert np.abs(a.g[:, i] - b.g[:, i]).max() < 1e-5 * peak, transfer.RECORD[i]


def test_compiled_steps_are_the_python_steps_bit_for_bit(system_25lb):
    """The identification steps through the master's compiled loop; its rows equal those of the Python
    step (the reference, the same calls) from the same saved state, bit for bit, and the state comes back."""
    start = system_25lb.save()
    compiled = system_25lb.run(500, transfer.RECORD)
    system_25lb.restore(start)
    python = []
    for _ in range(500):
        system_25lb.step()
        python.append([system_25lb.get(*q.split(".", 1)) for q in transfer.RECORD])
    system_25lb.restore(start)
    system_25lb.free_state(start)
    assert np.array_equal(compiled, np.array(python))


def test_bad_input_names_the_variable(system_25lb):
    with pytest.raises(ScenarioError, match="'mechanical.w_m' is not an input"):
        impulse_response(system_25lb, "mechanical.w_m", transfer.RECORD, 0.01, 0.1)
    with pytest.raises(ScenarioError, match="no variable 'electrical.nope'"):
        impulse_response(system_25lb, transfer.LOAD_INPUT, ["electrical.nope"], 0.01, 0.1)
    with pytest.raises(ValueError, match="delta = 0"):
        impulse_response(system_25lb, transfer.LOAD_INPUT, transfer.RECORD, 0.01, 0)


def test_a_scenario_with_an_input_table_is_refused():
    sc = transfer.linear_scenario(Case(gear_torque_Nm=2.825))
    sc.input_file = sc.base_dir / "load.csv"
    with pytest.raises(ScenarioError, match=r"\[inputs\] table cannot be linearised"):
        SteppedSystem(sc)


@pytest.mark.slow
@pytest.mark.parametrize("torque_Nm", [2.825, RATED_NM], ids=["25lb", "rated"])
def test_ripple_sidebands_agree_with_the_time_domain(torque_Nm, drive_25lb):
    """A 1 % load-torque ripple at 25 Hz on the gear shaft: the linear model's current sidebands at
    f_s -+ 25 Hz agree with the time-domain model (Brake ripple against a constant brake) within 0.5 dB, and
    its speed and vibration lines within 0.5 dB, at 25 lb and at the rated load."""
    case = Case(gear_torque_Nm=torque_Nm)
    lin = drive_25lb if torque_Nm == 2.825 else transfer.linearise(case)
    predicted = lin.transfer(25.0, 0.01 * torque_Nm)
    measured = transfer.time_domain_transfer(case, 0.01, 25.0)
    assert abs(predicted.lower_dbc - measured.lower_dbc) < 0.5, (predicted, measured)
    assert abs(predicted.upper_dbc - measured.upper_dbc) < 0.5, (predicted, measured)
    assert abs(20 * math.log10(predicted.w_m_rad_s / measured.w_m_rad_s)) < 0.5, (predicted, measured)
    assert abs(20 * math.log10(predicted.y_p_m / measured.y_p_m)) < 0.5, (predicted, measured)


@pytest.mark.slow
def test_electromechanical_mode_agrees_with_a_ring_down(drive_25lb):
    """The linear model's electromechanical mode (ERA) against a 5 % load step in the time-domain model,
    its speed fitted by least squares: frequency within 2 %, damping ratio within 10 %; and the mode lies
    near f_p (between 20 and 35 Hz) with a damping ratio between 0.05 and 0.2."""
    mode = drive_25lb.electromechanical_mode()
    fitted = transfer.ring_down(Case(gear_torque_Nm=2.825))
    assert abs(mode.f_n_hz - fitted.f_n_hz) < 0.02 * fitted.f_n_hz, (mode, fitted)
    assert abs(mode.zeta - fitted.zeta) < 0.1 * fitted.zeta, (mode, fitted)
    assert 20.0 < mode.f_n_hz < 35.0 and 0.05 < mode.zeta < 0.2


@pytest.mark.slow
def test_friction_share_agrees_with_time_domain_runs_with_mu_0(drive_25lb):
    """The linear model with the sliding friction switched off (mu = 0) against the time-domain model with
    mu = 0: the sidebands within 0.5 dB, and the change that friction makes to them (the friction path's
    share) the same in both to 0.2 dB."""
    case = Case(gear_torque_Nm=2.825)
    full_lin = drive_25lb.transfer(25.0, 0.02825)
    off_lin = transfer.linearise(case, gear={"mu": 0.0}).transfer(25.0, 0.02825)
    full_td = transfer.time_domain_transfer(case, 0.01, 25.0)
    off_td = transfer.time_domain_transfer(case, 0.01, 25.0, gear={"mu": 0.0})
    for side in ("lower_dbc", "upper_dbc"):
        assert abs(getattr(off_lin, side) - getattr(off_td, side)) < 0.5, (off_lin, off_td)
        change_lin = getattr(full_lin, side) - getattr(off_lin, side)
        change_td = getattr(full_td, side) - getattr(off_td, side)
        assert abs(change_lin - change_td) < 0.2, (side, change_lin, change_td)


@pytest.mark.slow
def test_a_crack_acts_on_the_motor_as_one_torque_line(drive_25lb):
    """A 60 % crack at 25 lb, with sliding friction and without (mu = 0): its two current sidebands at
    f_s -+ f_p, each divided by the linear model's transfer of a gear-shaft torque line at f_p, give the same
    torque to 0.5 dB (the linear model's asymmetry of the two sidebands is the crack's), and friction raises
    that torque (the time-domain claim of a friction path: more than 3 dB)."""
    case = Case(crack_percent=60.0, load="25lb")
    full = transfer.crack_lines(case, drive_25lb)
    off = transfer.crack_lines(case, drive_25lb, gear={"mu": 0.0})
    for lines in (full, off):
        assert abs(20 * math.log10(lines.equivalent_lower_Nm / lines.equivalent_upper_Nm)) < 0.5, lines
    assert 20 * math.log10(full.equivalent_lower_Nm / off.equivalent_lower_Nm) > 3.0, (full, off)


@pytest.mark.slow
def test_runout_lines_follow_their_body_and_act_as_a_kinematic_excitation(drive_25lb):
    """20 um of runout at 25 lb. The gear's runout repeats once per gear revolution: its current sidebands stand
    at f_s -+ f_g (f_g = f_p Z_p / Z_g), while at f_s -+ f_p they are at the numerical floor. Each runout acts
    on the motor as one gear-shaft torque line (both sidebands give the same torque to 0.1 dB). A runout is a
    transmission error e sin(2 pi f t) that the shafts must follow, so the torque it takes is an inertia times
    the acceleration (2 pi f)^2 e: equal runouts on the pinion and the gear give equivalent torques in the
    ratio (f_p / f_g)^2 (to 2 %), an independent kinematic reference for the line and its frequency."""
    gear = Case(gear_torque_Nm=2.825, gear_runout_um=20.0)
    pinion = Case(gear_torque_Nm=2.825, pinion_runout_um=20.0)
    assert transfer.fault_body(gear) == "gear" and transfer.fault_body(pinion) == "pinion"
    at_fg = transfer.crack_lines(gear, drive_25lb, body="gear", duration_s=1.0)
    at_fp = transfer.crack_lines(gear, drive_25lb, body="pinion", duration_s=1.0)
    own = transfer.crack_lines(pinion, drive_25lb, duration_s=1.0)
    assert at_fg.f_hz == pytest.approx(at_fg.f_p_hz * 19 / 48, rel=1e-12) and own.f_hz == own.f_p_hz
    assert max(at_fp.lower_dbc, at_fp.upper_dbc) < min(at_fg.lower_dbc, at_fg.upper_dbc) - 60.0, (at_fg, at_fp)
    for lines in (at_fg, own):
        assert abs(20 * math.log10(lines.equivalent_lower_Nm / lines.equivalent_upper_Nm)) < 0.1, lines
    ratio = own.equivalent_lower_Nm / at_fg.equivalent_lower_Nm
    assert ratio == pytest.approx((own.f_hz / at_fg.f_hz) ** 2, rel=0.02), ratio


def test_decomposition_reads_every_fault_at_its_own_line(monkeypatch):
    """The decomposition table gives a fault's own rows for every fault, not only a crack: a crack's rows keep
    their words ("stiffness alone"), a transmission-error fault's say "stiffness and transmission error alone",
    a gear runout is read at f_g, and a healthy case has none. The physics is faked here (the runs are the
    slow tests above); what is tested is which line each case's rows read."""
    bodies = {}

    class Drive:
        torque_Nm = 2.825

        def electromechanical_mode(self):
            return transfer.Mode(27.9, 0.11, 0j)

        def amplification_db(self, f):
            return 9.6

    def lines(case, lin, *, gear=None, duration_s=2.0, body="pinion"):
        bodies.setdefault(case, set()).add(body)
        f = 24.0 * (19 / 48 if body == "gear" else 1.0)
        return transfer.CrackLines(24.0, -70.0, -71.0, 0.01 if gear is None else 0.003, 0.01 if gear is None else 0.003, f)

    monkeypatch.setattr(transfer, "decomposition", lambda case, f, r: (Drive(), None, []))
    monkeypatch.setattr(transfer, "crack_lines", lines)
    cases = {"crack": Case(crack_percent=60.0, gear_torque_Nm=2.825), "spall": Case(spall_depth_um=20.0, spall_length_mm=1.0),
             "gear runout": Case(gear_runout_um=20.0), "healthy": Case()}
    table = transfer.decomposition_table(cases)
    assert "| crack | crack at f_p = 24.000 Hz: full model |" in table
    assert "| crack | crack: stiffness alone (mu = 0) | -70.00 | -71.00 | 0.003 | 30.0 |" in table
    assert "| spall | spall: stiffness and transmission error alone (mu = 0) |" in table
    assert "| spall | spall: sliding friction (full - mu = 0) | | | | 70.0 |" in table
    assert f"| gear runout | gear runout at f_g = {24 * 19 / 48:.3f} Hz: full model |" in table
    assert "| healthy |" not in table
    assert bodies == {cases["crack"]: {"pinion"}, cases["spall"]: {"pinion"}, cases["gear runout"]: {"gear"}}
