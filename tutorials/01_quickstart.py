# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Quick start: the STAR-RIS UVAA env and HMCD
#
# This notebook walks through the project in five steps, every one visible:
#
# 1. make the environment `StarRisUvaa-v0`,
# 2. look at the physics of one time slot,
# 3. train HMCD briefly through the Stable-Baselines3 Python API,
# 4. evaluate it against the random baseline on the same seeds,
# 5. plot the learning curve and the UAV trajectories.
#
# The training budget is read from the environment variable `SB3_HMCD_TUTORIAL_TIMESTEPS`
# (default 3000 slots, a few minutes on a laptop CPU; the test suite runs this notebook with 150).
# For real runs use the rl-zoo launcher: `python -m sb3_hmcd.train --algo hmcd` (see the README).

# %%
import os

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import torch

import star_ris_uvaa
from sb3_hmcd import HMCD, RandomAgent
from sb3_hmcd.callbacks import DomainMetricsCallback, EpisodeMetrics

TIMESTEPS = int(os.environ.get("SB3_HMCD_TUTORIAL_TIMESTEPS", "3000"))
torch.set_num_threads(1)  # small networks: one thread is fastest on a CPU
print(f"training budget: {TIMESTEPS} slots")

# %% [markdown]
# ## 1. The environment
#
# `import star_ris_uvaa` registers `StarRisUvaa-v0`. Every field of `ScenarioConfig` is a keyword;
# here 4 UAVs instead of the paper's 8, so that the tutorial trains quickly. The STAR-RIS agent (ATSO,
# the paper's Algorithm 1) runs inside every step; the learner controls the UAVs only.

# %%
SCENARIO = {"n_uavs": 4}
env = gym.make(star_ris_uvaa.ENV_ID, **SCENARIO)
config = env.unwrapped.config
print("observation:", env.observation_space)  # eq. 18, normalised UAV and user positions
print("action:     ", env.action_space)  # eq. 19, 4 values in [-1, 1] per UAV
print(
    f"STAR-RIS {config.ris_rows} x {config.ris_cols} elements at {config.ris_center_m} m, "
    f"{config.horizon} slots of {config.slot_s} s per episode"
)

# %% [markdown]
# ## 2. One slot of physics
#
# Each UAV's action is (excitation weight, horizontal speed, heading, vertical speed), mapped from
# `[-1, 1]` onto physical units. We fly every UAV north (towards the STAR-RIS) at about the
# maximum-endurance speed `v_me`, with full excitation and no climb, and read the slot's outcome.

# %%
observation, info = env.reset(seed=0)
guidance = env.unwrapped.velocity_guidance
v_min, v_me, v_max = guidance["v_min"], guidance["v_me"], guidance["v_max"]
speed = 2 * (v_me - v_min) / (v_max - v_min) - 1  # the affine map of the action docs, inverted
per_uav = [1.0, speed, 0.5, 0.0]  # I = 1, v = v_me, heading = pi/2 (north), climb 0
action = np.tile(per_uav, config.n_uavs).astype(np.float32)
print("physical action of UAV 0:", env.unwrapped.to_physical(action)[0].round(2))

observation, reward, terminated, truncated, info = env.step(action)
print(
    f"sum rate {info['rate_bps'] / 1e6:.3f} Mbit/s "
    f"(user K by reflection {info['rate_k_bps'] / 1e6:.3f}, user J by transmission {info['rate_j_bps'] / 1e6:.3f})"
)
print(f"energy per UAV this slot (J): {np.round(info['energy_j'], 1)}")
print(
    f"STAR-RIS: ATSO objective {info['ris_objective']:.3g}, "
    f"mean reflection split {info['ris_reflection_split_mean']:.2f}"
)
print(f"team reward {reward:.3f}; per-UAV reward terms (eq. 21):")
for name, values in info["reward_terms"].items():
    print(f"  {name:<22} {np.mean(values):+.3f}")
print("constraints of eq. 17:", info["constraints"])

