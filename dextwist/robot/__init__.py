"""Robot hands: role files and the Pinocchio kinematic model."""

from dextwist.robot.description import FingerRole, RobotDescription, load_description
from dextwist.robot.model import RobotHand

__all__ = ["FingerRole", "RobotDescription", "RobotHand", "load_description"]
