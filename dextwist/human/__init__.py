"""Human hand input: layouts, frames of keypoints, and the palm and operator frames."""

from dextwist.human.frame import HandFrame
from dextwist.human.layouts import FINGERS, LAYOUTS, Layout, get_layout
from dextwist.human.palm import operator_frame, palm_frame, palm_length

__all__ = [
    "FINGERS",
    "LAYOUTS",
    "HandFrame",
    "Layout",
    "get_layout",
    "operator_frame",
    "palm_frame",
    "palm_length",
]
