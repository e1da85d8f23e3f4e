"""Session directory: manifest, trial table and per-trial samples, written atomically.

Layout of a session directory::

    manifest.json                 config, seeds, subjects, software version, start/end, status
    trials.csv                    one row per completed trial (all subjects), sorted
    subjects/sNN.csv              the rows of subject NN — the commit record of its trials
    samples/sNN/tMMM.npz          per-trial samples (time, raw input, φ, v, palm pose, joints)

Every file is written to a temporary name in the same directory and moved into place with
``os.replace`` (atomic on POSIX). A trial is committed when its row is in ``subjects/sNN.csv``;
the samples file is written first, so a committed row always has its samples. ``trials.csv``
is rebuilt from the subject files. An interruption at any point leaves only whole files
(plus, at worst, a stray temporary or an uncommitted samples file that the resumed run
overwrites), so ``--resume`` continues without losing or duplicating a trial.
"""
from __future__ import annotations

import csv
import io
import json
import os
import subprocess
import time
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np

__all__ = ["COLUMNS", "Session", "atomic_write_bytes", "atomic_write_text", "read_rows", "software_version"]

COLUMNS = [
    "subject", "trial", "mode", "combination", "linear_target", "rotational_target", "c_tau",
    "success", "time_to_target", "timeout", "duration", "trans_dev", "rot_dev",
    "final_distance", "final_angle",
    "start_x", "start_y", "start_z", "start_qx", "start_qy", "start_qz", "start_qw",
    "target_x", "target_y", "target_z", "target_qx", "target_qy", "target_qz", "target_qw",
    "cylinder_x", "cylinder_y", "cylinder_z", "n_samples",
]
_INT = {"subject", "trial", "combination", "linear_target", "rotational_target", "success", "n_samples"}
_STR = {"mode"}


def atomic_write_bytes(path: Path, data: bytes, durable: bool = True) -> None:
    """Writes ``data`` to ``path`` via a temporary file in the same directory and os.replace
    (atomic: a reader, or a process killed at any point, sees the old or the new file, never a
    mix). ``durable`` also fsyncs the data before the rename (survives a power loss)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        if durable:
            f.flush()
            os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str, durable: bool = True) -> None:
    atomic_write_bytes(path, text.encode(), durable)


def _rows_to_csv(rows: Iterable[Mapping]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _fmt(r[k]) for k in COLUMNS})
    return buf.getvalue()


def _fmt(x):
    if isinstance(x, (bool, np.bool_)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return x


def read_rows(path: Path) -> list[dict]:
    """Rows of a trials CSV with numeric columns parsed."""
    path = Path(path)
    if not path.exists():
        return []
    out = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            out.append({k: (v if k in _STR else int(v) if k in _INT else float(v)) for k, v in r.items()})
    return out


def software_version() -> dict:
    import psvf
    info = {"psvf": psvf.__version__}
    try:
        root = Path(__file__).resolve().parents[3]
        info["git"] = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"],
                                     capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    info["numpy"] = np.__version__
    return info


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


class Session:
    """A session directory (see the module doc)."""

    def __init__(self, path: str | Path, durable: bool = True):
        """\\param durable  fsync every file before its rename (on for sessions with people or
        real hardware; the in-process backend turns it off — a killed process still leaves
        only whole files, only a power loss could lose the last trials)."""
        self.path = Path(path)
        self.durable = durable

    # -- manifest
    @property
    def manifest_path(self) -> Path:
        return self.path / "manifest.json"

    def exists(self) -> bool:
        return self.manifest_path.exists()

    def manifest(self) -> dict:
        return json.loads(self.manifest_path.read_text())

    def write_manifest(self, m: Mapping) -> None:
        atomic_write_text(self.manifest_path, json.dumps(m, indent=2, sort_keys=True, default=_json_default) + "\n")

    def create(self, cfg: Mapping, backend: str, subjects: list[dict], extra: Mapping | None = None) -> dict:
        """Creates the directory and its manifest (refuses to overwrite an existing session)."""
        if self.exists():
            raise FileExistsError(f"{self.path} already holds a session (use --resume to continue it)")
        (self.path / "subjects").mkdir(parents=True, exist_ok=True)
        (self.path / "samples").mkdir(exist_ok=True)
        m = {"config": cfg, "seed": cfg["session"]["seed"], "backend": backend, "subjects": subjects,
             "software": software_version(), "started": _now(), "finished": None, "status": "running",
             "runs": [{"started": _now(), "resumed": False, "software": software_version()}]}
        m.update(extra or {})
        self.write_manifest(m)
        return m

    def mark(self, status: str, **fields) -> None:
        m = self.manifest()
        m["status"] = status
        if status == "complete":
            m["finished"] = _now()
        if m.get("runs"):
            m["runs"][-1]["ended"] = _now()
            m["runs"][-1]["status"] = status
        m.update(fields)
        self.write_manifest(m)

    def begin_resume(self) -> dict:
        m = self.manifest()
        m["status"] = "running"
        # the software may have changed since the session began: record what this run uses
        m.setdefault("runs", []).append({"started": _now(), "resumed": True, "software": software_version()})
        self.write_manifest(m)
        self.clean_temporaries()
        return m

    def clean_temporaries(self) -> None:
        for p in self.path.rglob(".*.tmp*"):
            p.unlink(missing_ok=True)

    # -- trials
    def subject_csv(self, subject: int) -> Path:
        return self.path / "subjects" / f"s{subject:02d}.csv"

    def samples_path(self, subject: int, trial: int) -> Path:
        return self.path / "samples" / f"s{subject:02d}" / f"t{trial:03d}.npz"

    def rows(self, subject: int) -> list[dict]:
        return read_rows(self.subject_csv(subject))

    def commit_trial(self, rows_so_far: list[dict], row: Mapping, samples: Mapping[str, np.ndarray]) -> None:
        """Writes the samples of a trial, then commits its row (``rows_so_far`` + row)."""
        s, t = int(row["subject"]), int(row["trial"])
        sp = self.samples_path(s, t)
        sp.parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez_compressed(buf, **samples)
        atomic_write_bytes(sp, buf.getvalue(), self.durable)
        atomic_write_text(self.subject_csv(s), _rows_to_csv([*rows_so_far, row]), self.durable)

    def all_rows(self) -> list[dict]:
        rows = []
        for p in sorted((self.path / "subjects").glob("s*.csv")):
            rows.extend(read_rows(p))
        return sorted(rows, key=lambda r: (r["subject"], r["trial"]))

    def merge_trials(self) -> list[dict]:
        """Rebuilds trials.csv from the committed subject files; returns the rows."""
        rows = self.all_rows()
        atomic_write_text(self.path / "trials.csv", _rows_to_csv(rows), self.durable)
        return rows

    def write_trials(self, rows: list[dict]) -> None:
        """Rewrites the subject files and trials.csv from ``rows`` (used by rescoring)."""
        by_subject: dict[int, list[dict]] = {}
        for r in rows:
            by_subject.setdefault(int(r["subject"]), []).append(r)
        for s, rs in by_subject.items():
            atomic_write_text(self.subject_csv(s), _rows_to_csv(sorted(rs, key=lambda r: r["trial"])))
        self.merge_trials()

    def load_samples(self, subject: int, trial: int) -> dict[str, np.ndarray]:
        with np.load(self.samples_path(subject, trial)) as z:
            return {k: z[k] for k in z.files}


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o)}")
