from sb3_hmcd.hmcd.hmcd import HMCD, HMCDHyperparameters
from sb3_hmcd.hmcd.policies import AttentionCritic, HMCDPolicy
from sb3_hmcd.hmcd.velocity import VelocityGuidance, blend_velocity

__all__ = ["HMCD", "AttentionCritic", "HMCDHyperparameters", "HMCDPolicy", "VelocityGuidance", "blend_velocity"]
