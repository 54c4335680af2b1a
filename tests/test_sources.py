"""The Vision Pro source: protocol, conversion, loopback streaming, reconnection, teleop loop."""

from __future__ import annotations

import hashlib
import time

import numpy as np
import pytest

pytest.importorskip("grpc", reason="the avp extra (grpcio) is not installed")
pytest.importorskip("google.protobuf", reason="the avp extra (protobuf) is not installed")

from dextwist.human.layouts import get_layout
from dextwist.pipeline.retargeter import Retargeter
from dextwist.recording import Recording, load_recording
from dextwist.sources._proto import handtracking_pb2 as pb
from dextwist.sources.avp import AVPSource, discovery_request
from dextwist.sources.convert import YUP2ZUP, fill_hand, fill_matrix, hand_to_frame, update_to_frame
from dextwist.sources.loopback import LoopbackServer, mano21_to_avp25, recording_to_messages
from dextwist.sources.teleop import FrameRecorder, run_teleop

# sha256 of the serialized FileDescriptorProto of avp-stream 2.51's avp_stream/grpc_msg/handtracking_pb2.py
AVP_STREAM_DESCRIPTOR_SHA256 = "a490527663adc798ae23a7b2b9eb59ead9ec0bf4af372123b4658bfc37924b29"


def _recording(n_grips: int = 1, rate: float = 60.0) -> Recording:
    """A short twist recording (avp25, world frame, with wrist poses)."""
    try:
        from dextwist.synth import make_twist_recording
    except ImportError:  # the generator is optional for these tests
        make_twist_recording = None
    if make_twist_recording is not None:
        return make_twist_recording(3, n_grips=n_grips, rate=rate)
    from dextwist.synth.skeleton import HandSkeleton, default_pose

    sk = HandSkeleton()
    T = 90
    q = np.repeat(default_pose().reshape(1, 20), T, axis=0)
    q[:, 1::4] += np.linspace(0, 0.6, T)[:, None]
    kp = sk.keypoints(q)
    wrist = np.repeat(np.eye(4)[None], T, axis=0)
    wrist[:, :3, 3] = [0.3, 0.0, 1.1]
    return Recording(
        keypoints=kp + wrist[:, None, :3, 3],
        layout="avp25",
        timestamps=np.arange(T) / rate,
        hand="right",
        wrist=wrist,
    )


@pytest.fixture(scope="module")
def rec() -> Recording:
    return _recording()


# ---- protocol ------------------------------------------------------------------------------------


def test_descriptor_is_avp_streams_byte_for_byte():
    d = pb.DESCRIPTOR
    assert d.name == "handtracking.proto" and d.package == "handtracking"
    assert hashlib.sha256(d.serialized_pb).hexdigest() == AVP_STREAM_DESCRIPTOR_SHA256
    svc = d.services_by_name["HandTrackingService"]
    m = svc.methods_by_name["StreamHandUpdates"]
    assert m.input_type.full_name == m.output_type.full_name == "handtracking.HandUpdate"
    assert m.server_streaming and not m.client_streaming
    hu = pb.HandUpdate.DESCRIPTOR.fields_by_name
    assert [(hu[n].number, hu[n].message_type.name) for n in ("left_hand", "right_hand", "Head")] == [
        (1, "Hand"),
        (2, "Hand"),
        (3, "Matrix4x4"),
    ]
    names = [f.name for f in pb.Matrix4x4.DESCRIPTOR.fields]
    assert names == [f"m{r}{c}" for r in range(4) for c in range(4)]
    sk = pb.Skeleton()
    sk.jointMatrices.add()
    sk.jointMatrices.add()
    assert len(sk.jointMatrices) == 2  # repeated


def test_discovery_request_like_avp_stream():
    req = discovery_request("192.168.1.23")
    assert req.Head.m00 == 888.0
    assert (req.Head.m01, req.Head.m02, req.Head.m03, req.Head.m10) == (192.0, 168.0, 1.0, 23.0)
    assert req.Head.m30 == 25000.0


# ---- conversion ----------------------------------------------------------------------------------


