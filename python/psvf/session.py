"""Sessions that cannot be silently damaged: one module for every kind of session (the
experiment's, the arena's, any later one).

A session is a directory::

    manifest.json              what was run (config, arguments, seeds, software), status, runs,
                               and per trial what was written: its row and, per file, the size
                               and SHA-256 ("trials" index)
    records/<trial>.json       the commit record of one trial (its row, its files with their
                               checksums, a checksum of the record itself)
    <files of a trial>         written by the trial (e.g. samples/s01/t001.npz), named in its record
    <group tables>, <table>    CSV views of the rows (e.g. subjects/s01.csv, trials.csv), always
                               rebuilt from the records

Every file is written to a temporary name in the same directory and moved into place with
``os.replace`` (atomic on POSIX). A trial is committed when its record is in place; its files
are written before it, so a committed trial always has them. Processes that run trials write
only their trials' files, records and group tables; one process (the one that owns the
session) writes the manifest and the table.

Before a session is resumed, scored or reported, ``Session.verify`` checks it: whatever can be
rebuilt from the per-trial records (a table or group table with a duplicated, missing or
truncated row; a lost or damaged record whose copy is in the manifest; a manifest index that
lacks trials committed after its last update) is rebuilt and reported; whatever cannot (a
damaged or missing trial file, an unreadable manifest) raises ``SessionError`` naming the file
and what is wrong, and nothing is changed. No path leads to a lost or duplicated trial.

``worker_dies_with_parent`` is the initializer for process-pool workers: they get SIGKILL when
the process that started them dies.
"""
from __future__ import annotations

import csv
import ctypes
import hashlib
import io
import json
import math
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["SessionError", "SessionKind", "Session", "Verification", "atomic_write_bytes", "atomic_write_text",
           "sha256", "differing_fields", "software_version", "worker_dies_with_parent", "FORMAT"]

#: version of the on-disk layout written into every manifest ("format")
FORMAT = 2


class SessionError(ValueError):
    """A session that cannot be used as asked: the message is one line naming the file (or the
    argument) and what is wrong. Raised before anything is changed."""


# ---------------------------------------------------------------------------- atomic files

def atomic_write_bytes(path: str | Path, data: bytes, durable: bool = True) -> None:
    """Writes ``data`` to ``path`` via a temporary file in the same directory and os.replace
    (atomic: a reader, or a process killed at any point, sees the old or the new file, never a
    mix). ``durable`` also fsyncs the data before the rename (survives a power loss)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            if durable:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str, durable: bool = True) -> None:
    atomic_write_bytes(path, text.encode(), durable)


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# ---------------------------------------------------------------------------- helpers

def software_version() -> dict:
    """psvf version, git description of the source tree (when there is one), numpy version."""
    import psvf
    info = {"psvf": psvf.__version__}
    try:
        root = Path(__file__).resolve().parents[2]
        info["git"] = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"],
                                     capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    info["numpy"] = np.__version__
    return info


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o)}")


def _canonical(obj) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default).encode()


def _same(a, b) -> bool:
    """Deep equality in which NaN equals NaN (rows hold NaN for "no time to target")."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def differing_fields(recorded: Any, given: Any, prefix: str = "") -> list[str]:
    """Dotted names of the fields of ``given`` whose value differs from ``recorded`` (a field of
    ``given`` that ``recorded`` lacks differs; fields only in ``recorded`` are not compared)."""
    if isinstance(given, Mapping):
        if not isinstance(recorded, Mapping):
            return [prefix or "<root>"]
        out = []
        for k in given:
            name = f"{prefix}.{k}" if prefix else str(k)
            if k not in recorded:
                out.append(name)
            else:
                out.extend(differing_fields(recorded[k], given[k], name))
        return out
    return [] if _same(recorded, given) else [prefix or "<root>"]


def _lookup(m: Mapping, dotted: str):
    node = m
    for p in dotted.split("."):
        if not isinstance(node, Mapping) or p not in node:
            return "<absent>"
        node = node[p]
    return node


def worker_dies_with_parent(sig: int = signal.SIGKILL) -> None:
    """Pool initializer (``Pool(initializer=worker_dies_with_parent)`` or called first by
    another initializer): the kernel sends ``sig`` to this process when its parent dies
    (``PR_SET_PDEATHSIG``). A parent that died before the call sent nothing: then the worker
    exits at once. Linux only; elsewhere a no-op."""
    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, int(sig), 0, 0, 0) != 0:      # 1 = PR_SET_PDEATHSIG
            return
    except (OSError, AttributeError):
        return
    if os.getppid() != parent or parent == 1:
        os._exit(1)


