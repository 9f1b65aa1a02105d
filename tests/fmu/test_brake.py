"""The load as a component: the Brake FMU on the gear shaft of the GearPairL FMU (the GearPair with its load
torque T_L as an input), in the default drive (InductionMotor, 10 us, Gauss-Seidel).

References: the GearPair FMU with the same load as its T_L parameter (a constant Brake must give the same
numbers, bit for bit), and the brake's own formula for its output."""
import math
from pathlib import Path

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import parse_scenario

H = 1e-5
DURATION = 0.4   # s from the start: 10 periods of a 25 Hz brake ripple
LOG = ["mechanical.w_m", "mechanical.w_g", "mechanical.y_p", "mechanical.N_mesh", "mechanical.E_load",
       "electrical.T_e", "electrical.i_as"]
MOTOR = """
[fmus.electrical]
fmu = "InductionMotor"
[connections]
"mechanical.T_e" = "electrical.T_e"
"electrical.w_m" = "mechanical.w_m"
"""


def run(brake: str | None, duration: float = DURATION, extra_log=()):
    """The default drive with the gear's load as the GearPair's parameter (brake None) or from a Brake FMU
    with the given parameters; zoh, so that a constant brake torque reaches the gear as its very bits
    (extrapolated, it is w0*x + w1*x + w2*x, rounded)."""
    if brake is None:
        gear = '[fmus.mechanical]\nfmu = "GearPair"\nparameters = { T_L = 2.825, w_m0 = 156.71 }\n'
        order, extra = '["mechanical", "electrical"]', ""
    else:
        gear = '[fmus.mechanical]\nfmu = "GearPairL"\nparameters = { w_m0 = 156.71 }\n'
        order = '["mechanical", "brake", "electrical"]'
        extra = f'\n[fmus.brake]\nfmu = "Brake"\nparameters = {{ {brake} }}\n'
    text = f"""
[simulation]
step_s = {H}
duration_s = {duration}
coupling = "zoh"
order = {order}
{gear}{MOTOR}{'"mechanical.T_L" = "brake.T_L"' + chr(10) + '"brake.w_g" = "mechanical.w_g"' if brake else ""}
{extra}
[log]
variables = {[*LOG, *extra_log]!r}
""".replace("'", '"')
    return run_scenario(parse_scenario(text, source="brake.toml"), progress=False, write=False)


@pytest.fixture(scope="module")
def constant():
    return run("T_0 = 2.825", extra_log=("brake.T_L",))


def test_constant_brake_is_the_gear_pairs_load_parameter_bit_for_bit(constant):
    """GearPairL + Brake(T_0 = 2.825 N.m) against GearPair(T_L = 2.825): every logged variable identical."""
    reference = run(None)
    for q in LOG:
        assert np.array_equal(constant[q].to_numpy(), reference[q].to_numpy()), q


def test_periodic_brake_shows_its_line_in_the_motor_speed(constant):
    """A 25 Hz, 1 % torque ripple: the brake's output is its formula, and the motor speed carries a line at 25 Hz
    (the difference to the constant brake, the same switch-on transient, over the last 5 periods), at least 100
    times the rest of its spectrum, and proportional to the ripple (2 % gives twice the line, to 1 %)."""
    lines = []
    for a in (0.01, 0.02):
        df = run(f"T_0 = 2.825, a = {a}, f = 25.0", extra_log=("brake.T_L",))
        t = df["time"].to_numpy()
        assert np.allclose(df["brake.T_L"].to_numpy(), 2.825 * (1 + a * np.sin(2 * math.pi * 25.0 * t)),
                           rtol=1e-12, atol=0)
        tail = t >= DURATION - 0.2 - 0.5 * H
        dw = (df["mechanical.w_m"].to_numpy() - constant["mechanical.w_m"].to_numpy())[tail]
        dw = dw - dw.mean()
        spec = np.abs(np.fft.rfft(dw)) * 2 / len(dw)
        f = np.fft.rfftfreq(len(dw), H)
        k = int(np.argmin(np.abs(f - 25.0)))
        others = np.delete(spec, [k - 1, k, k + 1])
        assert spec[k] > 100 * others.max(), (spec[k], others.max())
        lines.append(spec[k])
    print(f"25 Hz, 1 % brake ripple (0.028 N.m on the gear shaft): motor speed line {lines[0]:.3e} rad/s")
    assert lines[1] == pytest.approx(2 * lines[0], rel=0.01)


SCENARIOS = Path(__file__).resolve().parents[2] / "study" / "scenarios"


def test_shipped_brake_example_runs_and_its_constant_form_is_dol():
    """study/scenarios/brake.toml for its first 0.05 s: the brake's output is its 25 Hz, 1 % formula; with the
    ripple set to 0 the example is dol.toml bit for bit."""
    import dataclasses

    from cemg.cosim.scenario import load_scenario

    def short(name, **brake):
        sc = dataclasses.replace(load_scenario(SCENARIOS / f"{name}.toml"), settle_time_s=0.0, duration_s=0.05,
                                 output=None)
        if brake:
            sc.fmus["brake"].parameters.update(brake)
        return run_scenario(sc, progress=False, write=False)

    periodic = short("brake")
    t = periodic["time"].to_numpy()
    assert np.allclose(periodic["brake.T_L"].to_numpy(), 2.825 * (1 + 0.01 * np.sin(2 * math.pi * 25.0 * t)),
                       rtol=1e-12, atol=0)
    flat, dol = short("brake", a=0.0), short("dol")
    for q in dol.columns:
        assert np.array_equal(flat[q].to_numpy(), dol[q].to_numpy()), q
