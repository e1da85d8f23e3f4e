"""A user's script on psvf's public API, checked with ``mypy --strict`` (tests/python/test_typing.py):
every name it uses must be exported explicitly and typed, so that a mistake such as
``method="cones"`` or a field of a message that does not exist is caught before it runs."""
from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt
import psvf_lcm

import psvf
from psvf import PositiveSpanFixture, filter_command, fixtures, pos_vectors, project
from psvf.runtime.messages import LogEvent, read_log


def assisted(method: Literal["greedy", "cone"], c_tau: float) -> npt.NDArray[np.float64]:
    cube = fixtures.cube_vertices(center=[0.4, 0.0, 0.1], half_size=0.05)
    delta_star = fixtures.toward_points(cube, np.zeros(3))
    phi = np.array([0.2, 0.1, 0.0, 0.0, 0.0, 0.3])
    picked: list[int] = pos_vectors(delta_star, phi)
    assert len(picked) <= 6
    phi_delta: npt.NDArray[np.float64] = project(delta_star, phi, method)
    v: npt.NDArray[np.float64] = filter_command(delta_star, phi, c_tau, method=method)
    fixture = PositiveSpanFixture(6, c_tau=c_tau, method=method, capacity=64)
    chosen: Literal["greedy", "cone"] = fixture.method
    assert chosen == method
    return v + 0.0 * phi_delta + 0.0 * fixture.filter(phi, delta_star)


def joint_positions(log: Path) -> list[float]:
    """The WAM's first joint over an LCM log: the message's fields are typed."""
    out: list[float] = []
    for event in read_log(log):
        assert isinstance(event, LogEvent)
        if event.channel == "WAM_STATE" and isinstance(event.msg, psvf_lcm.joint_state_t):
            out.append(event.msg.position[0])
            seq: int = event.msg.seq
            assert seq >= 0
    return out


if __name__ == "__main__":
    print(psvf.__version__, assisted("greedy", 0.5), assisted("cone", 0.5))
