"""The supply as a component: the Grid FMU feeding the InductionMotorV FMU (the InductionMotor's machine with
its phase voltages as inputs).

References: the InductionMotor FMU's own internal supply (the motor fed by a clean Grid must give the same
currents and torque), and the steady-state T-equivalent circuit of the machine (Krause, Wasynczuk & Sudhoff,
Analysis of Electric Machinery and Drive Systems, 3rd ed., section 6.9) evaluated at each component's own
frequency and slip for the Grid's negative sequence and 5th harmonic (superposition: the machine is linear at a
constant speed).
"""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import load_scenario, parse_scenario

H = 1e-5
P = dict(f_s=50.0, R_s=1.405, R_r=1.395, L_ls=0.005839, L_lr=0.005839, L_m=0.1722)
W_SYNC = 2 * math.pi * 50.0 / 2   # rad/s, mechanical synchronous speed of the 4-pole machine
W_M = 0.97 * W_SYNC               # rad/s, the prescribed speed of these runs (slip 3 %)
VOLTAGES = ("v_as", "v_bs", "v_cs", "vq_as", "vq_bs", "vq_cs")


def run(motor: str, settle: float, duration: float, grid: str = "", motor_parameters: str = "",
        connect=VOLTAGES, log=("T_e", "i_as", "i_bs", "i_cs"), w_m: float = W_M, step: float = H):
    """The motor at the prescribed speed w_m (rad/s), alone (InductionMotor) or fed by a Grid (InductionMotorV),
    with the communication step `step` (s); zoh: InductionMotorV holds (v, vq) as the sinusoid through the
    values at the step's start (docs/fmu_interface.md), which an extrapolated step mean would shift."""
    fed = motor == "InductionMotorV"
    unconnected = [v for v in VOLTAGES if v not in connect] if fed else []
    inputs = ", ".join([f"w_m = {w_m!r}"] + [f'{v} = "start"' for v in unconnected])
    text = f"""
[simulation]
step_s = {step}
coupling = "zoh"
settle_time_s = {settle}
duration_s = {duration}
order = ["electrical", "grid"]
[fmus.electrical]
fmu = "{motor}"
inputs = {{ {inputs} }}
{motor_parameters}
""" + (f"""
[fmus.grid]
fmu = "Grid"
{grid}
[connections]
{chr(10).join(f'"electrical.{v}" = "grid.{v}"' for v in connect)}
""" if fed else "") + f"""
[log]
variables = [{", ".join(f'"electrical.{q}"' for q in log)}]
"""
    if not fed:
        text = text.replace('order = ["electrical", "grid"]\n', "")
    return run_scenario(parse_scenario(text, source=f"{motor}_supply.toml"), progress=False, write=False)


def rel_rms(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(b ** 2)))


@pytest.fixture(scope="module")
def internal():
    """The switch-on transient and the approach to steady state: 0.3 s from de-energised windings."""
    return run("InductionMotor", settle=0.0, duration=0.3)


def test_grid_fed_motor_equals_the_internal_supply(internal):
    """A clean Grid and the sinusoidal hold of (v, vq) give the internal supply's currents and torque, including
    the switch-on transient, to 1e-9 relative RMS (what remains is rounding: cos(w t) against
    cos(w t_n) cos(w tau) - sin(w t_n) sin(w tau))."""
    fed = run("InductionMotorV", settle=0.0, duration=0.3)
    for q in ("electrical.i_as", "electrical.T_e"):
        e = rel_rms(fed[q].to_numpy(), internal[q].to_numpy())
        print(f"Grid + InductionMotorV vs internal supply: relative RMS difference {q} {e:.2e}")
        assert e < 1e-9, q


