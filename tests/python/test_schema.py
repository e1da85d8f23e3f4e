"""psvf._schema (config checking, LCM URLs, the bus rule) and the config resolver by name."""
import dataclasses
import shutil
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

import psvf._resources as res
from psvf._schema import (DEFAULT_LCM_URL, Bool, ConfigError, Float, Int, List, MapOf, OneOf, Str, Table,
                          check, from_section, key_lines, lcm_url, load_toml, resolve_lcm_url, sections_schema)

ROOT = Path(__file__).resolve().parents[2]

SCHEMA = Table({
    "session": Table({
        "subjects": Int(min=1),
        "mode": Str(choices=("gamepad", "bmi")),
        "gain": Float(min=0, max=1),
        "on": Bool(),
    }),
    "c_tau": OneOf(Float(0, 1), List(Float(0, 1), length=6)),
    "processes": MapOf(Table({"binary": Str(), "args": List(Str())}, required=("binary",)), min_len=1),
})

GOOD = """\
[session]
subjects = 2
mode = "bmi"
gain = 1

[processes.hal]
binary = "psvf-hal"
args = ["--input", "sim"]
"""


def _write(tmp_path, text, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_good_file_passes_and_ints_become_floats(tmp_path):
    data = load_toml(_write(tmp_path, GOOD), SCHEMA)
    assert data["session"] == {"subjects": 2, "mode": "bmi", "gain": 1.0}
    assert isinstance(data["session"]["gain"], float) and data["processes"]["hal"]["args"] == ["--input", "sim"]


def test_unknown_key_names_file_line_and_the_closest_key(tmp_path):
    p = _write(tmp_path, GOOD.replace("mode =", "mdoe ="))
    with pytest.raises(ConfigError) as e:
        load_toml(p, SCHEMA)
    assert str(e.value) == f"{p}:3: session.mdoe: unknown key (did you mean 'mode'?)"
    assert (e.value.file, e.value.key, e.value.line) == (str(p), "session.mdoe", 3)


def test_unknown_section_is_an_error_with_a_hint(tmp_path):
    p = _write(tmp_path, GOOD.replace("[session]", "[sesion]"))
    with pytest.raises(ConfigError, match=r":1: sesion: unknown key \(did you mean 'session'\?\)"):
        load_toml(p, SCHEMA)


def test_unknown_key_without_a_close_match_lists_the_known_ones(tmp_path):
    p = _write(tmp_path, GOOD + "[processes.hal.zzz]\n")
    with pytest.raises(ConfigError, match=r"processes.hal.zzz: unknown key \(known: args, binary\)"):
        load_toml(p, SCHEMA)


@pytest.mark.parametrize("line, key, lineno, what", [
    ('subjects = "two"', "session.subjects", 2, "must be an integer, got a string ('two')"),
    ("subjects = 0", "session.subjects", 2, "must be >= 1, got 0"),
    ("subjects = true", "session.subjects", 2, "must be an integer, got a boolean"),
    ("subjects = 2.5", "session.subjects", 2, "must be an integer, got a number"),
    ('mode = "bm"', "session.mode", 3, "must be one of 'gamepad', 'bmi', got 'bm' (did you mean 'bmi'?)"),
    ("gain = nan", "session.gain", 4, "must be a finite number, got nan"),
    ("gain = 1.5", "session.gain", 4, "must be <= 1, got 1.5"),
    ("on = 1", "session.on", 5, "must be true or false, got an integer"),
])
def test_types_and_ranges_name_key_and_line(tmp_path, line, key, lineno, what):
    text = "[session]\nsubjects = 2\nmode = 'bmi'\ngain = 0.5\non = true\n"
    field = line.split(" =")[0]
    text = "\n".join(line if ln.startswith(field + " =") else ln for ln in text.splitlines()) + "\n"
    schema = Table({"session": SCHEMA.fields["session"]})
    with pytest.raises(ConfigError) as e:
        load_toml(_write(tmp_path, text), schema)
    assert e.value.key == key and e.value.line == lineno and what in str(e.value)


def test_lists_and_one_of(tmp_path):
    schema = Table({"c_tau": SCHEMA.fields["c_tau"]})
    assert check({"c_tau": 0.5}, schema) == {"c_tau": 0.5}
    assert check({"c_tau": [0, 0, 0, 1, 1, 1]}, schema)["c_tau"] == [0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    with pytest.raises(ConfigError, match=r"c_tau: must have 6 entries, got 2"):
        check({"c_tau": [0.1, 0.2]}, schema)
    with pytest.raises(ConfigError, match=r"c_tau\[3\]: must be <= 1, got 2.0"):
        check({"c_tau": [0, 0, 0, 2, 0, 0]}, schema)
    with pytest.raises(ConfigError, match=r"c_tau: must be a number or a list of 6 numbers, got a string"):
        check({"c_tau": "x"}, schema)


def test_required_keys_and_maps(tmp_path):
    p = _write(tmp_path, "[processes.hal]\nargs = []\n")
    with pytest.raises(ConfigError, match=r"processes.hal.binary: missing \(expected a string\)"):
        load_toml(p, SCHEMA)
    with pytest.raises(ConfigError, match=r"processes.hal.args\[1\]: must be a string, got an integer"):
        check({"processes": {"hal": {"binary": "b", "args": ["a", 3]}}}, SCHEMA)
    with pytest.raises(ConfigError, match="processes: must have at least 1 entry"):
        check({"processes": {}}, SCHEMA)


def test_syntax_error_names_file_and_line(tmp_path):
    p = _write(tmp_path, "[session]\nsubjects = 2\nmode = \n")
    with pytest.raises(ConfigError) as e:
        load_toml(p, SCHEMA)
    assert e.value.file == str(p) and e.value.line == 3 and str(e.value).startswith(f"{p}:3: TOML syntax error")


def test_unreadable_files_are_config_errors(tmp_path):
    with pytest.raises(ConfigError, match=r"missing.toml: no such file"):
        load_toml(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match="is a directory"):
        load_toml(tmp_path)


def test_key_lines_follow_headers_and_skip_multiline_values():
    text = textwrap.dedent("""\
        a = 1
        [t]
        b = [
          1,
          2]
        c = { d = 1 }   # comment with = sign
        [t.u]
        "e" = "x = y"
        [[arr]]
        f = 1
    """)
    assert key_lines(text) == {"a": 1, "t": 2, "t.b": 3, "t.c": 6, "t.u": 7, "t.u.e": 8, "arr": 9, "arr.f": 10,
                               "arr[0]": 9, "arr[0].f": 10}


def test_arrays_of_tables_name_the_element_and_its_line(tmp_path):
    schema = Table({"objects": List(Table({"name": Str(), "grasps": Table({"count": Int(min=1)})},
                                          required=("name",)), min_len=1)})
    text = ('[[objects]]\nname = "a"\n  [objects.grasps]\n  count = 2\n'
            '[[objects]]\nname = "b"\n  [objects.grasps]\n  count = 0\n'
            '[[objects]]\nnmae = "c"\n')
    p = _write(tmp_path, text)
    with pytest.raises(ConfigError) as e:
        load_toml(p, schema)
    assert (e.value.key, e.value.line) == ("objects[1].grasps.count", 8) and "must be >= 1, got 0" in str(e.value)
    p.write_text(text.replace("count = 0", "count = 1"))
    with pytest.raises(ConfigError) as e:
        load_toml(p, schema)
    assert str(e.value) == f"{p}:10: objects[2].nmae: unknown key (did you mean 'name'?)"


def test_sections_of_dataclasses_one_key_per_field(tmp_path):
    @dataclasses.dataclass(frozen=True)
    class Arm:
        mass: float = 1.0
        links: int = 3
        origin: tuple = (0.0, 0.0, 0.0)
        derived: float = 2.0   # not a key of the config

    schema = sections_schema({"arm": Arm}, lambda section, name, default: None if name == "derived" else
                             List(Float(), length=3) if isinstance(default, tuple) else
                             Int(min=1) if isinstance(default, int) else Float(min=0))
    assert set(schema.fields) == {"arm"} and set(schema.fields["arm"].fields) == {"mass", "links", "origin"}
    p = _write(tmp_path, "[arm]\nmass = 2\norigin = [1, 2, 3]\n")
    arm = from_section(Arm, load_toml(p, schema)["arm"], derived=5.0)
    assert arm == Arm(mass=2.0, links=3, origin=(1.0, 2.0, 3.0), derived=5.0)
    assert isinstance(arm.origin, tuple) and from_section(Arm, {}) == Arm()
    p.write_text("[arm]\nmass = 2\nlinsk = 4\n")
    with pytest.raises(ConfigError) as e:
        load_toml(p, schema)
    assert str(e.value) == f"{p}:3: arm.linsk: unknown key (did you mean 'links'?)"
    p.write_text("[arm]\nderived = 1.0\n")
    with pytest.raises(ConfigError, match=r":2: arm.derived: unknown key"):
        load_toml(p, schema)


@pytest.mark.parametrize("url", [
    "udpm://239.255.76.67:7667?ttl=0", "udpm://239.255.76.67:7667", "udpm://224.0.0.1:1?ttl=1&recv_buf_size=65536",
    "file:///tmp/x.lcm?mode=w", "memq://", "tcpq://localhost:7700",
])
def test_good_lcm_urls(url):
    assert lcm_url(url) == url


@pytest.mark.parametrize("url, what", [
    ("udpm://239.255.76.67:7667?ttl=255", "ttl=255 sends the bus beyond the local network"),
    ("udpm://239.255.76.67:7667?ttl=256", "ttl must be in 0..255"),
    ("udpm://239.255.76.67:7667?ttl=-1", "ttl must be a non-negative integer"),
    ("udpm://239.255.76.67:7667?tll=0", "unknown option 'tll' for udpm:// (did you mean 'ttl'?)"),
    ("udpm://10.0.0.1:7667", "10.0.0.1 is not a multicast address"),
    ("udpm://239.255.76.67:99999", "port must be in 1..65535"),
    ("udpm://nowhere", "expected udpm://GROUP:PORT"),
    ("udp://239.255.76.67:7667", "unknown provider 'udp' (did you mean 'udpm'?)"),
    ("239.255.76.67:7667", "expected PROVIDER://ADDRESS"),
    ("file:///x?mode=q", "mode must be r, w or a"),
])
def test_bad_lcm_urls_say_what_is_wrong(url, what):
    with pytest.raises(ValueError) as e:
        lcm_url(url)
    assert what in str(e.value) and repr(url) in str(e.value)


def test_ttl_above_one_needs_the_flag():
    assert lcm_url("udpm://239.255.76.67:7667?ttl=2", allow_routed_ttl=True).endswith("ttl=2")
    with pytest.raises(ValueError, match="--allow-routed-ttl"):
        lcm_url("udpm://239.255.76.67:7667?ttl=2")


def test_the_bus_rule_in_order():
    a, b, c, d = (f"udpm://239.255.76.67:{p}?ttl=0" for p in (20001, 20002, 20003, 20004))
    env = {"LCM_DEFAULT_URL": c, "PSVF_LCM_URL": d}
    assert resolve_lcm_url(a, b, environ=env) == a
    assert resolve_lcm_url(None, b, environ=env) == b
    assert resolve_lcm_url(None, None, environ=env) == c
    assert resolve_lcm_url(None, None, environ={}) == DEFAULT_LCM_URL
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert resolve_lcm_url(None, None, environ=env) == c  # no warning while LCM_DEFAULT_URL is set
    with pytest.warns(FutureWarning, match="PSVF_LCM_URL is deprecated"):
        assert resolve_lcm_url(None, None, environ={"PSVF_LCM_URL": d}) == d


def test_the_bus_rule_names_where_a_bad_url_came_from():
    with pytest.raises(ValueError, match=r"^LCM_DEFAULT_URL: LCM URL 'nope'"):
        resolve_lcm_url(environ={"LCM_DEFAULT_URL": "nope"})
    with pytest.raises(ValueError, match=r"^--lcm-url: .*ttl=9"):
        resolve_lcm_url("udpm://239.255.76.67:7667?ttl=9", environ={})
    with pytest.raises(ValueError, match=r"^x.toml: lcm.url: "):
        resolve_lcm_url(None, "udpm://1.2.3.4:5", environ={}, config_source="x.toml: lcm.url")


# ------------------------------------------------------------------ the resolver by name

def test_shipped_config_names_and_resolution():
    assert {"sim", "gamepad", "robot_pc", "decoder_pc"} <= set(res.config_names("runtime"))
    assert res.config_names("experiment") == ["default"] and "mug" in res.config_names("grasp")
    assert res.resolve_config("runtime", "sim") == ROOT / "configs/runtime/sim.toml"
    assert res.resolve_config("grasp", "mug") == ROOT / "configs/grasp/mug.toml"


def test_a_path_still_works_and_wins_over_a_name(tmp_path, monkeypatch):
    p = _write(tmp_path, "", "sim.toml")
    assert res.resolve_config("runtime", str(p)) == p
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sim").write_text("")  # a file in the working directory named like a shipped config
    assert res.resolve_config("runtime", "sim") == Path("sim")


def test_an_unknown_name_or_missing_path_lists_the_names(tmp_path):
    with pytest.raises(ConfigError, match=r"^--config: 'sm' is neither a file nor a shipped runtime config "
                                          r"\(did you mean 'sim'\?\); shipped: decoder_pc, gamepad, robot_pc, sim"):
        res.resolve_config("runtime", "sm")
    with pytest.raises(ConfigError, match=r"nope.toml: no such file; give a path .* \(decoder_pc, gamepad"):
        res.resolve_config("runtime", str(tmp_path / "nope.toml"))
    with pytest.raises(ConfigError, match="is a directory"):
        res.resolve_config("runtime", str(tmp_path) + "/")


def test_names_are_found_in_an_installed_package(tmp_path):
    site = tmp_path / "site"
    pkg = site / "psvf"
    (pkg / "share/configs/runtime").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    for f in ("_resources.py", "_schema.py"):
        shutil.copy(ROOT / "python/psvf" / f, pkg / f)
    for name in ("sim", "gamepad"):
        (pkg / f"share/configs/runtime/{name}.toml").write_text("")
    code = "import psvf._resources as r; print(r.config_names('runtime'), r.resolve_config('runtime', 'sim'))"
    out = subprocess.run([sys.executable, "-S", "-c", code], cwd=tmp_path, env={"PYTHONPATH": str(site)},
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == f"['gamepad', 'sim'] {pkg / 'share/configs/runtime/sim.toml'}"
