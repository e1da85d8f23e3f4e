"""The experiment's session directory, on the generic ``psvf.session`` module.

Layout::

    manifest.json                 config, seeds, subjects, backend, plant, software, start/end,
                                  status, runs, and per trial its row and files with checksums
    records/sNN/tMMM.json         the commit record of trial MMM of subject NN
    samples/sNN/tMMM.npz          per-trial samples (time, raw input, φ, v, palm pose, joints)
    subjects/sNN.csv              the rows of subject NN (a view rebuilt from the records)
    trials.csv                    one row per committed trial (all subjects), sorted

A trial's samples are written first, then its record (the commit point), then its subject's
table; ``trials.csv`` is rebuilt from the records by the process that owns the session. An
interruption at any point leaves only whole files (plus, at worst, a stray temporary or an
uncommitted samples file that the resumed run overwrites), so ``--resume`` continues without
losing or duplicating a trial; damage found later is repaired from the records or refused
(see ``psvf.session``).
"""
from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import Mapping

import numpy as np

from psvf import session as _session
from psvf.session import SessionError, SessionKind, atomic_write_bytes, atomic_write_text, software_version

__all__ = ["COLUMNS", "KIND", "Session", "SessionError", "atomic_write_bytes", "atomic_write_text", "read_rows",
           "software_version"]

COLUMNS = [
    "subject", "trial", "mode", "combination", "linear_target", "rotational_target", "c_tau",
    "success", "time_to_target", "timeout", "duration", "trans_dev", "rot_dev",
    "final_distance", "final_angle",
    "start_x", "start_y", "start_z", "start_qx", "start_qy", "start_qz", "start_qw",
    "target_x", "target_y", "target_z", "target_qx", "target_qy", "target_qz", "target_qw",
    "cylinder_x", "cylinder_y", "cylinder_z", "n_samples", "faults",
]

#: the experiment's session layout
KIND = SessionKind(
    name="experiment", columns=COLUMNS, key=("subject", "trial"),
    int_columns=frozenset({"subject", "trial", "combination", "linear_target", "rotational_target", "success",
                           "n_samples"}),
    str_columns=frozenset({"mode", "faults"}),
    table="trials.csv", group="subject", group_table=lambda s: f"subjects/s{int(s):02d}.csv",
    record_name=lambda key: f"s{int(key[0]):02d}/t{int(key[1]):03d}")


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a trials CSV with numeric columns parsed ([] when the file does not exist)."""
    path = Path(path)
    if not path.exists():
        return []
    return KIND.parse_csv(path.read_text(), str(path))


class Session(_session.Session):
    """An experiment session directory (see the module doc)."""

    def __init__(self, path: str | Path, durable: bool = True):
        super().__init__(path, KIND, durable)

    def create(self, cfg: Mapping, backend: str, subjects: list[dict], extra: Mapping | None = None) -> dict:
        """Creates the directory and its manifest (refuses to overwrite an existing session)."""
        run = {"config": cfg, "seed": cfg["session"]["seed"], "backend": backend, "subjects": subjects,
               **(extra or {})}
        m = super().create(run, cfg["session"]["subjects"] * cfg["session"]["trials_per_subject"])
        (self.path / "subjects").mkdir(exist_ok=True)
        (self.path / "samples").mkdir(exist_ok=True)
        return m

    def subject_csv(self, subject: int) -> Path:
        return self.path / KIND.group_table(subject)

    def samples_rel(self, subject: int, trial: int) -> str:
        return f"samples/s{subject:02d}/t{trial:03d}.npz"

    def samples_path(self, subject: int, trial: int) -> Path:
        return self.path / self.samples_rel(subject, trial)

    def rows(self, subject: int) -> list[dict]:
        """The committed rows of ``subject``, by trial."""
        return super().rows(subject=subject)

    def commit_trial(self, rows_so_far: list[dict], row: Mapping, samples: Mapping[str, np.ndarray]) -> None:
        """Writes the samples of a trial, then commits it (record, then the subject's table of
        ``rows_so_far`` + row)."""
        s, t = int(row["subject"]), int(row["trial"])
        buf = io.BytesIO()
        np.savez_compressed(buf, **samples)
        super().commit_trial(row, {self.samples_rel(s, t): buf.getvalue()}, group_rows=rows_so_far)

    def all_rows(self) -> list[dict]:
        """Every committed row, sorted by (subject, trial)."""
        return super().rows()

    def merge_trials(self) -> list[dict]:
        """Indexes the committed trials into the manifest and rebuilds trials.csv; returns the rows."""
        return self.sync()

    def write_trials(self, rows: list[dict]) -> None:
        """Replaces the rows of committed trials (rescoring) and rebuilds the tables."""
        self.update_rows(rows)

    def load_samples(self, subject: int, trial: int) -> dict[str, np.ndarray]:
        """The samples of a committed trial, checked against its record (``SessionError`` naming
        the file when missing or damaged)."""
        rel = self.samples_rel(subject, trial)
        data = self.read_file(rel, (subject, trial))
        try:
            with np.load(io.BytesIO(data)) as z:
                return {k: z[k] for k in z.files}
        except (zipfile.BadZipFile, ValueError, OSError, EOFError) as e:
            raise SessionError(f"{self.path / rel}: not a readable samples file ({e})") from None