def test_zero_order_hold_of_the_voltage_alone_is_half_a_step_late(internal):
    """Without the quadrature voltages (f_s = 0: the voltage inputs held over the step, the plain FMI reading) the
    motor sees the supply delayed by half a step on average: a phase lag of w h / 2 = 1.6e-3 rad, which shows as a
    current difference of that relative size (measured, not a physical error of the machine)."""
    zoh = run("InductionMotorV", settle=0.0, duration=0.3, motor_parameters="parameters = { f_s = 0.0 }",
              connect=("v_as", "v_bs", "v_cs"))
    lag = 2 * math.pi * 50.0 * H / 2
    e_i = rel_rms(zoh["electrical.i_as"].to_numpy(), internal["electrical.i_as"].to_numpy())
    print(f"zero-order hold vs internal supply: relative RMS difference i_as {e_i:.3e}, T_e "
          f"{rel_rms(zoh['electrical.T_e'].to_numpy(), internal['electrical.T_e'].to_numpy()):.3e}; w h / 2 = {lag:.3e}")
    assert 0.5 * lag < e_i < 2.0 * lag


def circuit_current(v_peak: float, f: float, slip: float) -> complex:
    """Stator current phasor (peak, A) of the T-equivalent circuit at frequency f (Hz) and slip."""
    w = 2 * math.pi * f
    z_r = P["R_r"] / slip + 1j * w * P["L_lr"]
    z_m = 1j * w * P["L_m"]
    return v_peak / (P["R_s"] + 1j * w * P["L_ls"] + z_m * z_r / (z_m + z_r))


def phasors(df, f: float, duration: float):
    """Complex amplitude (peak) at f (Hz) of the three stator currents over a whole number of periods."""
    t = df["time"].to_numpy()
    kernel = np.exp(-2j * math.pi * f * t) * 2 / len(t)
    return [complex(np.sum(df[f"electrical.{p}"].to_numpy() * kernel)) for p in ("i_as", "i_bs", "i_cs")]


def test_unbalance_and_5th_harmonic_drive_the_currents_of_the_equivalent_circuit():
    """Negative sequence (5 %) and 5th harmonic (4 %, itself a negative-sequence set): each drives the current the
    equivalent circuit gives at its frequency and slip (negative sequence at f_s: slip 2 - s; 5th harmonic at 5 f_s
    turning backwards: slip 1 + (1 - s) / 5), to 2 %."""
    duration = 0.2   # 10 periods of 50 Hz, 50 of 250 Hz
    df = run("InductionMotorV", settle=1.0, duration=duration, grid="parameters = { unbalance = 0.05, h5 = 0.04 }")
    amp = math.sqrt(2 / 3) * 400.0
    s = 1 - W_M / W_SYNC
    a = np.exp(2j * math.pi / 3)
    i1 = phasors(df, 50.0, duration)
    i_neg = (i1[0] + a ** 2 * i1[1] + a * i1[2]) / 3       # symmetrical components (Fortescue)
    i_pos = (i1[0] + a * i1[1] + a ** 2 * i1[2]) / 3
    assert abs(i_pos) == pytest.approx(abs(circuit_current(amp, 50.0, s)), rel=0.02)
    assert abs(i_neg) == pytest.approx(abs(circuit_current(0.05 * amp, 50.0, 2 - s)), rel=0.02)
    i5 = phasors(df, 250.0, duration)
    for k in range(3):
        assert abs(i5[k]) == pytest.approx(abs(circuit_current(0.04 * amp, 250.0, 1 + (1 - s) / 5)), rel=0.02), k


def test_grid_rms_output_is_the_rms_of_its_waveform():
    """V_rms (the RMS of v_as^2 + v_bs^2 + v_cs^2 since the start, integrated in the FMU) is V_ll for a balanced
    set and V_ll sqrt(1 + u^2 + h5^2 + h7^2) with unbalance and harmonics (the components are orthogonal over
    whole periods); against the RMS of the logged samples as well."""
    text = """
[simulation]
step_s = 1e-5
duration_s = 0.20001
[fmus.grid]
fmu = "Grid"
parameters = { V_ll = 230.0, unbalance = 0.1, h5 = 0.05, h7 = 0.03, phi5 = 0.4, phi7 = -1.0, phi_neg = 0.3 }
[log]
variables = ["grid.v_as", "grid.v_bs", "grid.v_cs", "grid.V_rms"]
"""
    df = run_scenario(parse_scenario(text, source="grid.toml"), progress=False, write=False)
    assert df["time"].iloc[-1] == pytest.approx(0.2, abs=1e-12)   # 10 whole periods of 50 Hz
    expected = 230.0 * math.sqrt(1 + 0.1 ** 2 + 0.05 ** 2 + 0.03 ** 2)
    assert df["grid.V_rms"].iloc[-1] == pytest.approx(expected, rel=1e-9)
    v2 = sum(df[f"grid.{p}"].to_numpy()[:-1] ** 2 for p in ("v_as", "v_bs", "v_cs"))
    assert math.sqrt(v2.mean()) == pytest.approx(expected, rel=1e-9)


