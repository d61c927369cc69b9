from sb3_hmcd.maddpg.maddpg import MADDPG

__all__ = ["MADDPG"]
