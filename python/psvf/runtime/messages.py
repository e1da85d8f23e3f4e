"""Python side of the psvf_lcm message types: channel names, decoding by fingerprint, reading
LCM logs into decoded messages."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Union

import lcm
import psvf_lcm

# Channel -> message type (as the C++ processes use them; see cpp/apps/include/psvf/bus/bus.hpp).
CHANNELS = {
    "PSVF_GAMEPAD": psvf_lcm.gamepad_t,
    "PSVF_TWIST": psvf_lcm.twist_cmd_t,
    "PSVF_TARGET_SET": psvf_lcm.target_set_t,
    "PSVF_FIXTURE": psvf_lcm.fixture_vectors_t,
    "PSVF_TRIAL": psvf_lcm.trial_event_t,
    "PSVF_ESTOP": psvf_lcm.estop_t,
    "WAM_STATE": psvf_lcm.joint_state_t,
    "WAM_COMMAND": psvf_lcm.joint_command_t,
    "WAM_PALM": psvf_lcm.pose_t,
    "DENSO_STATE": psvf_lcm.joint_state_t,
    "DENSO_COMMAND": psvf_lcm.pose_t,
    "TARGET_POSE": psvf_lcm.pose_t,
}
#: Any psvf_lcm message (the classes are typed by the stubs the build writes beside them).
Message = Union[
    psvf_lcm.estop_t, psvf_lcm.fixture_vectors_t, psvf_lcm.gamepad_t, psvf_lcm.joint_command_t,
    psvf_lcm.joint_state_t, psvf_lcm.pose_t, psvf_lcm.status_t, psvf_lcm.target_set_t,
    psvf_lcm.trial_event_t, psvf_lcm.twist_cmd_t,
]
STATUS_PREFIX = "PSVF_STATUS_"
TYPES = [getattr(psvf_lcm, n) for n in dir(psvf_lcm) if n.endswith("_t")]
_BY_FINGERPRINT = {t._get_packed_fingerprint(): t for t in TYPES}

STATE_NAMES = {0: "starting", 1: "healthy", 2: "degraded", 3: "fault", 4: "stopping"}


def status_channel(process: str) -> str:
    """Status channel of a process name ("psvf-wam-control" -> "PSVF_STATUS_PSVF_WAM_CONTROL")."""
    return STATUS_PREFIX + "".join("_" if c in "- " else c.upper() for c in process)


def decode(data: bytes) -> Message:
    """Decodes any psvf_lcm message by its fingerprint; ValueError if unknown or malformed."""
    t = _BY_FINGERPRINT.get(bytes(data[:8]))
    if t is None:
        raise ValueError("unknown LCM fingerprint")
    try:
        return t.decode(data)
    except Exception as e:  # struct.error and friends
        raise ValueError(f"malformed {t.__name__}: {e}") from e


@dataclass
class LogEvent:
    channel: str
    timestamp: int  # µs since the epoch, when the logger received it
    msg: Message  # narrow with isinstance(event.msg, psvf_lcm.joint_state_t) etc.


def read_log(path: str | Path) -> Iterator[LogEvent]:
    """Decoded events of an LCM log (lcm-logger format); undecodable events are skipped."""
    log = lcm.EventLog(str(path), "r")
    try:
        for ev in log:
            try:
                yield LogEvent(ev.channel, ev.timestamp, decode(ev.data))
            except ValueError:
                continue
    finally:
        log.close()


def all_finite(values) -> bool:
    return all(math.isfinite(float(x)) for x in values)
