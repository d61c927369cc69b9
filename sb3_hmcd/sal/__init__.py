from sb3_hmcd.sal.policies import LocalCritic, SALPolicy
from sb3_hmcd.sal.sal import SAL

__all__ = ["SAL", "LocalCritic", "SALPolicy"]
