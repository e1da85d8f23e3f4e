"""psvf view without a browser: sources (log replay, live silence and rates), drawing into a viser server,
the robots' visual geometry against their kinematics, in-process streaming, and the command line."""
from __future__ import annotations

import io

import numpy as np
import psvf_lcm
import pytest
from scipy.spatial.transform import Rotation

from psvf import robots
from psvf.cli import main
from psvf.view import LogSource, StreamSource, View, draw, sources
from psvf.view.browser import free_port
from psvf.view.geometry import RobotGeometry, read_visuals
from psvf.view.stream import LogSink, TrialStream


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def _pose(utime, p, q=(0, 0, 0, 1)):
    m = psvf_lcm.pose_t()
    m.utime, m.seq, m.position, m.orientation = utime, 0, list(p), list(q)
    return m


@pytest.fixture
def small_log(tmp_path):
    """WAM_PALM at 10 Hz for 2 s (x = t), then 1 s of silence, then one last message at 3 s."""
    path = tmp_path / "small.lcm"
    t0 = 1_700_000_000_000_000
    with LogSink(path) as log:
        for k in range(21):
            log("WAM_PALM", _pose(t0 + k * 100_000, (k * 0.1, 0, 0)))
        log("TARGET_POSE", _pose(t0 + 500_000, (1, 2, 3)))
        log("WAM_PALM", _pose(t0 + 3_000_000, (9, 0, 0)))
    return path


def test_log_source_seek_rates_and_silence(small_log):
    clock = Clock()
    src = LogSource(small_log, clock=clock)
    assert src.duration == pytest.approx(3.0)
    assert src.channels == ["TARGET_POSE", "WAM_PALM"]
    src.set_playing(False)
    src.seek(1.25)
    f = src.frame()
    assert f.messages["WAM_PALM"].position[0] == pytest.approx(1.2)      # last message at or before 1.25 s
    assert list(f.messages["TARGET_POSE"].position) == [1, 2, 3]
    assert f.rates["WAM_PALM"] == pytest.approx(10.0)                     # 0.3 .. 1.2 s
    assert not f.stale
    src.seek(0.2)
    assert "TARGET_POSE" not in src.frame().messages                      # not logged yet
    src.seek(2.7)
    f = src.frame()
    assert f.silence == pytest.approx(0.7) and f.stale                    # silent since 2.0 s
    src.seek(-5)
    assert src.position() == 0.0
    src.seek(99)
    assert src.position() == pytest.approx(3.0)


def test_log_source_plays_at_speed_and_loops(small_log):
    clock = Clock()
    src = LogSource(small_log, speed=2.0, clock=clock)
    clock.t += 0.5
    assert src.position() == pytest.approx(1.0)
    src.set_speed(0.5)
    clock.t += 1.0
    assert src.position() == pytest.approx(1.5)
    src.set_playing(False)
    clock.t += 10
    assert src.position() == pytest.approx(1.5)
    src.set_playing(True)
    clock.t += 10                 # past the end: stops there
    assert src.position() == pytest.approx(3.0) and not src.playing
    looped = LogSource(small_log, loop=True, clock=clock)
    clock.t += 3.5
    assert looped.position() == pytest.approx(0.5) and looped.playing


def test_log_source_errors(tmp_path, small_log):
    with pytest.raises(ValueError, match="no such file"):
        LogSource(tmp_path / "missing.lcm")
    with pytest.raises(ValueError, match="speed must be > 0"):
        LogSource(small_log, speed=0)
    (tmp_path / "junk.lcm").write_bytes(b"not a log at all")
    with pytest.raises(ValueError, match="junk.lcm"):
        LogSource(tmp_path / "junk.lcm")


def test_stream_source_silence_after_half_a_second_and_rates():
    clock = Clock()
    src = StreamSource(clock=clock)
    assert src.frame().stale                                  # nothing yet
    for k in range(10):
        src.publish_raw("WAM_PALM", _pose(k, (k, 0, 0)).encode())
        clock.t += 0.05
    f = src.frame()
    assert f.messages["WAM_PALM"].position[0] == 9            # decoded when drawn
    assert f.rates["WAM_PALM"] == pytest.approx(10.0)
    clock.t += 0.4
    assert not src.frame().stale                              # 0.45 s of silence
    clock.t += 0.1
    assert src.frame().stale and sources.SILENCE_S == 0.5     # 0.55 s
    clock.t += 1.0
    assert src.frame().rates["WAM_PALM"] == 0.0
    src.publish_raw("JUNK", b"\x00" * 20)                     # not a psvf message: counted, not drawn
    f = src.frame()
    assert not f.stale and "JUNK" not in f.messages and f.rates["JUNK"] == 1.0


