"""The ML-ready data set of a sweep: labelled signal windows, one pinion revolution per row.

Each (grid point, SNR, seed) of the sweep gives the whole revolutions of its logged window: every channel
gets the noise of its analysis (:func:`cemg.analysis.noise.awgn` with the analysis' noise seed, so a row is
the very signal its features were computed from) and is resampled on the pinion angle
(:func:`cemg.analysis.tsa.tsa` with ``return_revolutions``: ``points_per_rev`` points per revolution,
revolutions starting where the angle is 0 mod 2 pi, i.e. where tooth 0 enters the mesh). A row holds the
labels of the point (every grid axis and case label), ``snr_db``, ``seed``, ``noise_seed_<channel>``,
``revolution`` (its index in the run), ``group`` and ``split``, and one list<float64> column per channel.

Split (``split`` = ``"train"`` / ``"test"``): by group, a group being one (grid point, SNR, seed)
recording, so that revolutions of one recording, which share its noise draw and transient, never sit on
both sides (the leakage that row-wise splitting of windowed signals causes). The groups are ordered by their
content key and shuffled by ``numpy.random.default_rng(split_seed)``; the first ``round(test_fraction *
n_groups)`` (at least one when ``test_fraction > 0`` and there are two groups or more) are the test set.
The same spec and split seed give the same split on any machine.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from cemg.study.cache import content_key, write_atomic


def write_windows(path: Path, run_path: str, inputs: dict) -> None:
    """The labelled revolutions of one run at one SNR and seed (``inputs``: see ``plan_tasks``) as Parquet."""
    from cemg.analysis.noise import awgn
    from cemg.analysis.sampling import sampling_rate
    from cemg.analysis.tsa import tsa
    from cemg.cosim.results import read_results

    channels, angle = inputs["channels"], inputs["angle_channel"]
    df, _ = read_results(run_path, columns=list(dict.fromkeys([angle, *channels.values()])))
    fs = sampling_rate(df["time"].to_numpy())
    th = df[angle].to_numpy()
    ppr, max_revs = inputs["dataset"]["points_per_rev"], inputs["dataset"]["max_revolutions"]
    snr = inputs["snr_db"]
    revs = {}
    for name, col in channels.items():
        x = df[col].to_numpy()
        if math.isfinite(snr):
            x = awgn(x, snr, seed=int(inputs["noise_seeds"][name]))
        revs[name] = tsa(x, fs, angle=th, points_per_rev=ppr, n_revs=max_revs, return_revolutions=True).revolutions
    n = min(r.shape[0] for r in revs.values())
    group = content_key({"run": inputs["run"], "snr_db": snr, "seed": inputs["seed"]})[:16]
    table = pd.DataFrame({**{k: [v] * n for k, v in inputs["labels"].items()},
                          "snr_db": snr, "seed": int(inputs["seed"]),
                          **{f"noise_seed_{c}": int(s) for c, s in inputs["noise_seeds"].items()},
                          "revolution": np.arange(n), "points_per_rev": ppr, "group": group,
                          **{c: list(r[:n]) for c, r in revs.items()}})
    table.to_parquet(path, index=False)


def assign_split(groups: pd.Series, test_fraction: float, split_seed: int) -> pd.Series:
    """``"train"``/``"test"`` per row, whole groups at a time (see the module docstring)."""
    unique = np.array(sorted(groups.unique()))
    order = np.random.default_rng(split_seed).permutation(unique.size)
    n_test = int(round(test_fraction * unique.size))
    if test_fraction > 0 and unique.size >= 2:
        n_test = min(max(n_test, 1), unique.size - 1)
    test = set(unique[order[:n_test]])
    return groups.map(lambda g: "test" if g in test else "train")


def write_dataset(path: Path, window_paths: list, settings: dict) -> Path:
    """One Parquet table of every window set, with the train/test split."""
    table = pd.concat([pd.read_parquet(p) for p in window_paths], ignore_index=True)
    table.insert(0, "split", assign_split(table["group"], settings["test_fraction"], settings["split_seed"]))
    write_atomic(path, lambda p: table.to_parquet(p, index=False))
    return path
