"""A study's results on disk, written so that nothing is lost.

- ``results.jsonl``: one JSON line per finished case, appended as it arrives,
  flushed and fsync'ed; a line cut short by a crash is skipped on reading; a
  case written twice (``--retry-failed``) counts by its last line.
- ``results.csv``: the same rows flat (inputs first), rewritten whole through a
  temporary file and ``os.replace`` (never half-written).
- ``attempts.jsonl``: the failed first attempts of retried cases.
- ``study.json``: the spec, the FMU's hash, the code's commit; also replaced atomically.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Iterable

import numpy as np

from .case import ResultRow


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, Path):
        return str(v)
    raise TypeError(f"not JSON serialisable: {type(v).__name__}")


def _clean(v):
    """NaN and infinities as null (strict JSON)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def write_atomic(path: Path, text: str) -> None:
    """``text`` into ``path`` through a temporary file in the same folder and ``os.replace``."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", newline="") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class ResultStore:
    """The results of the study in ``out_dir``."""

    def __init__(self, out_dir: Path | str):
        self.dir = Path(out_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.jsonl = self.dir / "results.jsonl"
        self.csv = self.dir / "results.csv"
        self.meta = self.dir / "study.json"
        self.attempts = self.dir / "attempts.jsonl"

    def load(self) -> dict[str, ResultRow]:
        """Finished rows by case key (the last line of a key wins; a torn line is skipped)."""
        rows: dict[str, ResultRow] = {}
        if not self.jsonl.is_file():
            return rows
        with open(self.jsonl) as f:
            for line in f:
                line = line.strip()
                if not line:
                    continue
                try:
                    row = ResultRow.from_json(json.loads(line))
                except (json.JSONDecodeError, TypeError):
                    continue
                rows[row.key] = row
        return rows

    def append(self, row: ResultRow) -> None:
        """One row, durably: a single write of one line, flushed and fsync'ed."""
        self._append(self.jsonl, row)

    def append_attempt(self, row: ResultRow) -> None:
        """A failed attempt that the runner retries (``attempts.jsonl``, for the record)."""
        self._append(self.attempts, row)

    @staticmethod
    def _append(path: Path, row: ResultRow) -> None:
        line = json.dumps(_clean(row.to_json()), default=_plain, allow_nan=False) + "\n"
        with open(path, "a") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def export_csv(self, rows: Iterable[ResultRow]) -> Path:
        flat = [_clean({k: json.dumps(v, default=_plain) if isinstance(v, (dict, list)) else v
                        for k, v in r.flat().items()}) for r in rows]
        columns: list[str] = []
        for r in flat:
            columns += [k for k in r if k not in columns]
        from io import StringIO

        buf = StringIO()
        w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
        w.writeheader()
        for r in flat:
            w.writerow({k: "" if r.get(k) is None else r.get(k) for k in columns})
        write_atomic(self.csv, buf.getvalue())
        return self.csv

    def read_meta(self) -> dict:
        if not self.meta.is_file():
            return {}
        try:
            return json.loads(self.meta.read_text())
        except json.JSONDecodeError:
            return {}

    def write_meta(self, meta: dict) -> None:
        write_atomic(self.meta, json.dumps(_clean(meta), indent=2, default=_plain) + "\n")