def _hand_msg(W_yup: np.ndarray, local: np.ndarray) -> pb.Hand:
    h = pb.Hand()
    fill_matrix(h.wristMatrix, W_yup)
    for p in local:
        m = h.skeleton.jointMatrices.add()
        fill_matrix(m, np.block([[np.eye(3), p[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    return h


def test_yup_to_zup_and_joint_order():
    # the app's y-up world: the wrist 1.2 m up (y), 0.3 m in front (−z), turned 90° about y
    c, s = 0.0, 1.0
    W = np.array([[c, 0, s, 0.1], [0, 1, 0, 1.2], [-s, 0, c, -0.3], [0, 0, 0, 1.0]])
    local = np.zeros((25, 3))
    local[9] = [0.05, 0.0, 0.0]  # indexTip, 5 cm along the wrist's x
    local[4] = [0.0, 0.02, 0.0]  # thumbTip
    f = hand_to_frame(_hand_msg(W, local), hand="right", timestamp=1.0)
    assert f.layout.name == "avp25" and f.frame == "world"
    assert f.layout.names[9] == "indexTip" and f.layout.names[4] == "thumbTip"
    # z-up = YUP2ZUP @ y-up: (x, y, z) → (x, −z, y)
    np.testing.assert_allclose(YUP2ZUP[:3, :3] @ [1.0, 2.0, 3.0], [1.0, -3.0, 2.0])
    np.testing.assert_allclose(f.keypoints[0], [0.1, 0.3, 1.2], atol=1e-7)  # wrist: 1.2 m up in z-up
    np.testing.assert_allclose(f.keypoints[9], (YUP2ZUP @ W @ [0.05, 0, 0, 1])[:3], atol=1e-7)
    np.testing.assert_allclose(f.keypoints[9], [0.1, 0.35, 1.2], atol=1e-7)  # wrist x = −z_yup = +y_zup
    np.testing.assert_allclose(f.T_wrist_to_world, YUP2ZUP @ W, atol=1e-7)


def test_roundtrip_of_a_recording_frame(rec):
    t = len(rec) // 2
    h = pb.Hand()
    fill_hand(h, rec.keypoints[t], rec.wrist[t])
    f = hand_to_frame(h, hand=rec.hand, timestamp=0.0)
    np.testing.assert_allclose(f.keypoints, rec.keypoints[t], atol=1e-6)  # float32 on the wire
    assert len(h.skeleton.jointMatrices) == 25


def test_untracked_hand_gives_nan_frame_and_the_retargeter_holds(rec):
    msg = pb.HandUpdate()
    f = update_to_frame(msg, hand="right", timestamp=0.0)  # no right hand at all
    assert np.all(np.isnan(f.keypoints)) and f.T_wrist_to_world is None
    h = msg.right_hand
    fill_matrix(h.wristMatrix, np.zeros((4, 4)))  # zero pose (not a rotation)
    for _ in range(25):
        h.skeleton.jointMatrices.add()
    assert np.all(np.isnan(update_to_frame(msg, timestamp=0.0).keypoints))
    rt = Retargeter.from_config("allegro_right")
    q0 = rt.step(rec[0]).q
    r = rt.step(f)
    assert r.held and np.array_equal(r.q, q0)


def test_avp27_and_extra_entries(rec):
    kp27 = np.vstack([rec.keypoints[0], rec.keypoints[0][:2] - [0.0, 0.0, 0.05]])
    h = pb.Hand()
    fill_hand(h, np.vstack([kp27, kp27[:3]]), rec.wrist[0])  # 30 entries: newer apps append data
    f25 = hand_to_frame(h, timestamp=0.0)
    f27 = hand_to_frame(h, timestamp=0.0, layout="avp27")
    np.testing.assert_allclose(f25.keypoints, rec.keypoints[0], atol=1e-6)
    np.testing.assert_allclose(f27.keypoints, kp27, atol=1e-6)
    short = pb.Hand()
    fill_hand(short, rec.keypoints[0], rec.wrist[0])
    assert np.all(np.isnan(hand_to_frame(short, timestamp=0.0, layout="avp27").keypoints))


def test_mano21_recordings_can_be_streamed():
    kp = np.random.default_rng(0).normal(size=(2, 21, 3))
    out = mano21_to_avp25(kp)
    L25, L21 = get_layout("avp25"), get_layout("mano21")
    for r in ("thumb", "index", "middle", "ring", "little"):
        np.testing.assert_array_equal(out[:, L25.tips[r]], kp[:, L21.tips[r]])
    np.testing.assert_array_equal(out[:, L25.index_knuckle], kp[:, L21.index_knuckle])
    rec = Recording(keypoints=kp, layout="mano21", timestamps=[0.0, 0.1], hand="right")
    f = update_to_frame(recording_to_messages(rec)[1], timestamp=0.0)
    np.testing.assert_allclose(f.keypoints, out[1], atol=1e-5)


# ---- streaming -----------------------------------------------------------------------------------


def _collect(src: AVPSource, n: int, timeout: float) -> list:
    out = []
    deadline = time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        f = src.get(timeout=0.2)
        if f is not None:
            out.append(f)
    return out


def _index_of(frame, rec) -> int:
    d = np.abs(rec.keypoints - frame.keypoints[None]).max(axis=(1, 2))
    k = int(np.argmin(d))
    assert d[k] < 1e-5
    return k


def test_every_frame_in_order_survives_a_server_restart_and_matches_offline(rec):
    n = len(rec)
    server = LoopbackServer(rec, rate=300.0).start()
    port = server.port
    src = AVPSource("127.0.0.1", port, lost_after=0.15, backoff_initial=0.05, backoff_max=0.2).start()
    rt_live = Retargeter.from_config("allegro_right")
    live_q = []
    try:
        first = _collect(src, n // 3, timeout=10.0)
        assert len(first) == n // 3
        server.stop()  # the app goes away mid-stream
        t0 = time.monotonic()
        while not src.lost and time.monotonic() - t0 < 2.0:
            time.sleep(0.01)
        assert src.lost
        got = first + _collect(src, n, timeout=0.5)  # frames that were in flight, if any
        assert src.get(timeout=0.2) is None
        # the app comes back on the same port; replay resumes where the client stopped receiving
        server2 = LoopbackServer(rec, rate=300.0, port=port, start_index=len(got)).start()
        try:
            got += _collect(src, n - len(got), timeout=10.0)
        finally:
            server2.stop()
        for f in got:
            live_q.append(rt_live.step(f).q)
    finally:
        src.stop()
        server.stop()
    assert [_index_of(f, rec) for f in got] == list(range(n))  # every frame, in order, once
    ts = np.array([f.timestamp for f in got])
    assert np.all(np.diff(ts) > 0)
    assert src.stats.reconnects >= 1 and src.stats.lost_events >= 1 and src.stats.received == n
    states = [e for _, e in src.stats.events]
    assert "streaming" in states[states.index("lost") :]  # lost, then streaming again
    # retargeting the received frames live and offline gives the same commands
    rt_off = Retargeter.from_config("allegro_right")
    off_q = [rt_off.step(f).q for f in got]
    np.testing.assert_allclose(np.array(live_q), np.array(off_q), atol=1e-9, rtol=0)
    # and the received frames are the recording's to float32 precision
    np.testing.assert_allclose(np.array([f.keypoints for f in got]), rec.keypoints, atol=1e-6)


def test_no_server_times_out_with_backoff():
    import socket

    with socket.socket() as s:  # a free port with nobody listening
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    src = AVPSource("127.0.0.1", port, connect_timeout=0.2, backoff_initial=0.05, backoff_max=0.4).start()
    try:
        t0 = time.monotonic()
        assert src.get(timeout=0.3) is None
        assert 0.25 <= time.monotonic() - t0 < 1.0
        time.sleep(1.0)
        assert src.lost and src.stats.connects == 0 and src.stats.failures >= 2
        assert "no server" in src.stats.last_error
    finally:
        src.stop()
    assert src.state == "stopped"


def test_silent_stream_is_lost_then_reopened(rec):
    # a server that sends one frame per stream and then stays silent (a half-open connection)
    server = LoopbackServer(rec, rate=0.1).start()
    src = AVPSource(
        "127.0.0.1", server.port, lost_after=0.1, reconnect_after=0.3, backoff_initial=0.05
    ).start()
    try:
        assert src.get(timeout=3.0) is not None
        time.sleep(0.2)
        assert src.lost  # no message for lost_after: lost, although the call is still open
        got = _collect(src, 2, timeout=3.0)  # the watchdog reopened the call: the next frames come
        assert len(got) == 2
    finally:
        src.stop()
        server.stop()
    assert src.stats.connects >= 3 and "no message" in src.stats.last_error


def test_teleop_loop_on_loopback_and_recording(rec, tmp_path):
    server = LoopbackServer(rec, rate=120.0).start()
    src = AVPSource("127.0.0.1", server.port, lost_after=0.2)
    recorder = FrameRecorder()
    src.on_frame = recorder
    src.start()
    rt = Retargeter.from_config("allegro_right")
    msgs = []
    try:
        rep = run_teleop(
            src,
            rt,
            every=True,
            duration=20.0,
            log=msgs.append,
            status_every=0.5,
            should_stop=lambda: (
                server.done.is_set() and src.pending() == 0 and src.seconds_since_message > 0.3
            ),
        )
    finally:
        src.stop()
        server.stop()
    assert rep.frames == len(rec) == rep.received and rep.dropped == 0
    assert np.isfinite(rep.latency_median_ms) and rep.latency_p95_ms >= rep.latency_median_ms > 0
    assert rep.rate_hz > 0 and "stream lost: holding the last command" in rep.messages
    out = recorder.recording()
    assert len(out) == len(rec) and out.layout.name == "avp25" and out.wrist is not None
    np.testing.assert_allclose(out.keypoints, rec.keypoints, atol=1e-6)
    from dextwist.recording import save_recording

    loaded = load_recording(save_recording(tmp_path / "r.npz", out))
    assert len(loaded) == len(rec)


def test_teleop_cli_loopback(rec, tmp_path):
    from dextwist.cli.main import main
    from dextwist.recording import save_recording

    src = save_recording(tmp_path / "in.npz", rec)
    code = main(
        [
            "teleop",
            "--loopback",
            str(src),
            "--rate",
            "120",
            "--every",
            "--quiet",
            "--record",
            str(tmp_path / "out.npz"),
            "--json",
            str(tmp_path / "rep.json"),
        ]
    )
    assert code == 0
    import json

    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["frames"] == len(rec) and rep["latency_p95_ms"] > 0
    assert len(load_recording(tmp_path / "out.npz")) == len(rec)
