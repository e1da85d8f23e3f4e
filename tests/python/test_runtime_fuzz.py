"""10 s of random bytes and of NaN-filled valid messages on every channel while the whole
system runs and moves: no process dies, no motor command is ever non-finite, the garbage is
counted on the status channels, and control carries on afterwards."""
import math
import os
import random
import time

import psvf_lcm

from psvf.runtime import messages
from runtime_support import Collector, Procs, palm_speed, private_url, wait_for, wait_healthy

PROCESSES = ["psvf-hal", "psvf-wam-control", "psvf-fixture"]
FUZZ_SECONDS = 10.0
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


def test_garbage_and_nan_on_every_channel_never_reach_a_motor():
    url = private_url()
    procs, col = Procs(url), Collector(url)
    try:
        procs.start("psvf-hal", "--input", "sim", "--input-axes", "1,0,0,0,0,0")
        procs.start("psvf-wam-control")
        procs.start("psvf-fixture", "--c-tau", "0.5")
        assert wait_healthy(col, PROCESSES)
        channels = list(messages.CHANNELS) + [messages.status_channel(p) for p in PROCESSES]
        types = dict(messages.CHANNELS, **{messages.status_channel(p): psvf_lcm.status_t for p in PROCESSES})
        nan_encoded = {}
        for ch, cls in types.items():
            if cls not in NAN_BUILDERS:
                continue
            msg = nan_message(cls)
            data = msg.encode()
            assert messages.decode(data) is not None  # really a valid encoding
            nan_encoded[ch] = data
        rng = random.Random(0)
        fingerprints = {ch: cls._get_packed_fingerprint() for ch, cls in types.items()}
        sent = 0
        t_end = time.monotonic() + FUZZ_SECONDS
        while time.monotonic() < t_end:
            for ch in channels:
                junk = os.urandom(rng.randint(0, 300))
                if rng.random() < 0.5:  # behind a valid fingerprint, to reach the decoders
                    junk = fingerprints[ch] + junk
                col.lc.publish(ch, junk)
                if ch in nan_encoded:
                    col.lc.publish(ch, nan_encoded[ch])
                sent += 2
            time.sleep(0.004)
            assert all(procs.alive().values()), procs.alive()
        assert sent > 5000
        time.sleep(0.5)
        assert all(procs.alive().values()), procs.alive()

        # No non-finite motor command, from the controller or applied by the HAL.
        cmds = [m for t, m in col.get("WAM_COMMAND") if m.seq != MARK]
        states = [m for t, m in col.get("WAM_STATE") if m.seq != MARK]
        assert len(cmds) > 3000 and len(states) > 3000
        assert all(all(math.isfinite(x) for x in m.torque + m.velocity_desired + m.position_desired) for m in cmds)
        assert all(all(math.isfinite(x) for x in m.effort + m.position + m.velocity) for m in states)

        # The garbage was counted where it arrived.
        wam = col.counters("psvf-wam-control")
        hal = col.counters("psvf-hal")
        fix = col.counters("psvf-fixture")
        assert wam.get("drop.PSVF_TWIST.non_finite", 0) > 100
        assert wam.get("drop.WAM_STATE.non_finite", 0) > 100
        assert hal.get("drop.WAM_COMMAND.non_finite", 0) > 100
        assert fix.get("drop.PSVF_GAMEPAD.non_finite", 0) > 100
        assert fix.get("drop.WAM_PALM.non_finite", 0) > 100
        assert sum(v for k, v in wam.items() if k.startswith("drop.") and k.endswith((".decode", ".bad_lengths"))) > 100
        assert col.status("psvf-wam-control").messages_dropped > 1000

        # Control carries on: the palm still moves under the gamepad input.
        col.clear()
        assert wait_for(lambda: len(col.get("WAM_PALM")) > 200, 3.0)
        speeds = [v for t, v in palm_speed(col.get("WAM_PALM"))]
        assert sorted(speeds)[len(speeds) // 2] > 0.01
        assert {m.mode for t, m in col.get("WAM_COMMAND")} == {1}  # MODE_TRACK
    finally:
        procs.close()
        col.close()
