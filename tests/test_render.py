"""Rendering: the frames show the scene, and the libraries that record or convert the envs work with them.

Gymnasium's ``RecordVideo``, SB3's ``VecVideoRecorder``, SuperSuit's vector-env conversion and PettingZoo's
AEC ``api_test`` / ``render_test`` run on a tiny scenario; rl_zoo3's ``record_video`` is in
``test_zoo_record_video.py``.
"""

from __future__ import annotations

import functools
import pickle
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from pettingzoo.test import api_test, render_test

import star_ris_uvaa
from star_ris_uvaa import render
from star_ris_uvaa.episode import SceneGeometry
from star_ris_uvaa.render import FRAME_SIZE, RENDER_FPS, SceneFrame, SceneRenderer

TINY: dict[str, Any] = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3, "horizon": 20}
SHAPE = (FRAME_SIZE[1], FRAME_SIZE[0], 3)
NO_DISPLAY = "ignore:render_mode='human' needs an interactive"


def _renderer() -> SceneRenderer:
    return SceneRenderer(SceneGeometry.from_config(star_ris_uvaa.ScenarioConfig(**TINY)), TINY["n_uavs"])


def _scene(**changes: Any) -> SceneFrame:
    values: dict[str, Any] = {
        "slot": 3,
        "uav_positions": np.array([[1470.0, 1370.0, 65.0], [1530.0, 1430.0, 85.0]]),
        "user_positions": np.array([[1500.0, 1450.0], [1500.0, 1560.0]]),
        "excitation": np.array([1.0, 1.0]),
        "rate_bps": 2.0e6,
        "rate_k_bps": 1.5e6,
        "rate_j_bps": 0.5e6,
        "reflection_split": 0.5,
    }
    return SceneFrame(**{**values, **changes})


def _near(frame: np.ndarray, pixel: tuple[int, int], radius: int = 2) -> np.ndarray:
    column, row = pixel
    return frame[row - radius : row + radius + 1, column - radius : column + radius + 1].reshape(-1, 3).astype(int)


def test_both_views_declare_their_render_modes() -> None:
    for cls in (star_ris_uvaa.StarRisUvaaEnv, star_ris_uvaa.StarRisUvaaParallelEnv):
        assert cls.metadata["render_modes"] == ["human", "rgb_array"]
        assert cls.metadata["render_fps"] == RENDER_FPS > 0
    assert star_ris_uvaa.parallel_env(render_mode="rgb_array", **TINY).render_mode == "rgb_array"
    assert star_ris_uvaa.parallel_env(**TINY).render_mode is None
    assert gymnasium.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array", **TINY).render_mode == "rgb_array"
    for make in (star_ris_uvaa.StarRisUvaaEnv, star_ris_uvaa.parallel_env):
        with pytest.raises(ValueError, match=r"render_mode must be None or one of \['human', 'rgb_array'\]"):
            make(render_mode="ansi", **TINY)


def test_a_frame_draws_uavs_users_and_the_ris_where_they_are() -> None:
    renderer, scene = _renderer(), _scene()
    frame = renderer.frame(scene)
    assert frame.shape == SHAPE and frame.dtype == np.uint8
    for position in scene.uav_positions:
        for pixel in renderer.pixels(position):
            red, green, blue = _near(frame, pixel, 1).mean(axis=0)
            assert green > red + 20 and green > blue + 20, (pixel, red, green, blue)  # a green UAV disc
    (k_x, k_y), (j_x, j_y) = scene.user_positions
    blue_k = _near(frame, renderer.pixels((k_x, k_y, 0.0))[0], 1).mean(axis=0)
    orange_j = _near(frame, renderer.pixels((j_x, j_y, 0.0))[0], 1).mean(axis=0)
    assert blue_k[2] > blue_k[0] + 60 and orange_j[0] > orange_j[2] + 60
    # The excitation weight shades the disc: I = 1 is darker than I = 0.
    dim = renderer.frame(_scene(excitation=np.array([0.0, 0.0])))
    uav = renderer.pixels(scene.uav_positions[0])[0]
    assert _near(dim, uav, 1).sum() > _near(frame, uav, 1).sum()


