"""The reward-landscape probe: held formations, and the place the learners must find."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments import landscape
from experiments.commands import landscape as landscape_command
from experiments.result_store import write_result


def test_the_corner_nearest_the_star_ris_beats_the_middle_of_the_box(tmp_path) -> None:
    out = tmp_path / "landscape.json"
    rows = landscape_command.main(["--y", "1400", "1449", "--z", "61", "75", "--episodes", "2", "--out", str(out)])
    assert [(r["y_m"], r["z_m"]) for r in rows] == [(1400, 61), (1400, 75), (1449, 61), (1449, 75)]
    best = max(rows, key=lambda r: r["episode_reward"])
    assert (best["y_m"], best["z_m"]) == (1449, 61)  # nearest the STAR-RIS, lowest altitude
    assert best["rate_mbps"] == max(r["rate_mbps"] for r in rows)
    assert all(r["out_of_bounds"] == 0 and r["collisions"] == 0 for r in rows)
    assert json.loads(out.read_text())["rows"] == rows


def test_end_positions_of_recorded_swarms_are_marked_on_the_figure(tmp_path) -> None:
    track = np.zeros((30, 2, 3))
    track[-landscape.LAST_SLOTS :, :, 1:] = [1440.0, 62.0]  # the last slots, both UAVs
    track[-landscape.LAST_SLOTS :, 1, 2] = 64.0
    for seed, shift in ((0, 0.0), (1, 2.0)):
        path = tmp_path / "results" / "hmcd" / f"seed_{seed}" / "result.json"
        write_result(path, {"tracks": {"uav_positions": (track + shift).tolist()}, "history": []})
    ends = landscape.end_positions(tmp_path / "results")
    assert ends.keys() == {"hmcd"}
    np.testing.assert_allclose(ends["hmcd"], (1441.0, 64.0))
    figure = tmp_path / "landscape.png"
    argv = ["--y", "1449", "--z", "61", "--episodes", "1", "--results", str(tmp_path / "results")]
    landscape_command.main([*argv, "--figure", str(figure), "n_uavs=2", "horizon=20"])
    assert figure.stat().st_size > 10_000


def test_anchors_outside_the_box_are_clipped_and_bad_counts_refused() -> None:
    (row,) = landscape.landscape([2000.0], [10.0], episodes=1, env_kwargs={"n_uavs": 2, "horizon": 30})
    assert (row["y_m"], row["z_m"]) == (1449.0, 61.0)  # 1 m inside the faces
    with pytest.raises(ValueError, match="episodes must be >= 1"):
        landscape.landscape([1400.0], [70.0], episodes=0)
    text = landscape.format_grid([row])
    assert "1449 | " in text and "61" in text


def test_a_uav_going_alone_to_the_corner_gains_for_itself_and_the_team() -> None:
    kwargs = {"n_uavs": 3, "horizon": 30}
    alone = landscape.lone_uav((1449.0, 61.0), (1400.0, 75.0), episodes=2, settle_slots=20, env_kwargs=kwargs)
    together = landscape.lone_uav((1400.0, 75.0), (1400.0, 75.0), episodes=2, settle_slots=20, env_kwargs=kwargs)
    assert alone["rate_mbps"] > together["rate_mbps"]
    assert alone["lone_reward"] > together["lone_reward"] and alone["team_reward"] > together["team_reward"]
