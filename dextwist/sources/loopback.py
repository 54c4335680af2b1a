"""A loopback server of the Vision Pro protocol that replays a recording (tests, benchmarks, demos).

:class:`LoopbackServer` serves the same ``handtracking.HandTrackingService`` as the Tracking Streamer
app, on a local address, streaming a recording's frames at a chosen rate, as the app would stream live
tracking: each frame becomes a ``HandUpdate`` with the wrist pose in the y-up world frame and one joint
matrix per keypoint relative to the wrist (:func:`dextwist.sources.convert.fill_hand`).

Replay is a cursor shared by the server's streams: a client that reconnects continues where the last
stream stopped (frames in flight when a stream breaks may be lost, as with the app). At the end of the
recording the stream closes (``loop=False``) or starts over (``loop=True``).
"""

from __future__ import annotations

import threading
import time
from concurrent import futures

import numpy as np

from dextwist.errors import InputError
from dextwist.human.palm import palm_frame
from dextwist.recording import Recording

try:
    import grpc

    from dextwist.sources._proto import handtracking_pb2 as pb
    from dextwist.sources._proto import handtracking_pb2_grpc as pb_grpc
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("the loopback server needs grpcio and protobuf: pip install 'dextwist[avp]'") from e

from dextwist.sources.convert import YUP2ZUP, fill_hand, fill_matrix

_METACARPAL_FRACTION = 0.3  # mano21 → avp25: metacarpal point at this fraction from wrist to knuckle


def mano21_to_avp25(kp: np.ndarray) -> np.ndarray:
    """(…, 25, 3) avp25 keypoints from (…, 21, 3) mano21 ones: the thumb's four points map to the AVP
    thumb joints, each finger's MCP, PIP, DIP, tip to Knuckle … Tip, and the missing Metacarpal points
    are placed on the wrist–knuckle line (only drawn; the pipeline does not use them)."""
    kp = np.asarray(kp, float)
    out = np.empty((*kp.shape[:-2], 25, 3))
    out[..., 0:5, :] = kp[..., 0:5, :]
    for f in range(4):
        m = 5 + 4 * f
        a = 5 + 5 * f
        out[..., a, :] = kp[..., 0, :] + _METACARPAL_FRACTION * (kp[..., m, :] - kp[..., 0, :])
        out[..., a + 1 : a + 5, :] = kp[..., m : m + 4, :]
    return out


def recording_to_messages(rec: Recording) -> list:
    """One ``HandUpdate`` per frame of ``rec`` (layouts avp25/avp27, or mano21 mapped to avp25).

    The wrist pose comes from the recording's ``wrist`` when present; otherwise a pose at the wrist
    keypoint with the palm frame's axes is used (any rigid frame at the wrist gives the same
    keypoints). Frames whose keypoints are not all finite are sent as an untracked hand (no skeleton).
    """
    kp = np.asarray(rec.keypoints, float)
    if rec.frame == "wrist":
        if rec.wrist is None:
            raise InputError("a wrist-frame recording needs its wrist poses to be streamed")
        kp = np.einsum("tij,tkj->tki", rec.wrist[:, :3, :3], kp) + rec.wrist[:, None, :3, 3]
    layout = rec.layout
    if layout.name == "mano21":
        kp = mano21_to_avp25(kp)
        from dextwist.human.layouts import get_layout

        layout = get_layout("avp25")
    elif layout.name not in ("avp25", "avp27"):
        raise InputError(f"cannot stream layout {layout.name!r}")
    head = np.eye(4)
    msgs = []
    for t in range(len(kp)):
        msg = pb.HandUpdate()
        fill_matrix(msg.Head, head)
        hand = msg.right_hand if rec.hand == "right" else msg.left_hand
        ok = bool(np.all(np.isfinite(kp[t])))
        W = None
        if ok and rec.wrist is not None and np.all(np.isfinite(rec.wrist[t])):
            W = rec.wrist[t]
        elif ok:
            try:
                W = palm_frame(kp[t], layout, rec.hand)
            except InputError:
                W = None
        if W is not None:
            fill_hand(hand, kp[t], W)
        else:
            fill_matrix(hand.wristMatrix, np.zeros((4, 4)))  # untracked: zero pose, no joints
        msgs.append(msg)
    return msgs


class _Servicer(pb_grpc.HandTrackingServiceServicer):
    def __init__(self, server: LoopbackServer) -> None:
        self.s = server

    def StreamHandUpdates(self, request, context):
        s = self.s
        s.requests.append(request)
        s.streams += 1
        t_start = time.perf_counter()
        k = 0
        while not s._stopping.is_set() and context.is_active():
            with s._lock:
                i = s.cursor
                if i >= len(s.messages):
                    if not s.loop:
                        s.done.set()
                        return
                    i = s.cursor = 0
                s.cursor = i + 1
            due = t_start + k / s.rate
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            k += 1
            s.sent += 1
            yield s.messages[i]


class LoopbackServer:
    """Replays a recording over the Vision Pro protocol on ``host:port`` (port 0: an ephemeral one).

    Args:
        recording: what to stream.
        rate: messages per second (default: the recording's own rate).
        host, port: where to listen (the app's port is 12345).
        start_index: first frame streamed.
        loop: start over at the end instead of closing the stream.
    """

    def __init__(
        self,
        recording: Recording,
        *,
        rate: float | None = None,
        host: str = "127.0.0.1",
        port: int = 0,
        start_index: int = 0,
        loop: bool = False,
    ) -> None:
        self.recording = recording
        self.messages = recording_to_messages(recording)
        self.rate = float(rate) if rate else recording.rate
        if not self.rate > 0:
            raise InputError(f"rate must be positive, got {rate}")
        self.host = host
        self.port = int(port)
        self.cursor = int(start_index)
        self.loop = loop
        self.sent = 0
        self.streams = 0
        self.requests: list = []
        self.done = threading.Event()
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._server = None

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    def start(self) -> LoopbackServer:
        """Start serving (returns self; :attr:`port` then holds the bound port)."""
        self._stopping.clear()
        server = grpc.server(futures.ThreadPoolExecutor(max_workers=4), options=[("grpc.so_reuseport", 0)])
        pb_grpc.add_HandTrackingServiceServicer_to_server(_Servicer(self), server)
        port = server.add_insecure_port(f"{self.host}:{self.port}")
        if port == 0:
            raise OSError(f"cannot listen on {self.host}:{self.port}")
        self.port = port
        server.start()
        self._server = server
        return self

    def stop(self, grace: float | None = 0.0) -> None:
        """Stop serving; open streams are cut (the client sees the stream break)."""
        self._stopping.set()
        if self._server is not None:
            self._server.stop(grace).wait()
            self._server = None

    def __enter__(self) -> LoopbackServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def __len__(self) -> int:
        return len(self.messages)


__all__ = ["YUP2ZUP", "LoopbackServer", "mano21_to_avp25", "recording_to_messages"]
