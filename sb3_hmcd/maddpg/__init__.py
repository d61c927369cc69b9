from sb3_hmcd.maddpg.maddpg import MADDPG, MADDPGHyperparameters
from sb3_hmcd.maddpg.policies import MADDPGPolicy, MultiAgentDeterministicActor

__all__ = ["MADDPG", "MADDPGHyperparameters", "MADDPGPolicy", "MultiAgentDeterministicActor"]
