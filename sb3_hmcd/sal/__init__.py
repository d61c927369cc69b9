from sb3_hmcd.sal.policies import LocalCritic, SALPolicy
from sb3_hmcd.sal.sal import SAL, SALHyperparameters

__all__ = ["SAL", "LocalCritic", "SALHyperparameters", "SALPolicy"]
