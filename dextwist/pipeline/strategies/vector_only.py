"""The null strategy (``mode = "vector"``): the vector stage's pose is the command, in a grip and
outside one; the arm follows the operator. Grips are still latched and measured (θ_r, axis
deviation), so vector retargeting is evaluated on the same terms as DexTwist."""

from __future__ import annotations

import numpy as np

from dextwist.pipeline.strategies.base import ArmTurn, EpisodeEnd, JointCommand, LatchedGrip, StrategyFrame


class VectorOnlyStrategy:
    """Nothing turns the grip but the operator's hand shape."""

    name = "vector"

    def reset(self) -> None:
        pass

    def latch_pose(self, f: StrategyFrame) -> np.ndarray:
        return f.q_vector

    def begin(self, f: StrategyFrame, grip: LatchedGrip) -> None:
        pass

    def during(self, f: StrategyFrame, grip: LatchedGrip) -> JointCommand:
        return JointCommand(f.q_vector)

    def turn(self, f: StrategyFrame, grip: LatchedGrip, theta_fingers: float) -> ArmTurn:
        return ArmTurn(0.0, f.T_live)

    def end(self, f: StrategyFrame, episode: EpisodeEnd) -> None:
        pass

    def between(self, f: StrategyFrame) -> tuple[np.ndarray, np.ndarray]:
        return f.q_vector, f.T_live

    def arm_command(self, T_live: np.ndarray) -> np.ndarray:
        return T_live
