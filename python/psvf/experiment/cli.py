"""``psvf experiment run | score | report`` (see psvf.cli)."""
from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def register(subparsers) -> None:
    """Adds ``experiment`` and its subcommands to the ``psvf`` parser."""
    from .._resources import config_names

    p = subparsers.add_parser("experiment", help="the grasping experiment: run a session, score it, report it",
                              description="The human-subject grasping experiment of the paper (section III-A), "
                                          "with simulated subjects: run a session, rescore it, write its report.")
    sub = p.add_subparsers(dest="experiment_command", metavar="SUBCOMMAND")

    r = sub.add_parser("run", help="run (or resume) a session of simulated subjects",
                       description="Runs (or, with --resume, continues) a session: every subject's trials, "
                                   "written trial by trial into the session directory.")
    r.add_argument("--subjects", type=_positive_int, default=None, help="number of subjects (default: config, 9)")
    r.add_argument("--trials", type=_positive_int, default=None, help="trials per subject (default: config, 80)")
    r.add_argument("--backend", choices=["inproc", "lcm"], default="inproc",
                   help="inproc: in-process pipeline on a simulated clock (default); lcm: the running distributed system")
    r.add_argument("--out", type=Path, default=None, help="session directory (default: sessions/<UTC time>)")
    r.add_argument("--resume", action="store_true", help="continue the interrupted session in --out")
    r.add_argument("--config", default=None, metavar="NAME|PATH",
                   help="a shipped experiment config (" + (", ".join(config_names("experiment")) or "none") +
                        ") or a TOML file, merged over configs/experiment/default.toml")
    r.add_argument("--lcm-url", default=None, metavar="URL",
                   help="--backend lcm: LCM provider URL (default: the config's [lcm] url, else $LCM_DEFAULT_URL, "
                        "else udpm://239.255.76.67:7667?ttl=0)")
    r.add_argument("--allow-routed-ttl", action="store_true",
                   help="allow a udpm URL with ttl above 1 (bus traffic that crosses routers)")
    r.add_argument("--mode", choices=["gamepad", "bmi"], default=None, help="protocol mode (default: config)")
    r.add_argument("--seed", type=int, default=None, help="session seed (default: config)")
    r.add_argument("--plant", choices=["wam", "kinematic"], default=None,
                   help="inproc plant (default: the simulated WAM when built, else the kinematic palm)")
    r.add_argument("--workers", type=_positive_int, default=None, help="processes (default: CPUs)")
    r.add_argument("--grasp-check", choices=["none", "physics"], default=None,
                   help="physics: close the Barrett Hand in MuJoCo at each trial's end pose and record held "
                        "(default: config [grasp_check] method, none)")
    r.add_argument("--report", action="store_true", help="write the report when the session completes")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)

    s = sub.add_parser("score", help="recompute the scores of a session from its samples and print the statistics",
                       description="Recomputes every trial's translational and rotational deviation from its "
                                   "recorded samples, rewrites trials.csv and prints the statistics by "
                                   "assistance level.")
    s.add_argument("dir", type=Path, metavar="DIR", help="session directory")
    s.set_defaults(func=_score)

    rep = sub.add_parser("report", help="write figures and report.md of a session",
                         description="Writes the session's figures (error by assistance level, a replayed "
                                     "trial, c_tau over trials) and report.md beside the paper's results.")
    rep.add_argument("dir", type=Path, metavar="DIR", help="session directory")
    rep.add_argument("--quiet", action="store_true", help="no progress bar")
    rep.set_defaults(func=_report)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _config(args):
    from psvf.experiment.config import load_config
    from psvf.experiment.session import Session, SessionError
    over = {}
    if args.subjects is not None:
        over["session.subjects"] = args.subjects
    if args.trials is not None:
        over["session.trials_per_subject"] = args.trials
    if args.mode is not None:
        over["session.mode"] = args.mode
    if args.seed is not None:
        over["session.seed"] = args.seed
    if getattr(args, "grasp_check", None) is not None:
        over["grasp_check.method"] = args.grasp_check
    if args.resume:
        # the session's own configuration, with what this command line gives on top: the runner
        # refuses to resume when that differs from the manifest, naming the field
        if args.out is None:
            raise SessionError("--resume needs --out DIR")
        sess = Session(args.out)
        if not sess.exists():
            sess.resume()            # refuses: names the missing directory or manifest
        if args.config is not None:
            return load_config(args.config, over)
        cfg = copy.deepcopy(sess.manifest()["config"])
        for key, value in over.items():
            section, name = key.split(".")
            cfg.setdefault(section, {})[name] = value
        return cfg
    return load_config(args.config, over)


