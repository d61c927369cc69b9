"""Packaging: the simulator installs and runs without the learning libraries, the sb3-hmcd wheel ships the
rl-zoo configs, and the licence and citation files agree with the project's metadata.

The wheels are built offline (``pip wheel --no-deps --no-build-isolation``) from copies of the sources in a
temporary folder. The simulator's wheel is installed into a fresh venv whose only other packages are its
declared dependencies (and theirs), linked from this interpreter's site-packages, so the run proves that
nothing else (torch, stable-baselines3, wandb, rl_zoo3) is needed.
"""

from __future__ import annotations

import ast
import importlib.metadata
import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest
import tomllib
import yaml
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parent.parent
LEARNING_LIBRARIES = (
    "torch",
    "stable_baselines3",
    "sb3_contrib",
    "wandb",
    "rl_zoo3",
    "sb3_hmcd",
    "tensorboard",
    "optuna",
)
PAPER_TITLE = "STAR-RIS-assisted Collaborative Beamforming for Low-altitude Wireless Networks"

#: What the simulator's smoke run does: an episode of both views with frames, the AEC view, the viewer.
SMOKE = textwrap.dedent(
    """
    import sys, gymnasium, numpy as np
    import star_ris_uvaa
    from star_ris_uvaa.episode import RecordEpisode
    from star_ris_uvaa.view import write_episode_html

    tiny = dict(n_uavs=2, ris_rows=2, ris_cols=3, horizon=5)
    env = RecordEpisode(gymnasium.make(star_ris_uvaa.ENV_ID, render_mode="rgb_array", **tiny), "episodes")
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    assert env.render().shape == (512, 640, 3)
    write_episode_html(env.saved[0], "episode.html")
    aec = star_ris_uvaa.env(**tiny)
    aec.reset(seed=0)
    for agent in aec.agent_iter(4):
        aec.step(aec.action_space(agent).sample())
    parallel = star_ris_uvaa.parallel_env(**tiny)
    parallel.reset(seed=0)
    parallel.step({a: parallel.action_space(a).sample() for a in parallel.agents})
    loaded = sorted(m for m in sys.modules if m.split(".")[0] in LEARNING)
    print("loaded learning libraries:", loaded)
    assert not loaded
    print("simulator ok from", star_ris_uvaa.__file__)
    """
)


def _build_wheel(source: Path, out: Path) -> Path:
    command = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "--no-deps",
        "--no-build-isolation",
        "-q",
        "-w",
        str(out),
        str(source),
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    (wheel,) = out.glob("*.whl")
    return wheel


def _closure(requirements: list[str], extras: tuple[str, ...]) -> set[str]:
    """Distribution names of ``requirements`` (with these extras of theirs) and everything they require,
    read from this environment's metadata."""

    def applies(requirement: Requirement, chosen: tuple[str, ...]) -> bool:
        marker = requirement.marker
        return marker is None or any(marker.evaluate({"extra": extra}) for extra in ("", *chosen))

    found: set[tuple[str, str]] = set()  # (distribution, extra or "")
    pending = [Requirement(r) for r in requirements if applies(Requirement(r), extras)]
    while pending:
        requirement = pending.pop()
        name = requirement.name.lower().replace("_", "-")
        chosen = tuple(sorted(requirement.extras))
        if {(name, extra) for extra in ("", *chosen)} <= found:
            continue
        found |= {(name, extra) for extra in ("", *chosen)}
        required = [Requirement(r) for r in importlib.metadata.distribution(name).requires or []]
        pending += [r for r in required if applies(r, chosen)]  # a requirement's own extras (ray[tune]) count
    return {name for name, _ in found}


def _link_distributions(names: set[str], folder: Path) -> None:
    """Link every top-level file or folder of these installed distributions (code and metadata) into ``folder``."""
    folder.mkdir()
    for name in names:
        distribution = importlib.metadata.distribution(name)
        base = Path(distribution.locate_file(""))
        for top in {Path(str(f)).parts[0] for f in distribution.files or []}:
            if top in ("..", "__pycache__") or top.endswith(".pth") or (folder / top).exists():
                continue
            if (base / top).exists():
                (folder / top).symlink_to(base / top)


def _no_learning_environment() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["MPLBACKEND"] = "Agg"
    return env


