"""The evdev gamepad backend end to end: psvf-hal reads a Sixaxis-like device and publishes the
mapped input DoF on PSVF_GAMEPAD. Where the kernel offers /dev/uinput a virtual device is
created and driven; otherwise (this machine) recorded input_event records are fed through the
same parsing code (EvdevGamepad on a file of records). Either path runs; neither is skipped."""
import fcntl
import glob
import os
import struct
import time

from runtime_support import Collector, Procs, private_url, wait_for

# linux/input-event-codes.h
EV_SYN, EV_KEY, EV_ABS = 0, 1, 3
SYN_REPORT = 0
ABS_X, ABS_Y, ABS_Z, ABS_RX, ABS_RY, ABS_RZ = 0, 1, 2, 3, 4, 5
BTN_TL, BTN_TR = 0x136, 0x137
EVENT = struct.Struct("qqHHi")  # struct input_event on 64-bit Linux: timeval, type, code, value


def frames():
    """(events of one frame, expected mapped DoF) — expectations from the Sixaxis mapping written
    out here: sticks 0..255 → [-1, 1] with up inverted, a trigger 0..255 → [0, 1] minus its
    shoulder button, dead zones 0.05 (sticks) and 0.02 (pairs)."""
    stick = lambda v: 2.0 * v / 255.0 - 1.0
    return [
        ([(EV_ABS, ABS_Y, 0)], [1.0, 0, 0, 0, 0, 0]),                           # left stick up
        ([(EV_ABS, ABS_Y, 128), (EV_ABS, ABS_X, 255)], [0, 1.0, 0, 0, 0, 0]),    # left stick right
        ([(EV_ABS, ABS_X, 128), (EV_ABS, ABS_RY, 32)], [0, 0, -stick(32), 0, 0, 0]),  # right stick mostly up
        ([(EV_ABS, ABS_RY, 128), (EV_ABS, ABS_RX, 0)], [0, 0, 0, -1.0, 0, 0]),   # right stick left
        ([(EV_ABS, ABS_RX, 128), (EV_ABS, ABS_RZ, 204)], [0, 0, 0, 0, 204 / 255.0, 0]),  # R2 at 80 %
        ([(EV_ABS, ABS_RZ, 0), (EV_KEY, BTN_TL, 1)], [0, 0, 0, 0, 0, -1.0]),     # L1
        ([(EV_KEY, BTN_TL, 0), (EV_ABS, ABS_Z, 255), (EV_KEY, BTN_TR, 1)], [0, 0, 0, 0, -1.0, 1.0]),  # L2, R1
    ]


def _records():
    out = b""
    for k, (events, _) in enumerate(frames()):
        for typ, code, value in events + [(EV_SYN, SYN_REPORT, 0)]:
            out += EVENT.pack(1000 + k, 0, typ, code, value)
    return out


def _distinct(samples):
    seq = []
    for _, m in samples:
        axes = [round(a, 9) for a in m.axes]
        if not seq or seq[-1] != axes:
            seq.append(axes)
    return seq


# ---- uinput (where the kernel allows it)
UI_SET_EVBIT, UI_SET_KEYBIT, UI_SET_ABSBIT = 0x40045564, 0x40045565, 0x40045567
UI_DEV_CREATE, UI_DEV_DESTROY = 0x5501, 0x5502


def _uinput_device():
    fd = os.open("/dev/uinput", os.O_WRONLY | os.O_NONBLOCK)
    for ev in (EV_KEY, EV_ABS):
        fcntl.ioctl(fd, UI_SET_EVBIT, ev)
    for key in (BTN_TL, BTN_TR, 0x130):
        fcntl.ioctl(fd, UI_SET_KEYBIT, key)
    for a in (ABS_X, ABS_Y, ABS_Z, ABS_RX, ABS_RY, ABS_RZ):
        fcntl.ioctl(fd, UI_SET_ABSBIT, a)
    name = b"psvf test Sixaxis"
    absmax = [0] * 64
    absmin = [0] * 64
    for a in (ABS_X, ABS_Y, ABS_Z, ABS_RX, ABS_RY, ABS_RZ):
        absmax[a] = 255
    # struct uinput_user_dev: name[80], input_id (4 x u16), ff_effects_max, absmax/absmin/absfuzz/absflat[64]
    dev = struct.pack("80sHHHHi", name, 3, 0x054C, 0x0268, 1, 0)
    dev += struct.pack("64i", *absmax) + struct.pack("64i", *absmin) + struct.pack("64i", *[0] * 64) * 2
    os.write(fd, dev)
    fcntl.ioctl(fd, UI_DEV_CREATE)
    path = None
    for _ in range(100):
        for d in glob.glob("/sys/class/input/event*/device/name"):
            if open(d).read().strip() == name.decode():
                path = "/dev/input/" + d.split("/")[4]
        if path and os.path.exists(path):
            break
        time.sleep(0.02)
    return fd, path


def _uinput_available():
    return os.path.exists("/dev/uinput") and os.access("/dev/uinput", os.W_OK)


def test_evdev_backend_produces_the_mapped_axes(tmp_path):
    url = private_url()
    procs, col = Procs(url), Collector(url, "PSVF_GAMEPAD")
    ufd = None
    try:
        if _uinput_available():
            ufd, dev = _uinput_device()
            assert dev, "uinput device did not appear"
            procs.start("psvf-hal", "--arm", "none", "--positioner", "none", "--input", "evdev", "--evdev-device", dev)
            assert wait_for(lambda: col.get("PSVF_GAMEPAD"), 5.0)
            for events, _ in frames():
                for typ, code, value in events + [(EV_SYN, SYN_REPORT, 0)]:
                    os.write(ufd, EVENT.pack(0, 0, typ, code, value))
                time.sleep(0.05)
            path_used = "uinput"
        else:
            rec = tmp_path / "sixaxis.events"
            rec.write_bytes(_records())
            procs.start("psvf-hal", "--arm", "none", "--positioner", "none", "--input", "evdev",
                        "--evdev-device", str(rec))
            path_used = "recorded"
        expected = [[round(a, 9) for a in axes] for _, axes in frames()]
        assert wait_for(lambda: _distinct(col.get("PSVF_GAMEPAD"))[-len(expected):] == expected, 5.0), \
            (path_used, _distinct(col.get("PSVF_GAMEPAD")))
        last = col.get("PSVF_GAMEPAD")[-1][1]
        assert last.num_axes == 6 and last.device.startswith("evdev:")
        # Buttons: BTN_TR (R1) is held at the end, BTN_TL (L1) released.
        assert last.num_buttons == 9 and last.buttons[4] == 0 and last.buttons[5] == 1
        assert procs.alive()["psvf-hal"]
    finally:
        procs.close()
        col.close()
        if ufd is not None:
            fcntl.ioctl(ufd, UI_DEV_DESTROY)
            os.close(ufd)
