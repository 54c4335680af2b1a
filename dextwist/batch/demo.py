"""Generated recordings for the batch tests and the throughput benchmark."""

from __future__ import annotations

from dextwist.recording import Recording


def demo_recording(seed: int = 0, n_grips: int = 4, rate: float = 30.0, layout: str = "avp25") -> Recording:
    """A generated tripod-twist recording (:func:`dextwist.synth.make_twist_recording`; about
    40 + 70 × ``n_grips`` frames at 30 Hz), deterministic in ``seed``."""
    from dextwist.synth import make_twist_recording

    return make_twist_recording(seed, n_grips=n_grips, rate=rate, layout=layout)
