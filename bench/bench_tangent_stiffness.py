"""Effect on the response of the stiffness the table holds: secant F/delta (default) or tangent dF/d(delta).

    python bench/bench_tangent_stiffness.py [--level 60] [--duration 1.0]

The GearPair FMU computes the mesh force as N = K(theta_p) delta + C d(delta)/dt. With the secant table the
static deflection under the load is exact (N = F at delta = F/K_sec); with the tangent table small vibrations
about it see the right stiffness (Hertz part 1/0.9 = 11 % stiffer, about 3 % on the pair), but the static
deflection is too small by the same 3 %. This runs the coupled co-simulation (both FMUs, the crack case at the
'25 lb' load) with each table and prints, side by side: the table's mean stiffness, the mean deflection
N/K, the RMS of the vibration y_p and a_yp about their means, the a_yp amplitude at the mesh frequency and its
first harmonics, and the kurtosis of a_yp (the crack's impulsiveness).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from cemg.cosim.cosim_master import run_scenario
from cemg.cosim.scenario import parse_scenario
from cemg.stiffness import StiffnessOptions, compute_mesh_stiffness
from cemg.stiffness.model import LOAD_PRESETS_NM
from cemg.stiffness.table_file import write_table

TEMPLATE = Path(__file__).resolve().parent.parent / "study" / "scenarios" / "crack60_25lb.toml"


def response(table_path: Path, duration: float) -> dict:
    text = TEMPLATE.read_text().replace('stiffness_table = "tvms_crack60.txt"', f'stiffness_table = "{table_path}"')
    text = text.replace("duration_s = 4.0", f"duration_s = {duration}")
    df = run_scenario(parse_scenario(text, source=str(table_path), base_dir=TEMPLATE.parent), write=False,
                      progress=False)
    t = df["time"].to_numpy()
    a = df["mechanical.a_yp"].to_numpy()
    y = df["mechanical.y_p"].to_numpy()
    K, N = df["mechanical.K_mesh"].to_numpy(), df["mechanical.N_mesh"].to_numpy()
    f_mesh = 19 * np.mean(df["mechanical.w_p"].to_numpy()) / (2 * np.pi)
    spec = np.abs(np.fft.rfft((a - a.mean()) * np.hanning(a.size))) * 2 / (0.5 * a.size)
    f = np.fft.rfftfreq(a.size, t[1] - t[0])
    harm = [spec[np.argmin(np.abs(f - k * f_mesh))] for k in (1, 2, 3)]
    ac = a - a.mean()
    return {"K_mean": K.mean(), "delta_mean": np.mean(N / np.maximum(K, 1.0)), "y_rms": np.std(y),
            "a_rms": np.std(a), "harm": harm, "kurt": np.mean(ac ** 4) / np.mean(ac ** 2) ** 2, "f_mesh": f_mesh}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--level", type=float, default=60.0, help="crack level, %%")
    ap.add_argument("--duration", type=float, default=1.0, help="logged seconds (after 1 s settling)")
    a = ap.parse_args()
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for kind in ("secant", "tangent"):
            tab = compute_mesh_stiffness(a.level, options=StiffnessOptions(table_stiffness=kind),
                                         gear_torque=LOAD_PRESETS_NM["25lb"]).to_table()
            out[kind] = response(write_table(Path(tmp) / f"tvms_{kind}.txt", tab), a.duration)
    s, t = out["secant"], out["tangent"]
    print(f"crack {a.level:g} %, '25 lb' load, {a.duration:g} s logged; mesh frequency {s['f_mesh']:.1f} Hz")
    print(f"{'':34s}{'secant':>12s}{'tangent':>12s}{'tangent/secant - 1':>22s}")
    rows = [("mean table stiffness (N/m)", "K_mean"), ("mean deflection N/K (m)", "delta_mean"),
            ("RMS y_p about its mean (m)", "y_rms"), ("RMS a_yp (m/s^2)", "a_rms"), ("kurtosis a_yp", "kurt")]
    for name, k in rows:
        print(f"{name:34s}{s[k]:12.4e}{t[k]:12.4e}{100 * (t[k] / s[k] - 1):+21.2f} %")
    for i in range(3):
        print(f"{f'a_yp at {i + 1} x mesh (m/s^2)':34s}{s['harm'][i]:12.4e}{t['harm'][i]:12.4e}"
              f"{100 * (t['harm'][i] / s['harm'][i] - 1):+21.2f} %")


if __name__ == "__main__":
    main()
