"""Coupling of the exchanged values (docs/coupling.md): the initial exchange passes connected values through
FMUs with direct feedthrough; [simulation] coupling = "extrapolate" gives the same bits in both loops, its
order 0 the bits of "zoh", and a coupling error that falls with the order as the step mean of the Lagrange
polynomial predicts (second order in h from order 1); the run's coupling-error estimate follows it; bad
option values are one-line errors."""
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from cemg.cosim.coupling import coupling_weights, step_mean_weights
from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import ScenarioError, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "study" / "scenarios"


def default_text(step="1e-5", settle="0.002", duration="0.01", algorithm="gauss-seidel", coupling="") -> str:
    text = (SCENARIOS / "default.toml").read_text()
    for old, new in (("settle_time_s = 1.0", f"settle_time_s = {settle}"),
                     ("duration_s = 4.0", f"duration_s = {duration}"),
                     ("step_s = 1e-5", f"step_s = {step}"),
                     ('algorithm = "gauss-seidel"', f'algorithm = "{algorithm}"\n{coupling}')):
        assert old in text
        text = text.replace(old, new)
    return text


def run(text, loop="compiled"):
    return run_scenario(parse_scenario(text, base_dir=SCENARIOS), write=False, progress=False, loop=loop)


def same_bits(a, b) -> bool:
    return list(a.columns) == list(b.columns) and all(np.array_equal(a[c].to_numpy(), b[c].to_numpy()) for c in a)


def test_weights_are_the_adams_coefficients():
    """The step mean of the Lagrange polynomial: Adams-Bashforth 2 and 3 from the step's start, Adams-Moulton
    2 (trapezoid), 3 and 4 from its end (Hairer, Norsett & Wanner, Solving ODEs I, tables III.1.1 and III.1.2)."""
    exact = {(1, False): (Fraction(3, 2), Fraction(-1, 2), 0), (2, False): (Fraction(23, 12), Fraction(-16, 12),
             Fraction(5, 12)), (1, True): (Fraction(1, 2), Fraction(1, 2), 0),
             (2, True): (Fraction(5, 12), Fraction(8, 12), Fraction(-1, 12)), (0, True): (1, 0, 0)}
    for (order, end), w in exact.items():
        assert coupling_weights(order, end) == tuple(float(x) for x in w)
    assert step_mean_weights(3, True) == [Fraction(9, 24), Fraction(19, 24), Fraction(-5, 24), Fraction(1, 24)]


@pytest.mark.usefixtures("gear_fmu", "motor_fmu")
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_extrapolation_gives_the_same_bits_in_both_loops_and_order_0_is_zoh(algorithm):
    zoh = run(default_text(algorithm=algorithm, coupling='coupling = "zoh"'))
    assert same_bits(zoh, run(default_text(algorithm=algorithm, coupling='coupling = "extrapolate"\n'
                                                                          'extrapolation_order = 0')))
    for order in (1, 2):
        text = default_text(algorithm=algorithm, coupling=f'coupling = "extrapolate"\nextrapolation_order = {order}')
        py, c = run(text, "python"), run(text, "compiled")
        assert same_bits(py, c), order
        assert py.attrs["metadata"]["coupling_error"] == c.attrs["metadata"]["coupling_error"]
        assert not same_bits(c, zoh)  # the scheme really acted


def errors(coupling: str, steps=("2e-5", "1e-5")) -> list:
    """RMS error of the motor speed and torque against a 1.25 us run extrapolating at order 2 (a zoh reference
    would carry a first-order error of its own, an eighth of zoh's at 10 us), at each step of ``steps`` (a
    switch-on transient of 8 ms, where both signals change fast)."""
    ref = run(default_text(step="1.25e-6", settle="0", duration="0.008",
                           coupling='coupling = "extrapolate"\nextrapolation_order = 2'))
    out = []
    for h in steps:
        df = run(default_text(step=h, settle="0", duration="0.008", coupling=coupling))
        r = ref.iloc[::round(float(h) / 1.25e-6)]
        np.testing.assert_allclose(df["time"], r["time"], rtol=0, atol=1e-12)
        out.append([np.sqrt(np.mean((df[s].to_numpy() - r[s].to_numpy()) ** 2))
                    for s in ("mechanical.w_m", "electrical.T_e")])
    return out


@pytest.mark.usefixtures("gear_fmu", "motor_fmu")
def test_coupling_error_is_first_order_with_zoh_and_second_with_extrapolation():
    """Halving the step halves the error of zoh Gauss-Seidel (first order) and quarters that of the step
    mean of order 1 and 2 (second order); at 10 us order 2 is well below zoh."""
    zoh = errors('coupling = "zoh"')
    ex = {o: errors(f'coupling = "extrapolate"\nextrapolation_order = {o}') for o in (1, 2)}
    for k in range(2):
        assert 1.6 < zoh[0][k] / zoh[1][k] < 2.6, zoh
        for o in (1, 2):
            assert ex[o][0][k] / ex[o][1][k] > 3.2, (o, ex[o])
        assert ex[2][1][k] < zoh[1][k] / 10, (ex[2], zoh)


