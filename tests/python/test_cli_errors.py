"""The command line as a user meets it: every user error one line `psvf: error: …` and exit 2
(`--debug` shows the traceback), configs by shipped name or path, usage of the subcommand at
fault, help for every option, and the package-level promises (requires-python, a broken core)."""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.specifiers import SpecifierSet

from psvf import cli
from psvf.runtime.launch import LaunchConfig
from runtime_support import private_url

ROOT = Path(__file__).resolve().parents[2]


def psvf(*args, env=None, cwd=None, timeout=120):
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([sys.executable, "-m", "psvf.cli", *map(str, args)], capture_output=True, text=True,
                          env=full_env, cwd=cwd, timeout=timeout)


def one_line_error(r, *fragments):
    """The command failed as a user error: exit 2, one stderr line `psvf: error: …` holding every
    fragment, no traceback."""
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("psvf: error: "), r.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])
    return lines[0]


# ------------------------------------------------------------------ the cases seen

def test_malformed_experiment_toml_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[session]\nsubjects = 2\ntrials_per_subject = \n")
    one_line_error(psvf("experiment", "run", "--config", bad, "--out", tmp_path / "s"),
                   f"{bad}:3: TOML syntax error")
    assert not (tmp_path / "s").exists()


def test_unknown_experiment_section_is_an_error_with_a_hint(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[sesion]\nsubjects = 2\n")
    one_line_error(psvf("experiment", "run", "--config", bad, "--out", tmp_path / "s"),
                   f"{bad}:1: sesion: unknown key (did you mean 'session'?)")


def test_a_string_where_a_number_belongs_names_the_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[session]\nsubjects = "two"\n')
    one_line_error(psvf("experiment", "run", "--config", bad, "--out", tmp_path / "s"),
                   f"{bad}:2: session.subjects: must be an integer, got a string ('two')")


def test_a_bad_lcm_url_is_named_not_a_runtime_error():
    r = psvf("estop", "--lcm-url", "udpm://nowhere")
    one_line_error(r, "--lcm-url: LCM URL 'udpm://nowhere'", "udpm://GROUP:PORT")
    assert "Couldn't create LCM" not in r.stderr


def test_ttl_above_one_needs_the_flag(tmp_path):
    url = "udpm://239.255.76.67:7667?ttl=255"
    one_line_error(psvf("estop", "--lcm-url", url), "ttl=255", "--allow-routed-ttl")
    cfg = tmp_path / "wide.toml"
    cfg.write_text(f'[lcm]\nurl = "{url}"\n[processes.hal]\nbinary = "psvf-hal"\n')
    one_line_error(psvf("launch", cfg), f"{cfg}: lcm.url:", "ttl=255")
    # with the flag it is accepted (printed, not sent)
    r = psvf("spy", "--print-command", "--lcm-url", url, "--allow-routed-ttl")
    assert r.returncode == 0 and url in r.stdout, r.stderr


def test_a_bad_grasp_pose_names_the_line(tmp_path):
    poses = tmp_path / "poses.txt"
    poses.write_text("# x y z qx qy qz qw\n0 -0.1 0.05 0 0 0 1\n0 -0.1 0.05 0 0 0 0\n")
    one_line_error(psvf("grasp-sim", "--grasps", poses, "--seeds", "1", "--no-figures", "--out", tmp_path / "g"),
                   f"{poses}:3: zero quaternion")


def test_a_misspelt_launch_key(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[launch]\nhealty_timeout = 3.0\n[processes.hal]\nbinary = "psvf-hal"\n')
    one_line_error(psvf("launch", cfg), f"{cfg}:2: launch.healty_timeout: unknown key (did you mean 'healthy_timeout'?)")
    cfg.write_text('[processes.hal]\nbinary = "psvf-hal"\nargs = "--input sim"\n')
    one_line_error(psvf("launch", cfg), f"{cfg}:3: processes.hal.args: must be a list of strings")


def test_a_missing_launch_config(tmp_path):
    one_line_error(psvf("launch", tmp_path / "nope.toml"), f"{tmp_path / 'nope.toml'}: no such file", "sim")
    one_line_error(psvf("launch", "simm"), "'simm' is neither a file nor a shipped runtime config",
                   "(did you mean 'sim'?)")


def test_a_missing_binary(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[lcm]\nurl = "{private_url()}"\n[processes.x]\nbinary = "psvf-no-such-binary"\n')
    one_line_error(psvf("launch", cfg), f"{cfg}: processes.x.binary: psvf-no-such-binary: not installed")


def test_an_existing_session_without_resume(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    (out / "manifest.json").write_text('{"status": "complete"}')
    r = psvf("experiment", "run", "--subjects", "1", "--trials", "1", "--out", out, "--quiet")
    one_line_error(r, str(out))


@pytest.mark.parametrize("option", ["--subjects", "--trials", "--workers"])
def test_zero_subjects_is_a_usage_error_naming_the_option(tmp_path, option):
    r = psvf("experiment", "run", option, "0", "--out", tmp_path / "s")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert f"psvf experiment run: error: argument {option}: must be >= 1, got 0" in r.stderr
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_shows_the_traceback(where):
    args = ["--debug", "launch", "simm"] if where == "before" else ["launch", "simm", "--debug"]
    r = psvf(*args)
    assert r.returncode != 0 and "Traceback (most recent call last)" in r.stderr
    assert "ConfigError" in r.stderr and "'simm' is neither a file" in r.stderr


def test_a_raised_system_exit_message_becomes_a_user_error():
    one_line_error(psvf("experiment", "run", "--resume"), "--resume needs --out DIR")


# ------------------------------------------------------------------ configs by name, launch with none

def test_launch_list_shows_the_shipped_names():
    r = psvf("launch", "--list")
    assert r.returncode == 0, r.stderr
    names = [line.split()[0] for line in r.stdout.splitlines()]
    assert {"sim", "gamepad", "robot_pc"} <= set(names)
    assert "every device simulated" in r.stdout


def test_launch_configs_by_name_and_path():
    for name in ("sim", "gamepad", "robot_pc"):
        by_name = LaunchConfig.load(name)
        by_path = LaunchConfig.load(ROOT / "configs" / "runtime" / f"{name}.toml")
        assert by_name.source == str(ROOT / "configs" / "runtime" / f"{name}.toml")
        assert by_name.processes == by_path.processes and by_name.url == by_path.url


def test_launch_without_an_argument_runs_the_shipped_simulated_system():
    url = private_url()
    r = psvf("launch", "--duration", "1", "--lcm-url", url, timeout=60)
    assert r.returncode == 0, r.stderr
    assert f"config {ROOT / 'configs' / 'runtime' / 'sim.toml'}" in r.stderr
    assert "all processes healthy" in r.stderr and "trial 1: 8 points" in r.stderr
    assert r.stderr.count(f"--lcm-url {url}") == 3


def test_experiment_and_grasp_configs_by_name(tmp_path):
    from psvf.experiment.config import load_config as experiment_config
    from psvf.grasp.config import load_config as grasp_config
    assert experiment_config("default") == experiment_config(ROOT / "configs/experiment/default.toml")
    assert grasp_config("mug") == grasp_config(str(ROOT / "configs/grasp/mug.toml")) == grasp_config()
    one_line_error(psvf("grasp-sim", "--config", "mg", "--out", tmp_path / "g"), "--config: 'mg'",
                   "(did you mean 'mug'?)")
    one_line_error(psvf("experiment", "run", "--config", "defualt", "--out", tmp_path / "s"),
                   "(did you mean 'default'?)")


def test_grasp_config_schema_names_file_key_and_line(tmp_path):
    bad = tmp_path / "g.toml"
    bad.write_text("[sim]\nsteps = 100\nseeds = 0\n")
    one_line_error(psvf("grasp-sim", "--config", bad, "--out", tmp_path / "g"), f"{bad}:3: sim.seeds: must be >= 1")
    bad.write_text("[hand]\nfriction = 0.5\nreech = 0.1\n")
    one_line_error(psvf("grasp-sim", "--config", bad, "--out", tmp_path / "g"),
                   f"{bad}:3: hand.reech: unknown key (did you mean 'reach'?)")


# ------------------------------------------------------------------ usage and help

def test_an_unknown_option_prints_the_usage_of_its_subcommand():
    r = psvf("experiment", "run", "--bogus")
    assert r.returncode == 2
    assert r.stderr.startswith("usage: psvf experiment run ")
    assert "psvf experiment run: error: unrecognized arguments: --bogus" in r.stderr
    r = psvf("launch", "--bogus")
    assert r.stderr.startswith("usage: psvf launch ") and "unrecognized arguments: --bogus" in r.stderr


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield name, sub
                yield from ((f"{name} {n}", s) for n, s in _subparsers(sub))


def test_every_command_has_a_description_and_every_option_help():
    parsers = dict(_subparsers(cli.build_parser()))
    described = {"spy", "record", "estop", "launch", "demo", "grasp-sim", "experiment", "experiment run",
                 "experiment score", "experiment report"}
    assert described <= set(parsers)
    assert not [name for name in described if not parsers[name].description]
    missing = [f"psvf {name} {a.option_strings or a.dest}" for name, p in parsers.items() for a in p._actions
               if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)) and not a.help]
    assert not missing, missing


def test_spy_without_a_display_says_to_use_headless():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run([sys.executable, "-m", "psvf.cli", "spy", "--lcm-url", private_url()], capture_output=True,
                       text=True, env=env, timeout=60)
    one_line_error(r, "no display", "psvf spy --headless")
    assert "java" not in r.stderr.lower().replace("lcm-spy", "")


def test_the_venv_lcm_spy_is_the_one_with_the_psvf_types(tmp_path):
    # The PyPI lcm package puts an lcm-spy without the psvf types into the environment's bin/,
    # first on PATH in an activated venv; psvf's entry point replaces it there. A stand-in `java`
    # shows what that lcm-spy runs.
    fake = tmp_path / "fakebin"
    fake.mkdir()
    (fake / "java").write_text('#!/bin/sh\necho "$@"\n')
    (fake / "java").chmod(0o755)
    venv_bin = Path(sys.executable).parent
    env = dict(os.environ, PATH=os.pathsep.join([str(venv_bin), str(fake), os.environ.get("PATH", "")]))
    r = subprocess.run(["lcm-spy", "--lcm-url", "udpm://239.255.76.67:7667?ttl=0"], capture_output=True, text=True,
                       env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    from psvf.runtime import paths
    assert str(paths.find_lcm_jar()) in r.stdout and "lcm.spy.Spy --lcm-url udpm://239.255.76.67:7667?ttl=0" in r.stdout


def test_demo_without_out_writes_into_the_working_directory(tmp_path):
    readme_figure = ROOT / "docs" / "img" / "01_cube_fixture.png"
    before = readme_figure.stat().st_mtime_ns
    r = psvf("demo", cwd=tmp_path, env={"MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    assert readme_figure.stat().st_mtime_ns == before   # the source tree is left alone
    assert (tmp_path / "01_cube_fixture.png").read_bytes()[:4] == b"\x89PNG"
    assert f"wrote {tmp_path / '01_cube_fixture.png'}" in r.stdout


# ------------------------------------------------------------------ the package

def test_requires_python_admits_only_versions_that_have_tomllib():
    spec = SpecifierSet(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"])
    assert not spec.contains("3.10") and spec.contains("3.11") and spec.contains("3.12")


def test_import_psvf_surfaces_the_real_error_of_a_broken_core():
    code = """
import importlib.abc, sys
class Broken(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "psvf._core":
            raise ImportError("_core.so: undefined symbol: _ZN4psvf5brokenEv")
sys.meta_path.insert(0, Broken())
import psvf
for attempt in ("psvf.filter_command", "from psvf import PositiveSpanFixture"):
    try:
        exec(attempt) if attempt.startswith("from") else eval(attempt)
    except ImportError as e:
        print(type(e).__name__, e)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 2, r.stdout
    for line in lines:
        assert line.startswith("ImportError") and "psvf._core failed to load" in line
        assert "undefined symbol: _ZN4psvf5brokenEv" in line


# ------------------------------------------------------------------ the error boundary itself

@pytest.mark.parametrize("exc, code, line", [
    (ValueError("--thing: must be > 0, got -1"), 2, "psvf: error: --thing: must be > 0, got -1"),
    (FileNotFoundError("x.toml: no such file"), 2, "psvf: error: x.toml: no such file"),
    (RuntimeError("boom"), 1, "psvf: error: internal error: RuntimeError: boom (run with --debug for the traceback)"),
])
def test_what_a_command_raises_becomes_one_line(monkeypatch, capsys, exc, code, line):
    from psvf.runtime import tools

    def fail(args):
        raise exc

    monkeypatch.setattr(tools, "main_estop", fail)
    assert cli.main(["estop"]) == code
    assert capsys.readouterr().err == line + "\n"
    with pytest.raises(type(exc)):
        cli.main(["estop", "--debug"])
