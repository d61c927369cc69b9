"""The multi-agent off-policy core shared by HMCD, MASAC, MADDPG and SAL (paper Sec. V-C, Algorithm 2)."""

from __future__ import annotations

from collections import defaultdict
from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from stable_baselines3.common.utils import polyak_update

from sb3_hmcd.common.allocator import keep_freed_cpu_memory
from sb3_hmcd.common.buffers import MultiAgentReplayBuffer
from sb3_hmcd.common.compile import compile_modules
from sb3_hmcd.common.critics import MultiAgentCritic
from sb3_hmcd.common.divergence import DivergenceMonitor, empty_return_range
from sb3_hmcd.common.hyperparameters import MultiAgentSACHyperparameters
from sb3_hmcd.common.layout import AgentLayout, get_env_attr, resolve_agent_layout
from sb3_hmcd.common.policies import MultiAgentPolicy, PerAgentActorMixin
from sb3_hmcd.common.run_names import RunNamedAfterClass
from sb3_hmcd.common.updates import PerAgentUpdates

__all__ = ["MultiAgentSAC"]


class MultiAgentSAC(RunNamedAfterClass, PerAgentUpdates):
    """
    Multi-agent soft actor-critic with per-agent actors, critics, rewards and entropy coefficients.

    ``N`` agents share one global state ``s`` (eq. 18) and act through one agent-major joint action
    (eq. 19). Agent ``m`` has an actor ``pi_m(a_m | s)`` (eq. 22), twin critics ``Q_m`` and its own
    reward ``r^m`` (eq. 21, read by :class:`~sb3_hmcd.common.buffers.MultiAgentReplayBuffer` from
    ``info["agent_rewards"]``). One gradient step, for all agents at once:

    - soft target (eq. 23): ``y_m = r^m + gamma (1 - d) [min_j Qbar_{m,j}(s', a') - alpha_m log pi_m(a'_m | s')]``
      with ``a'`` drawn from the target actors (or the actors when ``target_actor=False``), clamped into the
      range of returns the sampled rewards allow when ``clip_target_q`` is set;
    - critic loss (eq. 24): ``sum_m sum_j 1/2 E[(Q_{m,j}(s, a) - y_m)^2]``;
    - actor loss (eq. 25): ``sum_m E[alpha_m log pi_m(a_m | s) - min_j Q_{m,j}(s, a_hat^(m))]``, where
      ``a_hat^(m)`` is the buffer's joint action with agent ``m``'s block replaced by its fresh action;
    - soft update of the target critics and actors (eq. 26).

    Subclasses choose the actor and critic through their policy (``policy_aliases["MlpPolicy"]``, a
    :class:`MultiAgentPolicy` subclass: ``HMCD``'s attention critic, eqs. 27-28; ``MASAC``'s centralised
    MLP critics; ``MADDPG``'s deterministic actors, which have no log-probability and so no entropy
    terms; ``SAL``'s local critics). A subclass changes the rollout's actions through
    :meth:`~sb3_hmcd.common.rollout.GuidedRolloutSAC._rollout_action` (HMCD's adaptive velocity transition,
    eq. 29), its checked keywords through :attr:`hyperparameter_class`, and what its critic logs through
    :meth:`~sb3_hmcd.common.critics.MultiAgentCritic.log_values`. The defaults are the paper's (Sec. VI-A).

    :param policy: The policy model (``"MlpPolicy"`` or a subclass of the algorithm's ``"MlpPolicy"``).
    :param env: The environment (global state observation, agent-major joint ``Box`` action).
    :param learning_rate: Adam learning rate of all networks (the paper's 7e-4), or a schedule of
        the progress remaining.
    :param buffer_size: Size of the replay buffer.
    :param learning_starts: Number of warm-up steps before learning starts (uniformly random actions, or
        ``warmup_policy``'s).
    :param batch_size: Minibatch size ``N_B`` of each gradient step.
    :param tau: Soft update coefficient of eq. 26, in [0, 1].
    :param gamma: Discount factor, in [0, 1].
    :param train_freq: Update the model every ``train_freq`` steps (or ``(n, "episode")``).
    :param gradient_steps: Gradient steps ``N_U`` per rollout (``-1``: as many as env steps).
    :param action_noise: Extra exploration noise added to the normalised action.
    :param replay_buffer_class: Replay buffer class; ``None`` for :class:`MultiAgentReplayBuffer`.
        With a plain ``ReplayBuffer`` every agent learns from the scalar (team) reward.
    :param replay_buffer_kwargs: Keyword arguments of the replay buffer (``n_agents`` is filled in); copied,
        like ``policy_kwargs``, so that a caller may reuse its dict.
    :param optimize_memory_usage: Memory-efficient replay buffer variant (see SB3).
    :param ent_coef: Entropy coefficient ``alpha_m`` of every agent: a float (the paper's 0.01) or
        ``"auto"`` / ``"auto_<init>"`` to tune one coefficient per agent towards ``target_entropy``.
    :param target_update_interval: Soft-update the targets every this many gradient steps.
    :param target_entropy: Per-agent target entropy for ``ent_coef="auto"``; ``"auto"`` is
        ``-agent_action_dim``.
    :param stats_window_size: Window of the rollout statistics.
    :param tensorboard_log: Tensorboard log folder (``None``: no tensorboard).
    :param policy_kwargs: Keyword arguments of the policy, e.g. ``net_arch`` (and those of the algorithm's own
        policy).
    :param verbose: Verbosity level (0, 1 or 2).
    :param seed: Seed of the pseudo-random generators.
    :param device: Torch device (``"auto"``, ``"cpu"``, ``"cuda"``, ...).
    :param n_agents: Number of agents ``N``; ``None`` reads the env's ``n_agents`` attribute, or
        divides the joint action size by ``agent_action_dim``.
    :param agent_action_dim: Size of one agent's action block; ``None`` reads the env attribute
        (the paper's UAVs have 4: excitation, horizontal speed, heading, vertical speed).
    :param observation_layout: ``{"per_agent": p, "shared": c}``: the state holds each agent's own
        ``p`` entries then ``c`` shared ones; ``None`` reads the env attribute. Needed for local
        observations (SAL).
    :param target_actor: Keep target actors for the next action of eq. 23 (soft-updated by eq. 26).
    :param actor_observation: What each actor sees: ``"global"`` (eq. 22 as written, ``pi_m(a_m | s)``
        with the whole state of eq. 18) or ``"local"`` (decentralised actors ``pi_m(a_m | o_m)`` on the
        UAV's own position and the users, as in SAL, with the centralised critics kept: the usual CTDE
        split); ``None`` takes the algorithm's default (``"global"``, SAL ``"local"``).
    :param reward_credit: Which reward each agent's critic learns: ``"own"`` (eq. 21's ``r^m``, the paper's) or
        ``"team"`` (every agent learns the team reward, the mean of the ``r^m`` that the env returns as its
        scalar reward; with the shared rate term of eq. 21, an agent then sees what its move does to every
        agent's reward, not only to its own).
    :param reward_scale: Factor applied to the rewards in the soft targets of eq. 23 (SAC's reward scale,
        Haarnoja et al. 2018): with a fixed entropy coefficient it sets how much the entropy term weighs
        against the reward, since multiplying the rewards by ``c`` acts like dividing ``alpha`` by ``c``. 1.0
        leaves the rewards as the environment gives them; Q values are then in scaled units.
    :param clip_target_q: Clamp each agent's soft targets (eq. 23) into the range of discounted soft returns
        that the rewards and entropy bonuses sampled so far allow (see :mod:`sb3_hmcd.common.divergence`), so
        that a critic cannot feed on its own extrapolation; needs ``gamma < 1``. ``False`` (the paper's
        update) leaves the targets as they are.
    :param warmup_policy: A policy with SB3's ``predict`` (a scripted reference, a trained model) that flies
        the ``learning_starts`` warm-up steps instead of uniformly random actions; ``None`` keeps SB3's
        random warm-up. Not saved with the model.
    :param warmup_noise_std: Standard deviation of the Gaussian noise added to ``warmup_policy``'s normalised
        actions (clipped to ``[-1, 1]``), so that the warm-up also tries actions near the policy's.
    :param actor_learning_starts: Gradient steps during which only the critics (and the temperature) learn; the
        actors' first optimizer step is gradient step ``actor_learning_starts`` (counted over the whole run, like
        ``_n_updates``). A residual learner (the env's ``residual_base`` with ``zero_action_init``) then flies
        its base policy while its critics learn that policy's values, as residual policy learning's burn-in does.
        0 (the default) updates the actors from the first gradient step, as eq. 25 does.
    :param compile_networks: Run the actors' and critics' networks through ``torch.compile`` (inductor;
        :mod:`sb3_hmcd.common.compile`): compiled once per process when first called, again after a load,
        and eager with a warning where it cannot compile. The learned result differs from the eager one by
        float rounding only. ``False`` (the default) runs them eagerly (docs/performance.md compares the
        two).
    :param update_precision: Precision of the matrix products of each gradient step: ``"float32"`` (the
        default) or ``"bfloat16"``, which runs the step's forward passes under :func:`torch.autocast`
        (bfloat16 products with float32 accumulation; the weights, the optimizers' states, the losses'
        reductions and the rollout's actions stay float32). The learned result then differs from the
        float32 one by more than rounding (docs/performance.md has the speed and the learning A/B).
    :param _init_setup_model: Whether to build the networks at construction.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MultiAgentPolicy}  # type: ignore[assignment]
    policy: MultiAgentPolicy  # type: ignore[assignment]
    actor: PerAgentActorMixin  # type: ignore[assignment]
    actor_target: PerAgentActorMixin | None
    critic: MultiAgentCritic  # type: ignore[assignment]
    critic_target: MultiAgentCritic  # type: ignore[assignment]
    layout: AgentLayout

    #: The config of the keywords that :meth:`_check_hyperparameters` checks; a subclass with keywords of its
    #: own names a subclass of it.
    hyperparameter_class: ClassVar[type[MultiAgentSACHyperparameters]] = MultiAgentSACHyperparameters
    #: What the actors see by default (``"global"`` or ``"local"``); the ``actor_observation`` keyword overrides it.
    default_actor_observation: ClassVar[str] = "global"

    def __init__(
        self,
        policy: str | type[MultiAgentPolicy],
        env: GymEnv | str,
        learning_rate: float | Schedule = 7e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 256,
        tau: float = 0.005,
        gamma: float = 0.90,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        replay_buffer_class: type[ReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        ent_coef: str | float = 0.01,
        target_update_interval: int = 1,
        target_entropy: str | float = "auto",
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        n_agents: int | None = None,
        agent_action_dim: int | None = None,
        observation_layout: dict[str, int] | None = None,
        target_actor: bool = True,
        actor_observation: str | None = None,
        reward_credit: str = "own",
        reward_scale: float = 1.0,
        clip_target_q: bool = False,
        warmup_policy: Any = None,
        warmup_noise_std: float = 0.0,
        actor_learning_starts: int = 0,
        compile_networks: bool = False,
        update_precision: str = "float32",
        _init_setup_model: bool = True,
    ):
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs=dict(replay_buffer_kwargs or {}),
            optimize_memory_usage=optimize_memory_usage,
            ent_coef=ent_coef,
            target_update_interval=target_update_interval,
            target_entropy=target_entropy,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=dict(policy_kwargs or {}),
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.n_agents = n_agents
        self.agent_action_dim = agent_action_dim
        self.observation_layout = observation_layout
        self.target_actor = target_actor
        self.actor_observation = self.default_actor_observation if actor_observation is None else actor_observation
        self.reward_credit = reward_credit
        self.reward_scale = reward_scale
        self.clip_target_q = clip_target_q
        self.warmup_policy = warmup_policy
        self.warmup_noise_std = warmup_noise_std
        self.actor_learning_starts = actor_learning_starts
        self.compile_networks = compile_networks
        self.update_precision = update_precision
        self.actor_target = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup

    def _check_hyperparameters(self) -> None:
        """Check the hyperparameters (:attr:`hyperparameter_class`) and the policy class; ``ValueError`` if bad."""
        self.hyperparameter_class.of(self).check()
        expected = self.policy_aliases["MlpPolicy"]
        if not (isinstance(self.policy_class, type) and issubclass(self.policy_class, expected)):
            raise ValueError(
                f"The policy of {type(self).__name__} must be 'MlpPolicy' or a subclass of {expected.__name__}, "
                f"got {self.policy_class}."
            )

    def _setup_layout(self) -> None:
        self.layout = resolve_agent_layout(
            self.observation_space,
            self.action_space,
            self.env,
            n_agents=self.n_agents,
            agent_action_dim=self.agent_action_dim,
            observation_layout=self.observation_layout,
        )
        self.n_agents = self.layout.n_agents
        self.agent_action_dim = self.layout.agent_action_dim
        self.observation_layout = self.layout.observation_layout()
        if self.local_observations:
            self.layout.local_obs_indices()  # raises a clear error when the layout is unknown

    @property
    def local_observations(self) -> bool:
        """Whether the actors see only their local observation (``actor_observation == "local"``)."""
        return self.actor_observation == "local"

    def _policy_structure(self) -> dict[str, Any]:
        """Policy keyword arguments fixed by the algorithm (they are saved in ``policy_kwargs``)."""
        return {
            "layout": self.layout,
            "local_observations": self.local_observations,
            "target_actor": self.target_actor,
        }

    def _setup_model(self) -> None:
        self._check_hyperparameters()
        self._setup_layout()
        if self.device.type == "cpu":
            keep_freed_cpu_memory()
        for key, value in self._policy_structure().items():
            if key in self.policy_kwargs and self.policy_kwargs[key] != value:
                raise ValueError(
                    f"policy_kwargs[{key!r}]={self.policy_kwargs[key]!r} contradicts the algorithm's {value!r}; "
                    "set it through the algorithm's own arguments instead."
                )
            self.policy_kwargs[key] = value
        if self.replay_buffer_class is None:
            self.replay_buffer_class = MultiAgentReplayBuffer
        if issubclass(self.replay_buffer_class, MultiAgentReplayBuffer):
            given = self.replay_buffer_kwargs.get("n_agents", self.n_agents)
            if given != self.n_agents:
                raise ValueError(f"replay_buffer_kwargs['n_agents']={given} differs from n_agents={self.n_agents}.")
            self.replay_buffer_kwargs["n_agents"] = self.n_agents

        auto_target_entropy = isinstance(self.target_entropy, str) and self.target_entropy == "auto"
        # SAC builds buffer, policy, aliases and a scalar entropy coefficient ...
        super()._setup_model()
        # ... which become one coefficient (and one target entropy) per agent.
        n_agents = self.layout.n_agents
        if auto_target_entropy:
            self.target_entropy = -float(self.layout.agent_action_dim)
        if self.log_ent_coef is not None:
            self.log_ent_coef = self.log_ent_coef.detach().repeat(n_agents).requires_grad_(True)
            self.ent_coef_optimizer = th.optim.Adam([self.log_ent_coef], lr=self.lr_schedule(1))
        else:
            self.ent_coef_tensor = self.ent_coef_tensor.repeat(n_agents)
        self._divergence = DivergenceMonitor(self.gamma)
        self.return_range = empty_return_range(n_agents, self.device)
        if self.compile_networks:
            networks = {"actor": self.actor, "actor_target": self.actor_target, "critic": self.critic}
            compile_modules({**networks, "critic_target": self.critic_target}, self.device)

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return state_dicts, [*variables, "return_range"]  # the clamp of clip_target_q resumes where it was

    def _create_aliases(self) -> None:
        super()._create_aliases()
        self.actor_target = self.policy.actor_target
        # Listed once: walking the module trees for every soft update and critic freeze costs more
        # than the small updates themselves (loading a model keeps these tensors, in place).
        self._critic_parameters = list(self.critic.parameters())
        self._soft_update_pairs: list[tuple[list[th.Tensor], list[th.Tensor]]] = [
            (self._critic_parameters, list(self.critic_target.parameters()))
        ]
        if self.actor_target is not None:
            self._soft_update_pairs.append((list(self.actor.parameters()), list(self.actor_target.parameters())))

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "actor_target",
            "layout",
            "_divergence",
            "_critic_parameters",
            "_soft_update_pairs",
            "warmup_policy",
        ]

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        """Set a new environment (same spaces and, where it says so, the same number of agents)."""
        super().set_env(env, force_reset=force_reset)
        env_agents = get_env_attr(self.env, "n_agents")
        if env_agents is not None and env_agents != self.n_agents:
            raise ValueError(f"The new environment has n_agents={env_agents}, the model {self.n_agents}.")

    # --------------------------------------------------------------- training

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """
        Do ``gradient_steps`` updates of eqs. 23-26 for all agents at once.

        With deterministic actors (no log-probabilities) the targets and the actor loss have no entropy
        terms and no temperature is learnt or logged: the DDPG update. The critic's
        :meth:`~sb3_hmcd.common.critics.MultiAgentCritic.log_values` are logged as ``train/<name>``.
        """
        assert self.replay_buffer is not None
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)

        stats: dict[str, list[th.Tensor]] = defaultdict(list)
        for gradient_step in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            # log_prob is None for deterministic actors (MADDPG): then no term below involves ent_coef.
            with self._forward_precision():
                actions_pi, log_prob = self.actor.action_log_prob(replay_data.observations)
            ent_coef = self._entropy_coefficients(log_prob, stats)
            if log_prob is not None:
                stats["ent_coef"].append(ent_coef.detach())
            target_q = self._soft_targets(replay_data, ent_coef, stats)
            self._critic_step(replay_data, target_q, actions_pi, log_prob, stats)
            if self._n_updates + gradient_step >= self.actor_learning_starts:
                self._actor_step(replay_data, actions_pi, log_prob, ent_coef, stats)
            if gradient_step % self.target_update_interval == 0:  # eq. 26
                for online, target in self._soft_update_pairs:
                    soft_update(online, target, self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        means = {name: self._record_per_agent(name, values) for name, values in stats.items()}
        if gradient_steps > 0:
            seen = self.return_range.cpu().numpy()
            ratio = self._divergence.update(np.abs(seen[:2]).max(axis=0), seen[2], means["q_value"])
            self.logger.record("train/q_bound_ratio", float(ratio.max()))


def soft_update(online: list[th.Tensor], target: list[th.Tensor], tau: float) -> None:
    """
    SB3's :func:`~stable_baselines3.common.utils.polyak_update` (``target = (1 - tau) target + tau online``, the
    same two operations per element, so the same bits) as two multi-tensor operations instead of two per tensor.
    """
    if len(online) != len(target):
        raise ValueError(f"soft update of {len(target)} target tensors from {len(online)} online ones")
    with th.no_grad():
        th._foreach_mul_(target, 1 - tau)
        th._foreach_add_(target, online, alpha=tau)
