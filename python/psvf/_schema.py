"""Config files checked against a schema, with errors a user can read.

A schema is a tree of small spec objects (``Table``, ``MapOf``, ``Int``, ``Float``, ``Str``,
``Bool``, ``List``, ``OneOf``, ``Anything``). ``check(data, schema, source)`` walks a parsed
config and raises :class:`ConfigError` at the first problem: an unknown key (with a "did you
mean" hint), a value of the wrong type, a value out of range, a missing required key. The
message names the file, the dotted key and, where the TOML text says it, the line::

    configs/runtime/sim.toml:4: launch.healty_timeout: unknown key (did you mean 'healthy_timeout'?)

``load_toml(path, schema)`` reads, parses and checks in one call; a TOML syntax error becomes a
``ConfigError`` naming the file and the line. ``sections_schema`` and ``from_section`` map a
config's tables to dataclasses (a key per field) and back. ``lcm_url(url)`` parses and checks an LCM provider
URL; ``resolve_lcm_url(...)`` is the one rule by which every command picks the bus.
"""
from __future__ import annotations

import difflib
import math
import os
import re
import tomllib
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "ConfigError", "Spec", "Table", "MapOf", "Int", "Float", "Str", "Bool", "List", "OneOf",
    "Anything", "check", "parse_toml", "load_toml", "key_lines", "did_you_mean", "sections_schema", "from_section",
    "DEFAULT_LCM_URL", "LCM_TABLE", "lcm_url", "lcm_ttl", "resolve_lcm_url",
]


class ConfigError(ValueError):
    """A bad config value: ``str()`` is ``"<file>:<line>: <key>: <what is wrong>"`` (the parts
    that are known). The parts are also attributes: ``file``, ``key``, ``line``, ``problem``."""

    def __init__(self, problem: str, file: str | None = None, key: str | None = None,
                 line: int | None = None):
        self.problem, self.file, self.key, self.line = problem, file, key, line
        where = ""
        if file:
            where = f"{file}:{line}: " if line else f"{file}: "
        super().__init__(f"{where}{key + ': ' if key else ''}{problem}")


def did_you_mean(word: str, choices) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or ``""`` if none is close."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


_TYPE_NAMES = ((bool, "a boolean"), (int, "an integer"), (float, "a number"), (str, "a string"),
               (list, "a list"), (Mapping, "a table"))  # bool before int: a bool is an int


def _type_name(value: Any) -> str:
    return next((name for t, name in _TYPE_NAMES if isinstance(value, t)), type(value).__name__)


def _expect(ok: bool, what: str, value: Any) -> None:
    if not ok:
        raise _Problem(f"must be {what}, got {_type_name(value)} ({value!r})")


class _Problem(Exception):
    """Raised inside a spec: the message, and the key below the spec's own key where it lies."""

    def __init__(self, message: str, subkey: str = ""):
        super().__init__(message)
        self.message, self.subkey = message, subkey


class Spec:
    """Base of every spec: ``validate(value, key) -> value`` (the value, possibly converted, e.g. an
    int given for a float) or raise ``_Problem``. ``doc`` is a one-line description."""

    doc: str = ""

    def validate(self, value: Any, key: str) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def describe(self) -> str:
        return "a value"


class Anything(Spec):
    """Any value (its checks are left to the code that uses it)."""

    def __init__(self, doc: str = ""):
        self.doc = doc

    def validate(self, value, key):
        return value


def _check_range(value, lo, hi, lo_open, hi_open):
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise _Problem(f"must be {'>' if lo_open else '>='} {lo}, got {value!r}")
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise _Problem(f"must be {'<' if hi_open else '<='} {hi}, got {value!r}")


class Int(Spec):
    """An integer (not a boolean) in ``[min, max]``."""

    def __init__(self, min: int | None = None, max: int | None = None, doc: str = ""):
        self.min, self.max, self.doc = min, max, doc

    def describe(self):
        return "an integer"

    def validate(self, value, key):
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Problem(f"must be an integer, got {_type_name(value)} ({value!r})")
        _check_range(value, self.min, self.max, False, False)
        return value


