"""Live hand sources: the Apple Vision Pro stream (Tracking Streamer app, avp-stream's gRPC protocol).

- :class:`AVPSource` — frames of one hand from the app (or any server of the protocol), with timeouts,
  reconnection with backoff and a defined lost-stream behaviour (docs/teleop.md);
- :class:`LoopbackServer` — a local server of the same protocol replaying a recording;
- :mod:`dextwist.sources.convert` — messages ↔ :class:`~dextwist.human.frame.HandFrame` (numpy only).

The gRPC parts need the ``avp`` extra (``pip install 'dextwist[avp]'``: grpcio and protobuf); they are
imported on first use, so ``import dextwist.sources`` works without it.
"""

from __future__ import annotations

from typing import Any

_LAZY = {
    "AVPSource": "dextwist.sources.avp",
    "SourceStats": "dextwist.sources.avp",
    "DEFAULT_PORT": "dextwist.sources.avp",
    "LoopbackServer": "dextwist.sources.loopback",
    "recording_to_messages": "dextwist.sources.loopback",
    "mano21_to_avp25": "dextwist.sources.loopback",
}

__all__ = [
    "DEFAULT_PORT",
    "AVPSource",
    "LoopbackServer",
    "SourceStats",
    "mano21_to_avp25",
    "recording_to_messages",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'dextwist.sources' has no attribute {name!r}")