@pytest.mark.usefixtures("gear_fmu", "motor_fmu")
def test_coupling_error_estimate_in_the_metadata_falls_with_the_order():
    est = {}
    for o in (0, 1, 2):
        meta = run(default_text(coupling=f'coupling = "extrapolate"\nextrapolation_order = {o}')).attrs["metadata"]
        assert meta["coupling"] == "extrapolate" and meta["extrapolation_order"] == o
        est[o] = {e["target"]: e["rms_error"] for e in meta["coupling_error"]}
        assert set(est[o]) == {"mechanical.T_e", "electrical.w_m"}
        assert all(e["steps"] == 1000 - 3 for e in meta["coupling_error"])
    for target in est[0]:
        assert est[0][target] > 30 * est[1][target] > 0 and est[1][target] > est[2][target] > 0, est


@pytest.mark.parametrize("fmi_version", [2, 3])
@pytest.mark.parametrize("order", [["src", "ft"], ["ft", "src"]])
def test_initial_exchange_passes_values_through_direct_feedthrough(reference_fmu, tmp_path, fmi_version, order):
    """Dahlquist's x (1 at t0) into Feedthrough, whose Float64_continuous_output equals its input at once: the
    first row holds 1, the propagated value (before: the input's start value 0), whatever the order."""
    ft, src = reference_fmu("Feedthrough", fmi_version), reference_fmu("Dahlquist", fmi_version)
    others = [v.name for v in read_model_description(str(ft)).modelVariables
              if v.causality == "input" and v.name != "Float64_continuous_input"]
    # zoh: the feedthrough's output then equals the x it received, sample by sample (extrapolating, it would
    # receive the step mean of the polynomial through the last x values instead)
    text = (f'[simulation]\nstep_s = 0.1\nduration_s = 1.0\norder = {order}\ncoupling = "zoh"\n'
            f'[fmus.src]\nfmu = "{src}"\n[fmus.ft]\nfmu = "{ft}"\n'
            'inputs = { ' + ", ".join(f'{n} = "start"' for n in others) + ' }\n'
            '[connections]\n"ft.Float64_continuous_input" = "src.x"\n'
            '[log]\nvariables = ["src.x", "ft.Float64_continuous_output"]\n').replace("'", '"')
    for loop in ("compiled", "python"):
        df = run_scenario(parse_scenario(text, base_dir=tmp_path), write=False, progress=False, loop=loop)
        assert df["src.x"].iloc[0] == 1.0
        assert df["ft.Float64_continuous_output"].iloc[0] == 1.0
        if order == ["src", "ft"]:  # Gauss-Seidel: the feedthrough sees each new x at once
            np.testing.assert_array_equal(df["ft.Float64_continuous_output"], df["src.x"])


@pytest.mark.parametrize("lines, message", [
    ('coupling = "linear"', r"\[simulation\.coupling\] = 'linear'; allowed: \['zoh', 'extrapolate'\]$"),
    ('coupling = "extrapolate"\nextrapolation_order = 3',
     r"\[simulation\.extrapolation_order\] = 3; allowed: \[0, 1, 2\]$"),
    ('coupling = "extrapolate"\nextrapolation_order = 1.0',
     r"\[simulation\.extrapolation_order\] = 1\.0; allowed: \[0, 1, 2\]$"),
    ('coupling = "zoh"\nextrapolation_order = 1',
     r'\[simulation\.extrapolation_order\] is read only with coupling = "extrapolate"$'),
])
def test_bad_coupling_options_are_one_line_errors(lines, message):
    with pytest.raises(ScenarioError, match=message) as exc:
        parse_scenario(default_text(coupling=lines), source="s.toml", base_dir=SCENARIOS)
    assert "\n" not in str(exc.value) and str(exc.value).startswith("s.toml: ")


def test_direct_feedthrough_is_read_from_the_declared_dependencies(reference_fmu, gear_fmu, motor_fmu):
    """The project's connected outputs (the motor's torque, the gear's speed: states) declare no dependence on
    an input, so the default scenario's initial exchange is the one of before; Feedthrough's output does."""
    from types import SimpleNamespace

    from cemg.cosim.plan import direct_feedthrough

    def unit(path):
        md = read_model_description(str(path))
        return SimpleNamespace(md=md, vars={v.name: v for v in md.modelVariables})
    assert not direct_feedthrough(unit(motor_fmu), ["T_e", "i_as"])
    assert not direct_feedthrough(unit(gear_fmu), ["w_m", "y_p"])
    assert direct_feedthrough(unit(reference_fmu("Feedthrough", 2)), ["Float64_continuous_output"])