class Float(Spec):
    """A finite number (an integer is accepted and returned as float) in the range given;
    ``min_open``/``max_open`` make that end exclusive."""

    def __init__(self, min: float | None = None, max: float | None = None, *, min_open: bool = False,
                 max_open: bool = False, doc: str = ""):
        self.min, self.max, self.min_open, self.max_open, self.doc = min, max, min_open, max_open, doc

    def describe(self):
        return "a number"

    def validate(self, value, key):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _Problem(f"must be a number, got {_type_name(value)} ({value!r})")
        value = float(value)
        if not math.isfinite(value):
            raise _Problem(f"must be a finite number, got {value!r}")
        _check_range(value, self.min, self.max, self.min_open, self.max_open)
        return value


class Str(Spec):
    """A string, optionally one of ``choices``, optionally passed through ``check(value) -> value``
    (which raises ValueError with the reason)."""

    def __init__(self, choices=None, check: Callable[[str], Any] | None = None, nonempty: bool = False,
                 doc: str = ""):
        self.choices = tuple(choices) if choices is not None else None
        self.check, self.nonempty, self.doc = check, nonempty, doc

    def describe(self):
        return "a string"

    def validate(self, value, key):
        _expect(isinstance(value, str), "a string", value)
        if self.nonempty and not value:
            raise _Problem("must not be empty")
        if self.choices is not None and value not in self.choices:
            raise _Problem(f"must be one of {', '.join(map(repr, self.choices))}, got {value!r}"
                           + did_you_mean(value, self.choices))
        if self.check is not None:
            try:
                return self.check(value)
            except ValueError as e:
                raise _Problem(str(e)) from None
        return value


class Bool(Spec):
    """``true`` or ``false``."""

    def __init__(self, doc: str = ""):
        self.doc = doc

    def describe(self):
        return "a boolean"

    def validate(self, value, key):
        _expect(isinstance(value, bool), "true or false", value)
        return value


class List(Spec):
    """A list of ``item``; ``length`` (exact) or ``min_len``/``max_len``."""

    def __init__(self, item: Spec, *, length: int | None = None, min_len: int = 0,
                 max_len: int | None = None, doc: str = ""):
        self.item, self.length, self.min_len, self.max_len, self.doc = item, length, min_len, max_len, doc

    def describe(self):
        n = f"{self.length} " if self.length is not None else ""
        return f"a list of {n}{self.item.describe().replace('a ', '', 1).replace('an ', '', 1)}s"

    def validate(self, value, key):
        if not isinstance(value, list):
            raise _Problem(f"must be {self.describe()}, got {_type_name(value)} ({value!r})")
        n = len(value)
        if self.length is not None and n != self.length:
            raise _Problem(f"must have {self.length} entries, got {n}")
        if n < self.min_len:
            raise _Problem(f"must have at least {self.min_len} entr{'y' if self.min_len == 1 else 'ies'}, got {n}")
        if self.max_len is not None and n > self.max_len:
            raise _Problem(f"must have at most {self.max_len} entries, got {n}")
        out = []
        for i, v in enumerate(value):
            try:
                out.append(self.item.validate(v, f"{key}[{i}]"))
            except _Problem as p:
                raise _Problem(p.message, f"[{i}]" + _sub(p.subkey)) from None
        return out


class OneOf(Spec):
    """The first of ``options`` that accepts the value (e.g. a number or a list of 6 numbers)."""

    def __init__(self, *options: Spec, doc: str = ""):
        self.options, self.doc = options, doc

    def describe(self):
        return " or ".join(o.describe() for o in self.options)

    def validate(self, value, key):
        problems = []
        for o in self.options:
            try:
                return o.validate(value, key)
            except _Problem as p:
                problems.append(p)
        # a value of the right kind that fails inside (e.g. a list with a bad entry): say that
        for o, p in zip(self.options, problems):
            if (isinstance(o, List) and isinstance(value, list)) or (isinstance(o, Table) and isinstance(value, Mapping)):
                raise p
        raise _Problem(f"must be {self.describe()}, got {_type_name(value)} ({value!r})")


class Table(Spec):
    """A TOML table with the keys of ``fields`` (name -> spec) and no others; ``required`` keys
    must be present. ``validate`` returns a new dict with the checked values (absent optional keys
    stay absent: the defaults are the loader's business)."""

    def __init__(self, fields: Mapping[str, Spec], required=(), doc: str = ""):
        self.fields, self.required, self.doc = dict(fields), tuple(required), doc

    def describe(self):
        return "a table"

    def validate(self, value, key):
        _expect(isinstance(value, Mapping), "a table", value)
        out = {}
        for k, v in value.items():
            if k not in self.fields:
                known = ", ".join(sorted(self.fields)) or "none"
                raise _Problem(f"unknown key{did_you_mean(k, self.fields) or f' (known: {known})'}", _join("", k))
            try:
                out[k] = self.fields[k].validate(v, _join(key, k))
            except _Problem as p:
                raise _Problem(p.message, _join("", k) + _sub(p.subkey)) from None
        for k in self.required:
            if k not in value:
                raise _Problem(f"missing (expected {self.fields[k].describe()})", _join("", k))
        return out