# ---------------------------------------------------------------------------- kinds

@dataclass(frozen=True)
class SessionKind:
    """The layout of one kind of session.

    \\param name          the kind, written into the manifest ("experiment", "arena", ...)
    \\param columns       the columns of a trial row, in table order
    \\param key           the columns that identify a trial (e.g. ("subject", "trial"))
    \\param int_columns   columns parsed as int when a table is read (others float, or str)
    \\param str_columns   columns kept as str
    \\param table         the table of all rows, sorted by key (relative path)
    \\param group         the key column whose value selects a group table, or None
    \\param group_table   relative path of a group's table, from the group value
    \\param record_name   relative name (no suffix) of a trial's record under records/, from its key
    """
    name: str
    columns: Sequence[str]
    key: Sequence[str]
    int_columns: frozenset = frozenset()
    str_columns: frozenset = frozenset()
    table: str = "trials.csv"
    group: str | None = None
    group_table: Callable[[Any], str] | None = None
    record_name: Callable[[tuple], str] = field(default=lambda key: "_".join(str(k) for k in key))

    def key_of(self, row: Mapping) -> tuple:
        return tuple(row[k] for k in self.key)

    def trial_id(self, key: tuple) -> str:
        return self.record_name(tuple(key))

    def to_csv(self, rows: Iterable[Mapping]) -> str:
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(self.columns), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r[k]) for k in self.columns})
        return buf.getvalue()

    def parse_csv(self, text: str, source: str = "<table>") -> list[dict]:
        out = []
        for i, r in enumerate(csv.DictReader(io.StringIO(text)), start=2):
            try:
                out.append({k: (v if k in self.str_columns else int(v) if k in self.int_columns else float(v))
                            for k, v in r.items()})
            except (TypeError, ValueError) as e:
                raise SessionError(f"{source}: line {i}: not a row of {len(self.columns)} columns ({e})") from None
        return out

    def sort(self, rows: Iterable[Mapping]) -> list:
        return sorted(rows, key=self.key_of)


