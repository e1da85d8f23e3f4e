"""`psvf launch`: when one process dies the others are shut down (no orphans, even when the
launcher itself is killed); a process that never gets healthy fails the launch; config errors
are named."""
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from psvf.runtime.launch import LaunchConfig, target_set_from_trial
from runtime_support import private_url, wait_for

BASE = """
[lcm]
url = "{url}"
[launch]
healthy_timeout = {timeout}
shutdown_timeout = 2.0
[processes.hal]
binary = "psvf-hal"
args = ["--positioner", "none", "--input-axes", "0,0,0,0,0,0"]
[processes.wam_control]
binary = "psvf-wam-control"
[processes.fixture]
binary = "psvf-fixture"
args = [{fixture_args}]
"""


def _gone(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] == "Z"
    except FileNotFoundError:
        return True


def _launch(tmp_path, *extra, timeout=20.0, fixture_args="", **kw):
    cfg = tmp_path / "c.toml"
    cfg.write_text(BASE.format(url=private_url(), timeout=timeout, fixture_args=fixture_args))
    return subprocess.Popen([sys.executable, "-m", "psvf.cli", "launch", str(cfg), *extra],
                            stderr=subprocess.PIPE, text=True, **kw)


def _pids(err):
    return [int(p) for p in re.findall(r"\(pid (\d+)\)", err)]


def test_one_process_dying_shuts_everything_down(tmp_path):
    # The fixture exits by itself after 3 s: the launcher must stop the rest and fail.
    p = _launch(tmp_path, fixture_args='"--duration", "3"')
    _, err = p.communicate(timeout=40)
    assert p.returncode == 1, err
    assert "all processes healthy" in err
    assert re.search(r"process died: fixture \(exit 0\)", err), err
    pids = _pids(err)
    assert len(pids) == 3
    assert all(_gone(pid) for pid in pids)


def test_killing_the_launcher_leaves_no_orphans(tmp_path):
    p = _launch(tmp_path)
    lines = []
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        line = p.stderr.readline()
        lines.append(line)
        if "all processes healthy" in line:
            break
    pids = _pids("".join(lines))
    assert len(pids) == 3 and not any(_gone(pid) for pid in pids)
    p.kill()  # SIGKILL: no chance to clean up; PR_SET_PDEATHSIG takes the children down
    p.wait()
    assert wait_for(lambda: all(_gone(pid) for pid in pids), 5.0), [pid for pid in pids if not _gone(pid)]


def test_a_process_that_never_gets_healthy_fails_the_launch(tmp_path):
    # Without the HAL there is no joint state: the controller and the fixture stay degraded.
    cfg = tmp_path / "c.toml"
    cfg.write_text(f"""
[lcm]
url = "{private_url()}"
[launch]
healthy_timeout = 2.0
[processes.wam_control]
binary = "psvf-wam-control"
[processes.fixture]
binary = "psvf-fixture"
""")
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "psvf.cli", "launch", str(cfg)], capture_output=True, text=True,
                         timeout=30)
    assert out.returncode == 1
    assert "not healthy after 2.0 s: psvf-fixture, psvf-wam-control" in out.stderr
    assert time.monotonic() - t0 < 10
    assert all(_gone(pid) for pid in _pids(out.stderr))


def test_config_errors_are_named(tmp_path):
    with pytest.raises(ValueError, match="no \\[processes"):
        LaunchConfig.from_dict({"lcm": {"url": "udpm://x"}})
    with pytest.raises(ValueError, match="processes.hal.binary: missing"):
        LaunchConfig.from_dict({"processes": {"hal": {"args": []}}})
    with pytest.raises(ValueError, match="processes.hal.args"):
        LaunchConfig.from_dict({"processes": {"hal": {"binary": "psvf-hal", "args": "--x"}}})
    bad = tmp_path / "bad.toml"
    bad.write_text("[processes\n")
    with pytest.raises(ValueError, match="bad.toml"):
        LaunchConfig.load(bad)
    with pytest.raises(ValueError, match="trial.c_tau"):
        target_set_from_trial({"c_tau": [0.1, 0.2]})


def test_trial_target_set_from_a_cube():
    m = target_set_from_trial({"trial_id": 3, "c_tau": 0.4, "method": "cone",
                               "cube": {"center": [1.0, 2.0, 3.0], "half_size": 0.5},
                               "orientations": [[0, 0, 0, 1]]})
    assert m.trial_id == 3 and m.num_points == 8 and m.num_orientations == 1 and m.method == 1
    assert sorted(map(tuple, m.points)) == sorted((1 + a, 2 + b, 3 + c) for a in (-0.5, 0.5)
                                                  for b in (-0.5, 0.5) for c in (-0.5, 0.5))
    assert list(m.c_tau) == [0.4] * 6


def test_shipped_configs_load():
    root = os.path.join(os.path.dirname(__file__), "..", "..", "configs", "runtime")
    for name in ("sim.toml", "gamepad.toml"):
        cfg = LaunchConfig.load(os.path.join(root, name))
        assert [p.binary for p in cfg.processes] == ["psvf-hal", "psvf-wam-control", "psvf-fixture"]
        assert cfg.url.endswith("ttl=0")


