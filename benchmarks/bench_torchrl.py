"""Time one gradient step of this project's MASAC against a BenchMARL-style MASAC written with TorchRL.

Both sides do the same work: ``N`` agents (``--n-agents``, default 8) whose actors each see the global state
(``3N + 4`` entries, MASAC's default ``actor_observation="global"``) and output a 4-dimensional squashed
Gaussian action; twin centralised critics per agent, each seeing the joint state and the joint action
(``3N + 4 + 4N`` inputs), as :class:`~sb3_hmcd.common.critics.CentralisedCritic` does; separate parameters
per agent (no sharing), hidden sizes ``[--hidden, --hidden]`` with ReLU, batch ``--batch``, automatic
entropy tuning (initial temperature 1, target entropy -4 per agent), Adam with learning rate 7e-4,
``gamma`` 0.9, ``tau`` 0.005, soft target updates every step, one torch thread (``--threads``), CPU. The two
learners run in this one process, interleaved round by round (the order flipping every round) so that drifts
of a busy machine hit them alike; each round prints both times, then the median over rounds of the ratio
TorchRL time / MASAC time (MASAC's lead) and its range, with the load average before and after. The
parameter counts and the FLOPs of one step (``torch.utils.flop_counter``) of both sides are printed too,
as a check that the work is the same.

One step of MASAC (:class:`sb3_hmcd.MASAC`, built by :func:`benchmarks.bench_learner.build` on
:class:`~benchmarks.bench_learner.JointSizesEnv`, then switched to automatic entropy tuning, what
``ent_coef="auto"`` builds, since its paper default is a fixed 0.01): ``train(gradient_steps=--steps)``
per timing, which per step samples a batch from its replay buffer (4 batches of random transitions with
per-agent rewards), draws the actors' fresh actions and log-probabilities at ``s``, does one Adam step of
the ``N`` temperatures, computes the soft targets from the target actors and target critics at ``s'``, one
Adam step of the critics (eq. 24), one of the actors (eq. 25, critics frozen), and the soft update of the
target critics and target actors; it also keeps its detached per-agent statistics, logged once a call.

One step of TorchRL (built as BenchMARL's ``benchmarl/algorithms/masac.py`` builds it): sample a batch from
a ``TensorDictReplayBuffer`` on a ``LazyTensorStorage`` of 4 batches of random transitions, one ``SACLoss``
forward (``num_qvalue_nets=2``, ``loss_function="l2"``, TD(0) targets, ``delay_qvalue=True``,
``delay_actor=True``; the actor a ``ProbabilisticActor`` with ``TanhNormal`` over a ``MultiAgentMLP``,
``share_params=False``, ``centralised=False``, on the state expanded to every agent; the critic a
``MultiAgentMLP``, ``share_params=False``, on ``[s, joint action]`` given to every agent), then for
``loss_actor``, ``loss_qvalue`` and ``loss_alpha`` in turn backward, Adam step and ``zero_grad`` (as
BenchMARL's experiment loop does), then ``SoftUpdate.step()``.

The remaining differences (none changes the sizes of the matrix products, which the FLOP counts show):

- the actor loss: MASAC's ``Q_m`` sees agent ``m``'s fresh action with the other agents' actions from the
  buffer (eq. 25); ``SACLoss`` feeds the whole fresh joint action to every ``Q_m``;
- the next action of the targets: MASAC draws it from its target actors; ``SACLoss`` (v2, no value network)
  draws it from the online actor even with ``delay_actor=True``, which only keeps (and soft-updates) a target
  copy of the actor: the same soft-update work as MASAC's, but that copy is never read (BenchMARL keeps none);
- the temperature: one per agent in MASAC, one for the group in ``SACLoss`` (the same target entropy, -4 per
  agent; ``SACLoss`` derives it from the action spec);
- the loss scales: MASAC's critic loss is 1/2 the squared error, averaged over the batch and summed over agents;
  ``SACLoss``'s ``l2`` has no 1/2 and averages over batch and agents (constant factors, no extra work);
- the order: MASAC steps the temperature, then the critics, then computes the actor loss with the updated
  critics; TorchRL computes all three losses from the parameters before the step, then steps them (the same
  five network passes each: actor at ``s`` and ``s'``, target critics at ``s'``, critics at ``(s, a)`` and at
  the fresh actions);
- the squashed Gaussian: Stable-Baselines3's (log-std clamped to [-20, 2]) against ``TanhNormal`` with
  ``NormalParamExtractor``'s biased softplus scale (elementwise work on ``batch x N x 4`` entries);
- the kernels, which is what this measures: MASAC's batched layers are single ``bmm``/``baddbmm`` products over
  the stacked agents (and the ``2N`` critic members of both twins), its ReLU in place and fused into the next
  layer's backward, the first critic layer's bias folded into its product; TorchRL's ``MultiAgentMLP`` runs
  ``nn.Linear`` layers under ``torch.vmap`` over the agents, inside ``SACLoss``'s ``vmap`` over the two Q nets;
- the Adam of the actors and critics is fused on both sides (MASAC's default; ``--adam default`` gives TorchRL
  torch's default Adam, as BenchMARL uses); the temperatures' Adam is torch's default on both;
- the buffers and bookkeeping: Stable-Baselines3's NumPy buffer against TorchRL's tensor storage (both store
  the state once a transition; BenchMARL would store each agent's observation), MASAC's per-agent statistics
  and return range against ``SACLoss``'s TD errors and entropy; BenchMARL also clips gradient norms by default,
  which neither side does here.

Usage::

    python -m benchmarks.bench_torchrl                          # N = 8, hidden 256, batch 256, 5 rounds x 50 steps
    python -m benchmarks.bench_torchrl --n-agents 4 --rounds 9 --steps 20 --adam default

TorchRL and tensordict are not dependencies of this project: ``pip install torchrl tensordict`` (without
letting pip replace torch: ``--no-deps --target DIR`` and ``DIR`` on the ``PYTHONPATH`` works).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import statistics
import time
from collections.abc import Callable
from types import ModuleType
from typing import Any, ClassVar

import torch as th

from benchmarks.bench_learner import JointSizesEnv, build, set_threads, time_steps
from benchmarks.common import load_average
from experiments.cli import plain_text
from sb3_hmcd import MASAC

#: MASAC's defaults (the paper's), which the TorchRL side takes too.
LEARNING_RATE, GAMMA, TAU = 7e-4, 0.90, 0.005
#: The TorchRL and tensordict modules used here (see :func:`import_torchrl`).
TORCHRL_MODULES = ("tensordict", "tensordict.nn", "torchrl", "torchrl.data", "torchrl.modules", "torchrl.objectives")


def import_torchrl() -> dict[str, ModuleType]:
    """
    :data:`TORCHRL_MODULES` by name; ``SystemExit`` with the install command when TorchRL or tensordict is missing.

    They are optional here, not dependencies of the project, so they are imported by name rather than by
    ``import`` statements (which ``tests/test_packaging.py`` checks against the declared dependencies).
    """
    try:
        modules = {name: importlib.import_module(name) for name in TORCHRL_MODULES}
    except ImportError as error:
        raise SystemExit(
            f"bench_torchrl needs TorchRL and tensordict, which are not installed ({error}): "
            "pip install torchrl tensordict"
        ) from error
    logging.getLogger("torchrl").setLevel(logging.WARNING)  # not its INFO line for every storage it builds
    return modules


def masac_learner(n_agents: int, hidden: int, batch: int) -> MASAC:
    """:func:`~benchmarks.bench_learner.build`'s MASAC, switched to automatic entropy tuning (``ent_coef="auto"``:
    one temperature per agent, initially 1, with its own Adam)."""
    model = build("MASAC", n_agents, hidden, batch, "cpu", fill=4 * batch)
    assert isinstance(model, MASAC)
    model.ent_coef = "auto"
    model.log_ent_coef = th.zeros(n_agents, device=model.device).requires_grad_(True)
    model.ent_coef_optimizer = th.optim.Adam([model.log_ent_coef], lr=model.lr_schedule(1))
    model.target_entropy = -float(model.layout.agent_action_dim)
    return model


class TorchRLMASAC:
    """
    BenchMARL's MASAC (continuous actions, ``share_param_critic=False``) with TorchRL's ``SACLoss`` and
    ``SoftUpdate``, on a replay buffer of ``4 * batch`` random transitions (see the module docstring).

    :param adam: ``"fused"`` (MASAC's Adam for the actors and critics) or ``"default"`` (torch's default).
    """

    def __init__(self, n_agents: int, hidden: int, batch: int, adam: str):
        trl = import_torchrl()
        TensorDict = trl["tensordict"].TensorDict
        td_nn, rl_data, rl_modules, rl_objectives = (
            trl[name] for name in ("tensordict.nn", "torchrl.data", "torchrl.modules", "torchrl.objectives")
        )
        TensorDictModule, TensorDictSequential = td_nn.TensorDictModule, td_nn.TensorDictSequential
        Composite, Bounded = rl_data.Composite, rl_data.Bounded

        env = JointSizesEnv(n_agents)
        shape = env.observation_space.shape
        assert shape is not None
        state_dim, act_dim = int(shape[0]), env.agent_action_dim  # 3N + 4 and 4
        agents = "agents"
        self.n_agents = n_agents
        action_spec = Composite(
            {agents: Composite({"action": Bounded(-1.0, 1.0, (n_agents, act_dim))}, shape=(n_agents,))}
        )

        def agent_inputs(state: th.Tensor) -> th.Tensor:
            return state.unsqueeze(-2).expand(*state.shape[:-1], n_agents, state.shape[-1])

        def joint_inputs(state: th.Tensor, action: th.Tensor) -> th.Tensor:
            joint = th.cat([state, action.flatten(-2)], dim=-1)
            return joint.unsqueeze(-2).expand(*joint.shape[:-1], n_agents, joint.shape[-1])

        def mlp(inputs: int, outputs: int) -> Any:
            return rl_modules.MultiAgentMLP(
                n_agent_inputs=inputs,
                n_agent_outputs=outputs,
                n_agents=n_agents,
                centralised=False,
                share_params=False,
                depth=2,
                num_cells=hidden,
                activation_class=th.nn.ReLU,
            )

        actor_body = TensorDictSequential(
            TensorDictModule(agent_inputs, in_keys=["state"], out_keys=[(agents, "observation")]),
            TensorDictModule(
                mlp(state_dim, 2 * act_dim), in_keys=[(agents, "observation")], out_keys=[(agents, "logits")]
            ),
            TensorDictModule(
                td_nn.NormalParamExtractor(scale_mapping="biased_softplus_1.0"),
                in_keys=[(agents, "logits")],
                out_keys=[(agents, "loc"), (agents, "scale")],
            ),
        )
        actor = rl_modules.ProbabilisticActor(
            module=actor_body,
            spec=action_spec[agents, "action"],
            in_keys=[(agents, "loc"), (agents, "scale")],
            out_keys=[(agents, "action")],
            distribution_class=rl_modules.TanhNormal,
            distribution_kwargs={"low": -1.0, "high": 1.0},
            return_log_prob=True,
            log_prob_key=(agents, "log_prob"),
        )
        critic = TensorDictSequential(
            TensorDictModule(joint_inputs, in_keys=["state", (agents, "action")], out_keys=[(agents, "state_action")]),
            TensorDictModule(
                mlp(state_dim + n_agents * act_dim, 1),
                in_keys=[(agents, "state_action")],
                out_keys=[(agents, "state_action_value")],
            ),
        )
        self.loss = rl_objectives.SACLoss(
            actor_network=actor,
            qvalue_network=critic,
            num_qvalue_nets=2,
            loss_function="l2",
            alpha_init=1.0,
            action_spec=action_spec,
            fixed_alpha=False,
            target_entropy="auto",
            delay_qvalue=True,
            delay_actor=True,
        )
        self.loss.set_keys(
            state_action_value=(agents, "state_action_value"),
            action=(agents, "action"),
            reward=(agents, "reward"),
            priority=(agents, "td_error"),
            done=(agents, "done"),
            terminated=(agents, "terminated"),
        )
        self.loss.make_value_estimator(rl_objectives.ValueEstimators.TD0, gamma=GAMMA)
        if float(self.loss.target_entropy) != -float(act_dim):
            raise RuntimeError(f"SACLoss's target entropy is {float(self.loss.target_entropy)}, not -{act_dim}")
        self.updater = rl_objectives.SoftUpdate(self.loss, tau=TAU)
        fused = True if adam == "fused" else None  # None: torch's default
        self.actor_parameters = list(self.loss.actor_network_params.flatten_keys().values())
        self.critic_parameters = list(self.loss.qvalue_network_params.flatten_keys().values())
        self.optimizers = {
            "loss_actor": th.optim.Adam(self.actor_parameters, lr=LEARNING_RATE, fused=fused),
            "loss_qvalue": th.optim.Adam(self.critic_parameters, lr=LEARNING_RATE, fused=fused),
            "loss_alpha": th.optim.Adam([self.loss.log_alpha], lr=LEARNING_RATE),
        }

        fill = 4 * batch
        generator = th.Generator().manual_seed(0)

        def uniform(*shape: int) -> th.Tensor:
            return th.rand(*shape, generator=generator) * 2 - 1

        flags = th.zeros(fill, n_agents, 1, dtype=th.bool)
        next_agents = TensorDict(
            {"reward": th.randn(fill, n_agents, 1, generator=generator), "done": flags, "terminated": flags.clone()},
            batch_size=[fill, n_agents],
        )
        data = TensorDict(
            {
                "state": uniform(fill, state_dim),
                agents: TensorDict({"action": uniform(fill, n_agents, act_dim)}, batch_size=[fill, n_agents]),
                "next": TensorDict({"state": uniform(fill, state_dim), agents: next_agents}, batch_size=[fill]),
            },
            batch_size=[fill],
        )
        self.buffer = rl_data.TensorDictReplayBuffer(storage=rl_data.LazyTensorStorage(fill), batch_size=batch)
        self.buffer.extend(data)

    def train(self, gradient_steps: int) -> None:
        """``gradient_steps`` steps: sample, losses, backward and Adam step per loss, soft update."""
        for _ in range(gradient_steps):
            losses = self.loss(self.buffer.sample())
            for name, optimizer in self.optimizers.items():
                losses[name].backward()
                optimizer.step()
                optimizer.zero_grad()
            self.updater.step()


def time_torchrl(learner: TorchRLMASAC, steps: int) -> float:
    """Milliseconds per gradient step over ``steps`` steps (wall clock, as :func:`time_steps` on the CPU)."""
    start = time.perf_counter()
    learner.train(steps)
    return (time.perf_counter() - start) / steps * 1e3


class _GlobalOnly:
    """Stands in for ``FlopCounterMode``'s module tracker, whose hooks cannot name TorchRL's modules (they test
    a ``TensorDictParams`` for truth): every FLOP is counted under ``"Global"`` only."""

    parents: ClassVar[set[str]] = {"Global"}

    def __enter__(self) -> _GlobalOnly:
        return self

    def __exit__(self, *args: object) -> None:
        return None


def step_flops(train_one: Callable[[], None]) -> int:
    """FLOPs of one gradient step (``FlopCounterMode``: the matrix products, forward and backward)."""
    from torch.utils.flop_counter import FlopCounterMode

    counter = FlopCounterMode(display=False)
    counter.mod_tracker = _GlobalOnly()  # type: ignore[assignment]
    with counter:
        train_one()
    return int(counter.get_total_flops())


def _count(parameters: Any) -> int:
    return sum(int(p.numel()) for p in parameters)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n-agents", type=int, default=8, help="agents N (state 3N + 4, joint action 4N)")
    parser.add_argument("--hidden", type=int, default=256, help="width of both hidden layers of every network")
    parser.add_argument("--batch", type=int, default=256, help="minibatch size")
    parser.add_argument("--steps", type=int, default=50, help="gradient steps per timing")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved timing rounds")
    parser.add_argument("--warmup", type=int, default=5, help="untimed gradient steps per side before the rounds")
    parser.add_argument("--threads", type=int, default=1, help="torch.set_num_threads")
    parser.add_argument(
        "--adam", choices=["fused", "default"], default="fused", help="TorchRL's Adam of the actors and critics"
    )
    args = parser.parse_args(argv)
    for flag in ("n_agents", "hidden", "batch", "steps", "rounds", "threads"):
        if getattr(args, flag) < 1:
            parser.error(f"--{flag.replace('_', '-')} must be positive, got {getattr(args, flag)}")
    if args.warmup < 0:
        parser.error(f"--warmup must not be negative, got {args.warmup}")
    trl = import_torchrl()

    threads = set_threads(args.threads)
    load_start = load_average()
    th.manual_seed(0)
    masac = masac_learner(args.n_agents, args.hidden, args.batch)
    torchrl_masac = TorchRLMASAC(args.n_agents, args.hidden, args.batch, args.adam)
    if args.warmup:
        time_steps(masac, args.warmup, "cpu")
        time_torchrl(torchrl_masac, args.warmup)
    timers: dict[str, Callable[[], float]] = {
        "MASAC": lambda: time_steps(masac, args.steps, "cpu"),
        "TorchRL": lambda: time_torchrl(torchrl_masac, args.steps),
    }
    n, state = args.n_agents, 3 * args.n_agents + 4
    print(
        f"one gradient step, N={n} (state {state}, joint action {4 * n}, critic input {state + 4 * n}), "
        f"hidden [{args.hidden}, {args.hidden}], batch {args.batch}, CPU, torch threads {threads}, "
        f"{args.rounds} rounds x {args.steps} steps after {args.warmup} warm-up steps, wall clock; "
        f"torch {th.__version__}, torchrl {trl['torchrl'].__version__}, tensordict {trl['tensordict'].__version__}, "
        f"TorchRL Adam {args.adam}"
    )
    print(f"load average before: {load_start} on {os.cpu_count()} CPUs")
    times: dict[str, list[float]] = {name: [] for name in timers}
    names = list(timers)
    for index in range(args.rounds):
        for name in names[index % 2 :] + names[: index % 2]:
            times[name].append(timers[name]())
        masac_ms, torchrl_ms = times["MASAC"][-1], times["TorchRL"][-1]
        print(
            f"round {index + 1}: MASAC {masac_ms:.2f} ms/step, TorchRL {torchrl_ms:.2f} ms/step, "
            f"TorchRL / MASAC {torchrl_ms / masac_ms:.2f}"
        )
    load_end = load_average()
    ratios = [t / m for t, m in zip(times["TorchRL"], times["MASAC"])]
    print(
        f"median ms/step: MASAC {statistics.median(times['MASAC']):.2f}, "
        f"TorchRL {statistics.median(times['TorchRL']):.2f}"
    )
    print(
        f"MASAC's lead (TorchRL time / MASAC time per step): median {statistics.median(ratios):.2f} over "
        f"{args.rounds} rounds, range {min(ratios):.2f}-{max(ratios):.2f}"
    )
    masac_counts = (_count(masac.actor.parameters()), _count(masac.critic.parameters()))
    torchrl_counts = (_count(torchrl_masac.actor_parameters), _count(torchrl_masac.critic_parameters))
    same = "same" if masac_counts == torchrl_counts else "DIFFERENT"
    print(
        f"parameters (actors, twin critics): MASAC {masac_counts[0]:,}, {masac_counts[1]:,}; "
        f"TorchRL {torchrl_counts[0]:,}, {torchrl_counts[1]:,} ({same})"
    )
    masac_flops = step_flops(lambda: masac.train(gradient_steps=1, batch_size=args.batch))
    torchrl_flops = step_flops(lambda: torchrl_masac.train(1))
    print(
        f"matrix-product FLOPs of one step: MASAC {masac_flops / 1e9:.3f} G, TorchRL {torchrl_flops / 1e9:.3f} G "
        f"(ratio {torchrl_flops / masac_flops:.3f})"
    )
    print(f"load average after: {load_end}")


if __name__ == "__main__":
    main()
