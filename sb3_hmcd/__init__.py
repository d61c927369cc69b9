"""HMCD and baselines as Stable-Baselines3 algorithms."""

from sb3_hmcd.common.buffers import MultiAgentReplayBuffer
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.hmcd import HMCD
from sb3_hmcd.maddpg import MADDPG
from sb3_hmcd.masac import MASAC
from sb3_hmcd.random_agent import RandomAgent
from sb3_hmcd.sal import SAL

__version__ = "0.1.0"

__all__ = ["HMCD", "MADDPG", "MASAC", "SAL", "MultiAgentReplayBuffer", "MultiAgentSAC", "RandomAgent", "__version__"]
