"""cemg stiffness (= python -m cemg.stiffness): write mesh stiffness tables (and the figure).

    cemg stiffness --reference            # the 8 reference tables into the package (fmu/GearPair/resources/)
    cemg stiffness --levels 0 35 --gear-torque 4.0 --out /tmp/tables --figure /tmp/tvms.png
    cemg stiffness --coupling             # recompute the FE coupling coefficients
    cemg stiffness --fe-calibration       # recompute the FE-calibrated healthy-pair and cracked-tooth corrections
"""
from __future__ import annotations

import argparse
import sys
import time

from .geometry import GearPair
from .model import LOAD_PRESETS_NM, StiffnessOptions
from .tables import (REFERENCE_LEVELS, RESOURCE_DIR, plot_stiffness, stiffness_tables, write_reference_tables,
                     write_stiffness_tables)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="cemg stiffness", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reference", action="store_true", help="write the reference tables (25 lb and 50 lb)")
    ap.add_argument("--coupling", action="store_true", help="recompute the FE tooth-coupling coefficients")
    ap.add_argument("--fe-calibration", action="store_true",
                    help="recompute the FE-calibrated corrections (healthy pair, cracked tooth; a few minutes)")
    ap.add_argument("--levels", type=float, nargs="+", default=list(REFERENCE_LEVELS), help="crack levels, %%")
    ap.add_argument("--points", type=int, default=None,
                    help="points per revolution (default 200 Z_p = 3800: a multiple of Z_p)")
    load = ap.add_mutually_exclusive_group()
    load.add_argument("--gear-torque", type=float, help="torque on the gear shaft, N.m (default: 25 lb preset)")
    load.add_argument("--pinion-torque", type=float, help="torque on the pinion shaft, N.m")
    load.add_argument("--mesh-force", type=float, help="mesh force along the line of action, N")
    load.add_argument("--preset", choices=sorted(LOAD_PRESETS_NM), help="reference-study load preset")
    ap.add_argument("--tag", default="", help="suffix of the file names (e.g. 50lb)")
    ap.add_argument("--out", default=None, help="output folder (default: the package's fmu/GearPair/resources/ with --reference, else the current folder)")
    ap.add_argument("--figure", help="also write the stiffness figure (PNG) to this path")
    for name in ("root_segment", "real_profile", "coupling_term", "fillet_foundation"):
        ap.add_argument(f"--no-{name.replace('_', '-')}", action="store_true", help=f"switch off {name}")
    ap.add_argument("--hertz", choices=("nonlinear", "linear", "off"), default="nonlinear")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    if a.coupling:
        from .coupling import write_resource
        pair = GearPair()
        print(write_resource([pair.pinion, pair.gear]))
    if a.fe_calibration:
        from .fe_calibration import write_resource as write_calibration
        for p in write_calibration(progress=lambda m: print(m, file=sys.stderr)):
            print(p)
    if a.reference:
        for p in write_reference_tables(a.out or RESOURCE_DIR, *([a.points] if a.points else [])):
            print(p)
    only_fe = a.coupling or a.fe_calibration
    if not a.reference and not only_fe or a.figure:
        opts = StiffnessOptions(root_segment=not a.no_root_segment, real_profile=not a.no_real_profile,
                                coupling=not a.no_coupling_term, fillet_foundation=not a.no_fillet_foundation,
                                hertz=a.hertz)
        gt = LOAD_PRESETS_NM[a.preset] if a.preset else a.gear_torque
        kw = dict(options=opts, n_points=a.points, mesh_force=a.mesh_force, gear_torque=gt,
                  pinion_torque=a.pinion_torque)
        if not a.reference and not only_fe:
            for p in write_stiffness_tables(a.out or ".", a.levels, a.tag, **kw):
                print(p)
        if a.figure:
            print(plot_stiffness(stiffness_tables(a.levels, **kw), a.figure))
    print(f"done in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
