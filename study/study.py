"""The reference study: 8 operating cases x 2 SNR x 2 channels x noise seeds, and the comparison of
current-based against vibration-based diagnosis.

    cemg study [--output-dir study_output] [--seeds 3] [--duration 4.0] [--workers 2] ...

1. simulate the cases (loads "25 lb" and "50 lb" x crack 0, 20, 40, 60 %), each a
   :class:`cemg.study.case.Case` that makes its scenario (from ``default.toml``) and finds or makes its
   stiffness table; each run cached under ``<output>/runs/`` by the SHA-256 of its scenario text and of its
   FMUs (a second call reuses it); the crack label of every feature row is the FMU's own ``crack_level``
   output (the level in the header of the table it read), checked against the case's;
2. for every case, channel (vibration ``mechanical.y_p``, or ``mechanical.a_yp`` on request; stator
   current ``electrical.i_as``), SNR and seed: noise -> VMD (K = 5) -> TSA of every mode on the pinion
   revolution -> LE, CD, condition indicators (:func:`cemg.analysis.pipeline.analyse_signal`), one file per
   task under ``<output>/features/`` (an interrupted study resumes where it stopped);
   and the diagnosis methods beside LE/CD on the same noisy record
   (:func:`cemg.analysis.pipeline.analyse_methods`), one file per task under ``<output>/methods/``;
3. tables (``features.csv``, ``methods.csv``, ``summary.csv``, ``separation.csv``, ``statistics.csv``,
   ``detection.csv``, ``methods_auc.csv``, ``noise_levels.csv``, ``classification.csv``), figures and
   ``report.md`` (:mod:`cemg.study.report`).

Both cores are used: the simulations and the analysis tasks run in a process pool (``workers``).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from cemg.study.case import SCENARIO_DIR, Case

LOADS = ("25lb", "50lb")
CRACKS = (0, 20, 40, 60)
SNRS_DB = (-10.0, 10.0)
CHANNELS = {"vibration": "mechanical.y_p", "current": "electrical.i_as"}
ANGLE_CHANNEL = "mechanical.theta_p"
CRACK_CHANNEL = "mechanical.crack_level"   # the GearPair FMU's crack level (from its table's header), %


@dataclass
class StudyConfig:
    """Everything that defines a study; recorded in ``<output>/study.json``."""
    output_dir: Path = Path("study_output")
    loads: tuple = LOADS
    cracks: tuple = CRACKS
    snrs_db: tuple = SNRS_DB
    snr_reference: str = "as_given"      # what the SNR is relative to (cemg.analysis.noise.REFERENCES)
    channels: dict = field(default_factory=lambda: dict(CHANNELS))
    seeds: tuple = (0, 1, 2)
    duration_s: float | None = None      # logged duration; None: the scenario's (4 s)
    settle_time_s: float | None = None   # None: the scenario's
    K: int = 5
    vmd_options: dict | None = None
    points_per_rev: int = 4000
    workers: int = 2
    progress: bool = True

    def to_json(self) -> dict:
        """The settings as strict JSON values: paths as strings, the noise-free SNR (+inf dB) as the
        string ``"inf"`` (JSON has no infinity; Python's ``json`` would write the non-standard
        ``Infinity``)."""
        d = {k: (str(v) if isinstance(v, Path) else v) for k, v in self.__dict__.items()}
        d.pop("progress")
        d.pop("workers")
        d["snrs_db"] = [s if np.isfinite(s) else str(s) for s in d["snrs_db"]]
        return d


def case_name(crack: int, load: str) -> str:
    return Case(crack_percent=crack, load=load).name


def case_scenario_text(crack: int, load: str, cfg: StudyConfig) -> str:
    """The scenario of one case (:meth:`cemg.study.case.Case.scenario_text`) with the study's overrides
    (duration, settle time, the logged channels), so that the run records exactly what it simulated."""
    return Case(crack_percent=crack, load=load).scenario_text(
        duration_s=cfg.duration_s, settle_time_s=cfg.settle_time_s,
        log=[ANGLE_CHANNEL, CRACK_CHANNEL, *cfg.channels.values()])


def _fmu_hashes(text: str) -> dict:
    from cemg.cosim.cosim_master import _sha256, resolve_fmu
    from cemg.cosim.scenario import parse_scenario

    sc = parse_scenario(text, source="<study>", base_dir=SCENARIO_DIR)
    return {a: _sha256(resolve_fmu(sc, a)) for a in sc.fmus}


def run_key(text: str) -> str:
    """Cache key of a run: the scenario text and the FMUs it names."""
    h = hashlib.sha256(text.encode())
    h.update(json.dumps(_fmu_hashes(text), sort_keys=True).encode())
    return h.hexdigest()[:16]


def noise_seed(seed: int, crack: int, load: str, channel: str, snr_db: float) -> int:
    """The seed of the noise of one task: drawn from the study's seed index and the task's case,
    channel and SNR (numpy SeedSequence), so that every case gets its own noise. With the bare seed
    index, every crack level would get the very same noise sequence, the features of one seed would be
    nearly identical across crack levels, and a classifier would learn the noise draw instead of the crack
    (a cross-validated accuracy of 0 here)."""
    snr_code = int(round(snr_db * 100)) % 2 ** 32 if np.isfinite(snr_db) else 2 ** 32 - 1
    entropy = [int(seed), int(crack), LOADS.index(load), ("vibration", "current").index(channel), snr_code]
    return int(np.random.SeedSequence(entropy).generate_state(1)[0])


def _simulate(text: str, name: str, out: str) -> str:
    from cemg.cosim.cosim_master import run_scenario
    from cemg.cosim.scenario import parse_scenario

    run_scenario(parse_scenario(text, source=f"{name}.toml", base_dir=SCENARIO_DIR), output=out, progress=False)
    return out


def _analyse(run_path: str, channel: str, column: str, snr_db: float, seed: int, out: str, K: int,
             vmd_options, points_per_rev: int, case: dict, snr_reference: str = "as_given") -> str:
    from cemg.analysis.pipeline import analyse_methods, analyse_signal
    from cemg.analysis.sampling import sampling_rate
    from cemg.cosim.results import read_results
    from cemg.study.run_analysis import mesh_order_of, supply_freq_of

    df, meta = read_results(run_path, columns=[column, ANGLE_CHANNEL, CRACK_CHANNEL])
    fs = sampling_rate(df["time"].to_numpy())
    crack_fmu = float(df[CRACK_CHANNEL].iloc[0])   # what the FMU simulated, not what the file name says
    if abs(crack_fmu - case["crack_pct"]) > 1e-9:
        raise ValueError(f"{run_path}: the GearPair FMU simulated a {crack_fmu:g} % crack (its table's header) "
                         f"but the case is labelled {case['crack_pct']:g} %")
    nseed = noise_seed(seed, case["crack_pct"], case["load"], channel, snr_db)
    table = analyse_signal(df[column].to_numpy(), fs, df[ANGLE_CHANNEL].to_numpy(),
                           snr_db=snr_db if np.isfinite(snr_db) else None, seed=nseed, snr_reference=snr_reference,
                           K=K, vmd_options=vmd_options, points_per_rev=points_per_rev, channel=channel,
                           mesh_order=mesh_order_of(meta))
    table["snr_db"] = snr_db   # +inf: the noise-free baseline
    table["noise_seed"] = table["seed"]
    table["seed"] = int(seed)   # the study's seed index; the noise itself comes from noise_seed
    # the methods beside LE/CD on the same noisy record (the same noise seed gives the same noise)
    methods = analyse_methods(df[column].to_numpy(), fs, df[ANGLE_CHANNEL].to_numpy(),
                              snr_db=snr_db if np.isfinite(snr_db) else None, seed=nseed,
                              snr_reference=snr_reference, mesh_order=mesh_order_of(meta), channel=channel,
                              supply_freq_hz=supply_freq_of(meta) if channel == "current" else None)
    methods["snr_db"], methods["noise_seed"], methods["seed"] = snr_db, nseed, int(seed)
    for t in (table, methods):
        t.insert(0, "signal", column)
        for k, v in reversed(list(case.items())):
            t.insert(0, k, v)
    methods.to_csv(methods_path(out) + ".part", index=False)
    os.replace(methods_path(out) + ".part", methods_path(out))   # before the features: they mark the task done
    tmp = out + ".part"
    table.to_csv(tmp, index=False)
    os.replace(tmp, out)
    return out


def methods_path(features_path) -> str:
    """Where one task's row of diagnosis methods (:func:`cemg.analysis.pipeline.analyse_methods`) goes:
    ``<output>/methods/`` beside ``<output>/features/``, the same file name."""
    p = Path(features_path)
    return str(p.parent.parent / "methods" / p.name)


def _pool(workers: int):
    # one thread per worker process: the two processes are what uses the two cores
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    return ProcessPoolExecutor(max_workers=workers)


def _run_pool(jobs: list, workers: int, desc: str, progress: bool) -> None:
    """Run (fn, args, label) jobs in a process pool with a progress bar; the first failure is raised after the
    other jobs finish, so finished work is kept."""
    from tqdm.auto import tqdm

    if not jobs:
        return
    errors = []
    with _pool(workers) as pool, tqdm(total=len(jobs), desc=desc, disable=not progress, unit="task") as bar:
        futures = {pool.submit(fn, *args): label for fn, args, label in jobs}
        for fut in as_completed(futures):
            try:
                fut.result()
            except Exception as exc:  # keep going: the finished tasks are on disk
                errors.append(f"{futures[fut]}: {exc}")
            bar.update(1)
    if errors:
        raise RuntimeError(f"{len(errors)} {desc} task(s) failed; rerun to retry them. First: {errors[0]}")


def run_study(cfg: StudyConfig | None = None, **overrides) -> dict:
    """Run (or resume) a study; returns the paths of what it wrote and the tables."""
    from cemg.fmus.builder import ensure_fmu

    cfg = cfg or StudyConfig()
    for k, v in overrides.items():
        if not hasattr(cfg, k):
            raise ValueError(f"run_study: unknown setting {k!r}; allowed {sorted(cfg.__dict__)}")
        setattr(cfg, k, v)
    _check(cfg)
    out = Path(cfg.output_dir)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    (out / "features").mkdir(exist_ok=True)
    (out / "methods").mkdir(exist_ok=True)
    (out / "study.json").write_text(json.dumps(cfg.to_json(), indent=2, sort_keys=True, allow_nan=False))
    for name in ("InductionMotor", "GearPair"):  # build once here, not in each worker
        ensure_fmu(name)

    import time

    timings = {}
    t0 = time.perf_counter()
    cases = [(crack, load) for load in cfg.loads for crack in cfg.cracks]
    runs, sim_jobs = {}, []
    for crack, load in cases:
        text = case_scenario_text(crack, load, cfg)
        path = out / "runs" / f"{case_name(crack, load)}_{run_key(text)}.parquet"
        runs[(crack, load)] = path
        if not _complete(path):
            sim_jobs.append((_simulate, (text, case_name(crack, load), str(path)), case_name(crack, load)))
    _run_pool(sim_jobs, cfg.workers, "simulations", cfg.progress)
    timings["simulations_s"], timings["n_simulated"] = time.perf_counter() - t0, len(sim_jobs)
    t0 = time.perf_counter()

    tasks, ana_jobs = [], []
    for crack, load in cases:
        for channel, column in cfg.channels.items():
            for snr in cfg.snrs_db:
                # the noise-free baseline (+inf dB) is deterministic: one seed is enough
                for seed in (cfg.seeds if np.isfinite(snr) else cfg.seeds[:1]):
                    ref = "" if cfg.snr_reference == "as_given" else f"_{cfg.snr_reference}"
                    name = (f"{case_name(crack, load)}_{runs[(crack, load)].stem.rsplit('_', 1)[1]}_{channel}"
                            f"_snr{snr:+g}{ref}_seed{seed}.csv")
                    path = out / "features" / name
                    tasks.append(path)
                    if not (path.is_file() and Path(methods_path(path)).is_file()):
                        case = {"case": case_name(crack, load), "load": load, "crack_pct": crack}
                        ana_jobs.append((_analyse, (str(runs[(crack, load)]), channel, column, float(snr), int(seed),
                                                    str(path), cfg.K, cfg.vmd_options, cfg.points_per_rev, case,
                                                    cfg.snr_reference),
                                        path.name))
    _run_pool(ana_jobs, cfg.workers, "analyses", cfg.progress)
    timings["analyses_s"], timings["n_analysed"] = time.perf_counter() - t0, len(ana_jobs)
    t0 = time.perf_counter()

    features = pd.concat([pd.read_csv(p) for p in tasks], ignore_index=True)
    features = features.sort_values(["load", "crack_pct", "channel", "snr_db", "seed", "mode"], kind="stable")
    features = features.reset_index(drop=True)
    features.to_csv(out / "features.csv", index=False)
    methods = pd.concat([pd.read_csv(methods_path(p)) for p in tasks], ignore_index=True)
    methods.to_csv(out / "methods.csv", index=False)

    from cemg.study import report as study_report

    written = study_report.write_all(features, runs, cfg, out, methods=methods)
    timings["report_s"] = time.perf_counter() - t0
    return {"features": features, "output_dir": out, "timings": timings, **written}


def _complete(path: Path) -> bool:
    from cemg.cosim.results import read_metadata

    try:
        return read_metadata(path).get("status") == "complete"
    except (OSError, ValueError):
        return False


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

    if cfg.snr_reference not in REFERENCES:
        raise ValueError(f"study: snr_reference = {cfg.snr_reference!r}; allowed {list(REFERENCES)}")
    if cfg.workers < 1:
        raise ValueError(f"study: workers = {cfg.workers} must be >= 1")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="cemg study", description=__doc__.split("\n\n")[0])
    p.add_argument("--output-dir", default="study_output")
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
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--no-progress", action="store_true")
    a = p.parse_args(argv)
    cfg = StudyConfig(output_dir=Path(a.output_dir), loads=tuple(a.loads), cracks=tuple(a.cracks),
                      snrs_db=tuple(a.snr), snr_reference=a.snr_reference,
                      channels={"vibration": f"mechanical.{a.vibration}", "current": "electrical.i_as"},
                      seeds=tuple(range(a.seeds)), duration_s=a.duration, settle_time_s=a.settle, K=a.K,
                      workers=a.workers, progress=not a.no_progress)
    try:
        res = run_study(cfg)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"study written to {res['output_dir']}: report {res['report']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
