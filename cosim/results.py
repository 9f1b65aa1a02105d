"""Results files: one Parquet file per run, one column per logged variable, and the run's metadata.

Columns: ``time`` (s) and one float64 column per logged variable named ``alias.variable``. The file's
key-value metadata key ``cemg`` holds a
JSON object: the scenario text, the FMU checksums (SHA-256), the package versions, the seed, the units
and descriptions of the columns, and the run status (``complete`` or ``failed`` with where and why).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

METADATA_KEY = b"cemg"


def write_results(path: str | Path, time_s: np.ndarray, columns: dict, metadata: dict) -> Path:
    """Write the results atomically (a partial file never replaces a good one)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = [pa.field("time", pa.float64())]
    arrays = [pa.array(np.asarray(time_s, dtype=np.float64))]
    for name, values in columns.items():
        fields.append(pa.field(name, pa.float64()))
        arrays.append(pa.array(np.asarray(values, dtype=np.float64)))
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields))
    tmp = path.with_name(path.name + ".part")
    # store_schema=False: otherwise the Arrow schema, metadata included, is stored a second time,
    # base64-encoded, and the timestamp inside it keeps two runs of one scenario from being byte-identical
    # apart from the timestamp itself
    with pq.ParquetWriter(tmp, table.schema, compression="snappy", store_schema=False) as writer:
        writer.write_table(table)
        writer.add_key_value_metadata({METADATA_KEY: json.dumps(metadata, sort_keys=True).encode()})
    os.replace(tmp, path)
    return path


class ResultsFileError(ValueError):
    """The file exists but is not a usable cemg results file (the message names the file)."""


def read_metadata(path: str | Path) -> dict:
    """The ``cemg`` metadata of a results file, without reading its columns."""
    return _open(path)[1]


def read_results(path: str | Path, columns=None):
    """Read a results file: ``(pandas.DataFrame, metadata dict)``; the one reader of the project.

    ``columns``: read only these (``time`` is always read). Raises ``FileNotFoundError`` (the file does not
    exist) or :class:`ResultsFileError` (not Parquet, no or unreadable ``cemg`` metadata, no ``time``
    column, a requested column missing); every message names the file.
    """
    p, meta, names = _open(path)
    cols = None
    if columns is not None:
        missing = [c for c in columns if c not in names]
        if missing:
            raise ResultsFileError(f"results file {p} has no column(s) {missing}; it has {names}")
        cols = ["time"] + [c for c in columns if c != "time"]
    return pq.read_table(p, columns=cols).to_pandas(), meta


def _open(path):
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"results file not found: {p}")
    if not p.is_file():
        raise ResultsFileError(f"not a results file (not a regular file): {p}")
    try:
        schema = pq.read_schema(p)
    except (pa.ArrowException, OSError) as exc:
        raise ResultsFileError(f"not a results file (not a readable Parquet file): {p}: {exc}") from None
    raw = (schema.metadata or {}).get(METADATA_KEY)
    if raw is None:
        raise ResultsFileError(f"not a cemg results file (no {METADATA_KEY!r} entry in the Parquet schema "
                               f"metadata): {p}")
    try:
        meta = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultsFileError(f"results file has unreadable {METADATA_KEY!r} metadata (not JSON): {p}: {exc}") from None
    if not isinstance(meta, dict):
        raise ResultsFileError(f"results file {p}: the {METADATA_KEY!r} metadata is not a JSON object")
    if "time" not in schema.names:
        raise ResultsFileError(f"results file has no 'time' column: {p} (columns: {schema.names})")
    return p, meta, schema.names
