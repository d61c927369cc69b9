"""Callbacks that put the STAR-RIS / UVAA domain metrics into Stable-Baselines3's logger.

:class:`DomainMetricsCallback` reads the environment's step ``info`` dictionaries **by key name** (this
package never imports the simulator), aggregates them per episode with :class:`EpisodeMetrics` and
records the episode values through ``self.logger`` under ``rollout/``, so they reach every output the
logger writes: stdout, CSV, TensorBoard, and Weights & Biases (which mirrors TensorBoard when rl_zoo3's
``--track`` is on). :class:`OptionalWandbCallback` is wandb's own ``WandbCallback`` when a wandb run is
active and nothing otherwise, so one rl-zoo YAML serves tracked and untracked runs.

Info keys read (per step, all optional; a missing key is simply not logged):

=================  ==========================  ================================================
key                type, unit                  episode metric (``rollout/<name>``)
=================  ==========================  ================================================
``rate_bps``       float, bit/s                ``rate_mbps``: mean over the slots, Mbit/s
``rate_k_bps``     float, bit/s                ``rate_k_mbps``: same, reflected-side user K
``rate_j_bps``     float, bit/s                ``rate_j_mbps``: same, transmitted-side user J
``energy_j``       ``(N,)`` J of the slot      ``energy_kj``: swarm total over the episode, kJ;
                                               ``energy_per_uav_slot_j``: mean per UAV and slot, J
``qos_met``        bool                        ``qos_rate``: fraction of slots with both QoS met
``collisions``     ``(N,)`` close neighbours   ``collisions``: colliding pairs summed over slots
``out_of_bounds``  ``(N,)`` bool               ``out_of_bounds``: UAV-slots outside the area
``ris_objective``  float                       ``ris_objective``: mean over the slots
``reward_terms``   dict of ``(N,)`` arrays     ``term_<name>``: each term of eq. 21 summed over the
                                               episode (mean over the UAVs)
``agent_rewards``  ``(N,)``                    ``return_uav_<m>``: each UAV's episode return
=================  ==========================  ================================================

When the model exposes a mean attention entropy (``attention_entropy``, an attribute, property or method
of the model, its policy or its critic, in nats: HMCD's attention critic), the latest value is logged
as ``rollout/attention_entropy`` at each episode end (HMCD itself also logs ``train/attention_entropy``,
the mean over the gradient steps of each update).
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping
from typing import IO, Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import CSVOutputFormat

__all__ = ["METRIC_UNITS", "DomainMetricsCallback", "EpisodeMetrics", "OptionalWandbCallback"]

#: Episode metric name -> unit (what :meth:`EpisodeMetrics.summary` returns).
METRIC_UNITS: dict[str, str] = {
    "rate_mbps": "Mbit/s",
    "rate_k_mbps": "Mbit/s",
    "rate_j_mbps": "Mbit/s",
    "energy_kj": "kJ",
    "energy_per_uav_slot_j": "J",
    "qos_rate": "-",
    "collisions": "pairs x slots",
    "out_of_bounds": "UAVs x slots",
    "ris_objective": "-",
    "slots": "slots",
}


class EpisodeMetrics:
    """Running per-episode aggregate of the environment's step ``info`` dictionaries.

    Feed every step's ``info`` to :meth:`add`; :meth:`summary` returns the episode metrics of
    :data:`METRIC_UNITS` (only those whose info keys were present); :meth:`reset` starts a new episode.
    Usable outside training too, e.g. in an evaluation loop.
    """

    def __init__(self) -> None:
        self._sums: dict[str, float] = {}
        self._counts: dict[str, int] = {}
        self.slots = 0
        self.reset()

    def reset(self) -> None:
        """Forget the current episode."""
        self._sums = {}
        self._counts = {}
        self._episode_totals: set[str] = set()
        self.slots = 0

    def _add(self, name: str, value: float) -> None:
        self._sums[name] = self._sums.get(name, 0.0) + float(value)
        self._counts[name] = self._counts.get(name, 0) + 1

    def add(self, info: Mapping[str, Any]) -> None:
        """Account for one slot.

        :param info: the step ``info`` of the centralised env (keys in the module docstring).
        """
        self.slots += 1
        for key, name in (("rate_bps", "rate_mbps"), ("rate_k_bps", "rate_k_mbps"), ("rate_j_bps", "rate_j_mbps")):
            if key in info:
                self._add(name, float(info[key]) / 1e6)
        if "energy_j" in info:
            energy = np.asarray(info["energy_j"], dtype=float)
            self._add("energy_kj", float(energy.sum()) / 1e3)
            self._add("energy_per_uav_slot_j", float(energy.mean()))
        if "qos_met" in info:
            self._add("qos_rate", float(bool(info["qos_met"])))
        if "collisions" in info:
            # Each colliding pair is counted once by each of its two UAVs.
            self._add("collisions", float(np.sum(info["collisions"])) / 2.0)
        if "out_of_bounds" in info:
            self._add("out_of_bounds", float(np.count_nonzero(info["out_of_bounds"])))
        if "ris_objective" in info:
            self._add("ris_objective", float(info["ris_objective"]))
        for term, values in info.get("reward_terms", {}).items():
            self._add_total(f"term_{term}", float(np.mean(values)))
        if "agent_rewards" in info:
            for agent, value in enumerate(np.asarray(info["agent_rewards"], dtype=float).reshape(-1)):
                self._add_total(f"return_uav_{agent}", float(value))

    def _add_total(self, name: str, value: float) -> None:
        self._add(name, value)
        self._episode_totals.add(name)

    #: Metrics summed over the episode; all others are means over the slots.
    TOTALS = frozenset({"energy_kj", "collisions", "out_of_bounds"})

    def summary(self) -> dict[str, float]:
        """The episode metrics so far (name -> value in the unit of :data:`METRIC_UNITS`)."""
        result = {
            name: total if name in self.TOTALS or name in self._episode_totals else total / self._counts[name]
            for name, total in self._sums.items()
        }
        result["slots"] = float(self.slots)
        return result


def _attention_entropy(model: Any) -> float | None:
    """The model's mean attention entropy (nats) if it exposes one, else None.

    Looks for an ``attention_entropy`` attribute, property or method on the model, its policy and its
    critic (HMCD's attention critic reports the entropy of its latest attention weights).
    """
    for owner in (model, getattr(model, "policy", None), getattr(model, "critic", None)):
        value = getattr(owner, "attention_entropy", None) if owner is not None else None
        if callable(value):
            value = value()
        if value is None:
            continue
        try:
            number = float(value)
        except (TypeError, ValueError, RuntimeError):
            continue
        if math.isfinite(number):
            return number
    return None


class DomainMetricsCallback(BaseCallback):
    """Log the domain metrics of every finished episode through the SB3 logger.

    At each episode end (per vectorised env) the episode's :class:`EpisodeMetrics` are recorded with
    ``logger.record_mean("<prefix>/<name>", value)``, so each dump (the algorithm's, every
    ``log_interval`` episodes, or the ``EvalCallback``'s) writes the mean over the episodes finished since
    the previous dump, next to SB3's own ``rollout/`` and ``train/`` keys.

    :param log_dir: when set, also write there ``episodes.csv`` (one row per training episode: timestep,
        episode reward and length from ``info["episode"]``, and every metric) and add a CSV output
        (``progress.csv``) to the model's logger. The rl-zoo launcher (:mod:`sb3_hmcd.train`) fills it
        with the run folder when it is left None.
    :param prefix: logger key prefix.
    :param keep_history: keep every episode's row in :attr:`history` (a list of dicts) for plotting.
    :param verbose: 0 silent, 1 print where the CSV files go.
    """

    def __init__(
        self, log_dir: str | None = None, prefix: str = "rollout", keep_history: bool = True, verbose: int = 0
    ) -> None:
        super().__init__(verbose)
        self.log_dir = log_dir
        self.prefix = prefix
        self.keep_history = keep_history
        self.history: list[dict[str, float]] = []
        self._episodes: list[EpisodeMetrics] = []
        self._csv_file: IO[str] | None = None
        self._csv_writer: csv.DictWriter | None = None

    def _init_callback(self) -> None:
        self._episodes = [EpisodeMetrics() for _ in range(self.training_env.num_envs)]
        if self.log_dir is None:
            return
        os.makedirs(self.log_dir, exist_ok=True)
        progress = os.path.join(self.log_dir, "progress.csv")
        formats = self.model.logger.output_formats
        if not any(isinstance(f, CSVOutputFormat) for f in formats):
            formats.append(CSVOutputFormat(progress))
        if self.verbose >= 1:
            print(f"Domain metrics: {os.path.join(self.log_dir, 'episodes.csv')} and {progress}")

    def _write_row(self, row: dict[str, float]) -> None:
        if self.log_dir is None:
            return
        if self._csv_file is None:
            path = os.path.join(self.log_dir, "episodes.csv")
            exists = os.path.isfile(path) and os.path.getsize(path) > 0
            fields = ["timesteps", "episode_reward", "episode_length", *METRIC_UNITS]
            fields += [name for name in row if name not in fields]  # reward terms and per-UAV returns
            if exists:  # a resumed run keeps the columns of the file it continues
                with open(path, newline="") as existing:
                    fields = next(csv.reader(existing), fields)
            self._csv_file = open(path, "a", newline="")  # noqa: SIM115 - kept open across steps
            self._csv_writer = csv.DictWriter(self._csv_file, fieldnames=fields, extrasaction="ignore")
            if not exists:
                self._csv_writer.writeheader()
        assert self._csv_writer is not None and self._csv_file is not None
        self._csv_writer.writerow(row)
        self._csv_file.flush()

    def _on_step(self) -> bool:
        infos = self.locals.get("infos", ())
        dones = self.locals.get("dones", np.zeros(len(infos), dtype=bool))
        for index, (info, done) in enumerate(zip(infos, dones)):
            episode = self._episodes[index]
            episode.add(info)
            if not done:
                continue
            summary = episode.summary()
            episode.reset()
            for name, value in summary.items():
                if name != "slots":
                    self.logger.record_mean(f"{self.prefix}/{name}", value)
            entropy = _attention_entropy(self.model)
            if entropy is not None:
                self.logger.record_mean(f"{self.prefix}/attention_entropy", entropy)
            monitor = info.get("episode", {})
            row = {
                "timesteps": float(self.num_timesteps),
                "episode_reward": float(monitor.get("r", math.nan)),
                "episode_length": float(monitor.get("l", summary["slots"])),
                **summary,
            }
            if self.keep_history:
                self.history.append(row)
            self._write_row(row)
        return True

    def _on_training_end(self) -> None:
        if self._csv_file is not None:
            self._csv_file.close()
            self._csv_file, self._csv_writer = None, None


class OptionalWandbCallback(CallbackList):
    """``wandb.integration.sb3.WandbCallback`` while a wandb run is active, otherwise a no-op.

    rl_zoo3's ``--track`` calls ``wandb.init(sync_tensorboard=True)`` before it builds the YAML's
    ``callback:`` entries, but wandb's callback raises when no run exists. Listing this class instead
    keeps the same YAML valid for untracked runs and for ``-optimize`` trials.

    :param wandb_kwargs: keyword arguments of ``WandbCallback`` (``verbose``, ``model_save_path``,
        ``model_save_freq``, ``gradient_save_freq``, ``log``).
    """

    def __init__(self, **wandb_kwargs: Any) -> None:
        callbacks: list[BaseCallback] = []
        import wandb

        if wandb.run is not None:
            from wandb.integration.sb3 import WandbCallback

            callbacks.append(WandbCallback(**wandb_kwargs))
        super().__init__(callbacks)

    @property
    def active(self) -> bool:
        """Whether a ``WandbCallback`` is wrapped."""
        return bool(self.callbacks)
