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
# # HMCD ablations, and the PettingZoo view with another library
#
# 1. **Ablations** of HMCD's parts on a tiny scenario (2 UAVs, a 2 x 3 STAR-RIS, 20-slot episodes):
#    the full algorithm; `attention=False` (centralised MLP critics instead of the attention critics of
#    eqs. 27-28); `velocity_transition=False` (no adaptive velocity transition, eq. 29); and a single
#    critic per UAV, `policy_kwargs=dict(n_critics=1)`, instead of SAC's clipped double Q.
# 2. **The PettingZoo view** trained by a library that knows nothing about this project: SuperSuit turns
#    `star_ris_uvaa.parallel_env()` into a vector env with one entry per UAV, and Stable-Baselines3's
#    plain `SAC` learns one policy shared by all UAVs, each UAV acting on the global state with its own
#    reward (parameter-sharing independent learners).
#
# The budget is read from `SB3_HMCD_TUTORIAL_TIMESTEPS` (default 2000 slots per run, a few minutes on a
# laptop CPU); the test suite runs this notebook and the script with 150 slots, well under a minute each.
# At such budgets the numbers below show that every variant runs, not which one is better: compare
# them with `python -m experiments figure convergence` budgets and several seeds for that.

# %%
import os

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import supersuit
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.utils import set_random_seed

import star_ris_uvaa
from sb3_hmcd import HMCD
from sb3_hmcd.callbacks import EpisodeMetrics

TIMESTEPS = int(os.environ.get("SB3_HMCD_TUTORIAL_TIMESTEPS", "2000"))
TINY = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
SEEDS = [2000, 2001]
torch.set_num_threads(1)
print(f"training budget: {TIMESTEPS} slots per run")

# %% [markdown]
# ## 1. Ablations
#
# Every variant gets the same budget, warm-up and seed; `learning_starts` and `batch_size` are
# shortened for the tiny budget (the paper's other hyperparameters are HMCD's defaults).

# %%
VARIANTS = {
    "HMCD": {},
    "no attention": {"attention": False},
    "no velocity transition": {"velocity_transition": False},
    "one critic": {"policy_kwargs": {"n_critics": 1}},
}


def evaluate(predict, seeds=SEEDS) -> dict[str, float]:
    """Deterministic episodes of the centralised env; mean team reward and sum rate over ``seeds``."""
    env = gym.make(star_ris_uvaa.ENV_ID, **TINY)
    rewards, rates = [], []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        metrics, total, done = EpisodeMetrics(), 0.0, False
        while not done:
            observation, reward, terminated, truncated, info = env.step(predict(observation))
            done = terminated or truncated
            metrics.add(info)
            total += reward
        rewards.append(total)
        rates.append(metrics.summary()["rate_mbps"])
    return {"reward": float(np.mean(rewards)), "rate_mbps": float(np.mean(rates))}


ablations = {}
for name, options in VARIANTS.items():
    model = HMCD(
        "MlpPolicy",
        gym.make(star_ris_uvaa.ENV_ID, **TINY),
        learning_starts=min(100, TIMESTEPS // 2),
        batch_size=64,
        seed=0,
        verbose=0,
        **options,
    )
    model.learn(TIMESTEPS)
    critic = model.policy.critic
    ablations[name] = evaluate(lambda obs, model=model: model.predict(obs, deterministic=True)[0])
    print(
        f"{name:<24} {type(critic).__name__:<17} n_critics {critic.n_critics}  velocity transition "
        f"{model.velocity_transition!s:<5}  reward {ablations[name]['reward']:8.2f}  "
        f"sum rate {ablations[name]['rate_mbps']:.3f} Mbit/s"
    )

# %% [markdown]
# ## 2. The PettingZoo view through SuperSuit and plain SAC
#
# `pettingzoo_env_to_vec_env_v1` makes a vector env whose entries are the UAVs (same observation and
# action spaces); `concat_vec_envs_v1(..., base_class="stable_baselines3")` gives it SB3's `VecEnv`
# interface. The actions are the parallel env's physical ones in the config's frame (`horizontal_action`,
# Cartesian by default: excitation, velocity `(v_x, v_y)` in m/s, climb in m/s; `normalised_actions=True`
# gives the centralised view's `[-1, 1]` block instead); each entry's reward is that UAV's reward of eq. 21.

# %%
parallel = star_ris_uvaa.parallel_env(**TINY)
parallel.reset(seed=0)  # seeds the env's generator; SuperSuit's vector env has no seed() for SB3 to call
vec = supersuit.concat_vec_envs_v1(supersuit.pettingzoo_env_to_vec_env_v1(parallel), 1, base_class="stable_baselines3")
print(f"{vec.num_envs} vector entries (one per UAV), observation {vec.observation_space.shape}")
print(f"per-UAV physical action space {vec.action_space}")
set_random_seed(0)  # torch and numpy, as SB3's seed= would
shared = SAC("MlpPolicy", vec, learning_starts=min(100, TIMESTEPS // 2), batch_size=64, verbose=0)
shared.learn(TIMESTEPS)  # TIMESTEPS vector steps: TIMESTEPS slots, one transition per UAV each

# The shared policy flies every UAV of the centralised env (same frame): its actions are mapped to [-1, 1].
low, high = parallel.action_space("uav_0").low, parallel.action_space("uav_0").high


def shared_predict(observation: np.ndarray) -> np.ndarray:
    physical, _ = shared.predict(np.tile(observation, (TINY["n_uavs"], 1)), deterministic=True)
    return (2 * (physical - low) / (high - low) - 1).reshape(-1).astype(np.float32)


ablations["SuperSuit + SAC (shared)"] = evaluate(shared_predict)
print(f"SuperSuit + SAC (shared): reward {ablations['SuperSuit + SAC (shared)']['reward']:.2f}")

# %% [markdown]
# ## 3. Compare
#
# The mean team reward of the deterministic evaluation episodes (the same seeds for every policy).

# %%
names = list(ablations)
fig, axis = plt.subplots(figsize=(8, 3.5))
axis.barh(names, [ablations[n]["reward"] for n in names], color=["tab:blue"] * len(VARIANTS) + ["tab:green"])
axis.set(xlabel=f"evaluation team reward ({len(SEEDS)} episodes, {TIMESTEPS} training slots)")
axis.invert_yaxis()
plt.tight_layout()
plt.show()
