"""Seeing what the retargeter does, in Meshcat (the ``viz`` extra: ``pip install 'dextwist[viz]'``).

- :class:`HandScene` — the robot hand from its URDF's visual primitives, the human skeleton (scaled
  and placed as the vector retargeting sees it, beside the robot), both tripods with their tool frames,
  the screw axes as arrows, the object, and the turning angles as text (docs/viewer.md);
- :class:`FrameBuilder` — the drawn state (:class:`VizFrame`) of a live step or a stored result;
- :class:`LiveViewer`, :class:`BackgroundViewer`, :func:`play_realtime` — the live viewer;
- :func:`export_html`, :func:`animation_html` — one standalone HTML file that plays offline.
"""

from dextwist.viz.export import OfflineWindow, animation_html, export_html, offline_visualizer
from dextwist.viz.live import BackgroundViewer, LiveViewer, play_realtime
from dextwist.viz.scene import BACKGROUND, COLORS, HandScene, VizFrame
from dextwist.viz.states import FrameBuilder, virtual_object

__all__ = [
    "BACKGROUND",
    "COLORS",
    "BackgroundViewer",
    "FrameBuilder",
    "HandScene",
    "LiveViewer",
    "OfflineWindow",
    "VizFrame",
    "animation_html",
    "export_html",
    "offline_visualizer",
    "play_realtime",
    "virtual_object",
]
