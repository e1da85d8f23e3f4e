"""Private test ports: outside the kernel's ephemeral range, probed with a bind, redrawn when the
bind fails (a port taken by an unbound socket of another program made LCM's bind fail)."""
import random
import socket
from urllib.parse import urlparse

import pytest

from psvf.runtime import ports
from runtime_support import private_url


def test_private_urls_avoid_the_ephemeral_range():
    lo, hi = ports.ephemeral_range()
    with open("/proc/sys/net/ipv4/ip_local_port_range") as f:
        assert (lo, hi) == tuple(int(x) for x in f.read().split())
    for _ in range(300):
        u = urlparse(private_url())
        assert u.scheme == "udpm" and u.query == "ttl=0"
        assert ports.LOWEST_PORT <= u.port <= 65535
        assert not lo <= u.port <= hi, (u.port, lo, hi)


def test_candidate_ranges_exclude_the_ephemeral_range():
    assert ports.candidate_ranges((32768, 60999)) == [(10000, 32767), (61000, 65535)]
    with pytest.raises(RuntimeError, match="no port outside"):
        ports.candidate_ranges((1024, 65535))
    assert ports.candidate_ranges((40000, 65535)) == [(10000, 39999)]
    assert ports.candidate_ranges((5000, 20000)) == [(20001, 65535)]


def test_a_port_that_does_not_bind_is_replaced_by_a_new_draw(monkeypatch):
    held = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # no SO_REUSEADDR: the probe fails
    lo, _ = ports.ephemeral_range()
    taken = None
    for p in range(ports.LOWEST_PORT + 1000, lo - 1):
        try:
            held.bind(("", p))
            taken = p
            break
        except OSError:
            continue
    assert taken is not None
    try:
        assert not ports.udp_port_bindable(taken)
        draws = iter([taken - ports.LOWEST_PORT, taken - ports.LOWEST_PORT + 1])

        class Scripted(random.Random):
            def randrange(self, n):
                return next(draws)

        assert ports.free_port(Scripted()) == taken + 1
    finally:
        held.close()
