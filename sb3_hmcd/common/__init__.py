"""Building blocks shared by the multi-agent algorithms (what one algorithm alone uses lives in its folder)."""

from sb3_hmcd.common.buffers import MultiAgentReplayBuffer, MultiAgentReplayBufferSamples
from sb3_hmcd.common.critics import CentralisedCritic, MultiAgentCritic
from sb3_hmcd.common.layout import AgentLayout, resolve_agent_layout
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.common.policies import MultiAgentActor, MultiAgentPolicy, PerAgentActorMixin
from sb3_hmcd.common.torch_layers import BatchedLinear, create_batched_mlp

__all__ = [
    "AgentLayout",
    "BatchedLinear",
    "CentralisedCritic",
    "MultiAgentActor",
    "MultiAgentCritic",
    "MultiAgentPolicy",
    "MultiAgentReplayBuffer",
    "MultiAgentReplayBufferSamples",
    "MultiAgentSAC",
    "PerAgentActorMixin",
    "create_batched_mlp",
    "resolve_agent_layout",
]
