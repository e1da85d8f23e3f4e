"""``psvf arena run | report`` (see psvf.cli and docs/arena.md)."""
from __future__ import annotations

import argparse
import functools
import sys
import time
from pathlib import Path


def _csv(s: str) -> list[str]:
    return [x.strip() for x in s.split(",") if x.strip()]


def register(subparsers) -> None:
    """Adds ``arena`` and its subcommands to the ``psvf`` parser."""
    p = subparsers.add_parser("arena", help="every assistance law on the same simulated users and scenes")
    sub = p.add_subparsers(dest="arena_command", metavar="SUBCOMMAND")
    r = sub.add_parser("run", help="run (or resume) a sweep into a session directory")
    r.add_argument("--scenes", type=_csv, default=None, help="comma-separated scene names (default: all three)")
    r.add_argument("--laws", default=None, help="'all' or comma-separated law names (default: all)")
    r.add_argument("--users", type=_csv, default=None, help="comma-separated user kinds: gamepad, bmi, bmi_noise "
                                                          "(default: gamepad,bmi)")
    r.add_argument("--subjects", type=int, default=None, help="subjects per user kind (default 9)")
    r.add_argument("--trials", type=int, default=None, help="trials per (scene, user, subject, seed) (default: config)")
    r.add_argument("--seeds", type=int, default=None, help="seeds (default 1)")
    r.add_argument("--seed", type=int, default=None, help="first seed (default 2013)")
    r.add_argument("--plant", choices=["wam", "palm"], default=None, help="the simulated WAM or the kinematic palm")
    r.add_argument("--batch", type=int, default=None, help="trials per task (default: config)")
    r.add_argument("--executor", choices=["local", "ray"], default="local", help="local process pool or Ray")
    r.add_argument("--address", default=None, help="Ray cluster address (auto, ray://head:10001, ...)")
    r.add_argument("--workers", type=int, default=None, help="local processes / local Ray CPUs (default: all CPUs)")
    r.add_argument("--config", type=Path, default=None, help="TOML file merged over configs/arena/default.toml")
    r.add_argument("--out", type=Path, default=None, help="session directory (default: sessions/arena-<UTC time>)")
    r.add_argument("--resume", action="store_true", help="continue the session in --out")
    r.add_argument("--report", action="store_true", help="write the report when the sweep completes")
    r.add_argument("--grasp-check", choices=["none", "physics"], default=None,
                   help="physics: close the Barrett Hand in MuJoCo at the pose where each trial ended and record "
                        "held (default: config [grasp_check] method, none)")
    r.add_argument("--view", action="store_true",
                   help="stream the trial being run to a browser view (psvf view); runs in-process with one worker")
    r.add_argument("--view-port", type=int, default=8080, help="port of the --view (default 8080, next free if busy)")
    r.add_argument("--view-speed", type=float, default=1.0,
                   help="--view: run at this multiple of real time (default 1; 0: as fast as it runs)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)
    rep = sub.add_parser("report", help="write report.md and the figures of a session")
    rep.add_argument("dir", type=Path, help="the session directory (as given to run --out)")
    rep.set_defaults(func=_report)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _user_errors(fn):
    """Bad arguments, configs or sessions: one line ``psvf: error: ...``, exit status 2."""
    @functools.wraps(fn)
    def wrapped(args):
        try:
            return fn(args)
        except (ValueError, FileNotFoundError) as e:   # SessionError is a ValueError
            if getattr(args, "debug", False):
                raise
            print(f"psvf: error: {e}", file=sys.stderr)
            return 2
    return wrapped


def _sweep_args(args) -> dict:
    laws = None
    if args.laws is not None:
        laws = None if args.laws.strip() == "all" else _csv(args.laws)
        if laws is None:
            from psvf.arena.config import law_names
            laws = law_names()
    return {"scenes": args.scenes, "laws": laws, "users": args.users, "subjects": args.subjects,
            "trials": args.trials, "seeds": args.seeds, "seed": args.seed, "plant": args.plant, "batch": args.batch}


@_user_errors
def _run(args) -> int:
    from psvf.arena.config import load_config
    from psvf.arena.executors import make_executor
    from psvf.arena.session import ArenaSession
    from psvf.arena.sweep import run_sweep
    from psvf.arena.trial import run_batch
    for k in ("subjects", "trials", "seeds", "batch", "workers"):
        v = getattr(args, k)
        if v is not None and v < 1:
            raise ValueError(f"--{k} must be >= 1, got {v}")
    if args.resume and args.out is None:
        raise ValueError("--resume needs --out DIR")
    if args.view:
        if args.executor != "local":
            raise ValueError("--view streams in-process trials: it cannot be used with --executor ray")
        if args.workers not in (None, 1):
            raise ValueError(f"--view runs in-process with one worker, got --workers {args.workers}")
        if not args.view_speed >= 0:
            raise ValueError(f"--view-speed must be >= 0, got {args.view_speed}")
    sweep = _sweep_args(args)
    if args.resume and ArenaSession(args.out).exists() and args.config is None:
        # resume with the session's own config; options given now must agree with it
        cfg = ArenaSession(args.out).manifest()["config"]
        from psvf.arena.config import validate
        for k, v in sweep.items():
            if v is not None:
                cfg["sweep"][k] = v
        if args.grasp_check is not None and args.grasp_check != cfg.get("grasp_check", {}).get("method", "none"):
            raise ValueError(f"--grasp-check {args.grasp_check}: the session in {args.out} was run with "
                             f"grasp_check.method = {cfg.get('grasp_check', {}).get('method', 'none')!r}")
        validate(cfg)
    else:
        cfg = load_config(args.config, sweep)
        if args.grasp_check is not None:
            cfg.setdefault("grasp_check", {})["method"] = args.grasp_check
    out = args.out or Path("sessions") / time.strftime("arena-%Y%m%dT%H%M%SZ", time.gmtime())
    ex = make_executor(args.executor, 1 if args.view else args.workers, args.address)
    view, task = None, run_batch
    if args.view:
        from psvf.arena.view import ArenaStream
        from psvf.view import stream_view
        view = stream_view(port=args.view_port)
        print(f"psvf arena: streaming to the view at http://127.0.0.1:{view.port}", flush=True)
        task = functools.partial(run_batch, observer=ArenaStream(view.publish, speed=args.view_speed))
    t0 = time.perf_counter()
    try:
        sess = run_sweep(cfg, out, ex, resume=args.resume, progress=not args.quiet, task=task)
    finally:
        ex.close()
        if view is not None:
            view.stop()
    rows = sess.rows()
    n = max(1, len(rows))
    held = [r["held"] for r in rows if r["held"] == r["held"]]    # NaN: not checked
    hold = f", held {sum(held) / len(held):.0%} of {len(held)} checked" if held else ""
    print(f"arena session {out}: {len(rows)} trials, success {sum(r['success'] for r in rows) / n:.0%}{hold}, "
          f"{time.perf_counter() - t0:.1f} s")
    if args.report:
        from psvf.arena.report import write_report
        print(f"report: {write_report(out)}")
    return 0


@_user_errors
def _report(args) -> int:
    from psvf.arena.report import write_report
    from psvf.arena.session import ArenaSession
    if not ArenaSession(args.dir).exists():
        raise ValueError(f"{args.dir}: no arena session (manifest.json missing)")
    print(write_report(args.dir))
    return 0
