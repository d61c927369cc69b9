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
from star_ris_uvaa.physics.energy import RotorcraftParameters, propulsion_power
from star_ris_uvaa.scripted import make_scripted_policy
from star_ris_uvaa.view import DIV_ID, episode_figure, episodes_figure, main, write_episode_html, write_episodes_html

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


def _record(folder: Path, seed: int = 0, policy: str = "random", **scenario: Any) -> Path:
    """One episode of ``policy`` (``"random"`` or a scripted policy's name) saved in ``folder``."""
    env = RecordEpisode(gymnasium.make(star_ris_uvaa.ENV_ID, **{**TINY, **scenario}), folder, policy, label=policy)
    scripted = None if policy == "random" else make_scripted_policy(policy, env)
    env.action_space.seed(seed)
    observation, _ = env.reset(seed=seed)
    done = False
    while not done:
        action = env.action_space.sample() if scripted is None else scripted.predict(observation)[0]
        observation, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
    (path,) = env.saved
    return path


@pytest.fixture(scope="module")
def episode_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _record(tmp_path_factory.mktemp("episodes"))


@pytest.fixture(scope="module")
def scripted_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same seed as :func:`episode_file`, flown by the scripted ``toward_ris`` policy."""
    return _record(tmp_path_factory.mktemp("scripted"), policy="toward_ris")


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
    uavs_index = figure.layout.meta["episodes"][0]["scene"][0]
    for t in (0, 5, episode.n_slots):
        frame = figure.frames[t]
        uavs = frame.data[frame.traces.index(uavs_index)]
        np.testing.assert_allclose(np.column_stack([uavs.x, uavs.y, uavs.z]), episode.uav_positions[t])
        assert frame.layout.title.text.startswith(f"slot {t} / {episode.n_slots}")
    names = {trace.name for trace in figure.data}
    assert {"sum rate", "K", "J", "energy", "split", "flight box", "STAR-RIS (enlarged, colour = a^R)"} <= names


def test_one_episode_writes_the_episode_and_its_viewer(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from experiments.commands import episode as episode_command

    episode_command.main(["--seed", "3", "--html", str(tmp_path / "one.html"), *(f"{k}={v}" for k, v in TINY.items())])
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


def test_energy_terms_are_eq_15_from_the_recorded_positions(episode_file: Path) -> None:
    """propulsion = P(v) dl with v the recorded horizontal speed; a slot is negative exactly where the descent
    and slow-down terms outweigh it."""
    episode = Episode.load(episode_file)
    terms = episode.energy_terms()
    assert terms is not None
    dt = episode.geometry.slot_s
    horizontal = np.linalg.norm(np.diff(episode.uav_positions, axis=0)[:, :, :2], axis=2) / dt
    expected = propulsion_power(horizontal, RotorcraftParameters()) * dt
    np.testing.assert_allclose(terms["propulsion"], expected, rtol=1e-9)
    assert np.all(terms["propulsion"] > 0)
    negative = episode.energy_j < 0
    assert negative.any(), "a random episode has descending or slowing UAVs"
    np.testing.assert_array_equal(negative, terms["kinetic"] + terms["potential"] < -terms["propulsion"])
    assert np.all(terms["kinetic"][negative] + terms["potential"][negative] < 0)
    without_mass = Episode(**{**vars(episode), "metadata": {}})
    assert without_mass.energy_terms() is None


def test_tracks_are_coloured_per_uav_and_show_the_excitation(episode_file: Path) -> None:
    episode = Episode.load(episode_file)
    figure = episode_figure(episode)
    tracks = [trace for trace in figure.data if str(trace.name).startswith("UAV ") and trace.type == "scatter3d"]
    assert [t.name for t in tracks] == [f"UAV {m}" for m in range(episode.n_uavs)]
    assert len({t.line.color for t in tracks}) == episode.n_uavs
    for m, track in enumerate(tracks):
        sizes = np.asarray(track.marker.size)[1:]
        order = np.argsort(episode.excitation[:, m])
        assert np.all(np.diff(sizes[order]) >= 0) and sizes.max() > sizes.min()  # larger I_m, larger marker
        data = np.asarray(track.customdata, dtype=object)
        np.testing.assert_allclose(data[1:, 1].astype(float), episode.excitation[:, m])
        np.testing.assert_allclose(data[1:, 2].astype(float), episode.energy_j[:, m])
        assert "kinetic" in track.hovertemplate and "potential" in track.hovertemplate
    (excitation_map,) = [trace for trace in figure.data if trace.type == "heatmap"]
    np.testing.assert_array_equal(np.asarray(excitation_map.z), episode.excitation.T)


def test_the_energy_plot_says_why_it_can_be_negative(episode_file: Path) -> None:
    episode = Episode.load(episode_file)
    figure = episode_figure(episode)
    (energy,) = [trace for trace in figure.data if trace.name == "energy"]
    terms = episode.energy_terms()
    assert terms is not None
    data = np.asarray(energy.customdata, dtype=float)
    np.testing.assert_allclose(data[:, :3].sum(axis=1), episode.energy_j.sum(axis=1) / 1e3, rtol=1e-9)
    np.testing.assert_allclose(data[:, 2], terms["potential"].sum(axis=1) / 1e3)
    np.testing.assert_array_equal(data[:, 3], (episode.energy_j < 0).sum(axis=1))
    (note,) = [a for a in figure.layout.annotations if a.hovertext]
    assert "descent" in note.hovertext and "slow-down" in note.hovertext and "P(v) dl" in note.hovertext


def test_the_split_has_a_colour_scale(episode_file: Path) -> None:
    figure = episode_figure(Episode.load(episode_file))
    (split,) = [trace for trace in figure.data if trace.name == "split"]
    assert split.marker.showscale and split.marker.cmin == 0.0 and split.marker.cmax == 1.0
    assert split.marker.colorbar.title.text == "a^R"
    assert [c[1] for c in split.marker.colorscale] == ["#ff7f0e", "#1f77b4"]  # the STAR-RIS surface colours


def test_several_episodes_are_shown_side_by_side(episode_file: Path, scripted_file: Path) -> None:
    random, scripted = Episode.load(episode_file), Episode.load(scripted_file)
    figure = episodes_figure([random, scripted], names=["random", "toward_ris"])
    entries = figure.layout.meta["episodes"]
    assert [e["name"] for e in entries] == ["random", "toward_ris"]
    scenes = {figure.data[e["scene"][0]].scene for e in entries}
    assert scenes == {"scene", "scene2"}
    for t in (0, 7, random.n_slots):
        frame = figure.frames[t]
        for entry, episode in zip(entries, (random, scripted)):
            uavs = frame.data[frame.traces.index(entry["scene"][0])]
            np.testing.assert_allclose(np.column_stack([uavs.x, uavs.y, uavs.z]), episode.uav_positions[t])
    shorter = Episode(**{**vars(scripted), **_first_slots(scripted, 5)})
    clamped = episodes_figure([random, shorter])
    last = clamped.frames[-1]
    uavs = last.data[last.traces.index(clamped.layout.meta["episodes"][1]["scene"][0])]
    np.testing.assert_allclose(np.column_stack([uavs.x, uavs.y, uavs.z]), shorter.uav_positions[5])
    with pytest.raises(ValueError, match="names: 1 names for 2 episodes"):
        episodes_figure([random, scripted], names=["only one"])


def _first_slots(episode: Episode, n: int) -> dict[str, Any]:
    slots = ("rate_bps", "rate_k_bps", "rate_j_bps", "energy_j", "reflection_split", "rewards", "excitation", "qos_met")
    cut = {name: getattr(episode, name)[:n] for name in slots}
    return {**cut, "uav_positions": episode.uav_positions[: n + 1], "user_positions": episode.user_positions[: n + 1]}


def test_the_command_compares_episodes_and_shares_plotly_js(
    tmp_path: Path, episode_file: Path, scripted_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = main([str(episode_file), str(scripted_file), "--out", str(tmp_path / "cmp.html"), "--plotlyjs", "directory"])
    assert out == tmp_path / "cmp.html" and "2 episode(s)" in capsys.readouterr().out
    html = out.read_text()
    assert 'src="plotly.min.js"' in html and len(html) < 1_000_000
    assert (tmp_path / "plotly.min.js").stat().st_size > 1_000_000
    assert episode_file.name in html and scripted_file.name in html  # the default names
    cdn = write_episodes_html([episode_file], tmp_path / "cdn.html", plotlyjs="cdn").read_text()
    assert "cdn.plot.ly" in cdn and len(cdn) < 1_000_000
    with pytest.raises(ValueError, match="plotlyjs must be one of"):
        write_episodes_html([episode_file], tmp_path / "x.html", plotlyjs="web")
    with pytest.raises(SystemExit):
        main([str(episode_file), str(scripted_file)])
    assert "several episodes: name the page with --out" in capsys.readouterr().err


def test_the_help_is_plain_text() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "star_ris_uvaa.view", "--help"], capture_output=True, text=True, timeout=60, check=True
    )
    assert "--plotlyjs {inline,directory,cdn}" in result.stdout
    assert 'pip install "./envs[view]"' in result.stdout
    for markup in ("``", ":mod:", ":func:", ":class:"):
        assert markup not in result.stdout, markup


def test_a_missing_plotly_names_the_extra(monkeypatch: pytest.MonkeyPatch, episode_file: Path) -> None:
    for module in ("plotly", "plotly.graph_objects", "plotly.colors", "plotly.subplots"):
        monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ModuleNotFoundError, match=r'the HTML episode viewer .* pip install "\./envs\[view\]"'):
        episode_figure(Episode.load(episode_file))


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
            viewport={"width": 1400, "height": 1250},
        )
        yield context
        context.close()


SHOWN = """() => {
    const gd = document.getElementById("episode");
    return gd.layout.meta.episodes.map((entry) => {
        const uavs = gd._fullData[entry.scene[0]], sumRateNow = gd._fullData[entry.now[0]];
        return {uavs: [Array.from(uavs.x), Array.from(uavs.y), Array.from(uavs.z)], marker: Array.from(sumRateNow.x),
                scene: uavs.scene, active: gd._fullLayout.sliders[0].active, title: gd._fullLayout.title.text};
    });
}"""
BOXES = """() => {
    const box = (element) => { const r = element.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; };
    const root = document.getElementById("episode");
    return {grip: box(root.querySelector(".slider-grip-rect")),
            buttons: Array.from(root.querySelectorAll(".updatemenu-button")).map(box),
            colourbars: Array.from(root.querySelectorAll(".colorbar .cbtitle")).map((e) => e.textContent)};
}"""


def _intersect(a: list[float], b: list[float]) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _open(browser: Any, page_file: Path) -> tuple[Any, list[str]]:
    page = browser.new_page()
    messages: list[str] = []
    page.on("console", lambda message: messages.append(f"{message.type}: {message.text}"))
    page.on("pageerror", lambda error: messages.append(f"pageerror: {error}"))
    page.goto(page_file.as_uri())
    page.wait_for_selector(f"#{DIV_ID} .slider-rail-rect", timeout=30_000)
    page.wait_for_timeout(500)
    return page, messages


def _click_slot(page: Any, slot: int, n_slots: int) -> None:
    rail = page.locator(f"#{DIV_ID} .slider-rail-rect").bounding_box()
    page.mouse.click(rail["x"] + rail["width"] * slot / n_slots, rail["y"] + rail["height"] / 2)
    page.wait_for_function(f"() => document.getElementById('{DIV_ID}')._fullLayout.sliders[0].active === {slot}")
    page.wait_for_timeout(500)


def test_the_page_replays_the_episode_in_chromium(browser: Any, tmp_path: Path, episode_file: Path) -> None:
    episode = Episode.load(episode_file)
    page_file = write_episode_html(episode, tmp_path / "episode.html", title="browser test")
    page, messages = _open(browser, page_file)
    (before,) = page.evaluate(SHOWN)
    assert before["active"] == 0 and before["title"].startswith(f"slot 0 / {episode.n_slots}")
    assert before["marker"] == []
    np.testing.assert_allclose(np.transpose(before["uavs"]), episode.uav_positions[0])
    boxes = page.evaluate(BOXES)
    assert len(boxes["buttons"]) == 2
    assert not any(_intersect(boxes["grip"], button) for button in boxes["buttons"]), boxes  # slot 0: handle free
    assert "a^R" in boxes["colourbars"] and "I_m" in boxes["colourbars"]
    page.screenshot(path=str(tmp_path / "slot_0.png"))

    target = 8
    _click_slot(page, target, episode.n_slots)
    (after,) = page.evaluate(SHOWN)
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


def test_two_episodes_replay_side_by_side_in_chromium(
    browser: Any, tmp_path: Path, episode_file: Path, scripted_file: Path
) -> None:
    episodes = [Episode.load(episode_file), Episode.load(scripted_file)]
    page_file = write_episodes_html(episodes, tmp_path / "cmp.html", names=["random", "toward_ris"])
    page, messages = _open(browser, page_file)
    shown = page.evaluate(SHOWN)
    assert [s["scene"] for s in shown] == ["scene", "scene2"]
    assert page.locator(f"#{DIV_ID} .gl-container").count() >= 1
    for entry, episode in zip(shown, episodes):
        np.testing.assert_allclose(np.transpose(entry["uavs"]), episode.uav_positions[0])
    _click_slot(page, 8, episodes[0].n_slots)
    for entry, episode in zip(page.evaluate(SHOWN), episodes):
        assert entry["marker"] == [8]
        np.testing.assert_allclose(np.transpose(entry["uavs"]), episode.uav_positions[8])
    assert not np.allclose(episodes[0].uav_positions[8], episodes[1].uav_positions[8])  # two policies, two swarms
    boxes = page.evaluate(BOXES)
    assert not any(_intersect(boxes["grip"], button) for button in boxes["buttons"]), boxes
    errors = [m for m in messages if m.startswith(("error", "pageerror"))]
    assert not errors, errors
    page.close()
