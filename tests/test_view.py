"""The saved-episode format and the HTML episode viewer, the latter in real headless Chromium (Playwright).

The browser tests skip, saying why, only when Chromium (``/usr/bin/chromium``, Debian's ``chromium``
package; CI installs it) or the ``playwright`` package is missing.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import star_ris_uvaa
from star_ris_uvaa.episode import FORMAT_VERSION, Episode, EpisodeRecorder, RecordEpisode, SceneGeometry
from star_ris_uvaa.view import DIV_ID, episode_figure, write_episode_html

TINY: dict[str, Any] = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 12}
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _record(folder: Path, seed: int = 0, **scenario: Any) -> Path:
    env = RecordEpisode(gymnasium.make(star_ris_uvaa.ENV_ID, **{**TINY, **scenario}), folder, label="random")
    env.action_space.seed(seed)
    env.reset(seed=seed)
    done = False
    while not done:
        *_, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    (path,) = env.saved
    return path


@pytest.fixture(scope="module")
def episode_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _record(tmp_path_factory.mktemp("episodes"))


def test_record_episode_saves_what_the_env_did(tmp_path: Path) -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, **TINY)
    recorder = EpisodeRecorder(env.unwrapped.config, label="check")
    _, info = env.reset(seed=4)
    recorder.reset(info)
    infos, actions = [], []
    for _ in range(TINY["horizon"]):
        action = env.action_space.sample()
        infos.append(env.step(action)[4])
        actions.append(env.unwrapped.to_physical(action)[:, 0])
        recorder.step(infos[-1], actions[-1])
    episode = Episode.load(recorder.save(tmp_path / "run"))  # ".npz" is appended
    assert (tmp_path / "run.npz").is_file()
    assert episode.n_slots == TINY["horizon"] and episode.n_uavs == TINY["n_uavs"]
    np.testing.assert_array_equal(episode.uav_positions[0], info["uav_positions"])
    np.testing.assert_array_equal(episode.uav_positions[1:], [i["uav_positions"] for i in infos])
    np.testing.assert_array_equal(episode.user_positions[1:], [i["user_positions"] for i in infos])
    np.testing.assert_array_equal(episode.rate_bps, [i["rate_bps"] for i in infos])
    np.testing.assert_array_equal(episode.rate_k_bps + episode.rate_j_bps, episode.rate_bps)
    np.testing.assert_array_equal(episode.energy_j, [i["energy_j"] for i in infos])
    np.testing.assert_array_equal(episode.reflection_split, [i["ris_reflection_split_mean"] for i in infos])
    np.testing.assert_array_equal(episode.rewards, [i["agent_rewards"] for i in infos])
    np.testing.assert_array_equal(episode.excitation, actions)
    np.testing.assert_array_equal(episode.qos_met, [i["qos_met"] for i in infos])
    assert episode.geometry == SceneGeometry.from_config(env.unwrapped.config)
    assert episode.metadata["label"] == "check" and episode.metadata["config"]["n_uavs"] == TINY["n_uavs"]


def test_the_wrapper_saves_one_file_per_episode(tmp_path: Path) -> None:
    env = RecordEpisode(gymnasium.make(star_ris_uvaa.ENV_ID, **TINY), tmp_path, prefix="eval", policy="random")
    for seed in (1, 2):
        env.reset(seed=seed)
        for _ in range(TINY["horizon"]):
            env.step(env.action_space.sample())
    assert [p.name for p in env.saved] == ["eval_0000.npz", "eval_0001.npz"]
    second = Episode.load(env.saved[1])
    assert second.metadata["seed"] == 2 and second.metadata["policy"] == "random"
    assert np.all((second.excitation >= 0) & (second.excitation <= 1))


def test_the_env_records_its_episodes_on_request(tmp_path: Path) -> None:
    """``record_episodes=FOLDER`` is a constructor keyword (not a ScenarioConfig field): every finished
    episode goes to the next free ``episode_<index>.npz``, as the episode writer saves it."""
    scenario = {**TINY, "horizon": 5}
    env = gymnasium.make(star_ris_uvaa.ENV_ID, **scenario, record_episodes=tmp_path / "rec")
    assert not hasattr(env.unwrapped.config, "record_episodes")
    env.action_space.seed(0)
    _, first = env.reset(seed=7)
    infos = []
    for _ in range(scenario["horizon"]):
        infos.append(env.step(env.action_space.sample())[4])
        assert len(env.unwrapped.recorded_episodes) == (len(infos) == scenario["horizon"])
    (path,) = env.unwrapped.recorded_episodes
    assert path == tmp_path / "rec" / "episode_0000.npz" and sorted((tmp_path / "rec").iterdir()) == [path]
    episode = Episode.load(path)
    assert episode.n_slots == scenario["horizon"] and episode.n_uavs == scenario["n_uavs"]
    assert episode.metadata["seed"] == 7 and episode.metadata["config"]["horizon"] == scenario["horizon"]
    np.testing.assert_array_equal(episode.uav_positions[0], first["uav_positions"])
    np.testing.assert_array_equal(episode.rate_bps, [i["rate_bps"] for i in infos])
    assert np.all((episode.excitation >= 0) & (episode.excitation <= 1))
    # a second env on the same folder takes the next free name
    other = gymnasium.make(star_ris_uvaa.ENV_ID, **scenario, record_episodes=tmp_path / "rec")
    other.reset(seed=8)
    for _ in range(scenario["horizon"]):
        other.step(other.action_space.sample())
    assert [p.name for p in other.unwrapped.recorded_episodes] == ["episode_0001.npz"]
    plain = gymnasium.make(star_ris_uvaa.ENV_ID, **scenario).unwrapped
    assert plain.record_episodes is None and plain._recorder is None  # without the keyword nothing is recorded
    page = write_episode_html(path, tmp_path / "rec.html")
    assert "Plotly.newPlot" in page.read_text()


def test_the_format_is_checked(tmp_path: Path, episode_file: Path) -> None:
    episode = Episode.load(episode_file)
    with pytest.raises(ValueError, match=r"rate_bps must have shape \(12,\)"):
        Episode(**{**vars(episode), "rate_bps": np.zeros(5)})
    header = {"format_version": FORMAT_VERSION + 1}
    np.savez(tmp_path / "future.npz", header=np.array(str(header).replace("'", '"')))
    with pytest.raises(ValueError, match="format version 2"):
        Episode.load(tmp_path / "future.npz")
    recorder = EpisodeRecorder(star_ris_uvaa.ScenarioConfig(**TINY))
    with pytest.raises(RuntimeError, match="before reset"):
        recorder.episode()


def test_the_figure_has_a_frame_and_a_slider_step_per_slot(episode_file: Path) -> None:
    episode = Episode.load(episode_file)
    figure = episode_figure(episode)
    assert [frame.name for frame in figure.frames] == [str(t) for t in range(episode.n_slots + 1)]
    steps = figure.layout.sliders[0].steps
    assert [list(step.args[0]) for step in steps] == [[str(t)] for t in range(episode.n_slots + 1)]
    uavs_index = figure.layout.meta["dynamic_traces"][0]
    for t in (0, 5, episode.n_slots):
        frame = figure.frames[t]
        uavs = frame.data[frame.traces.index(uavs_index)]
        np.testing.assert_allclose(np.column_stack([uavs.x, uavs.y, uavs.z]), episode.uav_positions[t])
        assert frame.layout.title.text.startswith(f"slot {t} / {episode.n_slots}")
    names = {trace.name for trace in figure.data}
    assert {"sum rate", "K", "J", "energy", "split", "flight box", "STAR-RIS (enlarged, colour = a^R)"} <= names


def test_one_episode_writes_the_episode_and_its_viewer(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from experiments import one_episode

    one_episode.main(["--seed", "3", "--html", str(tmp_path / "one.html"), *(f"{k}={v}" for k, v in TINY.items())])
    out = capsys.readouterr().out
    assert f"viewer:  {tmp_path / 'one.html'}" in out and "Plotly.newPlot" in (tmp_path / "one.html").read_text()
    episode = Episode.load(tmp_path / "one.npz")
    assert episode.n_slots == TINY["horizon"] and episode.metadata["seed"] == 3


def test_view_command_writes_a_standalone_page(tmp_path: Path, episode_file: Path) -> None:
    out = tmp_path / "page.html"
    result = subprocess.run(
        [sys.executable, "-m", "star_ris_uvaa.view", str(episode_file), "-o", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert f"wrote {out}" in result.stdout
    html = out.read_text()
    assert f'id="{DIV_ID}"' in html and "Plotly.newPlot" in html
    assert "<script src=" not in html, "plotly.js must be embedded, not fetched"
    assert len(html) > 1_000_000  # plotly.js itself


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    if not CHROMIUM.is_file() and shutil.which("chromium") is None:
        pytest.skip("Chromium is not installed (apt-get install -y chromium); the viewer's browser test needs it")
    sync_api = pytest.importorskip("playwright.sync_api", reason="the viewer's browser test needs playwright")
    executable = str(CHROMIUM if CHROMIUM.is_file() else shutil.which("chromium"))
    with sync_api.sync_playwright() as playwright, tempfile.TemporaryDirectory() as profile:
        context = playwright.chromium.launch_persistent_context(
            profile,
            executable_path=executable,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1400, "height": 800},
        )
        yield context
        context.close()


SHOWN = """() => {
    const gd = document.getElementById("episode");
    const [uavs, , , , , , sumRateNow] = gd.layout.meta.dynamic_traces.map((i) => gd._fullData[i]);
    return {active: gd._fullLayout.sliders[0].active, title: gd._fullLayout.title.text,
            uavs: [Array.from(uavs.x), Array.from(uavs.y), Array.from(uavs.z)], marker: Array.from(sumRateNow.x)};
}"""


def test_the_page_replays_the_episode_in_chromium(browser: Any, tmp_path: Path, episode_file: Path) -> None:
    episode = Episode.load(episode_file)
    page_file = write_episode_html(episode, tmp_path / "episode.html", title="browser test")
    page = browser.new_page()
    messages: list[str] = []
    page.on("console", lambda message: messages.append(f"{message.type}: {message.text}"))
    page.on("pageerror", lambda error: messages.append(f"pageerror: {error}"))
    page.goto(page_file.as_uri())
    page.wait_for_selector(f"#{DIV_ID} .slider-rail-rect", timeout=30_000)
    page.wait_for_timeout(500)
    before = page.evaluate(SHOWN)
    assert before["active"] == 0 and before["title"].startswith(f"slot 0 / {episode.n_slots}")
    assert before["marker"] == []
    np.testing.assert_allclose(np.transpose(before["uavs"]), episode.uav_positions[0])
    page.screenshot(path=str(tmp_path / "slot_0.png"))

    rail = page.locator(f"#{DIV_ID} .slider-rail-rect").bounding_box()
    target = 8
    page.mouse.click(rail["x"] + rail["width"] * target / episode.n_slots, rail["y"] + rail["height"] / 2)
    page.wait_for_function(f"() => document.getElementById('{DIV_ID}')._fullLayout.sliders[0].active === {target}")
    page.wait_for_timeout(500)
    after = page.evaluate(SHOWN)
    assert after["title"].startswith(f"slot {target} / {episode.n_slots}: sum rate")
    assert after["marker"] == [target]
    np.testing.assert_allclose(np.transpose(after["uavs"]), episode.uav_positions[target])
    screenshot = tmp_path / f"slot_{target}.png"
    page.screenshot(path=str(screenshot))
    assert screenshot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and screenshot.stat().st_size > 20_000
    assert screenshot.read_bytes() != (tmp_path / "slot_0.png").read_bytes()
    errors = [m for m in messages if m.startswith(("error", "pageerror"))]
    assert not errors, errors
    page.close()
