"""The reference study: 8 operating cases x 2 SNR x 2 channels x noise seeds, and the comparison of
current-based against vibration-based diagnosis.

    cemg study [--output-dir study_output] [--seeds 3] [--duration 4.0] [--workers 2] ...

1. simulate the cases (loads "25 lb" and "50 lb" x crack 0, 20, 40, 60 %), each a
   :class:`cemg.study.case.Case` that makes its scenario (from ``default.toml``) and finds or makes its
   stiffness table; each run cached under ``<output>/runs/`` by the SHA-256 of everything that determines
   it (:mod:`cemg.study.cache`: a second call reuses it); the crack label of every feature row is the FMU's own ``crack_level``
   output (the level in the header of the table it read), checked against the case's;
2. for every case, channel (vibration ``mechanical.y_p``, or ``mechanical.a_yp`` on request; stator
   current ``electrical.i_as``), SNR and seed: noise -> VMD (K = 5) -> TSA of every mode on the pinion
   revolution -> LE, CD, condition indicators (:func:`cemg.analysis.pipeline.analyse_signal`), one file per
   task under ``<output>/features/`` (an interrupted study resumes where it stopped), and the diagnosis
   methods beside LE/CD on the same noisy record (:func:`cemg.analysis.pipeline.analyse_methods`), one file
   per task under ``<output>/methods/``;
3. tables (``features.csv``, ``methods.csv``, ``summary.csv``, ``separation.csv``, ``statistics.csv``,
   ``detection.csv``, ``methods_auc.csv``, ``noise_levels.csv``, ``classification.csv``), figures and
   ``report.md`` (:mod:`cemg.study.report`).

The study is the shipped sweep spec ``study/sweeps/reference.toml`` with the flags put in, run by the sweep
engine (:mod:`cemg.study.sweep`): the simulations and the analyses are Dask tasks on an embedded
``LocalCluster`` of ``workers`` processes, or on an existing cluster (``--scheduler tcp://host:port``).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cemg.errors import CemgError
from cemg.study.channels import alias_of, analysed_channels, shipped_channels
from cemg.stiffness.model import LOAD_PRESETS_NM
from cemg.stiffness.tables import REFERENCE_LEVELS

LOADS = tuple(LOAD_PRESETS_NM)                      # "25lb", "50lb"
CRACKS = tuple(int(c) for c in REFERENCE_LEVELS)    # the levels of the shipped tables: 0, 20, 40, 60 %
SNRS_DB = (-10.0, 10.0)


@dataclass
class StudyConfig:
    """Everything that defines a study; recorded in ``<output>/study.json``."""
    output_dir: Path = Path("study_output")
    loads: tuple = LOADS
    cracks: tuple = CRACKS
    snrs_db: tuple = SNRS_DB
    snr_reference: str = "as_given"      # what the SNR is relative to (cemg.analysis.noise.REFERENCES)
    channels: dict = field(default_factory=lambda: analysed_channels(shipped_channels()))   # role -> variable
    seeds: tuple = (0, 1, 2)
    duration_s: float | None = None      # logged duration; None: the scenario's (4 s)
    settle_time_s: float | None = None   # None: the scenario's
    K: int = 5
    vmd_options: dict | None = None
    vmd_max_iter: int | None = None      # the VMD's iteration cap (at most vmd_max_iter - 1 sweeps); None: 500
    require_vmd_convergence: bool = False   # True: the report leaves unconverged decompositions out (counted)
    points_per_rev: int = 4000
    workers: int = 2
    scheduler: str | None = None         # a Dask scheduler address; None: an embedded LocalCluster
    progress: bool = True

    def to_json(self) -> dict:
        """The settings as strict JSON values: paths as strings, the noise-free SNR (+inf dB) as the
        string ``"inf"`` (JSON has no infinity; Python's ``json`` would write the non-standard
        ``Infinity``)."""
        d = {k: (str(v) if isinstance(v, Path) else v) for k, v in self.__dict__.items()}
        for how in ("progress", "workers", "scheduler"):   # how it runs, not what it computes
            d.pop(how)
        d["snrs_db"] = [s if np.isfinite(s) else str(s) for s in d["snrs_db"]]
        return d


REFERENCE_SWEEP = "reference"   # study/sweeps/reference.toml


def study_spec(cfg: StudyConfig):
    """The shipped reference sweep spec with the study's settings put in (the flags of ``cemg study``)."""
    from dataclasses import replace

    from cemg.study.sweep_spec import load_spec, vmd_options_of

    spec = load_spec(REFERENCE_SWEEP)
    given = {"vmd_options": cfg.vmd_options, "vmd_max_iter": cfg.vmd_max_iter}
    vmd_options = vmd_options_of({k: v for k, v in given.items() if v is not None},
                                 lambda key, msg: ValueError(f"study: {key.split('.', 1)[1]} {msg}"))
    sim = dict(spec.simulation)
    if cfg.duration_s is not None:
        sim["duration_s"] = float(cfg.duration_s)
    if cfg.settle_time_s is not None:
        sim["settle_time_s"] = float(cfg.settle_time_s)
    return replace(spec, grid={"load": list(cfg.loads), "crack_percent": list(cfg.cracks)},
                   snrs_db=tuple(float(s) for s in cfg.snrs_db), snr_reference=cfg.snr_reference, seeds=tuple(int(s) for s in cfg.seeds),
                   channels=dict(cfg.channels), K=int(cfg.K), vmd_options=vmd_options,
                   require_vmd_convergence=bool(cfg.require_vmd_convergence),
                   points_per_rev=int(cfg.points_per_rev), simulation=sim, output_dir=Path(cfg.output_dir),
                   dataset=None)


