"""Grip strategies: who turns a latched grip (:class:`~dextwist.pipeline.strategies.base.GripStrategy`).

- ``fingers`` (:mod:`.fingers`): the twist refinement turns the tripod joints, the arm the rest;
- ``ratchet`` (:mod:`.ratchet`): the fingers hold, the arm turns the grip, the hand re-grasps;
- ``key`` (:mod:`.key_grip`): a face pinch on a key's bow, the arm turns it within the lock's range;
- ``bolt`` (:mod:`.bolt_grip`): the ratchet, its grip following a bolt's head along the axis;
- ``vector`` (:mod:`.vector_only`, ``mode = "vector"``): the null strategy.

:func:`make_strategy` builds the one a config names; a new strategy is a module with a class that
implements the protocol and an entry in :data:`BUILDERS`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from dextwist.pipeline.strategies.base import (
    ArmTurn,
    EpisodeEnd,
    GripStrategy,
    JointCommand,
    LatchedGrip,
    StrategyFrame,
)


def _fingers(rt: Any) -> GripStrategy:
    from dextwist.pipeline.strategies.fingers import FingersStrategy

    return FingersStrategy(
        rt.hand, rt.tripod_idx, rt.config.twist, rt.twist, rt.vector, rt.levers, rt.T_mount_palm
    )


def _ratchet_args(rt: Any) -> tuple:
    """The arguments of :class:`~.ratchet.RatchetStrategy` (and of the strategies built on it)."""
    cfg = rt.config
    return (rt.hand, rt.tripod_idx, cfg.twist.grip, cfg.twist.ratchet, cfg.vector.pinch.t_ramp)


def _ratchet(rt: Any) -> GripStrategy:
    from dextwist.pipeline.strategies.ratchet import RatchetStrategy

    return RatchetStrategy(*_ratchet_args(rt), rt.T_mount_palm, rt.levers)


def _key(rt: Any) -> GripStrategy:
    from dextwist.pipeline.strategies.key_grip import KeyStrategy

    cfg = rt.config
    return KeyStrategy(
        rt.hand, rt.tripod_idx, cfg.twist.grip, cfg.twist.key, cfg.vector.pinch.t_ramp, rt.T_mount_palm
    )


def _bolt(rt: Any) -> GripStrategy:
    from dextwist.pipeline.strategies.bolt_grip import BoltStrategy

    return BoltStrategy(*_ratchet_args(rt), rt.T_mount_palm, rt.levers, bolt=rt.config.twist.bolt)


def _vector(rt: Any) -> GripStrategy:
    from dextwist.pipeline.strategies.vector_only import VectorOnlyStrategy

    return VectorOnlyStrategy()


# strategy name → builder from the retargeter's parts (hand, tripod_idx, config, twist and vector
# stages, levers, T_mount_palm)
BUILDERS: dict[str, Callable[[Any], GripStrategy]] = {
    "fingers": _fingers,
    "ratchet": _ratchet,
    "key": _key,
    "bolt": _bolt,
    "vector": _vector,
}


def make_strategy(name: str, rt: Any) -> GripStrategy:
    """The strategy ``name`` built from the parts of retargeter ``rt``."""
    return BUILDERS[name](rt)


__all__ = [
    "BUILDERS",
    "ArmTurn",
    "EpisodeEnd",
    "GripStrategy",
    "JointCommand",
    "LatchedGrip",
    "StrategyFrame",
    "make_strategy",
]