def _run(args) -> int:
    cfg = _config(args)
    out = args.out or Path("sessions") / time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    t0 = time.perf_counter()
    if args.backend != "lcm" and (args.lcm_url or args.allow_routed_ttl):
        raise ValueError("--lcm-url/--allow-routed-ttl: only with --backend lcm (the inproc backend uses no bus)")
    if args.backend == "lcm":
        try:
            import psvf_lcm  # noqa: F401
            from psvf.runtime import launch  # noqa: F401
        except ImportError as e:
            raise SystemExit(f"--backend lcm needs the distributed runtime (psvf_lcm, psvf.runtime.launch) built: {e}")
        from psvf import _schema
        from psvf.experiment import lcm_backend
        url = _schema.resolve_lcm_url(args.lcm_url, cfg.get("lcm", {}).get("url"),
                                      allow_routed_ttl=args.allow_routed_ttl or cfg.get("lcm", {}).get("allow_routed_ttl", False),
                                      config_source="experiment config: lcm.url")
        lcm_backend.run_session(cfg, str(out), resume=args.resume, progress=not args.quiet, url=url,
                                allow_routed_ttl=True)  # url: checked above
    else:
        from psvf.experiment.runner import run_session
        run_session(cfg, str(out), plant=args.plant, resume=args.resume, workers=args.workers,
                    progress=not args.quiet)
    dt = time.perf_counter() - t0
    from psvf.experiment.session import Session
    sess = Session(out)
    rows = sess.all_rows()
    print(f"session {out}: {len(rows)} trials, success {sum(r['success'] for r in rows) / max(1, len(rows)):.0%}, "
          f"{dt:.1f} s")
    if args.report:
        from psvf.experiment.report import write_report
        print(f"report: {write_report(out)}")
    return 0


def _verified(path: Path):
    """The session in ``path``, verified and repaired (repairs said on stderr), or SessionError."""
    from psvf.experiment.session import Session, SessionError
    sess = Session(path)
    if not sess.path.is_dir():
        raise SessionError(f"{path}: no such session directory")
    sess.verify(repair=True).say()
    return sess


def _score(args) -> int:
    import numpy as np
    from psvf import scoring, stats
    sess = _verified(args.dir)
    rows = sess.all_rows()
    from tqdm import tqdm
    for r in tqdm(rows, desc="scoring", unit="trial"):
        smp = sess.load_samples(int(r["subject"]), int(r["trial"]))
        start = np.array([r["start_x"], r["start_y"], r["start_z"]])
        target = np.array([r["target_x"], r["target_y"], r["target_z"]])
        qs = np.array([r["start_qx"], r["start_qy"], r["start_qz"], r["start_qw"]])
        qt = np.array([r["target_qx"], r["target_qy"], r["target_qz"], r["target_qw"]])
        r["trans_dev"] = scoring.translational_deviation(smp["position"], start, target)
        r["rot_dev"] = scoring.rotational_deviation(smp["quat"], qs, qt)
    sess.write_trials(rows)
    summ = stats.summary(rows, sess.manifest()["config"]["stats"])
    print(f"{len(rows)} trials rescored into {sess.path / 'trials.csv'}")
    print(f"{'level':8s} {'success':>8s} {'trans [cm]':>11s} {'rot [deg]':>10s}")
    for lv in summ["levels"]:
        print(f"{lv:8s} {summ['success'][lv]:8.0%} {summ['trans_dev']['mean'][lv] * 100:11.2f} "
              f"{np.degrees(summ['rot_dev']['mean'][lv]):10.2f}")
    print(f"significant improvement over none (p < {summ['alpha']}, {summ['test']}):")
    for m in ("trans_dev", "rot_dev"):
        print(f"  {m}: " + ", ".join(f"{lv} {summ[m]['significant'][lv]}/{summ[m]['tested'][lv]}"
                                    for lv in reversed(summ["levels"][1:])))
    return 0


def _report(args) -> int:
    from psvf.experiment.report import write_report
    _verified(args.dir)
    print(write_report(args.dir, progress=not args.quiet))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(0)
