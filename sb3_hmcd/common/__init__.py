"""Building blocks shared by the multi-agent algorithms."""

from sb3_hmcd.common.buffers import MultiAgentReplayBuffer, MultiAgentReplayBufferSamples
from sb3_hmcd.common.critics import AttentionCritic, CentralisedCritic, LocalCritic, MultiAgentCritic
from sb3_hmcd.common.layout import AgentLayout, resolve_agent_layout
from sb3_hmcd.common.multi_agent_sac import MultiAgentSAC
from sb3_hmcd.common.policies import MultiAgentActor, MultiAgentDeterministicActor, MultiAgentPolicy
from sb3_hmcd.common.torch_layers import BatchedLinear, create_batched_mlp
from sb3_hmcd.common.velocity import VelocityGuidance, blend_velocity

__all__ = [
    "AgentLayout",
    "AttentionCritic",
    "BatchedLinear",
    "CentralisedCritic",
    "LocalCritic",
    "MultiAgentActor",
    "MultiAgentCritic",
    "MultiAgentDeterministicActor",
    "MultiAgentPolicy",
    "MultiAgentReplayBuffer",
    "MultiAgentReplayBufferSamples",
    "MultiAgentSAC",
    "VelocityGuidance",
    "blend_velocity",
    "create_batched_mlp",
    "resolve_agent_layout",
]
