"""The units of the columns of the tables a sweep writes (``features.parquet``, ``methods.parquet``,
``dataset.parquet``), written into each file's Parquet schema metadata.

Every table gets the key ``units``: a JSON object column -> unit. Conventions of the values:

* a unit as the FMUs write theirs (``"N.m"``, ``"m"``, ``"A"``, ``"Hz"``, ``"s"``, ``"dB"``, ``"%"``);
* ``"1"``: a dimensionless number (a ratio, an indicator, a count);
* ``""``: not a quantity (text, a flag, an index, a seed, a key);
* ``"<signal>"``: the unit of the row's analysed variable (the column ``signal``), which the key
  ``signal_units`` (variable -> unit, from the results files' metadata) gives;
* ``"unknown"``: a column this module has no entry for (a label added elsewhere without a unit suffix);
  the tests check that the shipped tables have none.

Read them with ``json.loads(pyarrow.parquet.read_schema(path).metadata[b"units"])``.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd

UNKNOWN = "unknown"
SIGNAL = "<signal>"

#: columns of the sweep's tables by exact name (labels, the chain's and the methods' columns)
COLUMN_UNITS = {
    # case labels (cemg.study.case.Case) and the sweep's bookkeeping
    "crack_percent": "%", "load": "", "crack_start": "", "template": "", "case": "",
    "table": "", "gear_torque_Nm": "N.m", "V_ll_V": "V", "f_s_Hz": "Hz",
    "crack_angle_deg": "deg", "crack_path": "", "crack_geometry": "", "missing_tooth": "", "broken_tooth": "",
    "signal": "", "channel": "", "seed": "", "noise_seed": "", "run_key": "", "mode": "",
    # noise (cemg.analysis.noise)
    "snr_db": "dB", "snr_power": "", "snr_reference": "", "snr_as_given_db": "dB", "snr_fluctuating_db": "dB",
    "measurement": "", "n_clipped": "1",   # the measurement axis: "awgn" or a preset (cemg.analysis.sensors)
    # the chain (cemg.analysis.pipeline.analyse_signal; units as its module docstring states them)
    "centre_freq_hz": "Hz", "le_per_rev": "1/rev", "le_per_s": "1/s", "le_min_tsep": "samples",
    "le_mean_period": "samples", "le_min_tsep_capped": "", "cd": "1", "rms": SIGNAL, "kurtosis": "1",
    "crest_factor": "1", "fm0": "1", "fm4": "1", "m6a": "1", "m8a": "1", "na4": "1",
    "vmd_n_iter": "1", "vmd_converged": "", "vmd_u_diff": f"1 if vmd_stopping = relative, else {SIGNAL}^2",
    "n_revs": "1", "points_per_rev": "1/rev", "shaft_freq_hz": "Hz", "vmd_K": "1", "vmd_alpha": "1",
    "vmd_penalty_factor": "1", "vmd_tau": "1", "vmd_dc": "", "vmd_init": "", "vmd_tol": "1",
    "vmd_stopping": "", "vmd_max_iter": "1", "le_emb_dim": "1", "le_lag": "samples",
    "le_trajectory_len": "samples", "le_fit_offset": "samples", "le_fit": "", "cd_emb_dim": "1",
    "cd_lag": "samples", "cd_radii": "", "cd_fit": "", "cd_self_pairs": "", "mesh_order": "1",
    "n_sidebands": "1", "fs": "Hz", "n_samples": "1",
    # the methods' settings and MCSA context (the methods' own units are in their records, cemg.analysis.registry)
    "supply_freq_hz": "Hz", "mcsa_window": "", "record_s": "s", "mcsa_floor_db": "dBc", "mcsa_readable": "",
    # the data set (cemg.study.dataset)
    "split": "", "group": "", "recording": "", "revolution": "",
}
#: columns by pattern
PATTERN_UNITS = [
    (re.compile(r"noise_seed_.+$"), ""),
]
#: a label named with its unit (the project's rule: units in names)
SUFFIX_UNITS = [("_Nm", "N.m"), ("_Hz", "Hz"), ("_hz", "Hz"), ("_V", "V"), ("_s", "s"), ("_db", "dB"),
                ("_percent", "%"), ("_pct", "%")]


def column_unit(name: str, extra: dict | None = None) -> str:
    """The unit of one column (``extra``: units known to the caller, e.g. of FMU parameter axes)."""
    if extra and name in extra:
        return extra[name]
    if name in COLUMN_UNITS:
        return COLUMN_UNITS[name]
    from cemg.analysis.registry import SIGNAL_UNIT, find

    method = find(name)
    if method is not None:   # a diagnosis method: the unit its record states
        return SIGNAL if method.unit == SIGNAL_UNIT else method.unit
    for pattern, unit in PATTERN_UNITS:
        if pattern.match(name):
            return unit
    for suffix, unit in SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return UNKNOWN


def unit_map(columns, extra: dict | None = None) -> dict:
    return {c: column_unit(c, extra) for c in columns}


def write_parquet(path: str | Path, table: pd.DataFrame, *, units: dict | None = None,
                  signal_units: dict | None = None, metadata: dict | None = None) -> None:
    """``table`` as Parquet with its unit map (``units``: overrides and additions to :func:`column_unit`)
    and, under the key ``cemg``, ``metadata`` (JSON) in the schema metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    t = pa.Table.from_pandas(table, preserve_index=False)
    meta = dict(t.schema.metadata or {})
    meta[b"units"] = json.dumps(unit_map(table.columns, units), sort_keys=True).encode()
    if signal_units is not None:
        meta[b"signal_units"] = json.dumps(signal_units, sort_keys=True).encode()
    if metadata is not None:
        meta[b"cemg"] = json.dumps(metadata, sort_keys=True, allow_nan=False).encode()
    # every page with its CRC-32, checked by readers that ask (pyarrow's page_checksum_verification)
    pq.write_table(t.replace_schema_metadata(meta), path, write_page_checksum=True)


def read_units(path: str | Path) -> dict:
    """The unit map of a table written by :func:`write_parquet`."""
    import pyarrow.parquet as pq

    return json.loads(pq.read_schema(path).metadata[b"units"])


def signal_units_of(run_paths) -> dict:
    """Variable -> unit, from the ``columns`` of the results files' metadata (the FMUs' model descriptions)."""
    from cemg.cosim.results import read_metadata

    out = {}
    for p in run_paths:
        for q, d in read_metadata(p).get("columns", {}).items():
            out.setdefault(q, d.get("unit") or "")
    return out