def test_the_ris_bar_and_beams_follow_the_energy_split() -> None:
    renderer = _renderer()
    ris = renderer.pixels(renderer.geometry.ris_center)[1]  # side view

    def orange_and_blue(split: float) -> tuple[int, int]:
        patch = _near(renderer.frame(_scene(reflection_split=split)), ris, 12)
        orange = int(np.sum((patch[:, 0] > 200) & (patch[:, 2] < 80)))
        blue = int(np.sum((patch[:, 2] > 150) & (patch[:, 0] < 80)))
        return orange, blue

    all_reflected, all_transmitted = orange_and_blue(1.0), orange_and_blue(0.0)
    assert all_reflected[1] > all_transmitted[1] and all_transmitted[0] > all_reflected[0]


def test_the_header_shows_the_rates() -> None:
    renderer = _renderer()
    first, second = renderer.frame(_scene()), renderer.frame(_scene(rate_bps=3.1e6, rate_k_bps=2.6e6))
    changed = np.flatnonzero(np.any(first != second, axis=(1, 2)))
    assert changed.size and changed.max() < 44  # only the status line changed
    before_first_slot = renderer.frame(_scene(rate_bps=None, rate_k_bps=None, rate_j_bps=None))
    assert np.any(before_first_slot[:44] != first[:44])


@pytest.mark.parametrize("view", ["gymnasium", "parallel"])
def test_frames_follow_the_episode(view: str) -> None:
    if view == "gymnasium":
        env: Any = gymnasium.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array", **TINY)
        env.reset(seed=0)

        def step() -> None:
            env.step(np.ones(env.action_space.shape, dtype=np.float32))
    else:
        env = star_ris_uvaa.parallel_env(render_mode="rgb_array", **TINY)
        env.reset(seed=0)

        def step() -> None:
            env.step({agent: env.action_space(agent).high for agent in env.agents})

    first = env.render()
    assert first.shape == SHAPE and first.dtype == np.uint8
    kept = first.copy()
    step()
    second = env.render()
    assert np.array_equal(first, kept), "a later frame must not overwrite an earlier one"
    assert np.any(second != first)
    assert np.array_equal(env.render(), second)  # rendering twice changes nothing
    env.close()


def test_render_without_a_mode_warns_and_returns_none() -> None:
    for env in (gymnasium.make(star_ris_uvaa.ENV_ID, **TINY).unwrapped, star_ris_uvaa.parallel_env(**TINY)):
        env.reset(seed=0)
        with pytest.warns(UserWarning, match="without a render_mode"):
            assert env.render() is None


def test_human_mode_without_a_display_warns_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(render, "_interactive_backend", lambda: False)
    env = gymnasium.make(star_ris_uvaa.ENV_ID, render_mode="human", **TINY)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.reset(seed=0)
        for _ in range(3):
            env.step(env.action_space.sample())
        assert env.render() is None
    assert [str(w.message)[:40] for w in caught] == ["render_mode='human' needs an interactive"]
    env.close()


