"""A content-addressed cache of a sweep's artefacts (runs, feature tables, signal windows), shared by every
worker through a folder (a local disk or a shared file system).

* The **key** of an artefact is the SHA-256 of everything that determines it (:func:`content_key` of a JSON
  document of its inputs: scenario text, FMU and table hashes, settings, code hashes), so two workers that
  compute the same thing agree on its name, and changing any input gives a new name.
* An artefact is **written atomically**: its producer writes a unique temporary name in the same folder
  (``.<name>.<uuid>.part``), which is renamed into place (``os.replace``, atomic on POSIX and on NFS for a
  single rename), so a reader never sees half a file and two workers computing the same artefact both
  leave one complete file.
* Each artefact is **recorded in the manifest** (``<root>/manifest/<kind>/<name>.json``, one small file per
  artefact, so concurrent writers never share a file and no lock is needed) with its own SHA-256 and size
  and the inputs it was made from. :meth:`ArtefactCache.lookup` hands back a file only when its manifest
  record exists and the file's size and SHA-256 match it; a missing, truncated or edited file is
  recomputed, never reused.
"""
from __future__ import annotations

import hashlib
import json
import os
import uuid
from pathlib import Path


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def canonical_json(doc) -> str:
    """The JSON text a key is hashed from: sorted keys, no spaces, floats by their shortest repr (so the
    same numbers always give the same text); +-inf and NaN as JSON's ``Infinity``/``NaN``."""
    return json.dumps(doc, sort_keys=True, separators=(",", ":"), default=str)


def content_key(doc) -> str:
    """SHA-256 (hex, 64 characters) of :func:`canonical_json` of ``doc``."""
    return hashlib.sha256(canonical_json(doc).encode()).hexdigest()


def write_atomic(path: Path, write) -> None:
    """Call ``write(tmp_path)`` on a unique temporary name next to ``path``, then rename it to ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.part")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


class ArtefactCache:
    """The cache in folder ``root``: an artefact of ``kind`` (a sub-folder, e.g. ``"runs"``) is the file
    ``<root>/<kind>/<name>`` with ``name`` = ``<stem>_<key[:16]><suffix>`` (the stem says what it is, for a
    human; the key alone decides identity)."""

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, kind: str, stem: str, key: str, suffix: str) -> Path:
        return self.root / kind / f"{stem}_{key[:16]}{suffix}"

    def _record_path(self, artefact: Path) -> Path:
        return self.root / "manifest" / artefact.parent.name / f"{artefact.name}.json"

    def lookup(self, artefact: Path, key: str) -> bool:
        """True when ``artefact`` is in the cache, complete and unchanged: its manifest record has ``key``
        and the file's size and SHA-256 equal the recorded ones."""
        try:
            rec = json.loads(self._record_path(artefact).read_text())
            if rec.get("key") != key or artefact.stat().st_size != rec["size"]:
                return False
            return file_sha256(artefact) == rec["sha256"]
        except (OSError, ValueError, KeyError, TypeError):
            return False

    def store(self, artefact: Path, key: str, write, inputs: dict) -> None:
        """Make ``artefact`` with ``write(tmp_path)`` (atomically) and record it with its SHA-256."""
        write_atomic(artefact, write)
        rec = {"key": key, "file": artefact.relative_to(self.root).as_posix(), "size": artefact.stat().st_size,
               "sha256": file_sha256(artefact), "inputs": inputs}
        record = self._record_path(artefact)
        write_atomic(record, lambda p: p.write_text(json.dumps(rec, indent=1, sort_keys=True, default=str)))

    def ensure(self, kind: str, stem: str, suffix: str, inputs: dict, write) -> tuple[Path, bool]:
        """The artefact of ``inputs``: reused when :meth:`lookup` accepts it, else made by ``write(tmp_path)``.
        Returns ``(path, computed)``."""
        key = content_key(inputs)
        path = self.path(kind, stem, key, suffix)
        if self.lookup(path, key):
            return path, False
        self.store(path, key, write, inputs)
        return path, True
