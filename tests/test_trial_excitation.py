"""Result files record the excitation weights flown in each slot of the first evaluation episode."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from experiments.result_files import read_result
from experiments.result_store import write_result
from experiments.trial import TrialSpec, run_trial

TINY_ENV = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}


def test_tracks_record_the_excitation_per_slot_and_uav(tmp_path: Path) -> None:
    run_trial(TrialSpec("random", eval_episodes=2, env_kwargs=TINY_ENV), tmp_path)
    saved = read_result(tmp_path / "result.json")
    excitation = np.array(saved["tracks"]["excitation"])
    assert excitation.shape == (TINY_ENV["horizon"], TINY_ENV["n_uavs"])
    assert np.all((excitation >= 0.0) & (excitation <= 1.0)) and np.ptp(excitation) > 0.1  # Random varies I_m
    assert np.array_equal(excitation, np.round(excitation, 3))  # rounded: the file stays small
    read_result(tmp_path / "result.json")  # the validated reader takes it


def test_hover_flies_full_excitation_and_old_files_without_it_stay_readable(tmp_path: Path) -> None:
    result = run_trial(TrialSpec("hover", eval_episodes=1, env_kwargs=TINY_ENV), tmp_path)
    assert np.all(np.array(result["tracks"]["excitation"]) == 1.0)
    saved = read_result(tmp_path / "result.json")
    del saved["tracks"]["excitation"]
    write_result(tmp_path / "result.json", saved)
    read_result(tmp_path / "result.json")
