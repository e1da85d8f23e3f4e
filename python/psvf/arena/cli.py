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
    for k in ("subjects", "trials", "seeds", "batch", "workers"):
        v = getattr(args, k)
        if v is not None and v < 1:
            raise ValueError(f"--{k} must be >= 1, got {v}")
    if args.resume and args.out is None:
        raise ValueError("--resume needs --out DIR")
    sweep = _sweep_args(args)
    if args.resume and ArenaSession(args.out).exists() and args.config is None:
        # resume with the session's own config; options given now must agree with it
        cfg = ArenaSession(args.out).manifest()["config"]
        from psvf.arena.config import validate
        for k, v in sweep.items():
            if v is not None:
                cfg["sweep"][k] = v
        validate(cfg)
    else:
        cfg = load_config(args.config, sweep)
    out = args.out or Path("sessions") / time.strftime("arena-%Y%m%dT%H%M%SZ", time.gmtime())
    ex = make_executor(args.executor, args.workers, args.address)
    t0 = time.perf_counter()
    try:
        sess = run_sweep(cfg, out, ex, resume=args.resume, progress=not args.quiet)
    finally:
        ex.close()
    rows = sess.rows()
    n = max(1, len(rows))
    print(f"arena session {out}: {len(rows)} trials, success {sum(r['success'] for r in rows) / n:.0%}, "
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
