"""Peak memory of a short HMCD training run, in its own process (``python -m benchmarks.bench_memory``).

Prints one JSON line: the peak RSS (``VmHWM``) after the imports, after building the learner and after
``learn``, the replay buffer's array sizes (what it actually stores) against the formula
``buffer_size * n_envs * (2 obs_dim + act_dim + 3 + N) * 4`` bytes (float32 observations, next
observations, actions, reward, done, timeout and the N per-agent rewards). ``np.zeros`` commits
pages only when written, so the resident share of the buffer grows with the transitions stored.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from experiments.cli import plain_text


def _max_rss_bytes() -> int:
    """Peak resident set size of this process (bytes).

    Linux: ``VmHWM`` of ``/proc/self/status``, the high-water mark of this process image. Not
    ``ru_maxrss``, which survives ``exec`` and so starts at the parent's RSS in a child process.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    scale = 1 if sys.platform == "darwin" else 1024  # ru_maxrss: bytes on macOS, KiB on Linux
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * scale


def memory_section(timesteps: int, buffer_size: int, learning_starts: int, timeout_s: float) -> dict[str, Any]:
    """The suite's ``memory`` section: :func:`main` in a fresh process (its peak RSS is the run's alone)."""
    command = [
        sys.executable,
        "-m",
        "benchmarks.bench_memory",
        "--timesteps",
        str(timesteps),
        "--buffer-size",
        str(buffer_size),
        "--learning-starts",
        str(learning_starts),
    ]
    try:
        done = subprocess.run(
            command,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            check=False,
            cwd=Path(__file__).resolve().parent.parent,
        )
    except subprocess.TimeoutExpired:
        return {"status": "error", "note": f"memory probe exceeded {timeout_s} s", "command": " ".join(command)}
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        return {"status": "error", "note": (done.stderr or done.stdout)[-2000:], "command": " ".join(command)}
    return {"status": "ok", **json.loads(lines[-1]), "command": " ".join(command[1:])}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=plain_text(__doc__))
    parser.add_argument("--timesteps", type=int, default=1500)
    parser.add_argument("--buffer-size", type=int, default=100_000)
    parser.add_argument("--learning-starts", type=int, default=500)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--hidden", type=int, default=256, help="net_arch = [hidden, hidden], as bench_learner")
    args = parser.parse_args(argv)

    import gymnasium
    import numpy as np
    import torch

    import star_ris_uvaa

    torch.set_num_threads(args.threads)
    from sb3_hmcd import HMCD

    rss_imports = _max_rss_bytes()
    env = gymnasium.make(star_ris_uvaa.ENV_ID)
    model = HMCD(
        "MlpPolicy",
        env,
        buffer_size=args.buffer_size,
        learning_starts=args.learning_starts,
        batch_size=args.batch_size,
        seed=0,
        verbose=0,
        policy_kwargs={"net_arch": [args.hidden, args.hidden]},
    )
    rss_built = _max_rss_bytes()
    start = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    seconds = time.perf_counter() - start
    buffer = model.replay_buffer
    assert buffer is not None
    arrays = {name: value for name, value in vars(buffer).items() if isinstance(value, np.ndarray)}
    obs_dim = int(np.prod(env.observation_space.shape or ()))
    act_dim = int(np.prod(env.action_space.shape or ()))
    n_agents = int(env.unwrapped.n_agents)  # type: ignore[attr-defined]
    per_agent = 1 if "agent_rewards" in arrays else 0
    formula = buffer.buffer_size * buffer.n_envs * (2 * obs_dim + act_dim + 3 + per_agent * n_agents) * 4
    result = {
        "algorithm": "HMCD",
        "timesteps": args.timesteps,
        "gradient_steps": max(0, args.timesteps - args.learning_starts),
        "hidden": args.hidden,
        "batch_size": args.batch_size,
        "learn_s": seconds,
        "buffer_size": buffer.buffer_size,
        "obs_dim": obs_dim,
        "act_dim": act_dim,
        "n_agents": n_agents,
        "buffer_arrays": {
            name: {"shape": list(a.shape), "dtype": str(a.dtype), "bytes": int(a.nbytes)} for name, a in arrays.items()
        },
        "buffer_bytes": int(sum(a.nbytes for a in arrays.values())),
        "buffer_formula_bytes": int(formula),
        "formula": "buffer_size * n_envs * (2 * obs_dim + act_dim + 3 + N) * 4"
        if per_agent
        else "buffer_size * n_envs * (2 * obs_dim + act_dim + 3) * 4",
        "max_rss_after_imports_bytes": rss_imports,
        "max_rss_after_build_bytes": rss_built,
        "max_rss_peak_bytes": _max_rss_bytes(),
    }
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