def test_grid_refuses_a_zero_frequency():
    text = """
[simulation]
step_s = 1e-5
duration_s = 0.001
[fmus.grid]
fmu = "Grid"
parameters = { f_s = 0.0 }
[log]
variables = ["grid.v_as"]
"""
    with pytest.raises(Exception, match="f_s"):
        run_scenario(parse_scenario(text, source="grid.toml"), progress=False, write=False)


SCENARIOS = Path(__file__).resolve().parents[2] / "study" / "scenarios"


def shortened(name: str, duration: float = 0.05):
    """A shipped scenario from its start (no settling), for `duration` s."""
    sc = load_scenario(SCENARIOS / f"{name}.toml")
    return dataclasses.replace(sc, settle_time_s=0.0, duration_s=duration, output=None)


def test_shipped_dol_grid_equals_dol():
    """study/scenarios/dol_grid.toml (Grid + InductionMotorV + GearPair) against dol.toml (InductionMotor on its
    internal supply + GearPair), the first 0.05 s of the coupled drive: the same currents, torque and speeds."""
    grid = run_scenario(shortened("dol_grid"), progress=False, write=False)
    dol = shortened("dol")
    assert grid.attrs["metadata"]["coupling"] == "zoh"  # dol_grid.toml holds the voltages (InductionMotorV's hold)
    dol.coupling = "zoh"  # the same coupling on the motor-gear link, or the two drives differ by its error
    dol = run_scenario(dol, progress=False, write=False)
    for q in ("electrical.i_as", "electrical.T_e", "mechanical.w_m", "mechanical.y_p"):
        assert rel_rms(grid[q].to_numpy(), dol[q].to_numpy()) < 1e-9, q


# ---- the source impedance: the Grid's EMF behind R_src, L_src per phase, set on the motor

R_SRC, L_SRC = 0.3, 1.0e-3          # ohm, H: a weak feeder (|Z| = 0.44 ohm, 6 % of the motor's rated impedance)
A_PEAK = math.sqrt(2 / 3) * 400.0   # V, the Grid's phase peak
W_E = 2 * math.pi * 50.0            # rad/s
IMPEDANCE = f"parameters = {{ R_src = {R_SRC}, L_src = {L_SRC} }}"
TERMINAL = ("T_e", "i_as", "i_bs", "i_cs", "v_as_t", "v_bs_t", "v_cs_t", "E_in", "E_cu", "E_mech", "W_mag")


