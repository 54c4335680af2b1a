"""Keypoint layouts of tracked human hands: names, and the indices the pipeline needs.

A layout is looked up by name with :func:`get_layout`. Every layout gives the wrist, the knuckles that
define the palm frame (§3.2 of the design) and the fingertips of the five fingers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from dextwist.errors import LayoutError

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")


@dataclass(frozen=True)
class Layout:
    """A named keypoint order.

    Attributes:
        name: the layout's name (``avp25``, ``avp27``, ``mano21``).
        names: one name per keypoint, in order.
        wrist: index of the wrist keypoint (origin of the palm frame).
        index_knuckle, middle_knuckle, little_knuckle: indices used for the palm and operator frames.
        tips: fingertip index for each finger of :data:`FINGERS`.
        chains: for each finger, the keypoint indices from the wrist outward (for drawing bones).
    """

    name: str
    names: tuple[str, ...]
    wrist: int
    index_knuckle: int
    middle_knuckle: int
    little_knuckle: int
    tips: dict[str, int]
    chains: dict[str, tuple[int, ...]] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of keypoints."""
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of a keypoint by its name; raises :class:`LayoutError` for an unknown name."""
        try:
            return self.names.index(name)
        except ValueError:
            raise LayoutError(f"layout {self.name!r} has no keypoint {name!r}") from None

    def bones(self) -> list[tuple[int, int]]:
        """Parent-child keypoint pairs, for drawing the skeleton."""
        out: list[tuple[int, int]] = []
        for chain in self.chains.values():
            out.extend(zip(chain[:-1], chain[1:]))
        return out


_AVP_FINGER_JOINTS = ("Metacarpal", "Knuckle", "IntermediateBase", "IntermediateTip", "Tip")
_AVP25_NAMES: tuple[str, ...] = (
    "wrist",
    "thumbKnuckle",
    "thumbIntermediateBase",
    "thumbIntermediateTip",
    "thumbTip",
    *(f"{f}{j}" for f in ("index", "middle", "ring", "little") for j in _AVP_FINGER_JOINTS),
)


def _avp(name: str, names: tuple[str, ...]) -> Layout:
    chains = {"thumb": (0, 1, 2, 3, 4)}
    for k, f in enumerate(("index", "middle", "ring", "little")):
        base = 5 + 5 * k
        chains[f] = (0, *range(base, base + 5))
    if len(names) > 25:
        chains["forearm"] = (26, 25, 0)
    return Layout(
        name=name,
        names=names,
        wrist=0,
        index_knuckle=6,
        middle_knuckle=11,
        little_knuckle=21,
        tips={"thumb": 4, "index": 9, "middle": 14, "ring": 19, "little": 24},
        chains=chains,
    )


_MANO_NAMES: tuple[str, ...] = (
    "wrist",
    "thumb_cmc",
    "thumb_mcp",
    "thumb_ip",
    "thumb_tip",
    *(f"{f}_{j}" for f in ("index", "middle", "ring", "little") for j in ("mcp", "pip", "dip", "tip")),
)

LAYOUTS: dict[str, Layout] = {
    "avp25": _avp("avp25", _AVP25_NAMES),
    "avp27": _avp("avp27", (*_AVP25_NAMES, "forearmWrist", "forearmArm")),
    "mano21": Layout(
        name="mano21",
        names=_MANO_NAMES,
        wrist=0,
        index_knuckle=5,
        middle_knuckle=9,
        little_knuckle=17,
        tips={"thumb": 4, "index": 8, "middle": 12, "ring": 16, "little": 20},
        chains={
            "thumb": (0, 1, 2, 3, 4),
            "index": (0, 5, 6, 7, 8),
            "middle": (0, 9, 10, 11, 12),
            "ring": (0, 13, 14, 15, 16),
            "little": (0, 17, 18, 19, 20),
        },
    ),
}


def get_layout(name: str | Layout) -> Layout:
    """The layout called ``name`` (a :class:`Layout` passes through); unknown names raise LayoutError."""
    if isinstance(name, Layout):
        return name
    try:
        return LAYOUTS[str(name)]
    except KeyError:
        raise LayoutError(f"unknown keypoint layout {name!r}; known layouts: {sorted(LAYOUTS)}") from None
