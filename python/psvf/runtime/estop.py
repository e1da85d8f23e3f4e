"""E-stop authority on the Python side: the operator's key file and signed resets.

Anyone may engage the e-stop. A reset releases the latch only if its ``tag`` is the HMAC-SHA256
(``hmac``/``hashlib``) under the operator's key of the ``estop_t`` encoded with the tag all zeros,
with a current ``utime`` and a random ``nonce`` (the receivers refuse anything older than the last
reset they accepted, or more than 5 s from their clock). The key is 32 random bytes, stored as hex
in a file only its owner can read or write (mode 0600); ``psvf estop --init-key`` creates it.
See docs/runtime.md, "E-stop authority".
"""
from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
import struct
import time
from pathlib import Path

KEY_BYTES = 32
KEY_ENV = "PSVF_ESTOP_KEY"


def default_key_file() -> Path:
    """``$PSVF_ESTOP_KEY``, else ``$XDG_CONFIG_HOME/psvf/estop.key`` (``~/.config/psvf/estop.key``)."""
    if os.environ.get(KEY_ENV):
        return Path(os.environ[KEY_ENV]).expanduser()
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "psvf" / "estop.key"


def init_key(path: str | Path) -> Path:
    """Creates a new key file at `path` (mode 0600, parent directories 0700); ValueError naming
    the path if it already exists (an existing key is never overwritten)."""
    path = Path(path).expanduser()
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise ValueError(f"estop key file {path}: already exists (remove it first to make a new key)") from None
    except OSError as e:
        raise ValueError(f"estop key file {path}: {e.strerror}") from None
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(KEY_BYTES) + "\n")
    os.chmod(path, 0o600)  # whatever the umask
    return path


def read_key(path: str | Path) -> bytes:
    """The key in `path`; ValueError naming the file if it is missing, not a regular file,
    accessible to group or others, or not hex text of at least 16 bytes (the rules psvf-hal and
    psvf-wam-control apply to --estop-key)."""
    path = Path(path).expanduser()
    try:
        st = path.stat()
    except FileNotFoundError:
        raise ValueError(f"estop key file {path}: does not exist (create it with `psvf estop --init-key`)") from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"estop key file {path}: not a regular file")
    if st.st_mode & 0o077:
        raise ValueError(f"estop key file {path}: readable or writable by others (mode {st.st_mode & 0o777:o}); "
                         f"it must be 600: chmod 600 {path}")
    text = "".join(path.read_text().split())
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise ValueError(f"estop key file {path}: not hexadecimal text") from None
    if len(key) < 16:
        raise ValueError(f"estop key file {path}: expected at least 32 hex digits, got {len(text)}")
    return key


def tag(msg, key: bytes) -> bytes:
    """HMAC-SHA256 under `key` of the estop_t `msg` encoded with its tag set to zeros."""
    import psvf_lcm

    z = psvf_lcm.estop_t.decode(msg.encode())
    z.tag = [0] * 32
    return hmac.new(key, z.encode(), hashlib.sha256).digest()


def reset_message(key: bytes, source: str = "psvf estop", reason: str = ""):
    """A signed reset: engaged = False, reset = True, utime now, a random nonce, the tag."""
    import psvf_lcm

    m = psvf_lcm.estop_t()
    m.utime = int(time.time() * 1e6)
    m.engaged = False
    m.reset = True
    m.source = source
    m.reason = reason
    m.nonce = secrets.randbits(63)
    m.tag = list(struct.unpack(">32b", tag(m, key)))  # the message's tag is int8_t[32]
    return m