def run_study(cfg: StudyConfig | None = None, **overrides) -> dict:
    """Run (or resume) a study on the sweep engine (:func:`cemg.study.sweep.run_sweep`, artefacts cached in
    the output folder); returns the paths of what it wrote and the tables."""
    import time

    from cemg.study import report as study_report
    from cemg.study.sweep import run_sweep
    from cemg.study.dataset import dataset_sentence
    from cemg.study.sweep_report import study_view

    cfg = cfg or StudyConfig()
    for k, v in overrides.items():
        if not hasattr(cfg, k):
            raise ValueError(f"run_study: unknown setting {k!r}; allowed {sorted(cfg.__dict__)}")
        setattr(cfg, k, v)
    _check(cfg)
    spec = study_spec(cfg)
    out = Path(cfg.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.json").write_text(json.dumps(cfg.to_json(), indent=2, sort_keys=True, allow_nan=False))
    t0 = time.perf_counter()
    res = run_sweep(spec, output_dir=out, scheduler=cfg.scheduler,
                    workers=None if cfg.scheduler else cfg.workers, progress=cfg.progress, report=False)
    timings = {"sweep_s": time.perf_counter() - t0, "n_simulated": res.counts["runs"]["computed"],
               "n_analysed": res.counts["features"]["computed"], "n_methods": res.counts.get("methods", {}).get("computed", 0)}
    t0 = time.perf_counter()
    features, runs = study_view(res)
    features = features.sort_values(["load", "crack_percent", "channel", "snr_db", "seed", "mode"], kind="stable")
    features = features.reset_index(drop=True)
    features.to_csv(out / "features.csv", index=False)
    methods = res.methods
    methods = methods.sort_values(["load", "crack_percent", "channel", "snr_db", "seed"], kind="stable")
    methods = methods.reset_index(drop=True)
    methods.to_csv(out / "methods.csv", index=False)
    from dataclasses import replace

    # the report's example figures decompose with the very VMD settings of the sweep (vmd_max_iter put in)
    written = study_report.write_all(features, runs, replace(cfg, vmd_options=spec.vmd_options), out, methods=methods,
                                     dataset=dataset_sentence(res))
    timings["report_s"] = time.perf_counter() - t0
    return {"features": features, "output_dir": out, "timings": timings, "counts": res.counts, **written}


def _check(cfg: StudyConfig) -> None:
    bad = [l for l in cfg.loads if l not in LOADS]
    if bad:
        raise ValueError(f"study: loads {bad} unknown; allowed {list(LOADS)}")
    bad = [c for c in cfg.cracks if not (isinstance(c, (int, np.integer)) and 0 <= c <= 100)]
    if bad:
        raise ValueError(f"study: crack levels {bad} must be integers in 0..100 %")
    if not cfg.snrs_db or not all(np.isfinite(s) or s == np.inf for s in cfg.snrs_db):
        raise ValueError(f"study: snrs_db {cfg.snrs_db} must be finite numbers of dB, or inf for a noise-free "
                         "baseline")
    if not cfg.seeds or len(set(cfg.seeds)) != len(cfg.seeds):
        raise ValueError(f"study: seeds {cfg.seeds} must be a non-empty list of distinct integers")
    unknown = set(cfg.channels) - {"vibration", "current"}
    if unknown:
        raise ValueError(f"study: channels {sorted(unknown)} unknown; allowed 'vibration', 'current'")
    from cemg.analysis.noise import REFERENCES
    from cemg.study.sweep_spec import VMD_K_RANGE

    lo, hi = VMD_K_RANGE
    if isinstance(cfg.K, bool) or not isinstance(cfg.K, (int, np.integer)) or not lo <= cfg.K <= hi:
        raise ValueError(f"study: --K = {cfg.K!r} (VMD modes) must be an integer in {lo}..{hi}")
    if cfg.snr_reference not in REFERENCES:
        raise ValueError(f"study: snr_reference = {cfg.snr_reference!r}; allowed {list(REFERENCES)}")
    if cfg.workers < 1:
        raise ValueError(f"study: workers = {cfg.workers} must be >= 1")


MAP_SWEEP = "detectability_map"   # the shipped sweep spec of the map (cemg specs detectability_map)
#: the shipped maps by version: ``cemg study --map v2`` is the map over fault types and conditions
MAP_VERSIONS = {"v1": MAP_SWEEP, "v2": "detectability_map_v2"}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="cemg study", description=__doc__.split("\n\n")[0])
    p.add_argument("--output-dir", default=None, help="output folder (default: study_output; with --map the "
                                                      "spec's map_output)")
    p.add_argument("--seeds", type=int, default=3, help="number of noise seeds (0 .. n-1), default 3")
    p.add_argument("--duration", type=float, default=None, help="logged duration, s (default: the scenarios' 4 s)")
    p.add_argument("--settle", type=float, default=None, help="settle time, s (default: the scenarios')")
    p.add_argument("--loads", nargs="+", default=list(LOADS), choices=LOADS)
    p.add_argument("--cracks", nargs="+", type=int, default=list(CRACKS))
    p.add_argument("--snr", nargs="+", type=float, default=list(SNRS_DB),
                   help="SNRs in dB; 'inf' adds a noise-free baseline (default: -10 10)")
    p.add_argument("--snr-reference", default="as_given", choices=["as_given", "fluctuating"],
                   help="what the SNR is relative to: the signal as given (MATLAB awgn 'measured', the seed "
                        "paper's convention; default) or its fluctuating part (mean removed)")
    p.add_argument("--vibration", default="y_p", choices=["y_p", "a_yp"], help="vibration channel")
    p.add_argument("--K", type=int, default=5, help="VMD modes")
    p.add_argument("--vmd-max-iter", type=int, default=None,
                   help="the VMD's iteration cap (at most N - 1 sweeps; default 500)")
    p.add_argument("--require-vmd-convergence", action="store_true",
                   help="leave the VMD decompositions that did not converge out of the report's tables (counted)")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, tcp://host:port "
                                                     "(default: an embedded LocalCluster of --workers processes)")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--map", nargs="?", const=MAP_SWEEP, default=None, metavar="SPEC",
                   help=f"the map (cemg docs detectability_map) instead: the shipped sweep "
                        f"spec {MAP_SWEEP} (cemg specs {MAP_SWEEP} prints it), v2 (the map over fault types and "
                        f"conditions, {MAP_VERSIONS['v2']}), or SPEC, a shipped name or a spec file; output "
                        "folder from the spec's [output] dir unless --output-dir is given")
    argv = sys.argv[1:] if argv is None else list(argv)
    a = p.parse_args(argv)
    if a.map:
        return _main_map(a, argv)
    a.output_dir = a.output_dir or "study_output"
    shipped = shipped_channels()   # the roles of the scenario the study's cases are made from (default.toml)
    cfg = StudyConfig(output_dir=Path(a.output_dir), loads=tuple(a.loads), cracks=tuple(a.cracks),
                      snrs_db=tuple(a.snr), snr_reference=a.snr_reference,
                      channels={"vibration": f"{alias_of(shipped.vibration)}.{a.vibration}", "current": shipped.current},
                      seeds=tuple(range(a.seeds)), duration_s=a.duration, settle_time_s=a.settle, K=a.K,
                      vmd_max_iter=a.vmd_max_iter, require_vmd_convergence=a.require_vmd_convergence,
                      workers=a.workers, scheduler=a.scheduler, progress=not a.no_progress)
    try:
        res = run_study(cfg)
    except (CemgError, ValueError) as exc:   # ValueError: the study settings' and analysis functions' checks
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"study written to {res['output_dir']}: report {res['report']}")
    return 0


def _main_map(a, argv) -> int:
    """``cemg study --map [SPEC]``: the shipped detectability map spec (or SPEC) on the sweep engine (the study's other
    settings belong to the reference study and are refused here rather than silently ignored)."""
    from cemg.study.sweep import run_sweep

    allowed = {"--map", "--output-dir", "--workers", "--scheduler", "--no-progress"}
    other = [x.split("=")[0] for x in argv if x.startswith("--") and x.split("=")[0] not in allowed]
    if other:
        print(f"error: cemg study --map: {other} belong to the reference study; the map's settings are in its "
              f"spec (cemg specs {MAP_SWEEP} > {MAP_SWEEP}.toml copies it; cemg study --map {MAP_SWEEP}.toml "
              f"runs the changed copy)", file=sys.stderr)
        return 2
    try:
        res = run_sweep(MAP_VERSIONS.get(a.map, a.map), output_dir=a.output_dir, scheduler=a.scheduler,
                        workers=None if a.scheduler else a.workers, progress=not a.no_progress)
    except (CemgError, ValueError) as exc:   # ValueError: an analysis function's own argument check
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"detectability map written to {res.output_dir}: {res.written['map']}, report {res.written['report']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