def stationary_frame_reference(t, w_m: float, R_src: float, L_src: float):
    """Krause, Wasynczuk & Sudhoff (3rd ed., 6.5-6.6) in the stationary frame (amplitude-invariant space vectors
    x = (2/3)(x_a + a x_b + a^2 x_c), so x_a = Re x for a zero-sum set), with the *machine's own* flux linkages
    as states and the source outside it: v_t = e - R_src i_s - L_src di_s/dt = R_s i_s + dpsi_s/dt,
    dpsi_r/dt = -R_r i_r + j w_r psi_r, psi_s = L_S i_s + L_m i_r, psi_r = L_m i_s + L_R i_r. The terminal
    equation, with di_s/dt = (L_R dpsi_s/dt - L_m dpsi_r/dt) / D, is solved for dpsi_s/dt at every evaluation
    (no lumping), by scipy's DOP853 from zero flux. Returns i_as, T_e = (3/2)(P/2) Im(conj(psi_s) i_s) and
    v_as_t at the times t (s)."""
    from scipy.integrate import solve_ivp

    R_s, R_r, L_m = P["R_s"], P["R_r"], P["L_m"]
    L_S, L_R = P["L_ls"] + L_m, P["L_lr"] + L_m
    D = L_S * L_R - L_m ** 2
    w_r = 2 * w_m   # electrical rotor speed of the 4-pole machine

    def derivatives(tt, y):
        ps, pr = complex(y[0], y[1]), complex(y[2], y[3])
        i_s, i_r = (L_R * ps - L_m * pr) / D, (L_S * pr - L_m * ps) / D
        dpr = -R_r * i_r + 1j * w_r * pr
        e = A_PEAK * np.exp(1j * W_E * tt)
        dps = (e - (R_s + R_src) * i_s + L_src * L_m * dpr / D) / (1 + L_src * L_R / D)
        return dps, dpr, i_s, e

    def f(tt, y):
        dps, dpr, _, _ = derivatives(tt, y)
        return [dps.real, dps.imag, dpr.real, dpr.imag]

    sol = solve_ivp(f, (0.0, t[-1]), [0.0] * 4, t_eval=t, method="DOP853", rtol=1e-12, atol=1e-12)
    i_as, T_e, v_t = (np.empty(len(t)) for _ in range(3))
    for k, tt in enumerate(t):
        dps, _, i_s, _ = derivatives(tt, sol.y[:, k])
        ps = complex(sol.y[0, k], sol.y[1, k])
        i_as[k], T_e[k] = i_s.real, 1.5 * 2 * (ps.conjugate() * i_s).imag
        v_t[k] = (R_s * i_s + dps).real
    return i_as, T_e, v_t


@pytest.mark.parametrize("w_m", [0.0, W_M], ids=["locked_rotor", "slip_3pc"])
def test_source_impedance_agrees_with_a_stationary_frame_model(w_m):
    """The Grid's EMF behind R_src = 0.3 ohm, L_src = 1 mH, the switch-on transient of the de-energised machine over
    0.1 s, locked and at 3 % slip: i_as, T_e and the terminal voltage v_as_t agree with the independent stationary
    frame model (the source kept outside the machine) to 1e-6 relative RMS; the FMU's power balance
    E_in = E_cu + E_mech + W_mag (source losses and field energy included) holds to 1e-6 of E_in."""
    df = run("InductionMotorV", settle=0.0, duration=0.1, motor_parameters=IMPEDANCE, log=TERMINAL, w_m=w_m)
    t = df["time"].to_numpy()
    i_as, T_e, v_t = stationary_frame_reference(t, w_m, R_SRC, L_SRC)
    # v_as_t from the first step on (at t = 0 the motor's output comes from its inputs' start values, 0)
    for q, ref in (("i_as", i_as), ("T_e", T_e), ("v_as_t", v_t)):
        e = rel_rms(df[f"electrical.{q}"].to_numpy()[1:], ref[1:])
        print(f"source impedance, w_m = {w_m:.2f} rad/s: {q} vs stationary-frame model, relative RMS {e:.2e}")
        assert e < 1e-6, q
    last = df.iloc[-1]
    balance = last["electrical.E_in"] - last["electrical.E_cu"] - last["electrical.E_mech"] - last["electrical.W_mag"]
    assert abs(balance) < 1e-6 * abs(last["electrical.E_in"])


def test_zero_source_impedance_gives_the_emf_at_the_terminals():
    """R_src = L_src = 0 (the defaults): the terminal voltages are the Grid's EMF (to rounding: the motor continues
    the voltage of t_n over the step by its sinusoidal hold), and setting the zeros explicitly changes no bit."""
    log = ("T_e", "i_as", "E_cu", "W_mag", "v_as_t", "v_bs_t", "v_cs_t")
    default = run("InductionMotorV", settle=0.0, duration=0.02, log=log)
    zeros = run("InductionMotorV", settle=0.0, duration=0.02, log=log,
                motor_parameters="parameters = { R_src = 0.0, L_src = 0.0 }")
    # from the first step on: the sample at t = 0 is the motor's initial output, from its inputs' start values (0)
    t = default["time"].to_numpy()[1:]
    for k, p in enumerate("abc"):
        emf = A_PEAK * np.cos(W_E * t - k * 2 * math.pi / 3)
        assert np.max(np.abs(default[f"electrical.v_{p}s_t"].to_numpy()[1:] - emf)) < 1e-12 * A_PEAK, p
    for q in default.columns:
        assert np.array_equal(default[q].to_numpy(), zeros[q].to_numpy()), q


