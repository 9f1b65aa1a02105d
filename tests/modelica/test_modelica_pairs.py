"""CEMG.GearPair with per-pair contact (docs/faults.md, "The equations"): a table with profile deviations e_i (a
spall, a pitch error) against the GearPair FMU.

* The C accessors behind the external object (modelica/CEMG/Resources/C-Sources/cemg_stiffness_pairs.c, over the
  FMU's reader) read a v2 table's k_i, e_i and friction shares as the table file holds them, say which tables hold
  deviations, and compile cleanly as a Modelica tool includes them; a v2 table is no longer refused.
* The Modelica model simulated by rumoca, with the rows as literals (rumoca cannot run the external object, as in
  test_modelica_simulation.py), against the FMU run by the project's master: a 20 um x 1 mm spall at a
  quasi-static speed (the static transmission error; the FMU's own test says it adds the depth, within 1 %), and a
  5 um spall with a 1 um pitch error and runout of both bodies at speed with friction, every output.
"""
import ctypes
import math
import shutil
import subprocess

import numpy as np
import pytest

import modelica_tools as mt
from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import parse_scenario
from cemg.stiffness.faults import ToothFaults, apply_faults
from cemg.stiffness.table_file import read_table, write_table

C_DIR = mt.PACKAGE_DIR / "Resources" / "C-Sources"
PAIRS_SOURCE = C_DIR / "cemg_stiffness_pairs.c"
HEALTHY_NAME = "tvms_crack00.txt"


def healthy():
    path = mt.TABLE_DIR / HEALTHY_NAME
    if not path.is_file():
        pytest.skip(f"the stiffness table {HEALTHY_NAME} is not in {mt.TABLE_DIR}")
    return read_table(path)


def cc_or_skip():
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc/gcc) to build the Modelica package's table reader")
    return cc


@pytest.fixture(scope="module")
def pairs_lib(tmp_path_factory):
    cc = cc_or_skip()
    so = tmp_path_factory.mktemp("pairs") / "libcemg_stiffness_pairs.so"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-DCEMG_STANDALONE",
                    "-o", str(so), str(PAIRS_SOURCE), "-lm"], check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(so))
    lib.cemg_table_load.restype = ctypes.c_void_p
    lib.cemg_table_load.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                    ctypes.c_double, ctypes.c_char_p, ctypes.c_size_t]
    lib.cemg_table_free.argtypes = [ctypes.c_void_p]
    lib.cemg_pairs_lookup.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_int] + \
        [ctypes.POINTER(ctypes.c_double)] * 6
    lib.cemg_pairs_has_deviations.argtypes = [ctypes.c_void_p]
    lib.cemg_pairs_count.argtypes = [ctypes.c_void_p]
    return lib


def load(lib, path):
    err = ctypes.create_string_buffer(5000)
    h = lib.cemg_table_load(str(path).encode(), 19, 48, 0.0032, 20.0, 0.016, err, len(err))
    assert h, err.value.decode()
    return h


def pair_lookup(lib, h, theta, n):
    arrays = [(ctypes.c_double * n)() for _ in range(6)]
    lib.cemg_pairs_lookup(h, float(theta), n, *[ctypes.cast(a, ctypes.POINTER(ctypes.c_double)) for a in arrays])
    return [np.array(a[:]) for a in arrays]


