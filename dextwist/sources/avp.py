"""The live Vision Pro source: the Tracking Streamer app's gRPC stream as :class:`HandFrame` objects.

Protocol (the same as the avp-stream package's, ``dextwist/sources/proto/handtracking.proto``): the app
serves ``handtracking.HandTrackingService`` on port 12345 (plain text, no TLS). The client calls the
server-streaming RPC ``StreamHandUpdates(HandUpdate) returns (stream HandUpdate)`` with one request
that announces it (``Head.m00 = 888``, its IPv4 address in ``Head.m01, m02, m03, m10`` and the
avp-stream library version code in ``Head.m30``, as avp-stream 2.50 does), then receives one
``HandUpdate`` per tracking sample. Messages whose ``Head.m00`` is 777 are avp-stream's latency
benchmark echoes and are skipped. Conversion to frames: :mod:`dextwist.sources.convert`.

Behaviour:

- A background thread holds the stream. Each message is stamped on receipt (``time.perf_counter``, the
  frame's ``timestamp``), converted and queued.
- Connection: ``connect_timeout`` to get a ready channel; on failure, on a broken stream or when no
  message came for ``reconnect_after`` seconds (a half-open connection), the call is dropped and the
  source reconnects with exponential backoff (``backoff_initial`` doubling up to ``backoff_max``;
  reset by the first message of a new stream). Channel keepalive pings detect dead peers too.
- While the stream is lost (no message for ``lost_after`` seconds, or not connected) the source yields
  nothing new: :meth:`get` and :meth:`latest` return None after their timeout and :attr:`lost` is
  True. It never invents or repeats frames; what to do meanwhile (hold the last command) is the
  consumer's decision — ``dextwist teleop`` holds and reports "stream lost".
"""

from __future__ import annotations

import collections
import socket
import threading
import time
from dataclasses import dataclass, field

from dextwist.errors import InputError
from dextwist.human.frame import HandFrame

try:
    import grpc

    from dextwist.sources._proto import handtracking_pb2 as pb
    from dextwist.sources._proto import handtracking_pb2_grpc as pb_grpc
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("the Vision Pro source needs grpcio and protobuf: pip install 'dextwist[avp]'") from e

from dextwist.sources.convert import update_to_frame

DEFAULT_PORT = 12345
#: avp-stream's LIBRARY_VERSION_CODE of the release whose protocol this reproduces (2.50.0).
CLIENT_VERSION_CODE = 25000
DISCOVERY_MARKER = 888.0
BENCHMARK_MARKER = 777.0

_CHANNEL_OPTIONS = [
    ("grpc.keepalive_time_ms", 2000),
    ("grpc.keepalive_timeout_ms", 2000),
    ("grpc.keepalive_permit_without_calls", 1),
    ("grpc.http2.max_pings_without_data", 0),
    ("grpc.max_receive_message_length", 16 * 1024 * 1024),
    ("grpc.initial_reconnect_backoff_ms", 100),
    ("grpc.max_reconnect_backoff_ms", 1000),
]