def test_source_impedance_is_lumped_into_the_stator_exactly():
    """Lumping, bit for bit: R_src, L_src on the motor give the currents, torque and energies of the motor with
    R_s + R_src and L_ls + L_src (values whose binary sums are exact: 1.25 + 0.25 ohm, 2^-8 + 2^-9 H)."""
    log = ("T_e", "i_as", "i_bs", "i_ar", "E_in", "E_cu", "W_mag")
    split = run("InductionMotorV", settle=0.0, duration=0.02, log=log,
                motor_parameters="parameters = { R_s = 1.25, R_src = 0.25, L_ls = 0.00390625, L_src = 0.001953125 }")
    lumped = run("InductionMotorV", settle=0.0, duration=0.02, log=log,
                 motor_parameters="parameters = { R_s = 1.5, L_ls = 0.005859375 }")
    for q in split.columns:
        assert np.array_equal(split[q].to_numpy(), lumped[q].to_numpy()), q


def test_terminal_voltage_is_the_emf_less_the_drop_in_the_source():
    """v_as_t = e_a - R_src i_as - L_src di_as/dt over the switch-on transient, with di/dt taken here by a centred
    difference of the logged i_as: the residual is the difference's own error, second order in its spacing (it
    grows 4 times from spacing h to 2h, within 3 to 5), and below 1e-4 of the L_src di/dt drop at spacing h."""
    df = run("InductionMotorV", settle=0.0, duration=0.05, motor_parameters=IMPEDANCE, log=TERMINAL)
    t, i, v_t = (df[c].to_numpy() for c in ("time", "electrical.i_as", "electrical.v_as_t"))
    e = A_PEAK * np.cos(W_E * t)

    def residual(k):   # centred difference over +-k samples
        di = (i[2 * k:] - i[:-2 * k]) / (t[2 * k:] - t[:-2 * k])
        s = slice(k, len(t) - k)
        r = v_t[s] - (e[s] - R_SRC * i[s] - L_SRC * di)
        return float(np.sqrt(np.mean(r[2:] ** 2))), float(np.sqrt(np.mean((L_SRC * di) ** 2)))

    (r1, drop), (r2, _) = residual(1), residual(2)
    print(f"v_t - (e - R i - L di/dt): RMS {r1:.2e} V at spacing h, {r2:.2e} V at 2h (ratio {r2 / r1:.2f}); "
          f"RMS L di/dt {drop:.2f} V")
    assert r1 < 1e-4 * drop
    assert 3.0 < r2 / r1 < 5.0


def steady_phasors(df, names):
    """Complex amplitudes (peak) at 50 Hz of the logged quantities over the last whole periods."""
    t = df["time"].to_numpy()
    kernel = np.exp(-1j * W_E * t) * 2 / len(t)
    return [complex(np.sum(df[f"electrical.{q}"].to_numpy() * kernel)) for q in names]


@pytest.mark.parametrize("w_m,label", [(0.0, "start (locked rotor)"), (W_M, "loaded (3 % slip)")],
                         ids=["starting", "loading"])