def test_pair_accessors_read_the_v2_columns(pairs_lib, tmp_path):
    """At the grid angles the accessors give each slot's k_i, e_i, sgn(s_i), sgn(s_i) s_i of the file; between
    them the linear interpolation and the cell's slope; 0 in the slots beyond the table's. A table without
    deviations (healthy, missing tooth) gives 0 everywhere and says so: the GearPair keeps the whole-mesh path."""
    h0 = healthy()
    spall = apply_faults(h0, ToothFaults(spall_depth_m=20e-6, spall_length_m=1e-3, spall_position_m=0.0,
                                         pitch_error_m=1e-6))
    path = write_table(tmp_path / "spall.txt", spall)
    table = read_table(path)
    rows = mt.pair_rows(table)
    n, npair = table.n_points, table.n_pairs
    h = load(pairs_lib, path)
    try:
        assert pairs_lib.cemg_pairs_has_deviations(h) == 1 and pairs_lib.cemg_pairs_count(h) == npair
        rng = np.random.default_rng(2)
        js = np.concatenate([np.flatnonzero(np.any(table.deviations != 0, axis=1)), rng.integers(0, n, 40)])
        for j in js:
            for f in (0.0, 0.37):
                theta = 2 * np.pi * (j + f) / n + 2 * np.pi * rng.integers(-2, 3)   # (round-off in f ~1e-12)
                k, dk, e, de, sg, ss = pair_lookup(pairs_lib, h, theta, 16)
                r0, r1 = rows[j], rows[j + 1]
                want = r0 + f * (r1 - r0)
                np.testing.assert_allclose(k[:npair], want[:npair], rtol=1e-12, atol=1e-3)
                np.testing.assert_allclose(e[:npair], want[npair:2 * npair], rtol=0, atol=1e-15)
                np.testing.assert_allclose(sg[:npair], want[2 * npair:3 * npair], rtol=0, atol=1e-9)
                np.testing.assert_allclose(ss[:npair], want[3 * npair:], rtol=0, atol=1e-12)
                if f > 0:   # (on a grid angle, round-off picks either cell's slope)
                    slope = (r1 - r0) * n / (2 * np.pi)
                    np.testing.assert_allclose(dk[:npair], slope[:npair], rtol=1e-9, atol=1e-3)
                    np.testing.assert_allclose(de[:npair], slope[npair:2 * npair], rtol=1e-9, atol=1e-15)
                assert not np.any(np.concatenate([k[npair:], e[npair:], sg[npair:], ss[npair:]]))
    finally:
        pairs_lib.cemg_table_free(h)
    for name, t in (("healthy", h0), ("missing", apply_faults(h0, ToothFaults(missing_tooth=True)))):
        h = load(pairs_lib, write_table(tmp_path / f"{name}.txt", t))
        try:
            assert pairs_lib.cemg_pairs_has_deviations(h) == 0
            assert not any(np.any(a) for a in pair_lookup(pairs_lib, h, 0.1, 16))
        finally:
            pairs_lib.cemg_table_free(h)


def test_modelica_external_object_reads_a_v2_table(tmp_path):
    """Compiled as a Modelica tool includes both C files (the ExternalTable constructor and the per-pair
    functions in one translation unit, ModelicaUtilities.h a stub): no warning beyond the unused ones, and the
    constructor now opens a spall's v2 table (the reader's whole-mesh cemg_stiffness_table_open refuses it)."""
    cc = cc_or_skip()
    (tmp_path / "ModelicaUtilities.h").write_text("void ModelicaFormatError(const char *fmt, ...);\n")
    main = tmp_path / "main.c"
    main.write_text(
        '#include <stdarg.h>\n#include <stdio.h>\n#include <stdlib.h>\n'
        f'#include "{C_DIR / "cemg_stiffness_table.c"}"\n#include "{PAIRS_SOURCE}"\n'
        "void ModelicaFormatError(const char *fmt, ...) { va_list ap; va_start(ap, fmt); vprintf(fmt, ap);\n"
        "  va_end(ap); exit(3); }\n"
        "int main(int argc, char **argv) { double K, dK, a, b, k[16], dk[16], e[16], de[16], sg[16], ss[16];\n"
        "  (void)argc; void *t = cemg_stiffness_pairs_open(argv[1], 19, 48, 0.0032, 20, 0.016);\n"
        "  cemg_stiffness_table_lookup(t, 0.0, &K, &dK, &a, &b);\n"
        "  cemg_stiffness_pairs_lookup(t, 0.0, 16, k, dk, e, de, sg, ss);\n"
        '  printf("%d %.17g %.17g %.17g\\n", cemg_stiffness_pairs_has_deviations(t), K, k[0] + k[1] + k[2],\n'
        "    e[0] + e[1] + e[2] + 0 * (cemg_stiffness_table_mean(t) + cemg_stiffness_table_crack_level(t)\n"
        "    + cemg_stiffness_table_kink_position(t, 0.1)));\n"
        "  cemg_stiffness_table_close(t); return 0; }\n")
    exe = tmp_path / "reader"
    build = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Wno-unused-function", "-Werror", "-I", str(tmp_path),
                            "-o", str(exe), str(main), "-lm"], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    h0 = healthy()
    pitch = apply_faults(h0, ToothFaults(pitch_error_m=2e-6))
    out = subprocess.run([str(exe), str(write_table(tmp_path / "p.txt", pitch))], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout
    has_dev, K, k_sum, e_sum = out.stdout.split()
    assert int(has_dev) == 1
    assert float(K) == pytest.approx(h0.k_mesh[0], rel=1e-12)
    assert float(k_sum) == pytest.approx(h0.k_pairs[0].sum(), rel=1e-12)
    assert float(e_sum) == pytest.approx(2e-6, rel=1e-12)   # tooth 0 enters at theta_p = 0 with its pitch error


# ------------------------------------------------------------------ against the FMU, simulated by rumoca

def simulate(rumoca, src, t_end, dt, rtol=1e-10, atol=1e-14):
    m = mt.load_model(rumoca, "G", src)
    return m.simulate(t=(0.0, t_end), dt=dt, config=rumoca.SimConfig(solver="bdf", rtol=rtol, atol=atol))


def cosim(text):
    return run_scenario(parse_scenario(text, source="modelica_pairs.toml"), progress=False, write=False)


def at_times(df, col, t, h):
    idx = np.rint((np.asarray(t) - df["time"].iloc[0]) / h).astype(int)
    assert np.allclose(df["time"].to_numpy()[idx], t, rtol=0, atol=h * 1e-6)
    return df[col].to_numpy()[idx]


def rel_rms(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(a ** 2)))