def test_visuals_follow_the_kinematics():
    """Each WAM link's capsule chain ends at the next joint's origin, for any joint positions (the
    generator's visuals against KDL's FK); the DENSO's cylinder has the target's dimensions."""
    geom = RobotGeometry("wam")
    rng = np.random.default_rng(3)
    moving = geom.frames[1:8]
    for _ in range(5):
        q = rng.uniform(geom.model.q_min, geom.model.q_max)
        poses = geom.link_poses(q)
        for a, b in zip(moving[1:-1], moving[2:]):
            cyl = [v for v in geom.visuals[a] if v.kind == "cylinder"]
            if not cyl:
                continue
            v = cyl[-1]
            end = v.position + Rotation.from_quat(v.quat).apply([0, 0, v.size[1] / 2])
            world_end = poses[a][:3, :3] @ end + poses[a][:3, 3]
            np.testing.assert_allclose(world_end, poses[b][:3, 3], atol=1e-9)
    upper = [v for v in geom.visuals["shoulder_pitch_link"] if v.kind == "cylinder"]
    assert upper and upper[0].size[1] == pytest.approx(0.55)       # libbarrett d3
    assert all(geom.visuals[f] for f in geom.frames[:8])             # every link up to the wrist has a shape
    target = read_visuals(robots.urdf_path("denso"))["target"]
    assert [(v.kind, v.size) for v in target] == [("cylinder", (0.03, 0.2))]


def test_positioner_base_is_recovered_from_the_bus():
    geom = RobotGeometry("denso")
    base_p, base_q = np.array([0.85, 0.1, 0.3]), Rotation.from_rotvec([0, 0, 3.0]).as_quat()
    q = robots.DENSO_READY + 0.1
    T = robots.pose_from_pq(base_p, base_q) @ geom.model.fk(q)
    js = psvf_lcm.joint_state_t()
    js.num_joints, js.position = 6, q.tolist()
    p, quat = draw.positioner_base(geom, js, _pose(0, T[:3, 3], robots.pq_from_pose(T)[1]), None)
    np.testing.assert_allclose(p, base_p, atol=1e-9)
    assert (Rotation.from_quat(quat).inv() * Rotation.from_quat(base_q)).magnitude() < 1e-9
    assert draw.positioner_base(geom, js, None, "default") == "default"


def test_trial_panel_text():
    ev = psvf_lcm.trial_event_t()
    ev.utime, ev.trial_id, ev.event, ev.c_tau, ev.duration = 1_000_000, 7, ev.START, [0.3] * 6, 6.0
    text = draw.trial_markdown(ev, None, None, 3_500_000, None)
    assert "**trial** 7" in text and "**c_τ** 0.30" in text and "**time left** 3.5 s" in text
    ev.event, ev.success, ev.duration = ev.END, True, 4.2
    assert "**success** after 4.2 s" in draw.trial_markdown(ev, None, None, 9_000_000, None)
    ev.event, ev.duration = ev.START, 0.0
    assert "**time** 2.5 s" in draw.trial_markdown(ev, None, None, 3_500_000, None)


