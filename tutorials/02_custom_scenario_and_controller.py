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
# # A custom scenario and your own STAR-RIS controller
#
# This notebook shows how to change the system the UAVs fly in and how to plug in your own STAR-RIS agent:
#
# 1. build a custom `ScenarioConfig` (every field is validated, with its unit and range),
# 2. write a STAR-RIS controller (the `RisController` interface: `name`, `reset`, `configure`),
# 3. register it with `register_controller` so that `ris_controller="maxmin"` works everywhere,
# 4. compare it with the built-in controllers on the same episodes,
# 5. look at one episode: a rendered frame and the interactive HTML viewer.
#
# Nothing is trained here: the UAVs fly the scripted `toward_ris` reference policy. It runs in about
# 10 seconds on a laptop CPU; the test suite runs it as a notebook and as a script (well under a minute
# each). The episode count is read from `SB3_HMCD_TUTORIAL_EPISODES` (default 3).

# %%
import os

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np

import star_ris_uvaa
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.episode import RecordEpisode
from star_ris_uvaa.physics.constants import TWO_PI
from star_ris_uvaa.ris_control import (
    CONTROLLER_NAMES,
    CophaseController,
    RisConfiguration,
    RisProblem,
    make_controller,
    register_controller,
)
from star_ris_uvaa.ris_control.base import effective_channels
from star_ris_uvaa.scripted import make_scripted_policy
from star_ris_uvaa.view import write_episode_html

EPISODES = int(os.environ.get("SB3_HMCD_TUTORIAL_EPISODES", "3"))
print(f"episodes per controller: {EPISODES}")

# %% [markdown]
# ## 1. A custom scenario
#
# `ScenarioConfig` is a frozen dataclass; `replace` returns a validated copy. Here: 4 UAVs in a smaller,
# lower flight box, a 4 x 4 STAR-RIS, 10 dB of extra blockage on the direct links (so that the STAR-RIS
# matters more), and 40-slot episodes. A wrong value raises `ValueError` naming the field and its range.

# %%
config = ScenarioConfig().replace(
    n_uavs=4,
    uav_area_x_m=(1470.0, 1530.0),
    uav_area_y_m=(1400.0, 1460.0),
    uav_altitude_m=(40.0, 60.0),
    ris_rows=4,
    ris_cols=4,
    direct_blockage_db=10.0,
    horizon=40,
)
print(f"{config.n_uavs} UAVs, {config.n_ris_elements} STAR-RIS elements, {config.horizon} slots")
try:
    config.replace(ris_rows=0)
except ValueError as error:
    print("rejected:", error)

# %% [markdown]
# ## 2. A STAR-RIS controller
#
# Each slot the env hands the controller a `RisProblem`: the per-element cascade channels of both users
# (`cascade`, shape `(2, N_S)`: row 0 the reflected user K, row 1 the transmitted user J), their direct
# channels, and the factor that turns a channel gain into an SNR. The controller returns the energy
# split `a^R` and the two phase vectors (eqs. 1-2). Its `configure` runs in numpy on both of the env's
# paths: only a controller that declares a compiled twin with `kernel()` (the built-in `atso` and
# `cophase` do) runs that instead when `fast_path=True`, the default.
#
# `MaxMinController` serves both users fairly. Every element is co-phased with its side's direct path, so
# that all contributions add up; the per-element splits `a_s(mu) = x_s^2 / (x_s^2 + mu^2 y_s^2)`
# (`x = |c_K|`, `y = |c_J|`) trace the best trade-offs between the two users, and it picks the `mu` that
# maximises the *smaller* of the two rates. (The built-in `cophase` walks the same curve to maximise
# their sum.)


# %%
def user_rates(problem: RisProblem, ris: RisConfiguration) -> np.ndarray:
    """Both users' rates (bit/s) under a configuration: B log2(1 + SNR) of the effective channels."""
    received = effective_channels(problem, ris.coefficients())
    return problem.bandwidth_hz * np.log2(1 + problem.snr_scale * np.abs(received) ** 2)


class MaxMinController:
    name = "maxmin"

    def __init__(self, points: int = 129) -> None:
        self.mu = np.logspace(-4, 4, points)[:, None]

    def reset(self, n_elements: int, rng: np.random.Generator) -> None:
        """No state between slots."""

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        x, y = np.abs(problem.cascade)
        splits = np.concatenate(
            [x**2 / np.maximum(x**2 + (self.mu * y) ** 2, 1e-300), [np.ones_like(x)], [np.zeros_like(x)]]
        )
        amplitude_k = np.abs(problem.direct[0]) + np.sqrt(splits) @ x
        amplitude_j = np.abs(problem.direct[1]) + np.sqrt(1 - splits) @ y
        weaker = np.log2(1 + problem.snr_scale * np.minimum(amplitude_k, amplitude_j) ** 2)
        best = splits[int(np.argmax(weaker))]
        phase_r = np.mod(np.angle(problem.direct[0]) - np.angle(problem.cascade[0]), TWO_PI)
        phase_t = np.mod(np.angle(problem.direct[1]) - np.angle(problem.cascade[1]), TWO_PI)
        ris = RisConfiguration(best, phase_r, phase_t, 0.0)
        return RisConfiguration(best, phase_r, phase_t, float(user_rates(problem, ris).min()))


