"""The coupled co-simulation (InductionMotor + GearPair, Gauss-Seidel, mechanical first, 10 us):
settling, energy balance, spectra of the vibration and of the stator current, and the co-simulation
error against the monolithic RK4 integration of both right-hand sides together."""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from cemg.cosim.cosim_master import run_scenario

from shipped_scenarios import SCENARIOS, scenario  # noqa: F401 - test_kinks and test_faults import it too
from reference_models import (GearParams, MotorParams, coupled_rk4, gear_initial_state, resolve_table_spec,
                              stored_energy)

H = 1e-5
F_S = 50.0
Z_P, Z_G = 19, 48
ENERGY_LOG = ["electrical.E_in", "electrical.E_cu", "electrical.W_mag", "electrical.E_mech",
              "mechanical.E_Te", "mechanical.E_load", "mechanical.E_bearing", "mechanical.E_mesh_damp",
              "mechanical.E_shaft_damp", "mechanical.E_visc", "mechanical.E_fric", "mechanical.W_param",
              "mechanical.E_kin", "mechanical.E_pot", "mechanical.E_balance"]


def spectrum(x, fs=1 / H):
    """Hann-windowed amplitude spectrum of x (mean removed)."""
    x = np.asarray(x, float) - np.mean(x)
    w = np.hanning(x.size)
    return np.fft.rfftfreq(x.size, 1 / fs), np.abs(np.fft.rfft(x * w)) * 2 / w.sum()


def line(f, X, f0, bins=2):
    i = int(np.argmin(np.abs(f - f0)))
    return X[i - bins:i + bins + 1].max()


def floor(f, X, f0, half_width=8.0, gap=3.0):
    """Median level within half_width of f0, outside the main lobe (gap) of a line at f0."""
    sel = (np.abs(f - f0) < half_width) & (np.abs(f - f0) > gap)
    return np.median(X[sel])


@pytest.fixture(scope="module")
def default_run():
    """default.toml as shipped (1 s settling, 4 s logged), with the energy outputs logged too."""
    sc = scenario("default", extra_log=ENERGY_LOG + ["mechanical.theta_m"])
    df = run_scenario(sc, write=False, progress=False)
    return sc, df


def test_scenarios_are_consistent():
    """Every reference scenario: the two FMUs, T_e and w_m exchanged, Gauss-Seidel mechanical first,
    10 us, 4 s logged, the SI load of its name, exactly one table: the IAM-TVMS table of its case (the
    square-wave placeholder only where a scenario names it)."""
    loads = {"25lb": 2.825, "50lb": 5.649}
    names = ["default"] + [f"{c}_{l}" for l in loads for c in ("healthy", "crack20", "crack40", "crack60")]
    for name in names:
        doc = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
        load = "25lb" if name == "default" else name.split("_")[1]
        crack = 0 if name in ("default",) or name.startswith("healthy") else int(name[5:7])
        sim, mech = doc["simulation"], doc["fmus"]["mechanical"]["parameters"]
        assert doc["connections"] == {"mechanical.T_e": "electrical.T_e", "electrical.w_m": "mechanical.w_m"}
        assert sim["algorithm"] == "gauss-seidel" and sim["order"] == ["mechanical", "electrical"]
        assert sim["step_s"] == 1e-5 and sim["duration_s"] == 4.0 and sim["settle_time_s"] >= 1.0
        assert mech["T_L"] == loads[load]
        assert mech["stiffness_table"] == f"tvms_crack{crack:02d}{'' if load == '25lb' else '_' + load}.txt"
        for v in ["mechanical.y_p", "mechanical.a_yp", "mechanical.theta_p", "mechanical.w_p", "mechanical.w_m",
                  "mechanical.theta_g", "mechanical.N_mesh", "mechanical.K_mesh", "electrical.T_e",
                  "electrical.i_as", "electrical.i_bs", "electrical.i_cs"]:
            assert v in doc["log"]["variables"], f"{name}: {v} not logged"
        resolve_table_spec(mech["stiffness_table"])       # one of them exists