class MapOf(Spec):
    """A table whose keys are names chosen by the user (e.g. ``[processes.<name>]``), each value
    checked by ``value``; at least ``min_len`` of them."""

    def __init__(self, value: Spec, min_len: int = 0, doc: str = ""):
        self.value, self.min_len, self.doc = value, min_len, doc

    def describe(self):
        return "a table"

    def validate(self, value, key):
        _expect(isinstance(value, Mapping), "a table", value)
        if len(value) < self.min_len:
            raise _Problem(f"must have at least {self.min_len} entr{'y' if self.min_len == 1 else 'ies'}")
        out = {}
        for k, v in value.items():
            try:
                out[k] = self.value.validate(v, _join(key, k))
            except _Problem as p:
                raise _Problem(p.message, _join("", k) + _sub(p.subkey)) from None
        return out


def _sub(subkey: str) -> str:
    """``subkey`` appended to a key: ``.x``, ``[0]`` or nothing."""
    return subkey if not subkey or subkey.startswith("[") else "." + subkey


def _join(a: str, b: str) -> str:
    b = b if re.fullmatch(r"[A-Za-z0-9_-]+", b) else repr(b)
    return f"{a}.{b}" if a else b


# ------------------------------------------------------------------ TOML with line numbers

_HEADER = re.compile(r"^\s*\[\[?\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$")
_KEYLINE = re.compile(r"^\s*([A-Za-z0-9_\-.\"' ]+?)\s*=")


def _split_dotted(text: str) -> list[str]:
    parts = re.findall(r'"([^"]*)"|\'([^\']*)\'|([A-Za-z0-9_\-]+)', text)
    return [a or b or c for a, b, c in parts]


def key_lines(text: str) -> dict[str, int]:
    """Line (1-based) of each table header and ``key =`` line of a TOML text, by dotted key
    (``"launch"``, ``"launch.healthy_timeout"``; in arrays of tables both ``"objects[1].name"``
    and, for the first, ``"objects.name"``). Keys inside inline tables and multi-line arrays are
    not listed (their enclosing key is)."""
    lines: dict[str, int] = {}
    table: list[str] = []
    arrays: dict[str, int] = {}  # dotted path of an array of tables -> index of its last element
    depth = 0  # open brackets of a multi-line value

    def put(parts: list[str], n: int) -> None:
        lines.setdefault(".".join(parts), n)
        lines.setdefault(re.sub(r"\[\d+\]", "", ".".join(parts)), n)

    for n, raw in enumerate(text.splitlines(), 1):
        line = re.sub(r"\"(?:[^\"\\]|\\.)*\"|'[^']*'", '""', raw).split("#", 1)[0]
        if depth == 0:
            m = _HEADER.match(raw)
            if m and raw.lstrip().startswith("["):
                plain = _split_dotted(m.group(1))
                if raw.lstrip().startswith("[["):
                    dotted = ".".join(plain)
                    arrays[dotted] = arrays.get(dotted, -1) + 1
                table = []
                for i, part in enumerate(plain):
                    prefix = ".".join(plain[:i + 1])
                    table.append(f"{part}[{arrays[prefix]}]" if prefix in arrays else part)
                put(table, n)
                continue
            k = _KEYLINE.match(raw)
            if k:
                put(table + _split_dotted(k.group(1)), n)
        depth = max(0, depth + line.count("[") + line.count("{") - line.count("]") - line.count("}"))
    return lines


def _line_of(lines: Mapping[str, int], dotted: str) -> int | None:
    for key in (dotted.replace("'", ""), re.sub(r"\[\d+\]", "", dotted).replace("'", "")):
        while key:
            if key in lines:
                return lines[key]
            key = re.sub(r"(\.[^.\[]*|\[\d+\])$", "", key) if re.search(r"(\.[^.\[]*|\[\d+\])$", key) else ""
    return None


