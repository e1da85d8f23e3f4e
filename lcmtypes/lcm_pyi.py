"""Writes type stubs (.pyi) and py.typed for the Python package lcm-gen makes from the .lcm files,
so that a type checker knows the message classes' fields (lcm-gen's Python has no annotations).

    python lcm_pyi.py OUT_DIR FILE.lcm...    (OUT_DIR: the generated package, e.g. .../psvf_lcm)

Numeric arrays are ``Sequence`` (decoding gives tuples, a sender may assign lists), byte arrays
``bytes``, nested types their class; constants ``ClassVar``.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

SCALARS = {"int8_t": "int", "int16_t": "int", "int32_t": "int", "int64_t": "int", "float": "float",
           "double": "float", "string": "str", "boolean": "bool", "byte": "int"}
STRUCT_RE = re.compile(r"struct\s+(\w+)\s*\{(.*?)\}", re.S)
CONST_RE = re.compile(r"^const\s+(\w+)\s+(.+)$")
FIELD_RE = re.compile(r"^([\w.]+)\s+(\w+)((?:\s*\[[^\]]+\])*)$")


def strip_comments(text: str) -> str:
    return re.sub(r"//[^\n]*", "", re.sub(r"/\*.*?\*/", "", text, flags=re.S))


def field_type(lcm_type: str, dims: int) -> str:
    base = SCALARS.get(lcm_type, lcm_type.rsplit(".", 1)[-1])
    if dims == 0:
        return base
    if lcm_type == "byte" and dims == 1:
        return "bytes"
    t = base
    for _ in range(dims):
        t = f"Sequence[{t}]"
    return t


def stub(name: str, body: str) -> tuple[str, set[str]]:
    lines = [f"class {name}:"]
    nested: set[str] = set()
    for decl in (d.strip() for d in body.split(";")):
        if not decl:
            continue
        if m := CONST_RE.match(decl):
            for const in m.group(2).split(","):
                lines.append(f"    {const.split('=')[0].strip()}: ClassVar[{SCALARS[m.group(1)]}]")
            continue
        m = FIELD_RE.match(decl)
        if not m:
            raise ValueError(f"{name}: cannot read the declaration {decl!r}")
        lcm_type, field, dims = m.group(1), m.group(2), m.group(3).count("[")
        if lcm_type not in SCALARS:
            nested.add(lcm_type.rsplit(".", 1)[-1])
        lines.append(f"    {field}: {field_type(lcm_type, dims)}")
    lines += [
        "    def __init__(self) -> None: ...",
        "    def encode(self) -> bytes: ...",
        "    @staticmethod",
        f"    def decode(data: bytes | BinaryIO) -> {name}: ...",
        "    @staticmethod",
        "    def _get_packed_fingerprint() -> bytes: ...",
    ]
    return "\n".join(lines) + "\n", nested


def main(out_dir: str, *lcm_files: str) -> None:
    out = Path(out_dir)
    names = []
    for f in lcm_files:
        for name, body in STRUCT_RE.findall(strip_comments(Path(f).read_text())):
            text, nested = stub(name, body)
            head = ["# Type stub written by lcmtypes/lcm_pyi.py from " + Path(f).name + ".",
                    "from typing import BinaryIO, ClassVar, Sequence", ""]
            head += [f"from .{n} import {n}" for n in sorted(nested)] + ([""] if nested else [])
            (out / f"{name}.pyi").write_text("\n".join(head) + "\n" + text)
            names.append(name)
    init = ["# Type stub written by lcmtypes/lcm_pyi.py."]
    init += [f"from .{n} import {n} as {n}" for n in sorted(names)]
    (out / "__init__.pyi").write_text("\n".join(init) + "\n")
    (out / "py.typed").write_text("")


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: lcm_pyi.py OUT_DIR FILE.lcm...")
    main(*sys.argv[1:])