def test_initial_rows_equal_libcosims_which_propagates(reference_fmu, tmp_path):
    """libcosim (libcosimpy), a second master that passes values through feedthrough at initialisation: the
    Dahlquist -> Feedthrough chain in Jacobi (its algorithm) gives its samples from t0 on, the first included."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    ft, src = reference_fmu("Feedthrough", 2), reference_fmu("Dahlquist", 2)
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=100_000_000)  # 0.1 s in ns
    index = {a: ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(p), instance_name=a))
             for a, p in (("src", src), ("ft", ft))}
    vr = {a: {v.name.decode(): v.reference for v in ex.slave_variables(i)} for a, i in index.items()}
    ex.connect_real_variables(index["src"], vr["src"]["x"], index["ft"], vr["ft"]["Float64_continuous_input"])
    obs = CosimObserver.create_time_series(buffer_size=20)
    ex.add_observer(obs)
    logged = [("src", "x"), ("ft", "Float64_continuous_output")]
    for a, n in logged:
        obs.start_time_series(index[a], vr[a][n], CosimVariableType.REAL)
    assert ex.step(10) is not False  # samples at steps 0 .. 9: t0 and the first nine points after it
    others = [v.name for v in read_model_description(str(ft)).modelVariables
              if v.causality == "input" and v.name != "Float64_continuous_input"]
    # libcosim holds each value as received (zoh), so the comparison sets zoh (the master's default extrapolates)
    text = (f'[simulation]\nstep_s = 0.1\nduration_s = 1.0\nalgorithm = "jacobi"\ncoupling = "zoh"\n'
            f'[fmus.src]\nfmu = "{src}"\n[fmus.ft]\nfmu = "{ft}"\n'
            'inputs = { ' + ", ".join(f'{n} = "start"' for n in others) + ' }\n'
            '[connections]\n"ft.Float64_continuous_input" = "src.x"\n'
            '[log]\nvariables = ["src.x", "ft.Float64_continuous_output"]\n').replace("'", '"')
    df = run_scenario(parse_scenario(text, base_dir=tmp_path), write=False, progress=False)
    for a, n in logged:
        # libcosimpy returns one sample less than sample_count
        _, steps, values = obs.time_series_real_samples(index[a], vr[a][n], from_step=0, sample_count=11)
        assert list(steps) == list(range(10))
        np.testing.assert_array_equal(df[f"{a}.{n}"].to_numpy(), values)


@pytest.mark.usefixtures("gear_fmu", "motor_fmu")
def test_the_default_coupling_is_extrapolate_order_2_and_the_metadata_says_what_ran():
    """A scenario that names no coupling runs Gauss-Seidel extrapolating at order 2 (the same bits as asking
    for it, not those of zoh), and each run's metadata names the scheme and order it ran."""
    default, zoh = run(default_text()), run(default_text(coupling='coupling = "zoh"'))
    assert same_bits(default, run(default_text(coupling='coupling = "extrapolate"\nextrapolation_order = 2')))
    assert not same_bits(default, zoh)
    assert (default.attrs["metadata"]["coupling"], default.attrs["metadata"]["extrapolation_order"]) \
        == ("extrapolate", 2)
    assert (zoh.attrs["metadata"]["coupling"], zoh.attrs["metadata"]["extrapolation_order"]) == ("zoh", 0)


def fluctuation_error_percent(df, ref) -> dict:
    """Per signal, the RMS of df - ref in % of ref's fluctuating RMS (its RMS less its mean over the window),
    as bench/bench_coupling.py measures it."""
    np.testing.assert_allclose(df["time"].to_numpy(), ref["time"].to_numpy(), rtol=0, atol=1e-12)
    out = {}
    for s in ("mechanical.y_p", "electrical.T_e"):
        r, x = ref[s].to_numpy(), df[s].to_numpy()
        out[s] = 100 * np.sqrt(np.mean((x - r) ** 2)) / np.sqrt(np.mean((r - r.mean()) ** 2))
    return out


@pytest.mark.slow
@pytest.mark.usefixtures("gear_fmu", "motor_fmu")
def test_default_scenario_is_within_0_1_percent_of_its_fluctuation_against_1_25_us():
    """The default scenario as shipped (its default coupling at 10 us), after its 1 s settling and over 0.2 s,
    is within 0.1 % of the fluctuating RMS of y_p and T_e of the same scenario at 1.25 us extrapolating at
    order 2 (the reference a first-order zoh error does not spoil, docs/coupling.md); zoh, the former default,
    is not (about 2 % of T_e's fluctuation)."""
    ref = run(default_text(step="1.25e-6", settle="1.0", duration="0.2",
                           coupling='coupling = "extrapolate"\nextrapolation_order = 2')).iloc[::8]
    err = fluctuation_error_percent(run(default_text(settle="1.0", duration="0.2")), ref)
    assert all(e < 0.1 for e in err.values()), err
    zoh = fluctuation_error_percent(run(default_text(settle="1.0", duration="0.2", coupling='coupling = "zoh"')), ref)
    assert zoh["electrical.T_e"] > 0.1, zoh
