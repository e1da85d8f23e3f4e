"""One way to name the bus, tested once per command and binary: `--lcm-url`, else the config's
`[lcm] url`, else `$LCM_DEFAULT_URL`, else the default; `$PSVF_LCM_URL` a deprecated alias."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import lcm
import psvf_lcm
import pytest

DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"   # LCM's own default, written out
from psvf.runtime import messages, paths
from psvf.runtime.launch import LaunchConfig
from runtime_support import Collector, private_url, wait_for


def _env(**over):
    env = {k: v for k, v in os.environ.items() if k not in ("LCM_DEFAULT_URL", "PSVF_LCM_URL")}
    env.update(over)
    return env


def _psvf(*args, env, **kw):
    return subprocess.run([sys.executable, "-m", "psvf.cli", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=kw.pop("timeout", 120), **kw)


def test_launch_config_precedence(tmp_path, monkeypatch):
    a, b, c = private_url(), private_url(), private_url()
    with_url = tmp_path / "with.toml"
    with_url.write_text(f'[lcm]\nurl = "{b}"\n[processes.f]\nbinary = "psvf-fixture"\n')
    without = tmp_path / "without.toml"
    without.write_text('[processes.f]\nbinary = "psvf-fixture"\n')
    monkeypatch.delenv("PSVF_LCM_URL", raising=False)
    monkeypatch.setenv("LCM_DEFAULT_URL", c)
    assert LaunchConfig.load(with_url, lcm_url=a).url == a
    assert LaunchConfig.load(with_url).url == b
    assert LaunchConfig.load(without).url == c
    monkeypatch.delenv("LCM_DEFAULT_URL")
    assert LaunchConfig.load(without).url == DEFAULT_LCM_URL


def test_launch_passes_the_environments_url_to_every_process(tmp_path):
    url = private_url()
    cfg = tmp_path / "c.toml"
    cfg.write_text('[launch]\nhealthy_timeout = 0.3\nshutdown_timeout = 1.0\n'
                   '[processes.fixture]\nbinary = "psvf-fixture"\n')
    r = _psvf("launch", cfg, env=_env(LCM_DEFAULT_URL=url), timeout=30)
    assert r.returncode == 1, r.stderr  # the fixture alone never gets healthy: that is not the point here
    assert f"bus {url}" in r.stderr and f"--lcm-url {url}" in r.stderr


def test_spy_and_the_deprecated_alias():
    url = private_url()
    r = _psvf("spy", "--print-command", env=_env(LCM_DEFAULT_URL=url))
    assert r.returncode == 0 and f"--lcm-url {url}" in r.stdout and not r.stderr, r.stderr
    r = _psvf("spy", "--print-command", env=_env(PSVF_LCM_URL=url))
    assert r.returncode == 0 and f"--lcm-url {url}" in r.stdout
    assert r.stderr.strip() == "psvf: warning: PSVF_LCM_URL is deprecated: set LCM_DEFAULT_URL or pass --lcm-url"
    other = private_url()
    r = _psvf("spy", "--print-command", "--lcm-url", other, env=_env(LCM_DEFAULT_URL=url))
    assert f"--lcm-url {other}" in r.stdout and url not in r.stdout


def test_record_logs_the_environments_bus(tmp_path):
    url = private_url()
    log = tmp_path / "x.lcm"
    p = subprocess.Popen([sys.executable, "-m", "psvf.cli", "record", str(log)], env=_env(LCM_DEFAULT_URL=url),
                         stderr=subprocess.PIPE, text=True)
    try:
        first = p.stderr.readline()
        assert f"--lcm-url={url}" in first, first
        lc = lcm.LCM(url)
        m = psvf_lcm.pose_t()
        m.position, m.orientation = [0.4, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0]
        assert wait_for(lambda: (lc.publish("PSVF_TEST_RECORD", m.encode()) or True) and log.exists()
                        and log.stat().st_size > 0, 10.0, step=0.1)
    finally:
        p.send_signal(signal.SIGINT)
        p.wait(timeout=10)
    channels = {e.channel for e in messages.read_log(log)}
    assert "PSVF_TEST_RECORD" in channels


def test_estop_is_sent_on_the_environments_bus():
    url = private_url()
    col = Collector(url, "PSVF_ESTOP")
    try:
        r = _psvf("estop", "--reason", "bus rule", env=_env(LCM_DEFAULT_URL=url))
        assert r.returncode == 0, r.stderr
        assert wait_for(lambda: col.get("PSVF_ESTOP"), 5.0)
        assert col.get("PSVF_ESTOP")[0][1].reason == "bus rule"
    finally:
        col.close()


def test_experiment_lcm_backend_follows_the_rule(tmp_path):
    # a bad $LCM_DEFAULT_URL is refused, named, before anything starts
    r = _psvf("experiment", "run", "--backend", "lcm", "--out", tmp_path / "bad", env=_env(LCM_DEFAULT_URL="nope"))
    assert r.returncode == 2 and "psvf: error: LCM_DEFAULT_URL: LCM URL 'nope'" in r.stderr, r.stderr
    assert not (tmp_path / "bad").exists()
    # the config's [lcm] url is used (and checked) when there is no --lcm-url
    cfg = tmp_path / "e.toml"
    cfg.write_text('[lcm]\nurl = "udpm://239.255.76.67:7667?ttl=7"\n')
    r = _psvf("experiment", "run", "--backend", "lcm", "--config", cfg, "--out", tmp_path / "bad", env=_env())
    assert r.returncode == 2 and "experiment config: lcm.url: " in r.stderr and "ttl=7" in r.stderr, r.stderr
    # --lcm-url has no meaning in-process
    r = _psvf("experiment", "run", "--lcm-url", private_url(), "--out", tmp_path / "bad", env=_env())
    assert r.returncode == 2 and "only with --backend lcm" in r.stderr
    # a real session on the environment's bus: its manifest names that bus
    url = private_url()
    cfg.write_text("[timing]\ntimeout_min = 1.0\ntimeout_max = 1.0\n")
    out = tmp_path / "s"
    r = _psvf("experiment", "run", "--backend", "lcm", "--config", cfg, "--subjects", "1", "--trials", "1",
              "--out", out, "--quiet", env=_env(LCM_DEFAULT_URL=url), timeout=180)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "manifest.json").read_text())["lcm_url"] == url


@pytest.mark.parametrize("binary", paths.BINARIES)
def test_each_binary_follows_the_rule(binary):
    env_url, cli_url = private_url(), private_url()
    process = {"psvf-hal": ["--positioner", "none", "--input", "none"]}.get(binary, [])
    cases = [({"LCM_DEFAULT_URL": env_url}, [], env_url, ""),
             ({"LCM_DEFAULT_URL": env_url}, ["--lcm-url", cli_url], cli_url, ""),
             ({"PSVF_LCM_URL": env_url}, [], env_url, "PSVF_LCM_URL is deprecated")]
    for env, args, heard_on, warning in cases:
        col = Collector(heard_on, messages.status_channel(binary))
        try:
            r = subprocess.run([str(paths.find_binary(binary)), *args, *process, "--duration", "0.6"],
                               env=_env(**env), capture_output=True, text=True, timeout=30)
            assert r.returncode == 0, r.stderr
            assert col.status(binary) is not None, f"{binary} {env} {args}: no status on {heard_on}"
            assert (warning in r.stderr) if warning else "deprecated" not in r.stderr
        finally:
            col.close()


@pytest.mark.parametrize("binary", paths.BINARIES)
def test_each_binary_refuses_a_routed_ttl_without_the_flag(binary):
    url = private_url().replace("ttl=0", "ttl=2")
    r = subprocess.run([str(paths.find_binary(binary)), "--lcm-url", url, "--duration", "0.1"], env=_env(),
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert r.stderr.strip() == (f"{binary}: LCM URL '{url}': ttl=2 sends the bus beyond the local network "
                                "(ttl=0: this host, ttl=1: this subnet); pass --allow-routed-ttl if that is meant")
    r = subprocess.run([str(paths.find_binary(binary)), "--lcm-url", url.replace("ttl=2", "ttl=256"),
                        "--allow-routed-ttl", "--duration", "0.1"], env=_env(), capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 2 and "ttl must be in 0..255" in r.stderr
    # the flag is an option every binary knows (here with a ttl that needs none)
    r = subprocess.run([str(paths.find_binary(binary)), "--lcm-url", private_url(), "--allow-routed-ttl",
                        "--duration", "0.1"], env=_env(), capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr


def test_launch_tells_the_binaries_when_a_routed_ttl_is_allowed(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[lcm]\nurl = "udpm://239.255.76.67:7667?ttl=3"\nallow_routed_ttl = true\n'
                   '[processes.f]\nbinary = "psvf-fixture"\nargs = ["--period", "0.03"]\n[processes.x]\nbinary = "other"\n')
    c = LaunchConfig.load(cfg)
    assert [p.args for p in c.processes] == [["--allow-routed-ttl", "--period", "0.03"], []]
    cfg.write_text(cfg.read_text().replace("ttl=3", "ttl=1"))
    assert [p.args for p in LaunchConfig.load(cfg).processes] == [["--period", "0.03"], []]