def test_the_view_draws_every_message_into_its_scene():
    """Decoded messages in, viser scene nodes and panels out (server side; the browser tests look at
    what a page receives)."""
    stream = StreamSource()
    view = View(stream, port=free_port(), log=None)
    try:
        sent = []
        s = TrialStream(lambda ch, m: (sent.append(ch), view.publish(ch, m)), speed=0.0)

        class Pipe:                       # the attributes TrialStream reads from a pipeline
            time, position, quat = 0.1, np.array([0.5, 0.0, 0.4]), np.array([0, 0, 0, 1.0])
            joint_positions, joint_velocities = robots.WAM_READY, np.zeros(7)
            phi, v = np.array([0.1, 0, 0, 0, 0, 0]), np.array([0.05, 0.02, 0, 0, 0, 0])
            delta_star = np.array([[0.1, 0.0], [0.0, 0.1], [0, 0], [0, 0], [0, 0], [0, 0]])

        goals = [(np.array([[0.6, 0, 0.4], [0.6, 0.05, 0.4]]), np.tile([0, 0, 0, 1.0], (2, 1))),
                 (np.array([[0.6, 0.2, 0.4]]), np.array([[0, 0, 0, 1.0]]))]
        s.begin_trial(3, [[0.6, 0, 0.4]], [[0, 0, 0, 1]], 0.4, timeout=6.0, goals=goals, law="psvf_goal")
        s.positioner(robots.DENSO_READY, [0.6, 0.0, 0.4], [0, 0, 0, 1])
        s.tick(Pipe())

        class Law:
            name, alpha, c_tau, goal = "psvf_goal", -1.0, 0.4, 1

            class posterior:
                probs = np.array([0.2, 0.8])

        s.intent(Law())
        view.step()
        for node in ("/wam/palm", "/wam/upper_arm_link/v1", "/denso/target/v0", "/palm", "/targets/points",
                     "/targets/orientations", "/targets/goals", "/fixture/delta_star", "/commands/phi", "/commands/v"):
            assert node in view.canvas.nodes, node
        assert view.canvas.nodes["/fixture/delta_star"].points.shape == (2, 2, 3)
        np.testing.assert_allclose(view.canvas.nodes["/commands/v"].points[0, 1] - Pipe.position,
                                   Pipe.v[:3] * draw.TWIST_ARROW_S, atol=1e-6)
        np.testing.assert_allclose(view.canvas.nodes["/palm"].position, Pipe.position, atol=1e-6)
        T = robots.load("wam").fk(robots.WAM_READY, frame="palm")
        np.testing.assert_allclose(view.canvas.nodes["/wam/palm"].position, T[:3, 3], atol=1e-6)
        bars = view.intent_panel["bars"]
        assert [b.value for b in bars] == [20.0, 80.0]
        assert "psvf_goal" in view.intent_panel["law"].content and "goal 1 (80%)" in view.intent_panel["law"].content
        assert "**trial** 3" in view.trial_panel.content
        assert not view.canvas.stale and not view.banner.visible
        assert {"PSVF_TARGET_SET", "PSVF_TRIAL", "WAM_STATE", "WAM_PALM", "PSVF_TWIST", "PSVF_FIXTURE",
                "DENSO_STATE", "TARGET_POSE", "PSVF_INTENT"} <= set(sent)
    finally:
        view.stop()


def test_streamed_trials_match_the_session_samples(tmp_path):
    """experiment run's observer: one START/END per trial and a palm pose per sample of the session."""
    from psvf.experiment.config import load_config
    from psvf.experiment.runner import run_session
    from psvf.view.stream import ExperimentStream
    cfg = load_config(None, {"session.subjects": 1, "session.trials_per_subject": 2})
    got = []
    sess = run_session(cfg, str(tmp_path / "s"), workers=1, progress=False,
                       observer=ExperimentStream(lambda ch, m: got.append((ch, m)), speed=0.0))
    events = [m for ch, m in got if ch == "PSVF_TRIAL"]
    assert [(e.trial_id, e.event) for e in events] == [(1001, 1), (1001, 2), (1002, 1), (1002, 2)]
    rows = sorted(sess.all_rows(), key=lambda r: r["trial"])
    assert [bool(e.success) for e in events[1::2]] == [bool(r["success"]) for r in rows]
    smp = sess.load_samples(1, 1)
    palm = [m for ch, m in got if ch == "WAM_PALM"][: len(smp["position"])]
    np.testing.assert_allclose([p.position for p in palm], smp["position"], atol=1e-12)
    assert events[0].duration == pytest.approx(rows[0]["timeout"])         # START carries the timeout


def test_cli_errors(capsys, tmp_path):
    assert main(["view", "--speed", "2"]) == 2
    assert "psvf: error: --speed and --loop need --log" in capsys.readouterr().err
    assert main(["view", "--log", str(tmp_path / "nope.lcm")]) == 2
    assert "psvf: error: log: no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["view", "--port", "70000"])
    assert e.value.code == 2
    with pytest.raises(SystemExit):
        main(["view", "--log", "a.lcm", "--lcm-url", "udpm://239.255.76.67:7667?ttl=0"])
    assert main(["experiment", "run", "--view", "--backend", "lcm", "--out", str(tmp_path / "x")]) == 2
    assert "--view streams the in-process backend" in capsys.readouterr().err


def test_public_host_warns():
    buf = io.StringIO()
    View(StreamSource(), host="0.0.0.0", port=free_port(), log=buf).stop()
    assert "anyone who can reach this machine" in buf.getvalue()
    buf = io.StringIO()
    View(StreamSource(), port=free_port(), log=buf).stop()
    assert buf.getvalue() == ""