def test_settling(default_run):
    """The logged window is in steady state: the mean speed drifts by less than 0.1 % over it and the
    speed ripple is the same at its start and at its end."""
    sc, df = default_run
    assert df["time"].iloc[0] == pytest.approx(1.0) and len(df) == 400000
    w = df["mechanical.w_m"].to_numpy()
    q = w.size // 4
    drift = (w[-q:].mean() - w[:q].mean()) / w.mean()
    ripple0, ripple1 = w[:20000].std(), w[-20000:].std()
    print(f"settling: mean speed drift over the logged 4 s {drift:.2e}; ripple {ripple0:.3e} -> {ripple1:.3e} rad/s")
    assert abs(drift) < 1e-3
    assert ripple0 == pytest.approx(ripple1, rel=0.05)
    # near the synchronous speed of the 4-pole 50 Hz machine, below it (motoring)
    assert 0.99 * 50 * np.pi < w.mean() < 50 * np.pi


def test_energy_balance(default_run):
    """Electrical input = winding losses + change of magnetic energy + mechanical dissipation (bearing,
    mesh and shaft damping, viscous, friction) + load work + change of stored mechanical energy - work
    of the time-varying stiffness; over the whole run (from the de-energised start) and over the logged
    window, within 1e-4 of the input."""
    sc, df = default_run
    e = {c.split(".", 1)[1]: df[c].to_numpy() for c in ENERGY_LOG}
    E_stored = e["E_kin"] + e["E_pot"]
    # the stored energy of the mechanical FMU's start state (t = 0), computed independently
    mech = sc.fmus["mechanical"].parameters
    gp = GearParams(T_L=mech["T_L"], w_m0=mech["w_m0"], table_path=resolve_table_spec(mech["stiffness_table"]))
    E_stored0 = stored_energy(gp, gear_initial_state(gp))
    diss = e["E_bearing"] + e["E_mesh_damp"] + e["E_shaft_damp"] + e["E_visc"] + e["E_fric"]
    rhs = e["E_cu"] + e["W_mag"] + diss + e["E_load"] + (E_stored - E_stored0) - e["W_param"]
    res = e["E_in"] - rhs
    whole = abs(res[-1]) / e["E_in"][-1]
    window = abs(res[-1] - res[0]) / (e["E_in"][-1] - e["E_in"][0])
    interface = e["E_mech"] - e["E_Te"]
    print(f"energy: input {e['E_in'][-1]:.3f} J over the run, residual {res[-1]:.3e} J ({whole:.1e}); "
          f"over the logged window {res[-1] - res[0]:.3e} J of {e['E_in'][-1] - e['E_in'][0]:.3f} J ({window:.1e}); "
          f"of which co-simulation interface {interface[-1]:.3e} J, mechanical FMU {e['E_balance'][-1]:.3e} J, "
          f"electrical FMU {(e['E_in'] - e['E_cu'] - e['W_mag'] - e['E_mech'])[-1]:.3e} J")
    assert whole < 1e-4 and window < 1e-4
    # every loss is a loss
    for k in ("E_cu", "E_bearing", "E_mesh_damp", "E_shaft_damp", "E_visc", "E_fric", "E_load"):
        assert e[k][-1] > 0, k


def test_vibration_spectrum(default_run):
    """The largest peaks of y_p are the mesh frequency Z_p f_p and its harmonics."""
    sc, df = default_run
    f_p = df["mechanical.w_p"].mean() / (2 * np.pi)
    f_mesh = Z_P * f_p
    f, X = spectrum(df["mechanical.y_p"])
    peaks = [i for i in range(1, X.size - 1) if X[i] >= X[i - 1] and X[i] >= X[i + 1] and f[i] > 5.0]
    top = sorted(peaks, key=lambda i: -X[i])[:8]
    order = [f[i] / f_mesh for i in top]
    print("y_p: largest peaks (Hz)", [round(f[i], 2) for i in top], "= mesh harmonics", [round(o, 3) for o in order])
    for o in order:
        assert abs(o - round(o)) * f_mesh < 2 * (f[1] - f[0]) and round(o) >= 1
    # the mesh fundamental itself stands far above the floor
    assert line(f, X, f_mesh) > 100 * floor(f, X, f_mesh)