def local_ip_toward(host: str) -> str:
    """This machine's IPv4 address on the route to ``host`` (127.0.0.1 if unknown)."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect((host, 9))  # no packet is sent for a UDP connect
            return s.getsockname()[0]
    except OSError:
        return "127.0.0.1"


def discovery_request(client_ip: str, version_code: int = CLIENT_VERSION_CODE) -> pb.HandUpdate:
    """The request avp-stream sends to open the stream (its IP and version in the Head matrix)."""
    req = pb.HandUpdate()
    parts = [float(p) for p in client_ip.split(".")] if client_ip.count(".") == 3 else [127.0, 0.0, 0.0, 1.0]
    req.Head.m00 = DISCOVERY_MARKER
    req.Head.m01, req.Head.m02, req.Head.m03, req.Head.m10 = parts
    req.Head.m30 = float(version_code)
    return req


@dataclass
class SourceStats:
    """Counters of an :class:`AVPSource`."""

    received: int = 0  # messages converted to frames
    untracked: int = 0  # of which the hand was not tracked (NaN keypoints)
    skipped: int = 0  # benchmark echoes and other non-tracking messages
    dropped: int = 0  # frames discarded unread (full queue, or older than the one :meth:`latest` took)
    connects: int = 0  # streams opened
    reconnects: int = 0  # streams opened after a loss
    failures: int = 0  # failed connection attempts and broken streams
    lost_events: int = 0  # transitions from streaming to lost
    last_error: str = ""
    events: list[tuple[float, str]] = field(default_factory=list)  # (time, what) of state changes


class AVPSource:
    """Frames of one hand from a Tracking Streamer app (or any server of the same protocol).

    Args:
        host: the Vision Pro's IP address (or ``127.0.0.1`` for a loopback server).
        port: the app's port (12345).
        hand: ``right`` or ``left``.
        layout: ``avp25`` or ``avp27`` (the latter needs an app that streams the forearm joints).
        connect_timeout: seconds to wait for a channel to become ready.
        lost_after: seconds without a message after which the stream counts as lost.
        reconnect_after: seconds without a message after which the call is dropped and reopened.
        backoff_initial, backoff_max: reconnection delays (s), doubling after each failure.
        queue_size: frames kept unread; when full, the oldest is dropped (counted).
        version_code: avp-stream version code announced to the app.
    """

    def __init__(
        self,
        host: str,
        port: int = DEFAULT_PORT,
        *,
        hand: str = "right",
        layout: str = "avp25",
        connect_timeout: float = 2.0,
        lost_after: float = 0.5,
        reconnect_after: float = 2.0,
        backoff_initial: float = 0.1,
        backoff_max: float = 2.0,
        queue_size: int = 100_000,
        version_code: int = CLIENT_VERSION_CODE,
    ) -> None:
        if hand not in ("right", "left"):
            raise InputError(f"hand must be 'right' or 'left', got {hand!r}")
        if layout not in ("avp25", "avp27"):
            raise InputError(f"layout must be avp25 or avp27, got {layout!r}")
        self.host, self.port, self.hand, self.layout = host, int(port), hand, layout
        self.connect_timeout = connect_timeout
        self.lost_after = lost_after
        self.reconnect_after = max(reconnect_after, lost_after)
        self.backoff_initial, self.backoff_max = backoff_initial, backoff_max
        self.version_code = version_code
        self.stats = SourceStats()
        self._queue: collections.deque[HandFrame] = collections.deque()
        self._queue_size = queue_size
        self._cv = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._watchdog: threading.Thread | None = None
        self._call = None
        self._ready = None
        self._streaming = False
        self._was_streaming = False
        self._last_msg = -float("inf")
        self._stream_start = -float("inf")
        self._last_ts = -float("inf")
        self.state = "idle"
        self._silenced = False
        self.on_frame = None  # optional callable(frame), called in the receiving thread for every frame

    @property
    def target(self) -> str:
        return f"{self.host}:{self.port}"

    # ---- lifecycle ---------------------------------------------------------------------------
    def start(self) -> AVPSource:
        """Start receiving in the background (returns self)."""
        if self._thread is not None:
            return self
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="dextwist-avp", daemon=True)
        self._watchdog = threading.Thread(target=self._watch, name="dextwist-avp-watchdog", daemon=True)
        self._thread.start()
        self._watchdog.start()
        return self

    def stop(self) -> None:
        """Stop receiving (pending frames stay readable)."""
        self._stop.set()
        call, ready = self._call, self._ready
        if call is not None:
            call.cancel()
        if ready is not None:
            ready.cancel()
        with self._cv:
            self._cv.notify_all()
        for t in (self._thread, self._watchdog):
            if t is not None:
                t.join(timeout=5.0)
        self._thread = self._watchdog = None
        self._set_state("stopped")

    def __enter__(self) -> AVPSource:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # ---- state -------------------------------------------------------------------------------
    def _set_state(self, state: str) -> None:
        if state != self.state:
            self.state = state
            self.stats.events.append((time.perf_counter(), state))

    @property
    def lost(self) -> bool:
        """True when frames are not arriving: not connected, or no message for ``lost_after`` s."""
        return not (self._streaming and time.perf_counter() - self._last_msg <= self.lost_after)

    @property
    def seconds_since_message(self) -> float:
        return time.perf_counter() - self._last_msg

    # ---- consumer side -----------------------------------------------------------------------
    def get(self, timeout: float | None = None) -> HandFrame | None:
        """The next frame in arrival order; None if none arrives within ``timeout`` s (or stopped)."""
        deadline = None if timeout is None else time.perf_counter() + timeout
        with self._cv:
            while not self._queue:
                if self._stop.is_set():
                    return None
                rest = None if deadline is None else deadline - time.perf_counter()
                if rest is not None and rest <= 0:
                    return None
                self._cv.wait(rest if rest is not None else 0.5)
            return self._queue.popleft()

    def latest(self, timeout: float | None = None) -> HandFrame | None:
        """The newest frame, discarding older unread ones (counted in ``stats.dropped``)."""
        f = self.get(timeout)
        if f is None:
            return None
        with self._cv:
            if self._queue:
                self.stats.dropped += len(self._queue)
                f = self._queue.pop()
                self._queue.clear()
        return f

    def pending(self) -> int:
        with self._cv:
            return len(self._queue)

    # ---- receiving thread --------------------------------------------------------------------
    def _sleep(self, seconds: float) -> bool:
        """Sleep unless stopped; True if stopped."""
        return self._stop.wait(seconds)

    def _run(self) -> None:
        backoff = self.backoff_initial
        client_ip = local_ip_toward(self.host)
        while not self._stop.is_set():
            self._set_state("connecting")
            channel = grpc.insecure_channel(self.target, options=_CHANNEL_OPTIONS)
            ready = self._ready = grpc.channel_ready_future(channel)
            try:
                ready.result(timeout=self.connect_timeout)
            except grpc.FutureCancelledError:  # stop() was called
                channel.close()
                break
            except grpc.FutureTimeoutError:
                channel.close()
                self.stats.failures += 1
                self.stats.last_error = f"no server at {self.target} within {self.connect_timeout:.1f} s"
                self._set_state("lost" if self._was_streaming else "connecting")
                if self._sleep(backoff):
                    break
                backoff = min(2 * backoff, self.backoff_max)
                continue
            stub = pb_grpc.HandTrackingServiceStub(channel)
            try:
                call = stub.StreamHandUpdates(discovery_request(client_ip, self.version_code))
                self._call = call
                self._stream_start = time.perf_counter()
                self.stats.connects += 1
                if self._was_streaming:
                    self.stats.reconnects += 1
                first = True
                for msg in call:
                    t = time.perf_counter()
                    if first:
                        first = False
                        backoff = self.backoff_initial
                        self._streaming = True
                        self._was_streaming = True
                    if self.state != "streaming":
                        self._set_state("streaming")
                    self._last_msg = t
                    self._on_message(msg, t)
                    if self._stop.is_set():
                        break
            except grpc.RpcError as e:
                if not self._stop.is_set():
                    self.stats.failures += 1
                    if not self._silenced:  # (the watchdog has already said why it cancelled)
                        code = e.code() if hasattr(e, "code") else None
                        self.stats.last_error = f"stream broken: {code.name if code else e}"
            finally:
                self._call = None
                self._silenced = False
                channel.close()
            if self._streaming:
                self.stats.lost_events += 1
            self._streaming = False
            if self._stop.is_set():
                break
            self._set_state("lost")
            if self._sleep(backoff):
                break
            backoff = min(2 * backoff, self.backoff_max)

    def _on_message(self, msg, t: float) -> None:
        if msg.HasField("Head") and msg.Head.m00 == BENCHMARK_MARKER:
            self.stats.skipped += 1
            return
        ts = t if t > self._last_ts else self._last_ts + 1e-6
        self._last_ts = ts
        frame = update_to_frame(msg, hand=self.hand, timestamp=ts, layout=self.layout)
        self.stats.received += 1
        if frame.T_wrist_to_world is None:
            self.stats.untracked += 1
        if self.on_frame is not None:
            self.on_frame(frame)
        with self._cv:
            if len(self._queue) >= self._queue_size:
                self._queue.popleft()
                self.stats.dropped += 1
            self._queue.append(frame)
            self._cv.notify()

    def _watch(self) -> None:
        """Drop a stream that has gone silent (half-open connection), so that it is reopened."""
        while not self._stop.wait(0.05):
            call = self._call
            if call is None:
                continue
            now = time.perf_counter()
            since = now - max(self._last_msg, self._stream_start)
            if self._streaming and now - self._last_msg > self.lost_after:
                self._set_state("lost")
            if since > self.reconnect_after:
                self.stats.last_error = f"no message for {since:.1f} s: reconnecting"
                self._silenced = True
                call.cancel()
                self._call = None
