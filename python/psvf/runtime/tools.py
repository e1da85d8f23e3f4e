"""``psvf spy`` (lcm-spy with the project's types) and ``psvf record`` (lcm-logger)."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

from . import paths


def spy_command(url: str | None = None) -> list[str]:
    """The java command line that runs lcm-spy with psvf_lcm.jar on the class path.

    Debian's /usr/bin/lcm-spy does not start on Java 17, and the PyPI lcm package's lcm-spy does
    not know the psvf types, so lcm.spy.Spy is run directly.
    """
    cmd = ["java", "-Djava.net.preferIPv4Stack=true", "-cp", paths.spy_classpath(), "lcm.spy.Spy"]
    if url:
        cmd += ["--lcm-url", url]
    return cmd


def lcm_spy_main() -> None:
    """The ``lcm-spy`` command the psvf package installs in its environment's ``bin/``, in place of
    the PyPI lcm package's (which has no psvf types): lcm.spy.Spy with psvf_lcm.jar, the arguments
    passed through. Replaces this process with java, so signals reach lcm-spy itself."""
    try:
        cmd = spy_command() + sys.argv[1:]
        os.execvp(cmd[0], cmd)
    except OSError as e:
        print(f"lcm-spy: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None


def has_display(environ=None) -> bool:
    """Whether a GUI can open: $DISPLAY (X11) or $WAYLAND_DISPLAY is set."""
    env = os.environ if environ is None else environ
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


# Runs "$@" in the background and, on SIGTERM/SIGINT/SIGHUP, sends SIGTERM to its whole process
# group: xvfb-run does not pass a signal on to Xvfb and java, so signalling it alone leaves both.
_GROUP_GUARD = 'trap "trap - TERM; kill -TERM 0" TERM INT HUP; "$@" & wait $!'


def _reap_group(pgid: int, grace: float = 3.0) -> None:
    """Waits up to `grace` s for the members of process group `pgid` to exit after SIGTERM (Xvfb
    removes its /tmp/.X<n>-lock then), then SIGKILLs what is left."""
    import signal
    import time

    deadline = time.monotonic() + grace
    while True:
        try:
            os.killpg(pgid, 0)
        except (ProcessLookupError, PermissionError):
            return  # none left
        if time.monotonic() >= deadline:
            break
        time.sleep(0.05)
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def main_spy(args) -> int:
    """Runs lcm-spy (under xvfb-run with --headless) and never leaves it behind: the tool runs in
    a process group of its own, which is terminated on Ctrl-C, SIGTERM, when this command exits,
    and (through PR_SET_PDEATHSIG on the group's guard shell) when this command is killed."""
    import signal

    from .launch import child_setup_for_this_process

    from .._schema import resolve_lcm_url

    cmd = spy_command(resolve_lcm_url(args.lcm_url, allow_routed_ttl=args.allow_routed_ttl))
    if args.headless:
        cmd = ["xvfb-run", "-a", *cmd]
    if args.print_command:
        print(" ".join(cmd))
        return 0
    if not args.headless and not has_display():
        raise ValueError("no display to open lcm-spy on ($DISPLAY is not set): use psvf spy --headless "
                         "(a virtual X server, xvfb-run), or set DISPLAY")
    for tool in cmd[:1]:
        if shutil.which(tool) is None:
            raise FileNotFoundError(f"{tool}: not on PATH (Debian: apt-get install "
                                    f"{'xvfb' if tool == 'xvfb-run' else 'default-jre'})")
    child = subprocess.Popen(["sh", "-c", _GROUP_GUARD, "psvf-spy", *cmd], start_new_session=True,
                             preexec_fn=child_setup_for_this_process())

    stopped = []

    def stop(signum=None, frame=None):
        stopped.append(signum)
        if child.poll() is None:
            child.send_signal(signal.SIGTERM)

    old = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        while True:
            try:
                rc = child.wait()
                break
            except KeyboardInterrupt:
                stop()
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _reap_group(child.pid)
    return 0 if stopped and rc == -signal.SIGTERM else rc


def record_command(path: str, url: str | None = None, channels: str | None = None) -> list[str]:
    cmd = [str(paths.find_lcm_tool("lcm-logger")), "-f"]
    if url:
        cmd.append(f"--lcm-url={url}")
    if channels:
        cmd.append(f"--channel={channels}")
    return cmd + [path]


def main_record(args) -> int:
    """Runs lcm-logger until Ctrl-C/SIGTERM, forwarding the signal so the log is flushed and
    closed, and the logger never outlives this command."""
    import signal

    from .._schema import resolve_lcm_url

    cmd = record_command(args.output, resolve_lcm_url(args.lcm_url, allow_routed_ttl=args.allow_routed_ttl),
                         args.channels)
    from .launch import child_setup_for_this_process

    print(f"[psvf record] {' '.join(cmd)} (Ctrl-C to stop)", file=sys.stderr)
    # The handlers are in place before the logger starts, so a signal at any moment is forwarded
    # (or stops us before the logger exists); the logger also dies with this process.
    state: dict = {"child": None, "stop": False}

    def forward(signum, frame):
        state["stop"] = True
        child = state["child"]
        if child is not None and child.poll() is None:
            child.send_signal(signal.SIGINT)

    old = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        if state["stop"]:
            return 0
        child = subprocess.Popen(cmd, preexec_fn=child_setup_for_this_process())
        state["child"] = child
        if state["stop"] and child.poll() is None:  # a signal while the logger was starting
            child.send_signal(signal.SIGINT)
        while True:
            try:
                rc = child.wait()
                break
            except KeyboardInterrupt:
                forward(signal.SIGINT, None)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    return 0 if rc in (0, -signal.SIGINT) else rc


def _estop_key_file(args):
    from . import estop

    if getattr(args, "key_file", None):
        return estop.Path(args.key_file).expanduser()
    if getattr(args, "config", None):
        from .launch import LaunchConfig
        cfg = LaunchConfig.load(args.config)
        if cfg.estop_key_file:
            return cfg.estop_key_file
    return estop.default_key_file()


def main_estop(args) -> int:
    """Publishes an e-stop (or, with --reset, the operator's signed release of the latch);
    --init-key creates the operator's key file."""
    import time

    import lcm
    import psvf_lcm

    from . import estop

    try:
        path = _estop_key_file(args)
        if getattr(args, "init_key", False):
            estop.init_key(path)
            print(f"e-stop key written to {path} (mode 600)", file=sys.stderr)
            return 0
        key = estop.read_key(path) if args.reset else None
    except ValueError as e:
        print(f"psvf: error: {e}", file=sys.stderr)
        return 2
    if args.reset:
        m = estop.reset_message(key, reason=args.reason or "")
    else:
        m = psvf_lcm.estop_t()
        m.utime = int(time.time() * 1e6)
        m.engaged = True
        m.reset = False
        m.source = "psvf estop"
        m.reason = args.reason or ""
    from .._schema import resolve_lcm_url

    lc = lcm.LCM(resolve_lcm_url(args.lcm_url, allow_routed_ttl=args.allow_routed_ttl))
    for _ in range(3):  # UDP: say it three times
        lc.publish("PSVF_ESTOP", m.encode())
        time.sleep(0.01)
    print("e-stop released" if args.reset else "e-stop engaged", file=sys.stderr)
    return 0
