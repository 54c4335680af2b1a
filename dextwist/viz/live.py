"""The live Meshcat viewer: a meshcat server, the scene drawn per frame, real-time playback.

:class:`LiveViewer` starts meshcat's server (or connects to one by its ZMQ URL), prints the page's URL
and draws :class:`~dextwist.viz.scene.VizFrame` states. :class:`BackgroundViewer` does the drawing
from a thread at a bounded rate, always the newest state, so a control loop never waits for the viewer.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable

from dextwist.viz.geometry import mg  # noqa: F401  (raises the install hint without meshcat)
from dextwist.viz.scene import HandScene, VizFrame, live_sink


class PipelinedWindow:
    """Sends meshcat commands without waiting for each reply.

    meshcat-python's window waits for the server's reply to every command (a ZMQ REQ socket), which
    costs about half a millisecond per command; a frame of the hand is a few dozen commands. This window
    sends on a DEALER socket to the same server (the REP socket answers each request in order) and
    collects the replies in :meth:`flush`, which the viewer calls once per frame.
    """

    def __init__(self, window, max_outstanding: int = 400) -> None:
        import zmq

        self.inner = window
        self.zmq_url = window.zmq_url
        self.web_url = window.web_url
        self.server_proc = getattr(window, "server_proc", None)
        self._sock = window.context.socket(zmq.DEALER)
        self._sock.setsockopt(zmq.LINGER, 0)
        self._sock.connect(window.zmq_url)
        self._outstanding = 0
        self._max = max_outstanding

    def send(self, command) -> None:
        import umsgpack

        data = command.lower()
        self._sock.send_multipart(
            [b"", data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        )
        self._outstanding += 1
        if self._outstanding >= self._max:
            self.flush()

    def flush(self, timeout: float = 5.0) -> None:
        """Wait for the replies of every command sent so far."""
        import zmq

        while self._outstanding:
            if not self._sock.poll(int(timeout * 1000), zmq.POLLIN):
                raise TimeoutError("the meshcat server did not answer")
            self._sock.recv_multipart()
            self._outstanding -= 1

    def wait(self):
        self.flush()
        return self.inner.wait()

    def get_scene(self) -> str:
        self.flush()
        return self.inner.get_scene()

    def close(self) -> None:
        self._sock.close(0)


class LiveViewer:
    """A meshcat viewer showing one :class:`HandScene`.

    Args:
        scene: what to draw.
        zmq_url: an existing meshcat server (``tcp://127.0.0.1:6000``); None starts one.
        text_rate: largest rate (Hz) of text updates (each one re-sends the text objects).
        quiet: do not print the URL.
    """

    def __init__(
        self, scene: HandScene, zmq_url: str | None = None, *, text_rate: float = 8.0, quiet: bool = False
    ) -> None:
        import contextlib
        import io

        import meshcat

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):  # meshcat prints its own banner; we print the URL once
            vis = meshcat.Visualizer(zmq_url=zmq_url)
        self.url: str = vis.url()
        self.window = PipelinedWindow(vis.window)
        self.vis = meshcat.Visualizer(window=self.window)
        if not quiet:
            print(f"meshcat viewer: {self.url}", flush=True)
        self.scene = scene
        scene.setup(self.vis, live=True)
        self.window.flush()
        self._sink = live_sink(self.vis, merged=True)
        self._text_dt = 1.0 / text_rate if text_rate > 0 else float("inf")
        self._text_at = -float("inf")
        self._text: list[str] | None = None
        self._lock = threading.Lock()

    def show(self, f: VizFrame, *, text: bool = True) -> None:
        """Draw one state."""
        with self._lock:
            self.scene.draw(self._sink, f)
            if text:
                lines = f.text_lines()
                now = time.monotonic()
                if lines != self._text and now - self._text_at >= self._text_dt:
                    self.scene.set_text(self.vis, lines)
                    self._text, self._text_at = lines, now
            self.window.flush()

    def wait_for_browser(self) -> None:
        """Block until a browser has opened the page."""
        self.window.wait()

    def close(self) -> None:
        """Stop the meshcat server if this viewer started it."""
        self.window.close()
        proc = self.window.server_proc
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def play_realtime(
    viewer: LiveViewer,
    frames: Iterable[VizFrame],
    *,
    speed: float = 1.0,
    should_stop: Callable[[], bool] | None = None,
) -> int:
    """Show ``frames`` at their own timestamps (× ``speed``); a frame whose time has already passed by
    more than one frame interval is skipped for drawing (the iterator is still consumed, so frames
    computed on the fly — a retargeter stepping a recording — all get computed). Returns the number of
    frames drawn."""
    start = None
    t_first = 0.0
    drawn = 0
    last_t = None
    for f in frames:
        if should_stop is not None and should_stop():
            break
        now = time.perf_counter()
        if start is None:
            start, t_first = now, f.t
        due = start + (f.t - t_first) / speed
        dt = (f.t - last_t) / speed if last_t is not None else 0.0
        last_t = f.t
        if due > now:
            time.sleep(due - now)
        elif now - due > max(dt, 1e-3):
            continue
        viewer.show(f)
        drawn += 1
    return drawn


class BackgroundViewer:
    """Draws the newest submitted state from a thread, at most ``rate`` times a second.

    :meth:`submit` takes a :class:`VizFrame` or a callable returning one (built in the viewer's thread,
    so the caller pays nothing for it); states submitted faster than they are drawn are skipped.
    """

    def __init__(self, viewer: LiveViewer, rate: float = 30.0) -> None:
        self.viewer = viewer
        self.period = 1.0 / rate
        self._state: VizFrame | None = None
        self._cv = threading.Condition()
        self._stop = False
        self.drawn = 0
        self.errors = 0
        self._thread = threading.Thread(target=self._run, name="dextwist-viewer", daemon=True)
        self._thread.start()

    def submit(self, f: VizFrame | Callable[[], VizFrame]) -> None:
        with self._cv:
            self._state = f
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while self._state is None and not self._stop:
                    self._cv.wait(0.5)
                if self._stop:
                    return
                f, self._state = self._state, None
            t0 = time.perf_counter()
            try:
                self.viewer.show(f() if callable(f) else f)
                self.drawn += 1
            except Exception:  # a closed browser or server must not stop the control loop
                self.errors += 1
            rest = self.period - (time.perf_counter() - t0)
            if rest > 0:
                time.sleep(rest)

    def close(self) -> None:
        with self._cv:
            self._stop = True
            self._cv.notify()
        self._thread.join(timeout=2.0)