def parse_toml(text: str, source: str) -> dict:
    """``tomllib.loads`` with a syntax error as ConfigError naming ``source`` and the line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        msg = str(e)
        m = re.search(r"\(at line (\d+), column \d+\)", msg)
        line = int(m.group(1)) if m else None
        problem = re.sub(r"\s*\(at line \d+, column \d+\)", "", msg) if m else msg
        raise ConfigError(f"TOML syntax error: {problem}", source, None, line) from None


def check(data: Mapping[str, Any], schema: Spec, source: str = "<config>", text: str | None = None) -> dict:
    """Checks ``data`` against ``schema``; returns the checked dict or raises ConfigError naming
    ``source``, the dotted key and (with the TOML ``text``) its line."""
    try:
        return schema.validate(data, "")
    except _Problem as p:
        line = _line_of(key_lines(text), p.subkey) if text is not None and p.subkey else None
        raise ConfigError(p.message, source, p.subkey or None, line) from None


def load_toml(path: str | Path, schema: Spec | None = None) -> dict:
    """Reads the TOML file ``path`` and checks it against ``schema`` (if given). Every failure is
    a ConfigError naming the file: unreadable, a syntax error (with its line), a bad key."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such file", str(path)) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, not a TOML file", str(path)) from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"cannot read: {e}", str(path)) from None
    data = parse_toml(text, str(path))
    return check(data, schema, str(path), text) if schema is not None else data


def sections_schema(sections: Mapping[str, type], spec_of: Callable[[str, str, Any], Spec | None]) -> Table:
    """A schema of one table per section (name -> dataclass) with a key per field of that
    dataclass, specified by ``spec_of(section, field name, field default)`` (None: the field is not
    a key of the config)."""
    from dataclasses import fields

    return Table({section: Table({f.name: spec for f in fields(cls)
                                  if (spec := spec_of(section, f.name, f.default)) is not None})
                  for section, cls in sections.items()})


def from_section(cls: type, values: Mapping[str, Any], **extra):
    """The dataclass ``cls`` from a checked section's ``values`` (lists as tuples) and ``extra``;
    keys the section leaves out take the dataclass's defaults."""
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}, **extra)


# ------------------------------------------------------------------ LCM URLs

#: The bus when nothing names one: UDP multicast that stays on this host (ttl=0).
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"

_PROVIDER_OPTIONS = {
    "udpm": {"ttl", "recv_buf_size"},
    "file": {"mode", "speed", "start_timestamp"},
    "memq": set(),
    "tcpq": set(),
}


