from sb3_hmcd.hmcd.hmcd import HMCD
from sb3_hmcd.hmcd.policies import AttentionCritic, HMCDPolicy

__all__ = ["HMCD", "AttentionCritic", "HMCDPolicy"]
