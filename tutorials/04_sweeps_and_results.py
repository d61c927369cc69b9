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
# # Reproduce a paper figure with the sweep runner
#
# The paper's experiments are registered in `experiments.sweep_specs.EXPERIMENTS` (Fig. 2(c) is
# `convergence`, Figs. 3-4 `uav_count`, Fig. 5 `ris_size`, ...). This notebook goes from a sweep to the
# report, on a budget small enough for a laptop:
#
# 1. run a tiny `convergence` sweep (Ray Tune, on this machine): HMCD trained, Random and hover
#    evaluated, two seeds each;
# 2. the same command on a Ray cluster (shown, not run);
# 3. aggregate the result files with `experiments.stats` (IQM and mean with 95 % bootstrap CIs);
# 4. rebuild the report (`results.md`, the claims table, the figures) into a temporary docs folder;
# 5. write the interactive 3D viewer page of one episode.
#
# Everything is written under a fresh temporary folder (printed below; `SB3_HMCD_TUTORIAL_DIR` picks
# its parent), never into the repository. `--quick` is the tests' tiny scenario (2 UAVs, a 2 x 3
# STAR-RIS, 20-slot episodes, 100 training slots): the numbers show how the pipeline works, not which
# algorithm is better. It takes under a minute (55 s on two busy cores), most of it Ray starting workers.

# %% [markdown]
# The `experiments` package lives at the repository's root and is not installed: run as a script, or started
# from `tutorials/` (Jupyter's default) or the root, the next cell finds it; elsewhere put the root on
# `PYTHONPATH`.

# %%
# ruff: noqa: E402 (the imports of the next cell need the path set here)
import sys
from pathlib import Path

script = [Path(globals()["__file__"]).resolve().parent] if "__file__" in globals() else []  # run as a script
for folder in (*script, *(script[0].parents if script else ()), Path.cwd(), *Path.cwd().parents):
    if (folder / "experiments" / "sweep.py").is_file():
        sys.path.insert(0, str(folder))
        break

# %%
import os
import shlex
import tempfile

import gymnasium as gym
import matplotlib.pyplot as plt

import star_ris_uvaa
from experiments import report, stats
from experiments.commands import report as report_command
from experiments.commands import sweep as sweep_command
from experiments.sweep_specs import EXPERIMENTS, QUICK_SCENARIO
from star_ris_uvaa.episode import load_episode
from star_ris_uvaa.scripted import make_scripted_policy
from star_ris_uvaa.view import write_episode_html

OUT = Path(tempfile.mkdtemp(prefix="sb3_hmcd_tutorial04_", dir=os.environ.get("SB3_HMCD_TUTORIAL_DIR")))
RESULTS, STORAGE, DOCS = OUT / "results", OUT / "tune", OUT / "docs"
print(f"output folder: {OUT}")
print(f"convergence ({EXPERIMENTS['convergence'].figure}): default algorithms {EXPERIMENTS['convergence'].algos}")

# %% [markdown]
# ## 1. A tiny sweep on this machine
#
# Every (algorithm, seed) is one Ray Tune trial: it trains through the zoo config and SB3's `learn`,
# checkpoints, and is evaluated on the shared evaluation seeds (10 episodes). Without `--address` Ray
# starts here with `--workers` CPUs, so that many trials run at once. Each finished trial's
# `result.json` lands in `<results>/convergence/<label>/seed_<s>/`, beside a `summary.json`.
#
# `sweep_command.main(argv)` (`experiments.commands.sweep`) is the command line `python -m experiments sweep ...`
# called in this process (the Python API below it is `experiments.sweep.run_sweep(experiment, specs, ...)`).
# Running the same command again finds its Tune experiment finished and repeats nothing.

# %%
argv = [
    "convergence",
    "--quick",
    "--seeds",
    "0",
    "1",
    "--algos",
    "hmcd",
    "random",
    "hover",
    "--workers",
    "2",
    "--results",
    str(RESULTS),
    "--storage",
    str(STORAGE),
]
print("python -m experiments sweep", shlex.join(argv))

# %% [markdown]
# The sweep prints one line per trial state change, then its summary. (Tune may clear the output of the
# cell that starts it in Jupyter, hence the command in a cell of its own.)

# %%
os.environ.pop("RAY_ADDRESS", None)  # a local Ray instance, even where a cluster address is set
summary = sweep_command.main(argv)
print("trials:", [(t["run_name"], t["status"]) for t in summary["trials"]])