def lcm_url(url: str, allow_routed_ttl: bool = False) -> str:
    """Parses and checks an LCM provider URL; returns it unchanged or raises ValueError saying
    what is wrong. ``udpm://GROUP:PORT?ttl=N``: GROUP an IPv4 multicast address (224.0.0.0/4),
    PORT in 1..65535, ttl in 0..255; a ttl above 1 lets traffic cross routers and is refused
    unless ``allow_routed_ttl``. Also ``file://PATH?mode=r|w|a``, ``memq://``, ``tcpq://HOST:PORT``."""
    if not isinstance(url, str):
        raise TypeError(f"lcm url: expected a string, got {type(url).__name__}")
    m = re.fullmatch(r"([a-z]+)://([^?]*)(?:\?(.*))?", url)
    if not m:
        raise ValueError(f"LCM URL {url!r}: expected PROVIDER://ADDRESS[?OPTIONS], "
                         f"e.g. {DEFAULT_LCM_URL!r}")
    provider, address, query = m.group(1), m.group(2), m.group(3) or ""
    if provider not in _PROVIDER_OPTIONS:
        raise ValueError(f"LCM URL {url!r}: unknown provider {provider!r}{did_you_mean(provider, _PROVIDER_OPTIONS)}"
                         f" (known: {', '.join(_PROVIDER_OPTIONS)})")
    options: dict[str, str] = {}
    for item in filter(None, query.split("&")):
        k, eq, v = item.partition("=")
        if not eq:
            raise ValueError(f"LCM URL {url!r}: option {item!r} has no value (expected NAME=VALUE)")
        if k not in _PROVIDER_OPTIONS[provider]:
            known = ", ".join(sorted(_PROVIDER_OPTIONS[provider])) or "none"
            raise ValueError(f"LCM URL {url!r}: unknown option {k!r} for {provider}://"
                             f"{did_you_mean(k, _PROVIDER_OPTIONS[provider]) or f' (known: {known})'}")
        options[k] = v
    if provider == "udpm":
        hm = re.fullmatch(r"(\d{1,3})\.(\d{1,3})\.(\d{1,3})\.(\d{1,3})(?::(\d+))?", address)
        if not hm or any(int(o) > 255 for o in hm.groups()[:4]):
            raise ValueError(f"LCM URL {url!r}: expected udpm://GROUP:PORT with GROUP an IPv4 multicast "
                             f"address, got {address!r}")
        if not 224 <= int(hm.group(1)) <= 239:
            raise ValueError(f"LCM URL {url!r}: {address.split(':')[0]} is not a multicast address "
                             "(224.0.0.0 - 239.255.255.255)")
        if hm.group(5) is not None and not 1 <= int(hm.group(5)) <= 65535:
            raise ValueError(f"LCM URL {url!r}: port must be in 1..65535, got {hm.group(5)}")
        for k in ("ttl", "recv_buf_size"):
            if k in options and not options[k].isdigit():
                raise ValueError(f"LCM URL {url!r}: {k} must be a non-negative integer, got {options[k]!r}")
        ttl = int(options.get("ttl", "0"))
        if ttl > 255:
            raise ValueError(f"LCM URL {url!r}: ttl must be in 0..255, got {ttl}")
        if ttl > 1 and not allow_routed_ttl:
            raise ValueError(f"LCM URL {url!r}: ttl={ttl} sends the bus beyond the local network "
                             "(ttl=0: this host, ttl=1: this subnet); pass --allow-routed-ttl "
                             "(or [lcm] allow_routed_ttl = true) if that is meant")
    elif provider == "file":
        if not address:
            raise ValueError(f"LCM URL {url!r}: file:// needs a path")
        if options.get("mode", "r") not in ("r", "w", "a"):
            raise ValueError(f"LCM URL {url!r}: mode must be r, w or a, got {options['mode']!r}")
    elif provider == "tcpq":
        if address and not re.fullmatch(r"[^:]+(:\d+)?", address):
            raise ValueError(f"LCM URL {url!r}: expected tcpq://HOST:PORT")
    return url


#: The ``[lcm]`` table every config that names the bus may have.
LCM_TABLE = Table({
    "url": Str(nonempty=True, doc="LCM provider URL, e.g. udpm://239.255.76.67:7667?ttl=0"),
    "allow_routed_ttl": Bool(doc="allow a udpm ttl above 1 (traffic beyond this subnet)"),
})


def lcm_ttl(url: str) -> int:
    """The multicast ttl of a udpm URL (LCM's default 0 when not given); 0 for other providers."""
    m = re.fullmatch(r"udpm://[^?]*(?:\?(.*))?", url)
    if not m:
        return 0
    for item in (m.group(1) or "").split("&"):
        k, _, v = item.partition("=")
        if k == "ttl" and v.isdigit():
            return int(v)
    return 0


def resolve_lcm_url(cli: str | None = None, config: str | None = None, *, allow_routed_ttl: bool = False,
                    environ: Mapping[str, str] | None = None, config_source: str = "[lcm] url") -> str:
    """The bus a command uses, by the one rule: ``cli`` (``--lcm-url``), else ``config`` (the
    config's ``[lcm] url``), else ``$LCM_DEFAULT_URL``, else :data:`DEFAULT_LCM_URL`. The
    deprecated ``$PSVF_LCM_URL`` stands in for ``$LCM_DEFAULT_URL`` (with a FutureWarning) when
    that is unset. The chosen URL is checked with :func:`lcm_url`; the ValueError says where it
    came from (``config_source`` names the config, e.g. ``"sim.toml: lcm.url"``)."""
    env = os.environ if environ is None else environ
    if cli:
        url, origin = cli, "--lcm-url"
    elif config:
        url, origin = config, config_source
    elif env.get("LCM_DEFAULT_URL"):
        url, origin = env["LCM_DEFAULT_URL"], "LCM_DEFAULT_URL"
    elif env.get("PSVF_LCM_URL"):
        warnings.warn("PSVF_LCM_URL is deprecated: set LCM_DEFAULT_URL or pass --lcm-url",
                      FutureWarning, stacklevel=2)
        url, origin = env["PSVF_LCM_URL"], "PSVF_LCM_URL"
    else:
        return DEFAULT_LCM_URL
    try:
        return lcm_url(url, allow_routed_ttl)
    except ValueError as e:
        raise ValueError(f"{origin}: {e}") from None
