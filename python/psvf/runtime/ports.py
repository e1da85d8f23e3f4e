"""Private LCM ports for tests, benchmarks and the soak: drawn outside the kernel's ephemeral
port range (``/proc/sys/net/ipv4/ip_local_port_range``), where no socket of another program
is given one behind our back, and probed with a bind before they are handed out."""
from __future__ import annotations

import random
import socket

EPHEMERAL_RANGE_FILE = "/proc/sys/net/ipv4/ip_local_port_range"
LOWEST_PORT = 10000      # below: well-known and registered services
_FALLBACK_EPHEMERAL = (32768, 60999)


def ephemeral_range(path: str = EPHEMERAL_RANGE_FILE) -> tuple[int, int]:
    """(first, last) port the kernel hands out to unbound sockets."""
    try:
        with open(path) as f:
            lo, hi = (int(x) for x in f.read().split())
    except (OSError, ValueError):
        return _FALLBACK_EPHEMERAL
    return lo, hi


def candidate_ranges(ephemeral: tuple[int, int] | None = None) -> list[tuple[int, int]]:
    """Inclusive port ranges at or above LOWEST_PORT that do not meet the ephemeral range."""
    lo, hi = ephemeral or ephemeral_range()
    out = []
    if lo - 1 >= LOWEST_PORT:
        out.append((LOWEST_PORT, lo - 1))
    if hi + 1 <= 65535:
        out.append((max(hi + 1, LOWEST_PORT), 65535))
    if not out:
        raise RuntimeError(f"no port outside the ephemeral range {lo}-{hi} at or above {LOWEST_PORT}")
    return out


def udp_port_bindable(port: int) -> bool:
    """True if a UDP socket can bind `port` the way LCM's udpm receiver does (SO_REUSEADDR)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("", port))
        except OSError:
            return False
    return True


def free_port(rng: random.Random | None = None, attempts: int = 50) -> int:
    """A random port outside the ephemeral range that binds now; a new one is drawn each time
    a bind fails (RuntimeError after `attempts`)."""
    rng = rng or random.SystemRandom()
    ranges = candidate_ranges()
    sizes = [b - a + 1 for a, b in ranges]
    for _ in range(attempts):
        k = rng.randrange(sum(sizes))
        for (a, _b), n in zip(ranges, sizes):
            if k < n:
                port = a + k
                break
            k -= n
        if udp_port_bindable(port):
            return port
    raise RuntimeError(f"no bindable UDP port found in {ranges} after {attempts} attempts")


def private_url(group: str = "239.255.76.67") -> str:
    """An LCM multicast URL on a private port, ttl=0 (this host only)."""
    return f"udpm://{group}:{free_port()}?ttl=0"
