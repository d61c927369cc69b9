"""What rendering costs next to the simulator: env steps/s, frames/s, their ratio, a recorded episode.

Usage: ``python -m benchmarks.bench_render [--steps 400] [--repeats 5] [key=value ...]`` (the keys are
:class:`star_ris_uvaa.ScenarioConfig` overrides; default: the paper's scenario).

Prints and returns

- ``env_steps_per_s``: slots per second of ``StarRisUvaa-v0`` without a render mode (random actions);
- ``frames_per_s``: ``render()`` calls per second of a ``render_mode="rgb_array"`` env (a frame after every
  slot, the frame alone timed);
- ``frames_per_env_step``: their ratio (above 1: a frame costs less than a slot);
- ``plain_episode_s`` / ``recorded_episode_s``: one whole episode without rendering, and the same
  episode under Gymnasium's ``RecordVideo`` (frames and the mp4 encoding included);
- ``frames_share_of_recording``: the frames' part of ``recorded_episode_s`` (``horizon + 1`` frames at
  ``frames_per_s``); the rest is the simulator and, mostly, moviepy's encoding.

The median over ``--repeats`` is reported (the machine is shared). No figure is asserted anywhere: the
numbers depend on the machine and its load (docs/visualisation.md has a measured run).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

import star_ris_uvaa
from benchmarks.common import load_average
from experiments.cli import parse_overrides, plain_text


def _actions(env: gym.Env, count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    assert shape is not None
    return rng.uniform(-1.0, 1.0, (count, *shape)).astype(np.float32)


def steps_per_second(overrides: dict[str, Any], steps: int) -> float:
    env = gym.make(star_ris_uvaa.ENV_ID, **overrides)
    env.reset(seed=0)
    actions = _actions(env, steps)
    start = time.perf_counter()
    for action in actions:
        if env.step(action)[3]:
            env.reset()
    return steps / (time.perf_counter() - start)


def frames_per_second(overrides: dict[str, Any], steps: int) -> float:
    env = gym.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array", **overrides)
    env.reset(seed=0)
    env.render()  # the background and the glyphs are drawn once, on the first frame
    rendering = 0.0
    for action in _actions(env, steps):
        if env.step(action)[3]:
            env.reset()
        start = time.perf_counter()
        env.render()
        rendering += time.perf_counter() - start
    return steps / rendering


def episode_seconds(overrides: dict[str, Any], record: bool) -> float:
    from gymnasium.wrappers import RecordVideo

    with tempfile.TemporaryDirectory() as folder:
        env = gym.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array" if record else None, **overrides)
        if record:
            env = RecordVideo(env, f"{folder}/videos", episode_trigger=lambda episode: True, disable_logger=True)
        actions = _actions(env, env.unwrapped.config.horizon)  # type: ignore[attr-defined]
        start = time.perf_counter()
        env.reset(seed=0)
        for action in actions:
            env.step(action)
        env.close()  # RecordVideo encodes the mp4 here
        return time.perf_counter() - start


def run(overrides: dict[str, Any], steps: int, repeats: int) -> dict[str, Any]:
    """Every figure of the module docstring (medians over ``repeats``)."""
    episode_seconds(overrides, record=True)  # warm-up: numba kernels, fonts, moviepy
    load_start = load_average()
    env_rate = statistics.median(steps_per_second(overrides, steps) for _ in range(repeats))
    frame_rate = statistics.median(frames_per_second(overrides, steps) for _ in range(repeats))
    plain = statistics.median(episode_seconds(overrides, record=False) for _ in range(repeats))
    recorded = statistics.median(episode_seconds(overrides, record=True) for _ in range(repeats))
    horizon = star_ris_uvaa.ScenarioConfig(**overrides).horizon
    return {
        "scenario": overrides or "default",
        "steps": steps,
        "repeats": repeats,
        "env_steps_per_s": env_rate,
        "frames_per_s": frame_rate,
        "frames_per_env_step": frame_rate / env_rate,
        "plain_episode_s": plain,
        "recorded_episode_s": recorded,
        "frames_share_of_recording": (horizon + 1) / frame_rate / recorded,
        "load_average": {"start": load_start, "end": load_average()},
    }


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(
        description=plain_text(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=400, help="slots (and frames) per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("overrides", nargs="*", help="ScenarioConfig overrides as key=value")
    args = parser.parse_args(argv)
    result = run(parse_overrides(args.overrides), args.steps, args.repeats)
    print(f"scenario {result['scenario']}, {args.steps} slots x {args.repeats} repeats (medians)")
    print(f"  env steps/s (no rendering)   {result['env_steps_per_s']:10.0f}")
    print(f"  frames/s (rgb_array render)  {result['frames_per_s']:10.0f}")
    print(f"  frames per env step          {result['frames_per_env_step']:10.2f}")
    print(f"  one episode, plain           {result['plain_episode_s']:10.3f} s")
    print(f"  one episode, RecordVideo     {result['recorded_episode_s']:10.3f} s (frames + mp4 encoding)")
    print(f"  frames' share of it          {100 * result['frames_share_of_recording']:10.1f} %")
    print(f"  load average {result['load_average']['start']} -> {result['load_average']['end']}")
    return result


if __name__ == "__main__":
    main()
