"""Fuzz messages for the runtime's tests and soak: for every psvf_lcm type with floating-point
fields, a valid encoding with every such field NaN, and random datagrams (half behind a valid
fingerprint, so they reach the decoders)."""
from __future__ import annotations

import os
import random

import psvf_lcm

from . import messages

MARK = -424242  # seq of the messages the fuzzer sends, to tell them from the processes' own

NAN = float("nan")


def _gamepad():
    m = psvf_lcm.gamepad_t()
    m.num_axes, m.axes, m.num_buttons, m.buttons = 6, [NAN] * 6, 2, [1, 1]
    return m


def _twist():
    m = psvf_lcm.twist_cmd_t()
    m.phi, m.v = [NAN] * 6, [NAN] * 6
    return m


def _target_set():
    m = psvf_lcm.target_set_t()
    m.num_points, m.points = 2, [[NAN] * 3] * 2
    m.num_orientations, m.orientations = 1, [[NAN] * 4]
    m.c_tau = [NAN] * 6
    return m


def _fixture():
    m = psvf_lcm.fixture_vectors_t()
    m.m, m.delta_star, m.c_tau = 3, [[NAN] * 3 for _ in range(6)], [NAN] * 6
    return m


def _trial():
    m = psvf_lcm.trial_event_t()
    m.event, m.c_tau, m.duration = 1, [NAN] * 6, NAN
    return m


def _joint_state():
    m = psvf_lcm.joint_state_t()
    m.num_joints, m.position, m.velocity, m.effort = 7, [NAN] * 7, [NAN] * 7, [NAN] * 7
    return m


def _joint_command():
    m = psvf_lcm.joint_command_t()
    m.num_joints, m.torque, m.position_desired, m.velocity_desired = 7, [NAN] * 7, [NAN] * 7, [NAN] * 7
    return m


def _pose():
    m = psvf_lcm.pose_t()
    m.position, m.orientation = [NAN] * 3, [NAN] * 4
    return m


def _status():
    m = psvf_lcm.status_t()
    m.loop_rate_hz, m.process = NAN, "fuzz"
    return m


# Every floating-point field NaN; psvf_lcm.estop_t has none (a valid e-stop would rightly stop the arm).
NAN_BUILDERS = {
    psvf_lcm.gamepad_t: _gamepad, psvf_lcm.twist_cmd_t: _twist, psvf_lcm.target_set_t: _target_set,
    psvf_lcm.fixture_vectors_t: _fixture, psvf_lcm.trial_event_t: _trial,
    psvf_lcm.joint_state_t: _joint_state, psvf_lcm.joint_command_t: _joint_command,
    psvf_lcm.pose_t: _pose, psvf_lcm.status_t: _status,
}


def nan_message(cls):
    m = NAN_BUILDERS[cls]()
    if hasattr(m, "seq"):
        m.seq = MARK
    return m




def channel_types(processes) -> dict:
    """Every channel of the runtime (and the status channels of `processes`) → its type."""
    return dict(messages.CHANNELS, **{messages.status_channel(p): psvf_lcm.status_t for p in processes})


def nan_encodings(types: dict) -> dict[str, bytes]:
    """Channel → encoded NaN-filled message, for the channels whose type has a builder."""
    return {ch: nan_message(cls).encode() for ch, cls in types.items() if cls in NAN_BUILDERS}


def random_datagram(rng: random.Random, fingerprint: bytes, max_len: int = 300) -> bytes:
    """Random bytes; half of the time behind `fingerprint` (the type's packed fingerprint)."""
    junk = os.urandom(rng.randint(0, max_len))
    return fingerprint + junk if rng.random() < 0.5 else junk
