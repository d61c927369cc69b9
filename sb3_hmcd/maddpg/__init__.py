from sb3_hmcd.maddpg.maddpg import MADDPG
from sb3_hmcd.maddpg.policies import MADDPGPolicy, MultiAgentDeterministicActor

__all__ = ["MADDPG", "MADDPGPolicy", "MultiAgentDeterministicActor"]