def fmu_run(path, t_end, h, params, T_e, variables):
    params = dict(params, stiffness_table=str(path))
    return cosim(f"""
[simulation]
step_s = {h}
duration_s = {t_end + h}
[fmus.mechanical]
fmu = "GearPair"
parameters = {{ {", ".join(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in params.items())} }}
inputs = {{ T_e = {T_e!r} }}
[log]
variables = [{", ".join(f'"mechanical.{v}"' for v in variables)}]
""")


def modelica_source(table, params, T_e):
    mods = "".join(f", {k} = {v!r}" for k, v in params.items())
    return f"""model G
{mt.pair_stiffness_source(table)}
  CEMG.GearPair gear(redeclare model MeshStiffness = Stiffness, T_e = {T_e!r}{mods});
end G;"""


@pytest.mark.slow
def test_spall_static_transmission_error_agrees_with_the_fmu(gear_fmu, tmp_path):
    """A 20 um x 1 mm spall centred on the pitch point (wholly in single contact), at 1 rad/s with no friction and no
    viscous loss, from the static start before it: the loaded transmission error r_bp theta_p - r_bg theta_g and the
    mesh deflection of the Modelica model agree with the FMU's within 1 % of the depth wherever the FMU's test
    reads them (inside the defect after the drop's transient, and outside it), and inside they exceed the healthy
    FMU's by the depth within 1 %. The table keeps every 2nd row (0.1 mm cells along the path)."""
    rumoca = mt.rumoca_or_skip()
    h0 = mt.downsample(healthy(), 2)
    spall = apply_faults(h0, ToothFaults(spall_depth_m=20e-6, spall_length_m=1e-3, spall_position_m=0.0))
    r_bp, s_start = h0.header["base_radius_p_m"], h0.header["s_start_m"]
    theta0, rotation, w, T_L = (-0.9e-3 - s_start) / r_bp, 1.8e-3 / r_bp, 1.0, 2.825
    params = dict(mu=0.0, B_v=0.0, T_L=T_L, w_m0=w, theta_p0=theta0)
    t_end, h = round(math.ceil(rotation / w / 1e-4) * 1e-4, 6), 1e-5   # whole steps and samples
    r_bg = r_bp * 48 / 19
    T_e = T_L * r_bp / r_bg
    out = ["theta_p", "theta_g", "delta", "N_mesh"]
    fmu = {name: fmu_run(write_table(tmp_path / f"{name}.txt", t), t_end, h, params, T_e, out)
           for name, t in (("healthy", h0), ("spall", spall))}
    r = simulate(rumoca, modelica_source(spall, params, T_e), t_end, 1e-4, rtol=1e-9, atol=1e-13)
    t = np.asarray(r.time)
    te = {name: r_bp * at_times(df, "mechanical.theta_p", t, h) - r_bg * at_times(df, "mechanical.theta_g", t, h)
          for name, df in fmu.items()}
    te_m = r_bp * np.asarray(r["gear.theta_p"]) - r_bg * np.asarray(r["gear.theta_g"])
    delta_f = at_times(fmu["spall"], "mechanical.delta", t, h)
    delta_m = np.asarray(r["gear.delta"])
    s0 = s_start + r_bp * np.mod(at_times(fmu["healthy"], "mechanical.theta_p", t, h), 2 * math.pi)
    depth = 20e-6
    figures = {}
    for lo, hi, inside in [(-0.35, 0.35, True), (-0.85, -0.6, False), (0.65, 0.85, False)]:
        sel = (s0 > lo * 1e-3) & (s0 < hi * 1e-3)
        assert sel.sum() >= 20
        d_te, d_delta = te_m[sel] - te["spall"][sel], delta_m[sel] - delta_f[sel]
        added = te_m[sel] - te["healthy"][sel]
        figures[f"s {lo} to {hi} mm"] = (f"TE vs FMU {np.max(np.abs(d_te)):.2e} m, delta vs FMU "
                                         f"{np.max(np.abs(d_delta)):.2e} m, TE added {added.min():.4e} to "
                                         f"{added.max():.4e} m")
        assert np.max(np.abs(d_te)) <= 0.01 * depth and np.max(np.abs(d_delta)) <= 0.01 * depth
        assert np.all(np.abs(added - (depth if inside else 0.0)) <= 0.01 * depth)
    print("spall 20 um x 1 mm, quasi-static, Modelica/rumoca against the FMU:", figures)


