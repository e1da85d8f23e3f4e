"""10 s of random bytes and of NaN-filled valid messages on every channel while the whole
system runs and moves: no process dies, no motor command is ever non-finite, the garbage is
counted on the status channels, and control carries on afterwards."""
import math
import random
import time

from psvf.runtime import fuzz, messages
from runtime_support import Collector, Procs, palm_speed, private_url, wait_for, wait_healthy

PROCESSES = ["psvf-hal", "psvf-wam-control", "psvf-fixture"]
FUZZ_SECONDS = 10.0


def test_garbage_and_nan_on_every_channel_never_reach_a_motor():
    url = private_url()
    procs, col = Procs(url), Collector(url)
    try:
        procs.start("psvf-hal", "--input", "sim", "--input-axes", "1,0,0,0,0,0")
        procs.start("psvf-wam-control")
        procs.start("psvf-fixture", "--c-tau", "0.5")
        assert wait_healthy(col, PROCESSES)
        types = fuzz.channel_types(PROCESSES)
        channels = list(types)
        nan_encoded = fuzz.nan_encodings(types)
        assert all(messages.decode(data) is not None for data in nan_encoded.values())  # really valid encodings
        rng = random.Random(0)
        fingerprints = {ch: cls._get_packed_fingerprint() for ch, cls in types.items()}
        sent = 0
        t_end = time.monotonic() + FUZZ_SECONDS
        while time.monotonic() < t_end:
            for ch in channels:
                col.lc.publish(ch, fuzz.random_datagram(rng, fingerprints[ch]))
                if ch in nan_encoded:
                    col.lc.publish(ch, nan_encoded[ch])
                sent += 2
            time.sleep(0.004)
            assert all(procs.alive().values()), procs.alive()
        assert sent > 5000
        time.sleep(0.5)
        assert all(procs.alive().values()), procs.alive()

        # No non-finite motor command, from the controller or applied by the HAL.
        cmds = [m for t, m in col.get("WAM_COMMAND") if m.seq != fuzz.MARK]
        states = [m for t, m in col.get("WAM_STATE") if m.seq != fuzz.MARK]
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
