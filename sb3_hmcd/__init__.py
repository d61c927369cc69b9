"""HMCD and baselines as Stable-Baselines3 algorithms.

:data:`ALGORITHMS` is the one registry of the package's algorithms (``--algo`` name -> class); rl_zoo3
registration (:mod:`sb3_hmcd.zoo`), the experiments and the benchmarks read it.
"""

from importlib import metadata

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_hmcd.common.buffers import MultiAgentReplayBuffer
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.hmcd import HMCD
from sb3_hmcd.maddpg import MADDPG
from sb3_hmcd.masac import MASAC
from sb3_hmcd.random_agent import RandomAgent
from sb3_hmcd.sal import SAL

try:
    __version__ = metadata.version("sb3-hmcd")
except metadata.PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"

#: Algorithm name (rl_zoo3's ``--algo``, lower case) -> class.
ALGORITHMS: dict[str, type[BaseAlgorithm]] = {
    "hmcd": HMCD,
    "masac": MASAC,
    "maddpg": MADDPG,
    "sal": SAL,
    "random": RandomAgent,
}

__all__ = [
    "ALGORITHMS",
    "HMCD",
    "MADDPG",
    "MASAC",
    "SAL",
    "MultiAgentReplayBuffer",
    "MultiAgentSAC",
    "RandomAgent",
    "__version__",
]
