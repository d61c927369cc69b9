"""The sidecar's stored form (experiments.result_store, format 2): what it keeps exactly, the precision of
the rest, the same bytes for the same series, and a record of another format refused."""

from __future__ import annotations

import json
import lzma
import math
from pathlib import Path

import numpy as np
import pytest

from experiments import result_store
from experiments.result_store import (
    SERIES,
    SERIES_FILE,
    SERIES_FORMAT,
    OlderFormatError,
    decode_series,
    encode_series,
    fixed_point,
    from_fixed_point,
)


def test_history_metrics_are_exact_at_6_decimals_else_5_significant_digits_of_their_largest() -> None:
    rewards = [159.813835, -12.5, 371.0]  # as SB3's Monitor logs them: exact
    assert from_fixed_point(fixed_point(rewards)) == rewards
    counts = [0.0, 258.0, 1200.0]  # whole numbers stay whole, their trailing zeros in the exponent
    assert fixed_point(counts) == {"exponent": 0, "values": [0, 258, 1200]}
    assert fixed_point([100.0, 200.0, 300.0]) == {"exponent": 2, "values": [1, 2, 3]}
    rates = [2.5135572693662898, 0.38681064218148525, 0.0034]  # largest 2.51...: to 1e-4
    stored = fixed_point(rates)
    assert stored["exponent"] == -4 and from_fixed_point(stored) == [2.5136, 0.3868, 0.0034]
    objective = [2513557.2693662886, 12.3456789]  # largest 2.5e6: to the hundred
    assert from_fixed_point(fixed_point(objective)) == [2513600.0, 0.0]
    assert from_fixed_point(fixed_point([9.999996, 1.23456789])) == [10.0, 1.235]  # the carry: 10.000
    for values in (rewards, counts, rates, objective, [9.999996, 1.23456789], [1e-9 / 3, 2e-9 / 3], []):
        once = fixed_point(values)
        assert fixed_point(from_fixed_point(once)) == once  # encoding what it gives back gives the same
        assert all(isinstance(k, int) for k in once["values"])


def test_what_is_not_a_finite_number_is_kept_for_the_reader_to_refuse() -> None:
    stored = fixed_point([1.5, math.inf, "x", None, True])
    assert stored["values"][1:] == [math.inf, "x", None, True] and stored["values"][0] == 15
    back = from_fixed_point(stored)
    assert back[0] == 1.5 and back[1] == math.inf and back[2:] == ["x", None, True]
    with pytest.raises(ValueError, match="an integer 'exponent'"):
        from_fixed_point({"exponent": 1.5, "values": [1]})


def test_series_round_trip_episodes_and_curve_exactly_and_tracks_to_the_centimetre() -> None:
    rng = np.random.default_rng(0)
    uavs = np.round(1450.0 + 100.0 * rng.random((11, 3, 3)), 2)  # as the trial records them
    excitation = np.round(rng.random((10, 3)), 3)
    series = {
        "episodes": [{"seed": 100_000 + i, "episode_reward": float(rng.normal(300, 10))} for i in range(3)],
        "curve": [{"timesteps": 500.0, "episode_reward": 1 / 3}, {"timesteps": 1000.0, "episode_reward": 2 / 3}],
        "history": [{"episode_reward": round(float(v), 6), "rate_mbps": float(v) / 77} for v in rng.normal(300, 9, 20)],
        "tracks": {"seed": 100_000, "uav_positions": uavs.tolist(), "excitation": excitation.tolist()},
    }
    stored = encode_series(series)
    assert set(stored["curve"]) == {"timesteps", "episode_reward"}  # one list per field
    assert stored["tracks"]["uav_positions"]["decimals"] == 2
    back = decode_series(json.loads(json.dumps(stored)))
    assert back["episodes"] == series["episodes"] and back["curve"] == series["curve"]
    assert back["tracks"] == series["tracks"]  # bit for bit
    assert [r["episode_reward"] for r in back["history"]] == [r["episode_reward"] for r in series["history"]]
    np.testing.assert_allclose(
        [r["rate_mbps"] for r in back["history"]], [r["rate_mbps"] for r in series["history"]], atol=5e-5
    )
    assert encode_series(back) == stored
    # a track that is not a finite array is kept as it is; a row without a field comes back without it
    odd = encode_series({"tracks": {"uav_positions": [[[math.nan]]]}, "episodes": [{"a": 1}, {"a": 2, "b": 3}]})
    assert decode_series(odd) == {"tracks": {"uav_positions": [[[math.nan]]]}, "episodes": [{"a": 1}, {"a": 2, "b": 3}]}


def test_the_record_names_the_sidecar_its_sha256_and_format_and_another_format_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "result.json"
    result = {"spec": {}, "episodes": [{"seed": 1}], "summary": {"x": 1.0}, "history": [], "commit": "c"}
    result_store.write_result(path, result)
    record = json.loads(path.read_text())
    assert list(record) == ["spec", SERIES_FILE, "summary", "commit"] and path.read_text().startswith('{\n "spec"')
    assert record[SERIES_FILE]["name"] == SERIES and record[SERIES_FILE]["format"] == SERIES_FORMAT
    assert json.loads(lzma.decompress((tmp_path / SERIES).read_bytes())) == {"episodes": {"seed": [1]}, "history": {}}
    assert result_store.read_series(path, record) == {"episodes": [{"seed": 1}], "history": []}
    earlier = {**record, SERIES_FILE: {"name": "series.json.gz", "sha256": record[SERIES_FILE]["sha256"]}}
    with pytest.raises(OlderFormatError, match=f"a sidecar of format 1, not {SERIES_FORMAT} .*results-format PATH"):
        result_store.read_series(path, earlier)
