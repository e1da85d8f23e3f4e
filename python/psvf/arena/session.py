"""The arena's session: a thin user of ``psvf.session`` (manifest, per-trial records with
checksums, atomic writes, verify/repair/refuse, resume checks).

Layout::

    manifest.json                                    the sweep (config, arguments), executor and wall times, runs, trial index
    records/<scene>/<user>/sNN/seedS/tTTT_<law>.json one record per trial (its row, its files' checksums)
    samples/<scene>/<user>/sNN/seedS/tTTT_<law>.npz  samples of the recorded example trials
    trials.csv                                       every row, sorted by key (scene, user, subject, trial, seed, law)

Trials run anywhere (a local process or a Ray worker on another host) and return their row and
samples; only the process that owns the session writes into it.
"""
from __future__ import annotations

import io

import numpy as np

from psvf.arena.trial import COLUMNS, KEY
from psvf.session import Session, SessionError, SessionKind

__all__ = ["KIND", "ArenaSession", "SessionError", "samples_name"]


def _name(key: tuple) -> str:
    scene, user, subject, trial, seed, law = key
    return f"{scene}/{user}/s{int(subject):02d}/seed{int(seed)}/t{int(trial):03d}_{law}"


KIND = SessionKind(
    name="arena",
    columns=list(COLUMNS),
    key=KEY,
    int_columns=frozenset({"subject", "trial", "seed", "intended", "reached", "success", "correct_object",
                           "wrong_object"}),
    str_columns=frozenset({"scene", "user", "law", "grasp_outcome"}),
    table="trials.csv",
    record_name=_name,
)


def samples_name(key: tuple) -> str:
    return f"samples/{_name(key)}.npz"


class ArenaSession(Session):
    """An arena session directory (see the module doc)."""

    def __init__(self, path, durable: bool = False):
        super().__init__(path, KIND, durable=durable)

    def commit(self, row: dict, samples: dict | None) -> None:
        files = {}
        if samples is not None:
            buf = io.BytesIO()
            np.savez_compressed(buf, **samples)
            files[samples_name(KIND.key_of(row))] = buf.getvalue()
        self.commit_trial(row, files)

    def load_samples(self, key: tuple) -> dict[str, np.ndarray]:
        rel = samples_name(key)
        with np.load(io.BytesIO(self.read_file(rel, key))) as z:
            return {k: z[k] for k in z.files}

    def recorded_keys(self) -> list[tuple]:
        """Keys of the committed trials that have samples."""
        return sorted(KIND.key_of(r["row"]) for r in self.records().values() if r["files"])