def _imported_packages(folder: Path) -> dict[str, set[str]]:
    """Module path -> top-level packages it imports (absolute imports, read from the source)."""
    found = {}
    for path in sorted(folder.rglob("*.py")):
        names = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
        found[str(path.relative_to(ROOT))] = names
    return found


@pytest.mark.parametrize(("package", "forbidden"), [("envs/star_ris_uvaa", "sb3_hmcd"), ("sb3_hmcd", "star_ris_uvaa")])
def test_the_two_packages_never_import_each_other(package: str, forbidden: str) -> None:
    imports = _imported_packages(ROOT / package)
    assert len(imports) > 10
    offenders = sorted(module for module, names in imports.items() if forbidden in names)
    assert not offenders, f"{offenders} import {forbidden}"


def test_simulator_runs_with_the_learning_libraries_blocked(tmp_path: Path) -> None:
    """This interpreter with imports of torch, SB3, wandb, rl_zoo3, ... made to fail, and only ``envs/`` on the path."""
    blocker = textwrap.dedent(
        f"""
        import importlib.abc, sys
        LEARNING = {LEARNING_LIBRARIES!r}
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in LEARNING:
                    raise ImportError(f"{{name}} is blocked: the simulator must not need it")
        sys.meta_path.insert(0, Block())
        """
    )
    env = {**_no_learning_environment(), "PYTHONPATH": str(ROOT / "envs")}
    result = subprocess.run(
        [sys.executable, "-c", blocker + SMOKE],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert f"simulator ok from {ROOT / 'envs'}" in result.stdout
    assert (tmp_path / "episode.html").stat().st_size > 1_000_000


@pytest.mark.slow
def test_simulator_wheel_installs_into_a_fresh_venv_with_its_dependencies_only(tmp_path: Path) -> None:
    source = tmp_path / "src"
    shutil.copytree(ROOT / "envs", source, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    wheel = _build_wheel(source, tmp_path / "dist")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        metadata = archive.read(next(n for n in names if n.endswith("dist-info/METADATA"))).decode()
    assert {n.split("/")[0] for n in names} == {"star_ris_uvaa", wheel.name.split("-")[0] + "-0.1.0.dist-info"}
    requirements = [
        line.split(":", 1)[1].strip() for line in metadata.splitlines() if line.startswith("Requires-Dist:")
    ]
    assert not [r for r in requirements if Requirement(r).name.replace("-", "_") in LEARNING_LIBRARIES]

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    pip = [sys.executable, "-m", "pip", "--python", str(python)]
    subprocess.run([*pip, "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True, timeout=300)
    dependencies = _closure(requirements, extras=("render", "view"))
    assert not {d.replace("-", "_") for d in dependencies} & set(LEARNING_LIBRARIES)
    _link_distributions(dependencies, tmp_path / "deps")
    (site,) = (venv / "lib").glob("python3*/site-packages")
    (site / "dependencies.pth").write_text(str(tmp_path / "deps") + "\n")
    check = subprocess.run([*pip, "check"], capture_output=True, text=True, timeout=120, check=False)
    assert check.returncode == 0, check.stdout + check.stderr

    probe = "import importlib.util as u; print([m for m in LEARNING if u.find_spec(m) is not None])"
    script = f"LEARNING = {LEARNING_LIBRARIES!r}\n{probe}\n{SMOKE}"
    result = subprocess.run(
        [str(python), "-c", script],
        cwd=tmp_path,
        env=_no_learning_environment(),
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert result.stdout.splitlines()[0] == "[]", "a learning library is importable in the fresh venv"
    assert f"simulator ok from {site / 'star_ris_uvaa'}" in result.stdout


def test_sb3_hmcd_wheel_ships_the_zoo_configs_and_finds_them(tmp_path: Path) -> None:
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(ROOT / "sb3_hmcd", source / "sb3_hmcd", ignore=ignore)
    shutil.copytree(ROOT / "envs" / "star_ris_uvaa", source / "envs" / "star_ris_uvaa", ignore=ignore)
    wheel = _build_wheel(source, tmp_path / "dist")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    configs = sorted(p.name for p in (ROOT / "zoo_configs").glob("*.yml"))
    assert configs == ["hmcd.yml", "maddpg.yml", "masac.yml", "random.yml", "sal.yml"]
    assert {f"sb3_hmcd/zoo_configs/{name}" for name in configs} <= names
    assert any(n.endswith("dist-info/licenses/LICENSE") for n in names)
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
        check=True,
        timeout=300,
    )
    code = "from sb3_hmcd import train; print(train.CONFIG_DIR); print(train.prepare_argv(['--algo', 'sal']))"
    env = {**os.environ, "PYTHONPATH": str(target)}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300, check=False
    )
    assert result.returncode == 0, result.stderr[-3000:]
    config_dir, argv = result.stdout.splitlines()[-2:]
    assert Path(config_dir) == target / "sb3_hmcd" / "zoo_configs"
    assert f"'--conf-file', '{target / 'sb3_hmcd' / 'zoo_configs' / 'sal.yml'}'" in argv


def test_licence_citation_and_changelog_agree_with_the_metadata() -> None:
    root = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    simulator = tomllib.loads((ROOT / "envs" / "pyproject.toml").read_text())["project"]
    assert root["license"] == simulator["license"] == {"text": "MIT"}
    assert (ROOT / "LICENSE").read_text().startswith("MIT License\n")
    for name in ("torch", "stable-baselines3", "wandb", "rl_zoo3"):
        assert not [d for d in simulator["dependencies"] if Requirement(d).name == name]
    assert set(simulator["dependencies"]) <= set(root["dependencies"]), "the root ships the simulator too"
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0" and citation["license"] == "MIT"
    assert citation["version"] == root["version"] == simulator["version"]
    paper = citation["preferred-citation"]
    assert paper["title"] == PAPER_TITLE and paper["authors"][0]["family-names"] == "Liang"
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog and f"## [{root['version']}]" in changelog


def test_both_packages_carry_their_pyproject_version() -> None:
    import sb3_hmcd
    import star_ris_uvaa

    root = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    envs = tomllib.loads((ROOT / "envs" / "pyproject.toml").read_text())["project"]["version"]
    assert sb3_hmcd.__version__ == root
    assert star_ris_uvaa.__version__ == envs == root


def test_the_gymnasium_env_follows_the_conventions() -> None:
    """``metadata["name"]`` is the id; the episode length is ``horizon`` (the env truncates), and a
    ``max_episode_steps`` that would disagree with it is refused at ``make``, naming the fix."""
    import gymnasium
    import numpy as np

    import star_ris_uvaa

    assert star_ris_uvaa.StarRisUvaaEnv.metadata["name"] == star_ris_uvaa.ENV_ID == "StarRisUvaa-v0"
    assert gymnasium.spec(star_ris_uvaa.ENV_ID).max_episode_steps is None
    tiny = {"n_uavs": 2, "ris_rows": 2, "ris_cols": 3}
    for kwargs in ({"horizon": 7}, {"horizon": 7, "max_episode_steps": 7}):
        env = gymnasium.make(star_ris_uvaa.ENV_ID, **tiny, **kwargs)
        env.reset(seed=0)
        truncated, steps = False, 0
        while not truncated:
            _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
            steps += 1
            assert not terminated
        assert steps == 7, kwargs
    with pytest.raises(ValueError, match=r"max_episode_steps=200: .* horizon=100 .* pass horizon=200"):
        gymnasium.make(star_ris_uvaa.ENV_ID, max_episode_steps=200)
    assert gymnasium.make(star_ris_uvaa.ENV_ID, **tiny, max_episode_steps=-1).spec.max_episode_steps is None


def test_every_third_party_import_is_a_declared_dependency() -> None:
    """A plain ``pip install`` (no dev extra) has every package that the library, the simulator, the
    experiments and the benchmarks import at module level: each imported top-level module belongs to a
    distribution in the closure of the root's declared dependencies (psutil, imported by the sweep's Ray
    watcher, was missing once: Ray stopped installing it)."""
    root = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    allowed = _closure(root["dependencies"], extras=())
    owners = importlib.metadata.packages_distributions()
    own = {"sb3_hmcd", "star_ris_uvaa", "experiments", "benchmarks", "tests"}
    missing: dict[str, set[str]] = {}
    for folder in ("sb3_hmcd", "envs/star_ris_uvaa", "experiments", "benchmarks"):
        for module, names in _imported_packages(ROOT / folder).items():
            for name in names - own - set(sys.stdlib_module_names):
                distributions = {d.lower().replace("_", "-") for d in owners.get(name, [])}
                if not distributions & allowed:
                    missing.setdefault(name, set()).add(module)
    assert not missing, f"imported but not a declared dependency (or one of theirs): {missing}"