@pytest.mark.filterwarnings("ignore:FigureCanvasAgg is non-interactive")
def test_human_mode_shows_each_slot_in_one_window(monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib.pyplot as plt

    monkeypatch.setattr(render, "_interactive_backend", lambda: True)  # Agg stands in for a GUI backend
    monkeypatch.setattr(plt, "pause", lambda interval: None)
    env = star_ris_uvaa.parallel_env(render_mode="human", **TINY)
    env.reset(seed=0)
    env.step({agent: env.action_space(agent).sample() for agent in env.agents})
    figure, image = env._scene._window
    reference = star_ris_uvaa.parallel_env(render_mode="rgb_array", **TINY)
    reference.reset(seed=0)
    reference.simulator.positions, reference.simulator.users = env.simulator.positions, env.simulator.users
    reference._scene._info, reference._scene._excitation = env._scene._info, env._scene._excitation
    reference.simulator.slot = env.simulator.slot
    assert np.array_equal(np.asarray(image.get_array()), reference.render())
    env.step({agent: env.action_space(agent).sample() for agent in env.agents})
    assert env._scene._window[0] is figure, "one window for the whole episode"
    env.close()
    assert not plt.fignum_exists(figure.number)


def test_an_env_that_rendered_still_pickles() -> None:
    env = gymnasium.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array", **TINY).unwrapped
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    copy = pickle.loads(pickle.dumps(env))
    assert np.array_equal(copy.render(), frame)


def test_gymnasium_record_video_writes_every_slot(tmp_path: Path) -> None:
    import imageio_ffmpeg
    from gymnasium.wrappers import RecordVideo

    env = gymnasium.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array", **TINY)
    env = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda episode: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    (video,) = (tmp_path / "videos").glob("*.mp4")
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == TINY["horizon"] + 1  # the reset frame and one per slot
    assert seconds == pytest.approx(frames / RENDER_FPS, abs=0.3)


def test_sb3_vec_video_recorder(tmp_path: Path) -> None:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecVideoRecorder

    vec = make_vec_env(star_ris_uvaa.ENV_ID, n_envs=1, env_kwargs=TINY)  # SB3 asks for "rgb_array" itself
    vec = VecVideoRecorder(vec, str(tmp_path), record_video_trigger=lambda step: step == 0, video_length=10)
    vec.reset()
    for _ in range(12):
        vec.step(np.zeros((1, 4 * TINY["n_uavs"]), dtype=np.float32))
    vec.close()
    assert len(list(tmp_path.glob("*.mp4"))) == 1


def test_supersuit_vector_env_steps_every_uav_as_one_env() -> None:
    import supersuit

    parallel = star_ris_uvaa.parallel_env(render_mode="rgb_array", **TINY)
    markov = supersuit.pettingzoo_env_to_vec_env_v1(parallel)
    vec = supersuit.concat_vec_envs_v1(markov, 2, num_cpus=0, base_class="stable_baselines3")
    assert vec.num_envs == 2 * TINY["n_uavs"]
    observations = vec.reset()
    assert observations.shape == (4, 3 * TINY["n_uavs"] + 4)
    action = np.tile(parallel.action_space("uav_0").high, (vec.num_envs, 1))
    for slot in range(1, TINY["horizon"] + 1):
        observations, rewards, dones, infos = vec.step(action)
        assert rewards.shape == (4,) and dones.all() == (slot == TINY["horizon"])
    assert all("terminal_observation" in info for info in infos)
    vec.close()


def test_supersuit_vector_env_renders() -> None:
    import supersuit

    markov = supersuit.pettingzoo_env_to_vec_env_v1(star_ris_uvaa.parallel_env(render_mode="rgb_array", **TINY))
    assert markov.render_mode == "rgb_array"
    markov.reset(seed=0)
    assert markov.render().shape == SHAPE


def test_aec_view_passes_pettingzoo_api_test() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = star_ris_uvaa.env(**TINY)
        raw = star_ris_uvaa.raw_env(render_mode="rgb_array", **TINY)
    assert not [str(w.message) for w in caught if "render_mode" in str(w.message)]
    api_test(env, num_cycles=2 * TINY["horizon"])
    api_test(raw, num_cycles=10)
    assert raw.render_mode == "rgb_array"
    assert raw.state_space == env.state_space == gymnasium.spaces.Box(-1.0, 1.0, (10,), np.float32)
    raw.reset(seed=0)
    assert raw.state_space.contains(raw.state())


@pytest.mark.filterwarnings(NO_DISPLAY)
def test_aec_view_passes_pettingzoo_render_test() -> None:
    render_test(functools.partial(star_ris_uvaa.env, **TINY))


def test_aec_cycle_is_one_slot_of_the_parallel_env() -> None:
    aec, parallel = star_ris_uvaa.env(**TINY), star_ris_uvaa.parallel_env(**TINY)
    aec.reset(seed=3)
    parallel.reset(seed=3)
    actions = {agent: parallel.action_space(agent).sample() for agent in parallel.agents}
    for agent in list(aec.agents):
        assert aec.agent_selection == agent
        aec.step(actions[agent])
    _, rewards, _, _, _ = parallel.step(actions)
    assert aec.rewards == pytest.approx(rewards)
    np.testing.assert_array_equal(aec.state(), parallel.state())


def test_render_benchmark_reports_the_ratio(capsys: pytest.CaptureFixture[str]) -> None:
    from benchmarks import bench_render

    result = bench_render.main(["--steps", "5", "--repeats", "1", *(f"{k}={v}" for k, v in TINY.items())])
    assert result["frames_per_env_step"] == pytest.approx(result["frames_per_s"] / result["env_steps_per_s"])
    assert 0.0 < result["frames_share_of_recording"] < 1.0
    assert "frames per env step" in capsys.readouterr().out


def _dark(pixels: np.ndarray) -> np.ndarray:
    return pixels.reshape(-1, 3).astype(int).sum(axis=1) < 3 * 120


def test_the_scale_bar_is_as_long_as_its_metres() -> None:
    renderer = _renderer()
    frame = renderer.frame(_scene())
    left, right, row, metres = renderer.axes.scale_bar()
    ris = np.asarray(renderer.geometry.ris_center)
    (u0, _), _ = renderer.pixels(ris)
    (u1, _), _ = renderer.pixels(ris + np.array([0.0, metres, 0.0]))
    assert right - left == pytest.approx(u1 - u0, abs=1.0)  # the bar is `metres` long on the map's own scale
    assert 40 <= right - left <= 160
    bar = frame[round(row), round(left) + 2 : round(right) - 1]
    assert _dark(bar).all(), "the bar is drawn"
    white = np.full_like(bar, 255)
    assert np.any(bar != white)


def test_ticks_are_where_their_metres_are() -> None:
    renderer = _renderer()
    frame = renderer.frame(_scene())
    axes, ticks = renderer.axes, renderer.axes.ticks()
    assert len(ticks["y"]) >= 3 and len(ticks["x"]) >= 3 and len(ticks["z"]) >= 3
    ground = renderer.geometry.area_low
    for value, column in ticks["y"]:
        assert column == pytest.approx(renderer.pixels((ground[0], value, 0.0))[1][0], abs=0.5)
        row = round(axes.side_panel[1])
        below = frame[row + 1 : row + 4, round(column) - 1 : round(column) + 2]
        assert _dark(below).any(), value
    for value, row in ticks["x"]:
        assert row == pytest.approx(renderer.pixels((value, axes.y[0], 0.0))[0][1], abs=0.5)
    for value, row in ticks["z"]:
        assert row == pytest.approx(renderer.pixels((0.0, axes.y[0], value))[1][1], abs=0.5)
        mark = frame[round(row) - 1 : round(row) + 2, round(axes.u(axes.y[0])) - 3 : round(axes.u(axes.y[0]))]
        assert _dark(mark).any(), value
    steps = np.diff([v for v, _ in ticks["y"]])
    assert np.allclose(steps, steps[0])


def test_labels_are_never_under_a_marker() -> None:
    renderer = _renderer()
    users = np.array([[1500.0, 1450.0], [1500.0, 1560.0]])
    # a UAV right where K's label would go first (to the right of its square, in the top view)
    (u, _), _ = renderer.pixels((users[0, 0], users[0, 1], 0.0))
    crowd = [users[0, 0], users[0, 1] + 14.0 / renderer.axes.scale, 70.0]
    scene = _scene(uav_positions=np.array([crowd, [1530.0, 1430.0, 85.0]]), user_positions=users)
    boxes = renderer.boxes(scene)
    assert boxes["labels"].shape == (4, 4)
    for label in boxes["labels"]:
        assert not _overlap(label, boxes["markers"]).any(), (label, boxes["markers"])
    assert boxes["labels"][0][0] < u, "K's label moved off the UAV to another side"
    frame = renderer.frame(scene)
    left, top, right, bottom = np.round(boxes["labels"][0]).astype(int)
    patch = frame[top:bottom, left:right].reshape(-1, 3).astype(int)
    assert np.sum((patch[:, 2] > 150) & (patch[:, 0] < 100)) > 3, "the blue K is drawn in its box"


def _overlap(box: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    return (boxes[:, 0] < box[2]) & (box[0] < boxes[:, 2]) & (boxes[:, 1] < box[3]) & (box[1] < boxes[:, 3])


def test_the_footer_has_a_legend() -> None:
    renderer = _renderer()
    frame = renderer.frame(_scene())
    _, right, row, _ = renderer.axes.scale_bar()
    strip = frame[round(row) - 5 : round(row) + 6, round(right) + 40 :].reshape(-1, 3).astype(int)
    assert np.sum((strip[:, 2] > 150) & (strip[:, 0] < 80)) > 20  # the blue square of K
    assert np.sum((strip[:, 0] > 200) & (strip[:, 2] < 80)) > 20  # the orange square of J


def test_a_missing_pillow_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    for module in ("PIL", "PIL.Image", "PIL.ImageDraw", "PIL.ImageFont"):
        monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ModuleNotFoundError, match=r'pip install "\./envs\[render\]"') as error:
        _renderer().frame(_scene())
    assert "no module named 'PIL'" in str(error.value) and error.value.name.startswith("PIL")