def test_current_spectrum(default_run):
    """i_as: the supply frequency dominates; the mesh appears as sidebands f_s +- f_mesh."""
    sc, df = default_run
    f_p = df["mechanical.w_p"].mean() / (2 * np.pi)
    f, X = spectrum(df["electrical.i_as"])
    assert abs(f[np.argmax(X)] - F_S) <= f[1] - f[0]
    for fs in (Z_P * f_p - F_S, Z_P * f_p + F_S):
        assert line(f, X, fs) > 100 * floor(f, X, fs)


def _current_sidebands(table: str):
    sc = scenario("healthy_25lb", settle=1.0, duration=1.0, stiffness_table=table)
    df = run_scenario(sc, write=False, progress=False)
    t, i = df["time"].to_numpy(), df["electrical.i_as"].to_numpy()
    # remove the supply-frequency line itself (least squares), then look beside it
    A = np.c_[np.cos(2 * np.pi * F_S * t), np.sin(2 * np.pi * F_S * t), np.ones_like(t)]
    r = i - A @ np.linalg.lstsq(A, i, rcond=None)[0]
    f, X = spectrum(r)
    f_p = df["mechanical.w_p"].mean() / (2 * np.pi)
    return {fs: (line(f, X, fs), floor(f, X, fs)) for fs in (F_S - f_p, F_S + f_p)}


def test_current_sidebands_of_a_cracked_tooth():
    """One softer pinion tooth (square-wave table with the crack placeholder on tooth 0) modulates the
    torque once per pinion revolution: i_as gets sidebands at f_s +- f_p that the healthy square-wave
    table (exactly periodic over a mesh period) does not have."""
    healthy = _current_sidebands("square_crack00.txt")
    cracked = _current_sidebands("square_crack60.txt")
    for fs in cracked:
        (c, c_floor), (h, h_floor) = cracked[fs], healthy[min(healthy, key=lambda x: abs(x - fs))]
        print(f"i_as at {fs:.2f} Hz: cracked {c:.2e} A (floor {c_floor:.1e}), healthy {h:.2e} A (floor {h_floor:.1e})")
        assert c > 30 * c_floor and c > 30 * h


@pytest.mark.slow
def test_cosimulation_error(default_run):
    """The 10 us co-simulation against the same system integrated as one RK4 system (both
    right-hand sides at every stage, tests/reference_models.py) at the same step: over the first 0.5 s
    of the logged window, RMS error below 1 % of RMS(y_p) and below 0.1 % of RMS(w_m)."""
    sc, df = default_run
    mech = sc.fmus["mechanical"].parameters
    gp = GearParams(T_L=mech["T_L"], w_m0=mech["w_m0"], table_path=resolve_table_spec(mech["stiffness_table"]))
    n_settle, n_cmp = sc.n_settle, 50000
    ref = coupled_rk4(gp, MotorParams(), n_settle + n_cmp, H)
    # co-simulation row k (k >= 1) is t = settle + k h = the reference's step n_settle + k - 1
    rows = slice(1, n_cmp)
    refs = slice(n_settle, n_settle + n_cmp - 1)
    np.testing.assert_allclose(df["time"].to_numpy()[rows], ref["time"][refs], rtol=0, atol=1e-9)
    out = {}
    for col, key in (("mechanical.y_p", "y_p"), ("mechanical.w_m", "w_m"), ("electrical.T_e", "T_e"),
                     ("electrical.i_as", "i_as")):
        a, b = df[col].to_numpy()[rows], ref[key][refs]
        rms_err = np.sqrt(np.mean((a - b) ** 2))
        out[key] = (rms_err / np.sqrt(np.mean(b ** 2)), rms_err / np.std(b))
    print("co-simulation vs monolithic RK4 (RMS error / RMS, / RMS of the fluctuation): " +
          ", ".join(f"{k} {v[0]:.1e} / {v[1]:.1e}" for k, v in out.items()))
    assert out["y_p"][0] < 1e-2
    assert out["w_m"][0] < 1e-3