# %% [markdown]
# ## 3. Register it
#
# `register_controller(name, factory)` adds the name to the values `ris_controller` accepts; the factory
# gets the scenario's config and returns a fresh controller for every env. (Register it in a module that
# your worker processes import too, e.g. one named in rl_zoo3's `--gym-packages`.)
#
# A controller can also wrap another one: `LoggedCophase` records every slot's problem while the
# analytic `cophase` agent acts, which the comparison below uses.

# %%
register_controller("maxmin", lambda config: MaxMinController(), overwrite=True)
problems: list[RisProblem] = []


class LoggedCophase(CophaseController):
    name = "logged_cophase"

    def configure(self, problem: RisProblem, rng: np.random.Generator) -> RisConfiguration:
        problems.append(problem)
        return super().configure(problem, rng)


register_controller("logged_cophase", lambda config: LoggedCophase(), overwrite=True)
print("ris_controller choices:", list(CONTROLLER_NAMES))

# %% [markdown]
# ## 4. Compare the controllers on the same slots
#
# The UAVs fly the scripted `toward_ris` policy (full excitation, to the face of the box nearest the
# STAR-RIS) for a few seeded episodes while `logged_cophase` records each slot's problem. Then every
# controller solves exactly those problems (the fading of a slot is drawn from the env's generator, so
# comparing whole episodes would also compare different channel draws).

# %%
SEEDS = [100 + i for i in range(EPISODES)]
env = gym.make(star_ris_uvaa.ENV_ID, config=config.replace(ris_controller="logged_cophase"))
policy = make_scripted_policy("toward_ris", env)
for seed in SEEDS:
    observation, _ = env.reset(seed=seed)
    done = False
    while not done:
        action, _ = policy.predict(observation)
        observation, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
print(f"{len(problems)} slot problems recorded")

rng = np.random.default_rng(0)
print(f"{'controller':<10} {'sum rate Mbit/s':>16} {'weaker user Mbit/s':>19} {'mean a^R':>9}")
for name in ["atso", "cophase", "fixed", "random", "maxmin"]:
    controller = make_controller(config.replace(ris_controller=name))
    controller.reset(config.n_ris_elements, rng)
    chosen = [controller.configure(problem, rng) for problem in problems]
    rates = np.array([user_rates(problem, ris) for problem, ris in zip(problems, chosen)]) / 1e6
    split = np.mean([ris.reflection_split.mean() for ris in chosen])
    print(f"{name:<10} {rates.sum(axis=1).mean():>16.3f} {rates.min(axis=1).mean():>19.3f} {split:>9.2f}")

# %% [markdown]
# `cophase` has the highest sum rate (it is the sum-rate optimum of each slot up to its grid), `atso`
# (the paper's Algorithm 1) comes close to it, and `maxmin` has the highest rate of the weaker user at
# the cost of some sum rate: the two objectives put the energy split in different places.
#
# ## 5. Look at one episode
#
# `render_mode="rgb_array"` gives a frame per slot (what `RecordVideo` records); `RecordEpisode` saves
# the episode, and `write_episode_html` (or `python -m star_ris_uvaa.view FILE.npz`) turns it into a
# self-contained interactive page: 3D tracks, the STAR-RIS split, a slot slider and the rate plots.
# Several files make one page that shows them side by side (two controllers or policies on the same seed):
# `python -m star_ris_uvaa.view a.npz b.npz --out compare.html` (`--plotlyjs directory` keeps pages small).

# %%
env = RecordEpisode(
    gym.make(star_ris_uvaa.ENV_ID, config=config.replace(ris_controller="maxmin"), render_mode="rgb_array"),
    "episodes",
    label="maxmin STAR-RIS, toward_ris UAVs",
)
policy = make_scripted_policy("toward_ris", env)
observation, _ = env.reset(seed=SEEDS[0])
for _ in range(config.horizon // 2):
    observation, *_ = env.step(policy.predict(observation)[0])
frame = env.render()
for _ in range(config.horizon - config.horizon // 2):
    observation, *_ = env.step(policy.predict(observation)[0])
page = write_episode_html(env.saved[0], "episodes/maxmin.html", title="tutorial 02: maxmin controller")
print(f"episode file {env.saved[0]}, viewer {page} (open it in a browser)")

plt.figure(figsize=(8, 6.4))
plt.imshow(frame)
plt.axis("off")
plt.title(f"slot {config.horizon // 2} of the maxmin episode")
plt.show()
