"""The references command: the search writes a parameters file that best_scripted loads."""

from __future__ import annotations

import json
from pathlib import Path

from experiments import references
from experiments.evaluation import evaluate
from star_ris_uvaa import ScenarioConfig
from star_ris_uvaa.scripted_family import BestScriptedPolicy, FormationParameters, FormationPolicy, scenario_key


def test_search_writes_an_entry_that_best_scripted_loads(tmp_path: Path) -> None:
    path = tmp_path / "best.json"
    entry = references.search("uav4", trials=2, episodes=1, path=path)
    assert entry["tuning"]["episodes"] == 1 and entry["tuning"]["first_env_seed"] == 100_000
    assert entry["tuning"]["trials"] == 2
    config = ScenarioConfig(n_uavs=4)
    stored = json.loads(path.read_text())["scenarios"][scenario_key(config)]
    assert stored["parameters"] == entry["parameters"]
    policy = BestScriptedPolicy(config, strict=True, path=path)
    assert policy.parameters == FormationParameters(**entry["parameters"])
    # the first trial is the family's defaults (enqueued), so the best is at least as good as they are
    defaults = evaluate(FormationPolicy(config), {"n_uavs": 4}, [100_000])[0]["episode_reward"]  # type: ignore[arg-type]
    assert entry["tuning"]["mean_episode_reward"] >= defaults - 1e-9


def test_every_scenario_is_a_valid_configuration_with_its_own_key() -> None:
    keys = {scenario_key(ScenarioConfig(**kwargs)) for kwargs in references.SCENARIOS.values()}
    # N_M = 8 and N_S = 60 are the default scenario; the two exact-array scenarios reuse their far-field twins'
    assert len(keys) == len(references.SCENARIOS) - 2 == 18 - 2