def test_voltage_dip_matches_the_phasor_estimate(w_m, label):
    """At steady state the drop across the source, |E - V_t|, is |I| |R_src + j w L_src| (phasors of the logged
    current and terminal voltage); and the terminal voltage |V_t| is the equivalent circuit's, |E - Z_src I| with
    I = E / (Z_src + Z_motor(s)) (Krause 6.9 with the source in series), both to 2 %."""
    df = run("InductionMotorV", settle=0.6 if w_m else 0.3, duration=0.1, motor_parameters=IMPEDANCE,
             log=("i_as", "v_as_t"), w_m=w_m, step=5e-5)
    i, v_t = steady_phasors(df, ("i_as", "v_as_t"))
    E = A_PEAK   # phase a's EMF phasor: e_a = A cos(w t), and the kernel of steady_phasors is exp(-j w t)
    z_src = R_SRC + 1j * W_E * L_SRC
    drop = abs(E - v_t)
    slip = 1 - w_m / W_SYNC
    i_circuit = E / (z_src + E / circuit_current(A_PEAK, 50.0, slip))
    v_circuit = abs(E - z_src * i_circuit)
    print(f"{label}: |I| = {abs(i):.2f} A peak, dip {100 * (1 - abs(v_t) / A_PEAK):.2f} % "
          f"(circuit {100 * (1 - v_circuit / A_PEAK):.2f} %), |E - V_t| = {drop:.3f} V, |I||Z| = {abs(i) * abs(z_src):.3f} V")
    assert drop == pytest.approx(abs(i) * abs(z_src), rel=0.02)
    assert abs(v_t) == pytest.approx(v_circuit, rel=0.02)
    assert abs(i) == pytest.approx(abs(i_circuit), rel=0.02)


@pytest.mark.parametrize("assignment", ["R_src = -0.1", "L_src = -1e-3", "R_src = nan", "L_src = nan"])
def test_bad_source_impedance_is_a_one_line_error(assignment):
    from cemg.cosim.scenario import ScenarioError

    with pytest.raises(ScenarioError) as info:
        run("InductionMotorV", settle=0.0, duration=1e-4, motor_parameters=f"parameters = {{ {assignment} }}")
    message = str(info.value)
    print(message)
    assert "\n" not in message and assignment.split()[0] in message


def test_modelica_twin_with_source_impedance_agrees_with_the_fmu():
    """CEMG.InductionMotorV with R_src = 0.3 ohm, L_src = 1 mH, fed by the continuous Grid voltages at 3 % slip,
    simulated by the independent front end rumoca (BDF): i_as, T_e and the terminal voltage v_as_t (there
    v - R_src i - L_src der(i), differentiated by the tool) agree with the FMU's over the 0.1 s switch-on transient
    to 2e-4 relative RMS (the limit of the motor's own Modelica check)."""
    import modelica_tools as mt

    rumoca = mt.rumoca_or_skip()
    df = run("InductionMotorV", settle=0.0, duration=0.1 + H, motor_parameters=IMPEDANCE, log=TERMINAL)
    cos = "cos(2*3.14159265358979323846*50*time{})"
    phases = ("", " - 2*3.14159265358979323846/3", " + 2*3.14159265358979323846/3")
    source = f"""model M
  CEMG.InductionMotorV motor(R_src = {R_SRC}, L_src = {L_SRC}, w_m = {W_M!r},
    {", ".join(f"v_{p}s = {A_PEAK!r}*{cos.format(ph)}" for p, ph in zip("abc", phases))},
    vq_as = 0, vq_bs = 0, vq_cs = 0);
end M;"""
    r = mt.load_model(rumoca, "M", source).simulate(
        t=(0.0, 0.1), dt=1e-4, config=rumoca.SimConfig(solver="bdf", rtol=1e-8, atol=1e-9))
    t = np.asarray(r.time)[1:]   # from the first step on (the FMU's v_as_t at t = 0 is from its inputs' start values)
    idx = np.rint(t / H).astype(int)
    assert np.allclose(df["time"].to_numpy()[idx], t, rtol=0, atol=1e-9)
    for q in ("i_as", "T_e", "v_as_t"):
        e = rel_rms(np.asarray(r[f"motor.{q}"])[1:], df[f"electrical.{q}"].to_numpy()[idx])
        print(f"Modelica twin (rumoca) vs FMU with the source impedance: {q} relative RMS {e:.1e}")
        assert e < 2e-4, q