# %% [markdown]
# ## 2. The same sweep on a Ray cluster (not run here)
#
# Start Ray on every node, with the repository at the same path and the project installed on each
# (`make install`):
#
# ```bash
# ray start --head --port=6379                 # on the head node
# ray start --address=<head-ip>:6379           # on each worker node
# ```
#
# then run the same command on the head node with the cluster's address and a storage every node can
# reach (an NFS path, or an `s3://` / `gs://` URI):
#
# ```bash
# python -m experiments sweep convergence --seeds 0 1 2 3 4 --timesteps 300000 \
#     --address auto --storage /shared/tune --results results
# ```
#
# (`RAY_ADDRESS=ray://head:10001` works instead of `--address`.) Trials checkpoint every
# `--checkpoint-every` slots; a trial whose worker dies restarts from its checkpoint, and rerunning the
# command after the driver died resumes the sweep without repeating finished trials.
#
# ## 3. Aggregate with `experiments.stats`
#
# The unit of evidence is the training seed: each seed's evaluation episodes are averaged within it, and
# the point estimates (mean, interquartile mean) and 95 % CIs are over those per-seed scores: rliable's
# bootstrap over seeds (seeded, so the same files give the same numbers) and Student's t-interval beside
# it. With two seeds the intervals are wide (the t-interval with one degree of freedom very wide); the
# scripted `hover` policy is deterministic, so its seeds agree and its CI collapses. Differences give
# Welch's p-value.

# %%
results = report.load_results(RESULTS)["convergence"]
scores = {}
print(f"{'configuration':<14} {'n seeds':>8} {'reward mean [bootstrap CI]':>28} {'t-interval':>20}")
for label, items in stats.group_results(results).items():
    scores[label] = stats.units(items, "episode_reward")
    ci = stats.interval(scores[label])
    mean = f"{ci['mean']:.2f} [{ci['mean_low']:.2f}, {ci['mean_high']:.2f}]"
    t_interval = f"[{ci['t_low']:.2f}, {ci['t_high']:.2f}]"
    print(f"{label:<14} {ci['n']:>8} {mean:>28} {t_interval:>20}")
gain = stats.difference_interval(scores["hmcd"], scores["random"])
print(
    "HMCD vs Random, relative gain of the mean reward:",
    f"{gain['value']:+.1%} [{gain['low']:+.1%}, {gain['high']:+.1%}], Welch p = {gain['p']:.2g}",
)

# %% [markdown]
# ## 4. Rebuild the report
#
# `python -m experiments report --results RESULTS --docs DOCS` (here `report_command.main([...])`; the
# function is `experiments.report.build_report`) writes `DOCS/results.md`: the paper's Sec. VI-C claims
# beside the measured values and a verdict, then one table per experiment ("not run" where there are no
# result files), and the figures under `DOCS/figures/`. Only the convergence ranking can be checked with
# these three configurations; the other claims need MASAC, MADDPG, SAL or the other experiments. A claim
# is judged only from at least five seeds per configuration whose learners pass the convergence gate
# (their evaluation curve has flattened, and they beat the strongest scripted reference): with two seeds
# of 100 training slots the verdict reads *too few seeds*, and the gate column says what else is missing.

# %%
written = report_command.main(["--results", str(RESULTS), "--docs", str(DOCS)])
claims = [row for row in written["claims"] if row["verdict"] != "not run"]
print(f"{len(written['claims'])} claims, {len(claims)} checked by these result files:")
for row in claims:
    cells = [row["claim"], row["scenario"], row["measured"], row["budget"], row["gate"], f"**{row['verdict']}**"]
    print("| " + " | ".join(cells) + " |")
lines = Path(written["markdown"]).read_text().splitlines()
section = lines[lines.index("## convergence (Fig. 2(c))") :]
print(
    "\n".join(section[: section.index("The commands that made these files (rerunning one skips its finished trials):")])
)
figure = Path(written["figures"]["convergence"][0])
print(f"figures: {[Path(p).name for p in written['figures']['convergence']]}")

plt.figure(figsize=(9, 5.5))
plt.imshow(plt.imread(figure))
plt.axis("off")
plt.show()

# %% [markdown]
# ## 5. Look at one episode in the 3D viewer
#
# `record_episodes=FOLDER` (a keyword of the env, like `render_mode`) saves every finished episode as
# `FOLDER/episode_<index>.npz`; here the UAVs fly the scripted `toward_ris` policy on the sweep's tiny
# scenario. `write_episode_html` (or `python -m star_ris_uvaa.view FILE.npz`) turns the file into one
# self-contained HTML page: 3D tracks, the STAR-RIS split, a slot slider and the rate plots. The same
# keyword records what a trained agent does: `python -m sb3_hmcd.enjoy --algo hmcd --exp-id 1
# --env-kwargs record_episodes:"'episodes'"`.

# %%
env = gym.make(star_ris_uvaa.ENV_ID, **QUICK_SCENARIO, record_episodes=OUT / "episodes")
policy = make_scripted_policy("toward_ris", env)
observation, _ = env.reset(seed=100000)
done = False
while not done:
    observation, _, terminated, truncated, _ = env.step(policy.predict(observation)[0])
    done = terminated or truncated
(episode_file,) = env.unwrapped.recorded_episodes
episode = load_episode(episode_file)
page = write_episode_html(episode, OUT / "episodes" / "toward_ris.html", title="tutorial 04: toward_ris UAVs")
print(f"episode {episode_file.name}: {episode.n_slots} slots, {episode.n_uavs} UAVs")
print(f"viewer: {page} (open it in a browser)")