def _fmt(x):
    if isinstance(x, (bool, np.bool_)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    return x


# ---------------------------------------------------------------------------- verification

@dataclass
class Verification:
    """What ``Session.verify`` found and did. ``repaired`` lists one line per rebuilt file."""
    trials: int = 0
    repaired: list[str] = field(default_factory=list)

    def say(self, out=None) -> None:
        """Prints one line per repair (to stderr by default)."""
        import sys
        for line in self.repaired:
            print(f"psvf: repaired: {line}", file=out or sys.stderr)


# ---------------------------------------------------------------------------- the session

class Session:
    """A session directory of ``kind`` (see the module doc)."""

    def __init__(self, path: str | Path, kind: SessionKind, durable: bool = True):
        """\\param durable  fsync every file before its rename (on for sessions with people or
        real hardware; simulated batch runs may turn it off — a killed process still leaves
        only whole files, only a power loss could lose the last trials)."""
        self.path = Path(path)
        self.kind = kind
        self.durable = durable

    # -- paths
    @property
    def manifest_path(self) -> Path:
        return self.path / "manifest.json"

    @property
    def records_dir(self) -> Path:
        return self.path / "records"

    def record_path(self, key: tuple) -> Path:
        return self.records_dir / f"{self.kind.trial_id(key)}.json"

    def exists(self) -> bool:
        return self.manifest_path.exists()

    # -- manifest
    def manifest(self) -> dict:
        """The manifest; ``SessionError`` naming it when it is missing, empty or not valid."""
        p = self.manifest_path
        try:
            text = p.read_text()
        except FileNotFoundError:
            raise SessionError(f"{p}: missing ({self.path} holds no session)") from None
        except (OSError, UnicodeDecodeError) as e:
            raise SessionError(f"{p}: unreadable ({e})") from None
        if not text.strip():
            raise SessionError(f"{p}: empty (the session's configuration is lost; it cannot be used)")
        try:
            m = json.loads(text)
        except json.JSONDecodeError as e:
            raise SessionError(f"{p}: not valid JSON ({e}); the session cannot be used") from None
        if not isinstance(m, dict) or not isinstance(m.get("trials", {}), dict) or "status" not in m:
            raise SessionError(f"{p}: not a psvf session manifest")
        if m.get("kind") != self.kind.name or m.get("format") != FORMAT:
            raise SessionError(f"{p}: a session of kind {m.get('kind', '?')!r} format {m.get('format', 1)}, "
                               f"not {self.kind.name!r} format {FORMAT}")
        return m

    def write_manifest(self, m: Mapping) -> None:
        atomic_write_text(self.manifest_path,
                          json.dumps(m, indent=1, sort_keys=True, default=_json_default) + "\n", self.durable)

    def create(self, run: Mapping[str, Any], planned: int) -> dict:
        """Creates the directory and its manifest: ``run`` (what was run: config, arguments,
        subjects, ...) goes to the manifest's top level; ``planned`` is the number of trials of
        the whole session. Refuses an existing session, a path that is a file, and a directory
        that cannot be written, with ``SessionError``."""
        if self.path.exists() and not self.path.is_dir():
            raise SessionError(f"{self.path}: exists and is not a directory")
        if self.exists():
            raise SessionError(f"{self.path}: already holds a session (use --resume to continue it)")
        try:
            self.records_dir.mkdir(parents=True, exist_ok=True)
            m = {**run, "kind": self.kind.name, "format": FORMAT, "planned": int(planned),
                 "software": software_version(), "started": _now(), "finished": None, "status": "running",
                 "runs": [{"started": _now(), "resumed": False, "software": software_version()}], "trials": {}}
            self.write_manifest(m)
        except OSError as e:
            raise SessionError(f"{e.filename or self.path}: cannot create the session ({e.strerror})") from None
        return m

    def mark(self, status: str, **fields) -> None:
        """Sets the status (``complete`` also sets ``finished``) and closes the current run."""
        m = self.manifest()
        m["status"] = status
        if status == "complete":
            m["finished"] = _now()
        if m.get("runs"):
            m["runs"][-1]["ended"] = _now()
            m["runs"][-1]["status"] = status
        m.update(fields)
        self.write_manifest(m)

    def resume(self, given: Mapping[str, Any] | None = None, labels: Mapping[str, str] | None = None,
               say=None) -> tuple[dict, Verification]:
        """Opens an existing session to continue it: refuses a missing session, refuses when a
        field of ``given`` differs from the manifest (``SessionError`` naming it, by
        ``labels[field]`` when given, e.g. ``{"config.session.seed": "--seed"}``), verifies and
        repairs (see ``verify``), then records a new run. Returns (manifest, verification);
        ``self.complete(manifest)`` tells whether anything is left to run — a complete session
        is not marked running again."""
        if not self.path.exists():
            raise SessionError(f"{self.path}: no such session directory (nothing to resume)")
        if not self.path.is_dir():
            raise SessionError(f"{self.path}: not a directory (nothing to resume)")
        if not self.exists():
            raise SessionError(f"{self.manifest_path}: missing ({self.path} holds no session to resume)")
        m = self.manifest()
        diff = differing_fields(m, dict(given or {}))
        if diff:
            f = diff[0]
            label = (labels or {}).get(f, f)
            raise SessionError(f"{self.path}: --resume with {label} = {_lookup(given, f)!r}, but the session "
                               f"was started with {f} = {_lookup(m, f)!r}")
        v = self.verify(repair=True)
        if say is not None:
            v.say(say)
        m = self.manifest()
        if self.complete(m):
            return m, v
        m["status"] = "running"
        # the software may have changed since the session began: record what this run uses
        m.setdefault("runs", []).append({"started": _now(), "resumed": True, "software": software_version()})
        self.write_manifest(m)
        self.clean_temporaries()
        return m, v

    def complete(self, m: Mapping | None = None) -> bool:
        m = self.manifest() if m is None else m
        return len(m.get("trials", {})) >= int(m.get("planned", 0)) > 0

    def clean_temporaries(self) -> None:
        for p in self.path.rglob(".*.tmp*"):
            p.unlink(missing_ok=True)

    # -- trials (written by the process that runs them)
    def commit_trial(self, row: Mapping, files: Mapping[str, bytes], group_rows: Sequence[Mapping] | None = None) -> dict:
        """Commits one trial: writes its ``files`` (relative path → bytes), then its record (the
        commit point), then — when the kind has group tables and ``group_rows`` (the group's
        committed rows before this one) is given — the group table. Returns the record."""
        key = self.kind.key_of(row)
        entries = {}
        for rel, data in files.items():
            p = self.path / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(p, data, self.durable)
            entries[str(rel)] = {"bytes": len(data), "sha256": sha256(data)}
        rec = self._record(dict(row), entries)
        rp = self.record_path(key)
        rp.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(rp, _canonical(rec), self.durable)
        if group_rows is not None and self.kind.group is not None:
            g = row[self.kind.group]
            atomic_write_text(self.path / self.kind.group_table(g), self.kind.to_csv(self.kind.sort([*group_rows, row])),
                              self.durable)
        return rec

    @staticmethod
    def _record(row: dict, files: dict) -> dict:
        body = {"row": row, "files": files}
        return {**body, "sha256": sha256(_canonical(body))}

    def _read_record(self, p: Path) -> dict | None:
        """The record in ``p``, or None when it is unreadable or fails its checksum."""
        try:
            rec = json.loads(p.read_bytes())
            body = {"row": rec["row"], "files": rec["files"]}
            if rec.get("sha256") != sha256(_canonical(body)):
                return None
            return rec
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def records(self) -> dict[str, dict]:
        """The valid records on disk, by trial id (damaged ones are left out; ``verify``
        handles them)."""
        out = {}
        if not self.records_dir.is_dir():
            return out
        for p in sorted(self.records_dir.rglob("*.json")):
            rec = self._read_record(p)
            if rec is not None:
                out[self.kind.trial_id(self.kind.key_of(rec["row"]))] = rec
        return out

    def rows(self, **where) -> list[dict]:
        """Committed rows (from the records), sorted by key; ``where`` filters by column value."""
        rows = [r["row"] for r in self.records().values()]
        rows = [r for r in rows if all(r[k] == v for k, v in where.items())]
        return self.kind.sort(rows)

    def read_file(self, rel: str, key: tuple | None = None) -> bytes:
        """The bytes of a trial's file, checked against its record (``SessionError`` naming the
        file when it is missing or damaged)."""
        p = self.path / rel
        try:
            data = p.read_bytes()
        except OSError as e:
            raise SessionError(f"{p}: cannot be read ({e.strerror})") from None
        if key is not None:
            rec = self._read_record(self.record_path(key))
            ent = (rec or {}).get("files", {}).get(str(rel))
            if ent is not None and (len(data) != ent["bytes"] or sha256(data) != ent["sha256"]):
                raise SessionError(f"{p}: damaged (its checksum does not match the trial record)")
        return data

    # -- owned by the session's process
    def sync(self) -> list[dict]:
        """Indexes the committed records into the manifest and rebuilds the table (and group
        tables) from them; returns the rows."""
        m = self.manifest()
        recs = self.records()
        m["trials"] = {tid: {"row": r["row"], "files": r["files"]} for tid, r in sorted(recs.items())}
        self.write_manifest(m)
        rows = self.kind.sort(r["row"] for r in recs.values())
        self._write_tables(rows)
        return rows

    def _expected_tables(self, rows: list[dict]) -> dict[Path, str]:
        out = {self.path / self.kind.table: self.kind.to_csv(rows)}
        if self.kind.group is not None:
            groups: dict[Any, list] = {}
            for r in rows:
                groups.setdefault(r[self.kind.group], []).append(r)
            for g, rs in groups.items():
                out[self.path / self.kind.group_table(g)] = self.kind.to_csv(rs)
        return out

    def _write_tables(self, rows: list[dict]) -> None:
        for p, text in self._expected_tables(rows).items():
            p.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(p, text, self.durable)

    def update_rows(self, rows: Iterable[Mapping]) -> list[dict]:
        """Replaces the rows of committed trials (e.g. rescored), keeping their files: rewrites
        their records, the manifest index and the tables."""
        recs = self.records()
        for row in rows:
            key = self.kind.key_of(row)
            tid = self.kind.trial_id(key)
            if tid not in recs:
                raise SessionError(f"{self.record_path(key)}: trial {tid} is not committed")
            atomic_write_bytes(self.record_path(key), _canonical(self._record(dict(row), recs[tid]["files"])),
                               self.durable)
        return self.sync()

    def verify(self, repair: bool = True) -> Verification:
        """Checks the session: every committed trial (a valid record, or a copy in the manifest
        index) has its files with the recorded size and checksum; the records, the manifest
        index and the tables agree. Rebuilds what can be rebuilt from the records (when
        ``repair``; else raises), and raises ``SessionError`` naming the first file that cannot
        be rebuilt — before changing anything."""
        m = self.manifest()
        v = Verification()
        index = m.get("trials", {})
        on_disk: dict[str, tuple[Path, dict | None]] = {}
        if self.records_dir.is_dir():
            for p in sorted(self.records_dir.rglob("*.json")):
                rec = self._read_record(p)
                tid = self.kind.trial_id(self.kind.key_of(rec["row"])) if rec else p.relative_to(self.records_dir).with_suffix("").as_posix()
                if rec is not None and p != self.record_path(self.kind.key_of(rec["row"])):
                    raise SessionError(f"{p}: holds the record of trial {tid}, which belongs in "
                                       f"{self.record_path(self.kind.key_of(rec['row']))}")
                on_disk[tid] = (p, rec)
        fixes_records: dict[Path, dict] = {}
        committed: dict[str, dict] = {}
        for tid in sorted(set(on_disk) | set(index)):
            p, rec = on_disk.get(tid, (None, None))
            if rec is not None:
                committed[tid] = rec
                if tid in index and not _same(index[tid], {"row": rec["row"], "files": rec["files"]}):
                    v.repaired.append(f"{self.manifest_path}: index entry of trial {tid} updated from {p}")
                continue
            if tid in index:                       # record lost or damaged: rebuild it from the index
                ent = index[tid]
                rec = self._record(ent["row"], ent["files"])
                rp = self.record_path(self.kind.key_of(ent["row"]))
                fixes_records[rp] = rec
                committed[tid] = rec
                v.repaired.append(f"{rp}: {'damaged' if p is not None else 'missing'}, rebuilt from the manifest")
            else:
                raise SessionError(f"{p}: damaged trial record (not valid, or its checksum does not match) "
                                   f"and the manifest has no copy of it")
        for tid, rec in committed.items():
            for rel, ent in rec["files"].items():
                fp = self.path / rel
                try:
                    data = fp.read_bytes()
                except FileNotFoundError:
                    raise SessionError(f"{fp}: missing (a file of committed trial {tid})") from None
                except OSError as e:
                    raise SessionError(f"{fp}: cannot be read ({e.strerror})") from None
                if len(data) != ent["bytes"] or sha256(data) != ent["sha256"]:
                    raise SessionError(f"{fp}: damaged ({len(data)} bytes, checksum does not match trial {tid}'s "
                                       f"record of {ent['bytes']} bytes)")
        new_index = {tid: {"row": r["row"], "files": r["files"]} for tid, r in sorted(committed.items())}
        missing_from_index = sorted(set(new_index) - set(index))
        if missing_from_index:
            v.repaired.append(f"{self.manifest_path}: {len(missing_from_index)} committed trial(s) added to the index "
                              f"from their records")
        rows = self.kind.sort(r["row"] for r in committed.values())
        table_fixes = {}
        for p, text in self._expected_tables(rows).items():
            try:
                now = p.read_text()
            except (OSError, UnicodeDecodeError):
                now = None
            if now != text:
                table_fixes[p] = text
                v.repaired.append(f"{p}: {self._table_problem(now, text)}, rebuilt from the trial records")
        if self.kind.group is not None:
            expected = set(self._expected_tables(rows))
            for p in self._group_table_files():
                if p not in expected:
                    table_fixes[p] = None
                    v.repaired.append(f"{p}: holds no committed trial, removed")
        v.trials = len(committed)
        if v.repaired and not repair:
            raise SessionError(v.repaired[0].replace(", rebuilt from", ", can be rebuilt from"))
        if v.repaired:
            for p, rec in fixes_records.items():
                p.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_bytes(p, _canonical(rec), self.durable)
            if not _same(new_index, index):
                m["trials"] = new_index
                self.write_manifest(m)
            for p, text in table_fixes.items():
                if text is None:
                    p.unlink(missing_ok=True)
                else:
                    p.parent.mkdir(parents=True, exist_ok=True)
                    atomic_write_text(p, text, self.durable)
        return v

    def _group_table_files(self) -> list[Path]:
        if self.kind.group is None:
            return []
        probe = Path(self.kind.group_table(0))        # all group tables share its folder and suffix
        d = self.path / probe.parent
        return sorted(d.glob(f"*{probe.suffix}")) if d.is_dir() else []

    def _table_problem(self, now: str | None, expected: str) -> str:
        if now is None:
            return "missing or unreadable"
        try:
            got = self.kind.parse_csv(now)
            want = self.kind.parse_csv(expected)
        except SessionError:
            return "truncated or malformed"
        keys = [self.kind.key_of(r) for r in got if all(k in r for k in self.kind.key)]
        if len(keys) != len(set(keys)):
            return "duplicated rows"
        if len(got) < len(want):
            return f"{len(want) - len(got)} row(s) missing"
        if len(got) > len(want):
            return f"{len(got) - len(want)} row(s) of uncommitted trials"
        return "rows differ from the trial records"