@pytest.mark.slow
def test_cosimulation_error_during_the_start(default_run):
    """For the record: the same comparison over the first 0.3 s from the de-energised start, where the
    switch-on torque (+-80 N.m) makes the teeth separate; only the speed is held to 0.1 %."""
    sc0 = scenario("default", settle=0.0, duration=0.3)
    df = run_scenario(sc0, write=False, progress=False)
    mech = sc0.fmus["mechanical"].parameters
    gp = GearParams(T_L=mech["T_L"], w_m0=mech["w_m0"], table_path=resolve_table_spec(mech["stiffness_table"]))
    ref = coupled_rk4(gp, MotorParams(), 30000, H)
    a_y, b_y = df["mechanical.y_p"].to_numpy()[1:], ref["y_p"][:29999]
    a_w, b_w = df["mechanical.w_m"].to_numpy()[1:], ref["w_m"][:29999]
    ey = np.sqrt(np.mean((a_y - b_y) ** 2)) / np.sqrt(np.mean(b_y ** 2))
    ew = np.sqrt(np.mean((a_w - b_w) ** 2)) / np.sqrt(np.mean(b_w ** 2))
    print(f"co-simulation vs monolithic over the start transient: y_p {ey:.1e}, w_m {ew:.1e} (RMS error / RMS)")
    assert ew < 1e-3


@pytest.mark.slow
def test_default_job(tmp_path):
    from cemg.study.default_job import run_default_job
    from cemg.cosim.results import read_results

    paths = run_default_job(tmp_path, progress=False)
    df, meta = read_results(paths["results"])
    assert meta["status"] == "complete" and len(df) == 400000
    assert paths["figure"].suffix == ".png" and paths["figure"].stat().st_size > 20000
    # and its analysis: K = 5 modes of the vibration and of the current, every feature finite
    import pandas as pd

    features = pd.read_csv(paths["analysis"]["features"])
    assert len(features) == 10 and set(features["channel"]) == {"vibration", "current"}
    assert features[["le_per_rev", "cd", "fm4", "na4"]].notna().all().all()
    for key, path in paths["analysis"].items():
        assert path.is_file() and path.stat().st_size > 0, key


def test_libcosim_runs_the_same_fmus():
    """A second, independent FMI master (libcosim) runs the two FMUs with the same connections; its
    fixed-step algorithm steps every FMU on the previous communication point's values, which is the
    project master's Jacobi: the two agree to round-off."""
    pytest.importorskip("libcosimpy")
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    from bench_coupled import libcosim_run

    sc = scenario("default", settle=0.0, duration=0.1)
    sc.algorithm, sc.coupling = "jacobi", "zoh"  # libcosim holds each value as received: Jacobi with zoh
    df = run_scenario(sc, write=False, progress=False)
    _, _, _, lc = libcosim_run(0.1, sc)
    for col in ("mechanical.w_m", "mechanical.y_p", "electrical.i_as", "electrical.T_e"):
        t_lc, v_lc = lc[col]
        m = min(len(v_lc), len(df))
        np.testing.assert_allclose(t_lc[:m], df["time"].to_numpy()[:m], atol=1e-9)
        ref = df[col].to_numpy()[:m]
        assert np.sqrt(np.mean((v_lc[:m] - ref) ** 2)) < 1e-6 * np.sqrt(np.mean(ref ** 2)), col