def _processes_with_arg(arg: str) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/cmdline", "rb") as f:
                    if arg.encode() in f.read().split(b"\0") and not _gone(int(d)):
                        out.append(int(d))
            except OSError:
                pass
    return out


def _venv_path_env():
    # As under an activated venv: the PyPI lcm package's `lcm-logger` wrapper (a Python script
    # that runs the real logger as its child) comes first on PATH.
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    return env


def test_lcm_tools_are_native_even_behind_a_wrapper(tmp_path):
    from psvf.runtime import paths, tools

    fake = tmp_path / "lcm-logger"
    fake.write_text("#!/bin/sh\nexec sleep 100\n")
    fake.chmod(0o755)
    old = os.environ["PATH"]
    os.environ["PATH"] = str(tmp_path) + os.pathsep + old
    try:
        logger = paths.find_lcm_tool("lcm-logger")
        assert logger != fake
        assert logger.read_bytes()[:4] == b"\x7fELF"
        assert tools.record_command("x.lcm")[0] == str(logger)
    finally:
        os.environ["PATH"] = old


def test_the_recorder_dies_with_the_launcher(tmp_path):
    log = str(tmp_path / "rec.lcm")
    p = _launch(tmp_path, "--record", log, env=_venv_path_env())
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        if "all processes healthy" in p.stderr.readline():
            break
    assert _processes_with_arg(log), "no logger running"
    p.kill()  # SIGKILL: the logger itself must get PR_SET_PDEATHSIG, not a wrapper around it
    p.wait()
    assert wait_for(lambda: not _processes_with_arg(log), 5.0), _processes_with_arg(log)


def test_a_child_whose_launcher_died_before_prctl_does_not_start():
    # PR_SET_PDEATHSIG set after the parent is already gone never fires; the child must notice
    # that it has been reparented (here: it was told to expect a parent it does not have).
    import functools

    from psvf.runtime import launch

    orphan = subprocess.Popen(["sleep", "30"], preexec_fn=functools.partial(launch._child_setup, 1))
    assert orphan.wait(timeout=5) == launch._ORPHANED_EXIT
    ours = subprocess.Popen(["sleep", "30"], preexec_fn=launch.child_setup_for_this_process())
    try:
        time.sleep(0.2)
        assert ours.poll() is None  # the right parent: it runs
    finally:
        ours.kill()
        ours.wait()


def test_two_host_split_runs_as_two_launchers(tmp_path):
    """configs/runtime/robot_pc.toml + decoder_pc.toml: two launchers (as on two hosts) make one
    system. Here both run on this host with a private ttl=0 URL, and the decoder PC's Sixaxis is
    replaced by the scripted gamepad (there is no gamepad on this machine)."""
    import tomllib

    from runtime_support import Collector, palm_speed

    root = os.path.join(os.path.dirname(__file__), "..", "..", "configs", "runtime")
    url = private_url()
    robot = tomllib.loads(open(os.path.join(root, "robot_pc.toml")).read())
    decoder = tomllib.loads(open(os.path.join(root, "decoder_pc.toml")).read())
    assert robot["lcm"]["url"].endswith("ttl=1") and decoder["lcm"]["url"] == robot["lcm"]["url"]
    args = decoder["processes"]["gamepad"]["args"]
    i = args.index("evdev")
    decoder["processes"]["gamepad"]["args"] = args[:i] + ["sim", "--input-axes", "1,0,0,0,0,0"]
    paths = []
    for name, cfg in (("robot.toml", robot), ("decoder.toml", decoder)):
        p = tmp_path / name
        p.write_text(_toml(cfg))
        paths.append(p)
    col = Collector(url, "WAM_PALM|PSVF_STATUS_.*")
    procs = [subprocess.Popen([sys.executable, "-m", "psvf.cli", "launch", str(p), "--lcm-url", url,
                               "--duration", "6"], stderr=subprocess.PIPE, text=True) for p in paths]
    try:
        outs = [p.communicate(timeout=60) for p in procs]
    finally:
        col.close()
    for p, (_, err) in zip(procs, outs):
        assert p.returncode == 0, err
        assert "all processes healthy" in err
    for name in ("psvf-hal", "psvf-wam-control", "psvf-hal-gamepad", "psvf-fixture"):
        assert any(m.state == 1 for _, m in col.get(f"PSVF_STATUS_{name.upper().replace('-', '_')}")), name
    speeds = [v for t, v in palm_speed(col.get("WAM_PALM"))]
    assert max(speeds) > 0.01  # the palm moved under the decoder PC's input


def _toml(cfg):
    """Writes a launch config back as TOML: [processes.<name>] tables, other tables of values."""
    def val(v):
        if isinstance(v, str):
            return '"' + v.replace('"', '\\"') + '"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + " }"
        return repr(v)

    def table(name, d):
        return f"[{name}]\n" + "".join(f"{k} = {val(v)}\n" for k, v in d.items()) + "\n"

    out = ""
    for name, d in cfg.items():
        if name == "processes":
            out += "".join(table(f"processes.{p}", spec) for p, spec in d.items())
        else:
            out += table(name, d)
    return out