# %% [markdown]
# ## 3. Train HMCD
#
# HMCD is a Stable-Baselines3 off-policy algorithm (per-UAV actors, attention critics, adaptive
# velocity transition); its defaults are the paper's hyperparameters (lr 7e-4, gamma 0.90,
# tau 0.005, batch 256, alpha 0.01). We shorten the warm-up and the batch for the small budget.
# `DomainMetricsCallback` logs the domain metrics (`rollout/rate_mbps`, `rollout/energy_kj`, ...)
# through SB3's logger and keeps one row per episode in `callback.history`.

# %%
model = HMCD(
    "MlpPolicy",
    env,
    learning_starts=min(500, TIMESTEPS // 2),
    batch_size=128,
    seed=0,
    verbose=0,
)
callback = DomainMetricsCallback()
model.learn(TIMESTEPS, callback=callback)
last = dict(callback.history[-1]) if callback.history else {}
# the callback's `out_of_bounds` counts the moves the geofence clipped: the UAVs themselves stay in the box
last["clipped_moves"] = last.pop("out_of_bounds", 0)
print(f"{len(callback.history)} training episodes; last: {last}")

# %% [markdown]
# ## 4. Evaluate against the random baseline
#
# Both policies play the same seeded episodes; `EpisodeMetrics` turns the step infos into episode
# metrics with units (Mbit/s, kJ).

# %%
SEEDS = [1000, 1001]


def run_episodes(policy, seeds):
    """One episode per seed: (metrics with the reward, UAV track of shape (T + 1, N, 3))."""
    results = []
    for seed in seeds:
        observation, info = env.reset(seed=seed)
        metrics, total, track = EpisodeMetrics(), 0.0, [info["uav_positions"]]
        done = False
        while not done:
            action, _ = policy.predict(observation, deterministic=True)
            observation, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            metrics.add(info)
            total += reward
            track.append(info["uav_positions"])
        results.append(({**metrics.summary(), "reward": total}, np.stack(track)))
    return results


evaluation = {
    "HMCD": run_episodes(model, SEEDS),
    "RandomAgent": run_episodes(RandomAgent("MlpPolicy", env, seed=0), SEEDS),
}
print(f"{'policy':<12} {'sum rate Mbit/s':>16} {'energy kJ':>10} {'reward':>8}")
for name, results in evaluation.items():
    rate = np.mean([m["rate_mbps"] for m, _ in results])
    energy = np.mean([m["energy_kj"] for m, _ in results])
    total = np.mean([m["reward"] for m, _ in results])
    print(f"{name:<12} {rate:>16.3f} {energy:>10.1f} {total:>8.2f}")

# %% [markdown]
# ## 5. Plot
#
# Left: the training episodes' mean sum rate. Right: the top view of the first evaluation
# episode; the star is the STAR-RIS, the dashed box the UAV flight area.

# %%
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
steps = [row["timesteps"] for row in callback.history]
left.plot(steps, [row["rate_mbps"] for row in callback.history], "o-", label="HMCD training episodes")
left.axhline(
    np.mean([m["rate_mbps"] for m, _ in evaluation["RandomAgent"]]),
    ls="--",
    color="tab:red",
    label="RandomAgent (evaluation)",
)
left.set(xlabel="training timesteps", ylabel="mean sum rate (Mbit/s)")
left.legend()
track = evaluation["HMCD"][0][1]
for m in range(track.shape[1]):
    right.plot(track[:, m, 0], track[:, m, 1], lw=1)
    right.plot(*track[0, m, :2], "o", ms=4, color="gray")
(x0, x1), (y0, y1) = config.uav_area_x_m, config.uav_area_y_m
right.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", color="gray"))
right.plot(*config.ris_center_m[:2], "k*", ms=14)
right.set(xlabel="x (m)", ylabel="y (m)", title="HMCD, evaluation episode (top view)", aspect="equal")
plt.tight_layout()
plt.show()