GEAR_VARS = ["w_m", "theta_m", "y_p", "y_g", "x_p", "x_g", "a_yp", "theta_p", "theta_g", "w_p", "w_g", "N_mesh",
             "K_mesh", "delta", "F_fric", "T_shaft", "E_Te", "E_load", "E_bearing", "E_mesh_damp", "E_shaft_damp",
             "E_visc", "E_fric", "W_param", "E_kin", "E_pot"]
GEAR_LIMITS = {"a_yp": 1e-2, "W_param": 5e-2}   # as test_modelica_simulation.py's healthy and runout runs


@pytest.mark.slow
def test_faulted_pair_at_speed_agrees_with_the_fmu(gear_fmu, tmp_path):
    """A 5 um x 2 mm spall at +2 mm and a 1 um pitch error on tooth 0, runout of pinion and gear (the FMU's energy
    test's case, whose pairs stay in contact), friction on: 0.05 s from the static start at theta_p = 0, where
    tooth 0 enters with its pitch error (the start's per-pair root), at a constant motor torque. Every output within
    the limits of the healthy comparison, and the energy identity closes in both."""
    rumoca = mt.rumoca_or_skip()
    table = apply_faults(mt.downsample(healthy(), 10), ToothFaults(
        spall_depth_m=5e-6, spall_length_m=2e-3, spall_position_m=2e-3, pitch_error_m=1e-6))
    assert table.has_deviations
    params = dict(pinion_runout=1e-5, gear_runout=5e-6, gear_runout_phase=1.0)
    t_end, h, T_e = 0.05, 1e-5, 0.62
    df = fmu_run(write_table(tmp_path / "faults.txt", table), t_end, h, params, T_e, GEAR_VARS + ["E_balance"])
    r = simulate(rumoca, modelica_source(table, params, T_e), t_end, 1e-4)
    t = np.asarray(r.time)
    errors = {v: rel_rms(at_times(df, f"mechanical.{v}", t, h), np.asarray(r[f"gear.{v}"])) for v in GEAR_VARS}
    print("faulted pair at constant T_e, relative RMS differences:", {k: f"{e:.1e}" for k, e in errors.items()})
    bad = {v: e for v, e in errors.items() if e > GEAR_LIMITS.get(v, 2e-3)}
    assert not bad, f"relative RMS differences over the limits (Modelica/rumoca vs FMU): {bad}"
    e_te = np.max(np.abs(np.asarray(r["gear.E_Te"])))
    assert np.max(np.abs(np.asarray(r["gear.E_balance"]))) < 1e-6 * e_te
    assert np.max(np.abs(df["mechanical.E_balance"])) < 1e-6 * e_te


@pytest.mark.slow
def test_matrix_table_of_a_v2_file_gives_the_pairs_like_the_reader(pairs_lib, tmp_path):
    """CEMG.MeshStiffness.Table(version = 2) with a v2 file's rows as the matrix (pairRows at parameter time,
    interpolatePairs) gives each slot's k_i, e_i, friction shares and slopes as the C accessors give them for the
    same file, over more than a revolution and backwards, and says that the rows hold deviations."""
    rumoca = mt.rumoca_or_skip()
    table = apply_faults(mt.downsample(healthy(), 50), ToothFaults(
        spall_depth_m=8e-6, spall_length_m=4e-3, spall_position_m=0.0, pitch_error_m=1e-6))
    path = write_table(tmp_path / "v2.txt", table)
    rows = mt.table_rows(table)
    src = f"""model T
  CEMG.MeshStiffness.Table st(version = 2, table = {mt.modelica_matrix(np.hstack([rows, table.deviations]))},
    theta_p = 8*time - 1);
  Real dev = if st.deviations then 1 else 0;
end T;"""
    r = mt.load_model(rumoca, "T", src).simulate(t=(0.0, 1.0), dt=1e-3,
                                                 config=rumoca.SimConfig(solver="bdf", rtol=1e-8, atol=1e-9))
    theta = 8 * np.asarray(r.time) - 1
    n = table.n_pairs
    h = load(pairs_lib, path)
    try:
        want = np.array([np.concatenate(pair_lookup(pairs_lib, h, th, n)) for th in theta])
    finally:
        pairs_lib.cemg_table_free(h)
    assert np.all(np.asarray(r["dev"]) == 1)
    for c, (name, atol) in enumerate([("k", 1e-3), ("dk", 1e-2), ("e", 1e-18), ("de", 1e-15), ("sg", 1e-12),
                                      ("ss", 1e-15)]):
        got = np.column_stack([np.asarray(r[f"st.{name}[{i + 1}]"]) for i in range(n)])
        np.testing.assert_allclose(got, want[:, c * n:(c + 1) * n], rtol=1e-9, atol=atol, err_msg=name)
