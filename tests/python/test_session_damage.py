"""Sessions that cannot be silently damaged: every damage case of a finished (or interrupted)
session either is repaired from the per-trial records (and said so) or is refused with one line
naming the file, exit status 2, nothing changed; resume argument checks; pool workers that die
with their parent."""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from _experiment_helpers import fast_impl
from psvf.experiment import config, runner
from psvf.experiment.session import KIND, Session, read_rows
from psvf.session import SessionError, differing_fields

PLANT, IMPL = fast_impl()
ARGS = ["--subjects", "2", "--trials", "3", "--plant", PLANT, "--quiet"]


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "psvf.cli", "experiment", *args], capture_output=True, text=True,
                          timeout=120, **kw)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished session of 2 subjects × 3 trials (the reference every test copies)."""
    out = tmp_path_factory.mktemp("ref") / "s"
    runner.run_session(config.load_config(overrides={"session.subjects": 2, "session.trials_per_subject": 3}),
                       out, PLANT, workers=1, progress=False, impl=IMPL)
    return out


@pytest.fixture
def copy(finished, tmp_path):
    dst = tmp_path / "s"
    shutil.copytree(finished, dst)
    return dst


def snapshot(d: Path) -> dict:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


def assert_refused(r, name: str, what: str):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("psvf: error: ") and "Traceback" not in r.stderr, r.stderr
    assert name in lines[0] and what in lines[0], lines[0]


def keys(path: Path):
    return [(r["subject"], r["trial"]) for r in read_rows(path)]


ALL = [(s, t) for s in (1, 2) for t in (1, 2, 3)]


# ---------------------------------------------------------------- repaired from the records

def test_duplicated_row_in_a_subject_table_is_repaired_on_resume(copy, finished):
    sub = copy / "subjects" / "s01.csv"
    lines = sub.read_text().splitlines(keepends=True)
    sub.write_text("".join(lines + [lines[2]]))          # trial 2 twice
    r = cli("run", "--out", str(copy), "--resume", *ARGS)
    assert r.returncode == 0, r.stderr
    assert "repaired" in r.stderr and "s01.csv: duplicated rows" in r.stderr
    assert "is complete (6 trials)" in r.stderr
    assert keys(copy / "trials.csv") == ALL
    assert sub.read_bytes() == (finished / "subjects" / "s01.csv").read_bytes()
    assert (copy / "trials.csv").read_bytes() == (finished / "trials.csv").read_bytes()


def test_truncated_subject_table_is_rebuilt_and_the_session_not_left_running(copy, finished):
    sub = copy / "subjects" / "s01.csv"
    data = sub.read_bytes()
    sub.write_bytes(data[: len(data) * 2 // 3])         # cut in the middle of a row
    r = cli("run", "--out", str(copy), "--resume", *ARGS)
    assert r.returncode == 0, r.stderr
    assert "s01.csv: truncated or malformed" in r.stderr
    assert sub.read_bytes() == (finished / "subjects" / "s01.csv").read_bytes()
    assert json.loads((copy / "manifest.json").read_text())["status"] == "complete"


def test_truncated_subject_table_of_an_interrupted_session_resumes_to_the_uninterrupted_result(tmp_path, finished):
    cfg = config.load_config(overrides={"session.subjects": 2, "session.trials_per_subject": 3})
    out = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        runner.run_session(cfg, out, PLANT, workers=1, progress=False, impl=IMPL, interrupt_at=(2, 2, 5))
    (out / "subjects" / "s02.csv").write_text("subject,trial\n2,")
    (out / "trials.csv").write_text("")
    runner.run_session(cfg, out, PLANT, resume=True, workers=1, progress=False, impl=IMPL)
    assert (out / "trials.csv").read_bytes() == (finished / "trials.csv").read_bytes()
    assert Session(out).manifest()["status"] == "complete"


def test_kill_between_record_and_tables_is_completed_from_the_record(copy, finished):
    # as a kill -9 right after a trial's record (the commit point) would leave it: the subject
    # table and the manifest index lack the trial, trials.csv is stale
    m = json.loads((copy / "manifest.json").read_text())
    del m["trials"]["s02/t003"]
    m["status"] = "running"
    (copy / "manifest.json").write_text(json.dumps(m))
    sub = copy / "subjects" / "s02.csv"
    sub.write_text("".join(sub.read_text().splitlines(keepends=True)[:3]))
    (copy / "trials.csv").write_text("".join((finished / "trials.csv").read_text().splitlines(keepends=True)[:6]))
    r = cli("run", "--out", str(copy), "--resume", *ARGS)
    assert r.returncode == 0, r.stderr
    assert "1 committed trial(s) added to the index" in r.stderr and "1 row(s) missing" in r.stderr
    assert (copy / "trials.csv").read_bytes() == (finished / "trials.csv").read_bytes()
    assert "s02/t003" in json.loads((copy / "manifest.json").read_text())["trials"]


def test_lost_or_damaged_record_is_rebuilt_from_the_manifest(copy, finished):
    (copy / "records" / "s01" / "t002.json").unlink()
    (copy / "records" / "s02" / "t001.json").write_text('{"row": {"subject": 2, "trial": 1}, "files": {}, "sha256": "0"}')
    r = cli("score", str(copy))
    assert r.returncode == 0, r.stderr
    assert "t002.json: missing, rebuilt from the manifest" in r.stderr
    assert "t001.json: damaged, rebuilt from the manifest" in r.stderr
    for t in ("s01/t002.json", "s02/t001.json"):
        assert (copy / "records" / t).read_bytes() == (finished / "records" / t).read_bytes()


# ---------------------------------------------------------------- refused, nothing changed

@pytest.mark.parametrize("command", ["resume", "score", "report"])
def test_corrupt_samples_file_is_refused_naming_it(copy, command):
    npz = copy / "samples" / "s01" / "t002.npz"
    data = bytearray(npz.read_bytes())
    data[len(data) // 2] ^= 0xFF
    npz.write_bytes(bytes(data))
    before = snapshot(copy)
    args = ("run", "--out", str(copy), "--resume", *ARGS) if command == "resume" else (command, str(copy))
    r = cli(*args)
    assert_refused(r, "samples/s01/t002.npz", "damaged")
    assert snapshot(copy) == before


def test_missing_samples_file_is_refused_naming_it(copy):
    (copy / "samples" / "s02" / "t003.npz").unlink()
    before = snapshot(copy)
    assert_refused(cli("score", str(copy)), "samples/s02/t003.npz", "missing")
    assert snapshot(copy) == before


def test_load_samples_names_a_damaged_file():
    with tempfile.TemporaryDirectory() as d:
        s = Session(Path(d) / "s")
        cfg = config.load_config(overrides={"session.subjects": 1, "session.trials_per_subject": 1})
        s.create(cfg, "inproc", [])
        row = {c: 0.0 for c in KIND.columns} | {"subject": 1, "trial": 1, "mode": "gamepad", "faults": ""}
        for c in KIND.int_columns:
            row[c] = row[c] if c in ("subject", "trial") else 0
        s.commit_trial([], row, {"time": np.arange(3.0)})
        np.testing.assert_array_equal(s.load_samples(1, 1)["time"], np.arange(3.0))
        s.samples_path(1, 1).write_bytes(b"PK\x03\x04 not a zip")
        with pytest.raises(SessionError, match=r"samples/s01/t001\.npz: damaged"):
            s.load_samples(1, 1)


@pytest.mark.parametrize("content, what, command", [(b"", "empty", "resume"),
                                                    (b'{"status": "complete", "config": {', "not valid JSON", "score"),
                                                    (b"[1, 2]", "not a psvf session manifest", "report"),
                                                    (b'{"status": "complete", "config": {', "not valid JSON", "resume")])
def test_corrupt_or_empty_manifest_is_refused_naming_it(copy, content, what, command):
    (copy / "manifest.json").write_bytes(content)
    before = snapshot(copy)
    args = ("run", "--out", str(copy), "--resume", *ARGS) if command == "resume" else (command, str(copy))
    assert_refused(cli(*args), "manifest.json", what)
    assert snapshot(copy) == before


def test_out_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    assert_refused(cli("run", "--out", str(f), *ARGS), str(f), "not a directory")
    assert_refused(cli("run", "--out", str(f / "sub"), *ARGS), str(f), "cannot create the session")
    assert f.read_text() == "x"


def test_read_only_out_is_refused():
    # root writes anywhere: then the command runs as an ordinary user (setpriv, util-linux)
    drop = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"] if os.geteuid() == 0 else []
    d = Path(tempfile.mkdtemp())
    try:
        d.chmod(0o755)
        ro = d / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        r = subprocess.run([*drop, sys.executable, "-m", "psvf.cli", "experiment", "run", "--out", str(ro / "s"),
                            *ARGS], capture_output=True, text=True, timeout=120)
        assert_refused(r, str(ro / "s"), "Permission denied")
        assert list(ro.iterdir()) == []
    finally:
        shutil.rmtree(d)


def test_damaged_record_without_a_copy_is_refused(copy):
    m = json.loads((copy / "manifest.json").read_text())
    del m["trials"]["s01/t003"]
    (copy / "manifest.json").write_text(json.dumps(m))
    rec = copy / "records" / "s01" / "t003.json"
    rec.write_bytes(rec.read_bytes()[:-20])
    before = snapshot(copy)
    assert_refused(cli("score", str(copy)), "records/s01/t003.json", "damaged trial record")
    assert snapshot(copy) == before


# ---------------------------------------------------------------- resume arguments

@pytest.mark.parametrize("flag, value, field", [("--seed", "99", "config.session.seed"),
                                                ("--subjects", "3", "config.session.subjects"),
                                                ("--trials", "4", "config.session.trials_per_subject"),
                                                ("--mode", "bmi", "config.session.mode"),
                                                ("--plant", "wam" if PLANT != "wam" else "kinematic", "plant")])
def test_resume_with_other_arguments_is_refused_naming_the_field(copy, flag, value, field):
    before = snapshot(copy)
    args = list(ARGS)
    if flag in args:
        del args[args.index(flag):args.index(flag) + 2]
    r = cli("run", "--out", str(copy), "--resume", *args, flag, value)
    assert_refused(r, f"{flag} = ", f"started with {field} = ")
    assert snapshot(copy) == before


def test_resume_with_another_config_file_is_refused_naming_the_key(copy, tmp_path):
    toml = tmp_path / "other.toml"
    toml.write_text("[target]\nregion_radius = 0.2\n")
    r = cli("run", "--out", str(copy), "--resume", "--config", str(toml), *ARGS)
    assert_refused(r, "config.target.region_radius = 0.2", "started with config.target.region_radius = 0.12")


def test_resume_of_a_missing_directory_is_an_error(tmp_path):
    r = cli("run", "--out", str(tmp_path / "nothing"), "--resume", *ARGS)
    assert_refused(r, str(tmp_path / "nothing"), "no such session directory")
    assert not (tmp_path / "nothing").exists()
    with pytest.raises(SessionError, match="no such session directory"):
        runner.run_session(config.load_config(), tmp_path / "nothing", PLANT, resume=True, progress=False)


def test_resume_of_a_complete_session_says_so_and_exits_0(copy):
    before = snapshot(copy)
    r = cli("run", "--out", str(copy), "--resume", *ARGS)
    assert r.returncode == 0, r.stderr
    assert f"session {copy} is complete (6 trials); nothing to run" in r.stderr
    assert snapshot(copy) == before


def test_differing_fields_names_nested_keys():
    rec = {"config": {"a": {"b": 1, "c": float("nan")}, "d": [1, 2]}, "plant": "wam"}
    assert differing_fields(rec, {"config": {"a": {"b": 1, "c": float("nan")}, "d": [1, 2]}}) == []
    assert differing_fields(rec, {"config": {"a": {"b": 2}}, "plant": "kinematic"}) == ["config.a.b", "plant"]
    assert differing_fields(rec, {"config": {"x": 1, "d": [1, 3]}}) == ["config.x", "config.d"]


# ---------------------------------------------------------------- workers die with their parent

def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        out += [int(x) for x in (task / "children").read_text().split()]
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except (FileNotFoundError, ProcessLookupError):
        return False


def test_pool_workers_die_within_1_s_of_a_kill_9_of_their_parent(tmp_path):
    out = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "-m", "psvf.cli", "experiment", "run", "--out", str(out), "--subjects", "2",
                          "--trials", "80", "--plant", PLANT, "--quiet", "--workers", "2"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list((out / "records").rglob("*.json")):
            time.sleep(0.05)
        workers = _children(p.pid)
        assert len(workers) >= 2 and all(_alive(w) for w in workers)
        p.send_signal(signal.SIGKILL)
        t0 = time.monotonic()
        p.wait(timeout=10)
        while any(_alive(w) for w in workers) and time.monotonic() - t0 < 5:
            time.sleep(0.01)
        gone_after = time.monotonic() - t0
        assert not any(_alive(w) for w in workers), "pool workers outlived their parent"
        assert gone_after < 1.0, gone_after
    finally:
        if p.poll() is None:
            p.kill()
        for w in workers:                # do not leave them behind if the test failed
            if _alive(w):
                os.kill(w, signal.SIGKILL)
    # the killed session resumes to whole trials, none lost or duplicated
    r = cli("run", "--out", str(out), "--resume", "--subjects", "2", "--trials", "80", "--plant", PLANT, "--quiet",
            "--workers", "2")
    assert r.returncode == 0, r.stderr
    assert keys(out / "trials.csv") == [(s, t) for s in (1, 2) for t in range(1, 81)]
