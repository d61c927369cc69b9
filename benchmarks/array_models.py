"""The two array models side by side (docs/modelling.md sec. 3): what ``array_model="exact"`` changes.

Usage::

    python -m benchmarks.array_models                  # 1000 swarm draws, 10 evaluation episodes per policy
    python -m benchmarks.array_models --episodes 2 --draws 50

Prints two markdown tables: the gains ``4 pi |AF|^2 / int |AF|^2`` of a full-excitation swarm placed
uniformly in the default flight box, toward the STAR-RIS centre, on its elements (mean over elements) and
toward user K (uniform in its region), under both models; and the sum rate and reward of ``hover``,
``toward_ris`` and random actions on the evaluation episodes (``experiments.evaluation.eval_seeds``).
The slot cost of both models is in the env section of ``python -m benchmarks.run_all``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.config import ARRAY_MODELS
from star_ris_uvaa.scenario import Scenario

GAIN_NAMES = ("ris_centre", "ris_elements", "user_k")
"""The gains :func:`swarm_gains` reports."""


def swarm_gains(scenario: Scenario, positions: np.ndarray, user_positions: np.ndarray) -> dict[str, float]:
    """Gains of a full-excitation swarm (``I_m = 1``) under the scenario's array model.

    The gain toward a point is ``4 pi |AF|^2 / int |AF|^2`` with the AF relative to the UVAA centre's path
    loss: at the STAR-RIS centre (its first element, where the UPA response is 1), averaged over its elements,
    and toward user K.

    :param scenario: the scenario (its ``array_model`` and steering).
    :param positions: UAV positions, shape ``(N, 3)`` (m).
    :param user_positions: ``(x, y)`` of users K and J, shape ``(2, 2)`` (m).
    :return: the linear gains by :data:`GAIN_NAMES`.
    """
    links = scenario.uvaa_links(positions, np.ones(len(positions)), user_positions)
    path_loss = np.sqrt(scenario.reference_gain * links.uvaa_dist[0] ** -scenario.config.path_loss_exponent_uav_ris)
    on_elements = np.abs(links.uvaa_ris / path_loss) ** 2
    scale = 4.0 * np.pi / links.integral
    return {
        "ris_centre": float(scale * on_elements[0]),
        "ris_elements": float(scale * on_elements.mean()),
        "user_k": float(scale * abs(links.af_users[0]) ** 2),
    }


def gain_statistics(draws: int, seed: int = 0, **overrides: Any) -> dict[str, dict[str, dict[str, float]]]:
    """Mean and median of :func:`swarm_gains` over ``draws`` swarms and user positions (the same under both models),
    and the correlation over the draws between the two models' gains.

    :return: ``{model: {gain name: {"mean", "median"}}}``; the exact model's entries also have ``"correlation"``.
    """
    scenarios = {model: Scenario(ScenarioConfig(array_model=model, **overrides)) for model in ARRAY_MODELS}
    config = scenarios[ARRAY_MODELS[0]].config
    scn = scenarios[ARRAY_MODELS[0]]
    rng = np.random.default_rng(seed)
    found: dict[str, dict[str, list[float]]] = {model: {name: [] for name in GAIN_NAMES} for model in ARRAY_MODELS}
    for _ in range(draws):
        positions = scn.area_low + rng.random((config.n_uavs, 3)) * (scn.area_high - scn.area_low)
        users = scn.user_regions[:, 0] + rng.random((2, 2)) * (scn.user_regions[:, 1] - scn.user_regions[:, 0])
        for model, scenario in scenarios.items():
            for name, value in swarm_gains(scenario, positions, users).items():
                found[model][name].append(value)
    out: dict[str, dict[str, dict[str, float]]] = {
        model: {name: {"mean": float(np.mean(v)), "median": float(np.median(v))} for name, v in gains.items()}
        for model, gains in found.items()
    }
    far, exact = (found[model] for model in ARRAY_MODELS)
    for name in GAIN_NAMES:  # do the two models rank the same placements alike? (nan where one barely varies)
        varies = min(np.std(far[name]) / np.mean(far[name]), np.std(exact[name]) / np.mean(exact[name])) > 1e-3
        correlation = float(np.corrcoef(far[name], exact[name])[0, 1]) if varies else float("nan")
        out[ARRAY_MODELS[1]][name]["correlation"] = correlation
    return out


def rate_statistics(episodes: int) -> dict[str, dict[str, dict[str, float]]]:
    """Sum rate (Mbit/s) and episode reward of ``hover``, ``toward_ris`` and random actions under both models,
    on the same evaluation episodes: ``{model: {policy: {"rate_mbps", "reward"}}}`` (means over episodes)."""
    import gymnasium as gym

    import star_ris_uvaa
    from experiments.evaluation import eval_seeds, evaluate
    from sb3_hmcd import RandomAgent
    from star_ris_uvaa.scripted import make_scripted_policy

    out: dict[str, dict[str, dict[str, float]]] = {}
    for model in ARRAY_MODELS:
        env_kwargs: dict[str, Any] = {"array_model": model}
        reference_env = gym.make(star_ris_uvaa.ENV_ID, **env_kwargs)
        policies = {
            "hover": make_scripted_policy("hover", reference_env),
            "toward_ris": make_scripted_policy("toward_ris", reference_env),
            "random": RandomAgent("MlpPolicy", reference_env, seed=0),
        }
        out[model] = {}
        for name, policy in policies.items():
            found = evaluate(policy, env_kwargs, eval_seeds(episodes))  # type: ignore[arg-type]
            out[model][name] = {
                "rate_mbps": float(np.mean([e["rate_mbps"] for e in found])),
                "reward": float(np.mean([e["episode_reward"] for e in found])),
            }
        reference_env.close()
    return out


def markdown(gains: dict[str, Any], rates: dict[str, Any] | None, draws: int, episodes: int) -> str:
    """The two tables (the rate table only when ``rates`` is given)."""
    far, exact = ARRAY_MODELS
    lines = [
        f"Gains of a full-excitation swarm, {draws} draws (mean / median):",
        "",
        f"| gain | `{far}` | `{exact}` | ratio of means | correlation over draws |",
        "|---|---|---|---|---|",
    ]
    for name in GAIN_NAMES:
        a, b = gains[far][name], gains[exact][name]
        correlation = "-" if np.isnan(b["correlation"]) else f"{b['correlation']:.2f}"
        lines.append(
            f"| {name} | {a['mean']:.2f} / {a['median']:.2f} | {b['mean']:.2f} / {b['median']:.2f} "
            f"| {b['mean'] / a['mean']:.2f} | {correlation} |"
        )
    if rates is not None:
        lines += [
            "",
            f"Sum rate (Mbit/s) and episode reward, {episodes} evaluation episodes:",
            "",
            f"| policy | rate `{far}` | rate `{exact}` | reward `{far}` | reward `{exact}` |",
            "|---|---|---|---|---|",
        ]
        for policy in rates[far]:
            a, b = rates[far][policy], rates[exact][policy]
            lines.append(
                f"| {policy} | {a['rate_mbps']:.2f} | {b['rate_mbps']:.2f} | {a['reward']:.1f} | {b['reward']:.1f} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    parser.add_argument("--draws", type=int, default=1000, help="swarm and user draws for the gain table")
    parser.add_argument("--episodes", type=int, default=10, help="evaluation episodes per policy and model (0: none)")
    args = parser.parse_args(argv)
    gains = gain_statistics(args.draws)
    rates = rate_statistics(args.episodes) if args.episodes > 0 else None
    print(markdown(gains, rates, args.draws, args.episodes), end="")


if __name__ == "__main__":
    main()
