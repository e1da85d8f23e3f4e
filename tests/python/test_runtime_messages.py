"""The generated message types: importable as psvf_lcm from the environment, every type
round-trips, every type carries a utime, the Java jar holds every type, logs decode."""
import math
import zipfile

import lcm
import psvf_lcm

from psvf.runtime import messages, paths


def test_every_type_has_a_utime_and_round_trips():
    assert len(messages.TYPES) == 11
    for cls in messages.TYPES:
        m = cls()
        assert "utime" in cls.__slots__ and cls.__slots__[0] == "utime", cls
        m.utime = 1234567
        back = messages.decode(m.encode())
        assert type(back) is cls and back.utime == 1234567


def test_decode_rejects_garbage():
    for data in (b"", b"\x00" * 7, b"not an lcm message at all", psvf_lcm.pose_t().encode()[:20]):
        try:
            messages.decode(data)
        except ValueError:
            continue
        raise AssertionError(f"decoded {data!r}")


def test_jar_holds_every_type():
    jar = paths.find_lcm_jar()
    names = set(zipfile.ZipFile(jar).namelist())
    for cls in messages.TYPES:
        assert f"psvf_lcm/{cls.__name__}.class" in names


def test_status_channel_names():
    assert messages.status_channel("psvf-wam-control") == "PSVF_STATUS_PSVF_WAM_CONTROL"


def test_read_log(tmp_path):
    path = tmp_path / "x.lcm"
    log = lcm.EventLog(str(path), "w", overwrite=True)
    p = psvf_lcm.pose_t()
    p.utime, p.position, p.orientation = 5, [1.0, 2.0, 3.0], [0, 0, 0, 1]
    log.write_event(10, "WAM_PALM", p.encode())
    log.write_event(11, "JUNK", b"garbage")
    log.close()
    evs = list(messages.read_log(path))
    assert len(evs) == 1 and evs[0].channel == "WAM_PALM" and evs[0].timestamp == 10
    assert list(evs[0].msg.position) == [1.0, 2.0, 3.0] and math.isclose(evs[0].msg.orientation[3], 1.0)


def test_binaries_are_found():
    for name in paths.BINARIES:
        assert paths.find_binary(name).is_file()


def test_psvf_estop_command_publishes_the_latch_and_its_release(tmp_path):
    import hashlib
    import hmac
    import struct
    import subprocess
    import sys
    import time

    from psvf.runtime import estop
    from runtime_support import Collector, private_url, wait_for

    url = private_url()
    key_file = tmp_path / "estop.key"
    col = Collector(url, "PSVF_ESTOP")
    try:
        subprocess.run([sys.executable, "-m", "psvf.cli", "estop", "--init-key", "--key-file", str(key_file)],
                       check=True)
        subprocess.run([sys.executable, "-m", "psvf.cli", "estop", "--lcm-url", url, "--reason", "test"], check=True)
        subprocess.run([sys.executable, "-m", "psvf.cli", "estop", "--lcm-url", url, "--reset", "--key-file",
                        str(key_file)], check=True)
        assert wait_for(lambda: len(col.get("PSVF_ESTOP")) >= 4, 3.0)
        msgs = [m for _, m in col.get("PSVF_ESTOP")]
        assert msgs[0].engaged and not msgs[0].reset and msgs[0].reason == "test" and not any(msgs[0].tag)
        r = msgs[-1]
        assert not r.engaged and r.reset and abs(r.utime / 1e6 - time.time()) < 5
        # The tag: HMAC-SHA256 under the key of the message encoded with a zero tag.
        zero = psvf_lcm.estop_t.decode(r.encode())
        zero.tag = [0] * 32
        expected = hmac.new(estop.read_key(key_file), zero.encode(), hashlib.sha256).digest()
        assert bytes(struct.pack(">32b", *r.tag)) == expected
    finally:
        col.close()
