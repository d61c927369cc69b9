"""Run folders: one per run, even for runs started in the same second, and their ``args.yml`` read safely.

rl_zoo3 names a run ``<log folder>/<algo>/<env>_<N>`` with ``N`` one more than the highest existing,
and creates it with ``exist_ok=True``: two runs started together get the same folder and write into each
other's files. :func:`reserve_run_folder` creates the folder with ``os.mkdir`` (atomic, fails if it
exists) and moves on to ``N + 1`` until it gets one of its own.

rl_zoo3 writes ``args.yml`` with ``yaml.dump`` (an ``OrderedDict``, tuples as ``!!python/tuple``) and
reads it back with ``yaml.UnsafeLoader``, which can construct arbitrary Python objects: a run folder
from elsewhere could run code. :func:`load_args_yaml` reads it with a ``SafeLoader`` that knows only the
tags rl_zoo3 writes; any other ``!!python/...`` tag is kept as its text.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import yaml
from rl_zoo3.utils import get_latest_run_id

__all__ = ["ArgsLoader", "load_args_yaml", "reserve_run_folder"]


def reserve_run_folder(log_path: str, env_name: str, suffix: str = "", attempts: int = 10_000) -> str:
    """Create and return ``<log_path>/<env_name>_<N><suffix>`` for the lowest free ``N`` above the latest.

    :param log_path: the algorithm's log folder (created when missing).
    :param env_name: rl_zoo3's env name (``StarRisUvaa-v0``).
    :param suffix: rl_zoo3's ``--uuid`` suffix (``_<uuid4>``), or empty.
    :raises RuntimeError: when ``attempts`` names in a row are taken.
    """
    os.makedirs(log_path, exist_ok=True)
    run_id = get_latest_run_id(log_path, env_name) + 1
    for _ in range(attempts):
        path = os.path.join(log_path, f"{env_name}_{run_id}{suffix}")
        try:
            os.mkdir(path)
        except FileExistsError:
            run_id += 1
            continue
        return path
    raise RuntimeError(f"{log_path}: could not create a new run folder for {env_name} in {attempts} attempts")


class ArgsLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` plus the tags of rl_zoo3's ``args.yml``: ``!!python/tuple`` and
    ``!!python/object/apply:collections.OrderedDict`` (read as a dict); other ``!!python/`` tags become
    their tag text instead of objects."""


def _tuple(loader: yaml.SafeLoader, node: yaml.Node) -> tuple[Any, ...]:
    return tuple(loader.construct_sequence(node, deep=True))  # type: ignore[arg-type]


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[Any, Any]:
    # yaml.dump writes an OrderedDict as `!!python/object/apply:collections.OrderedDict` over a
    # one-item sequence (or a mapping with `args`) holding the list of [key, value] pairs.
    if isinstance(node, yaml.SequenceNode):
        arguments = loader.construct_sequence(node, deep=True)
    else:
        arguments = loader.construct_mapping(node, deep=True).get("args", [])  # type: ignore[arg-type]
    pairs = arguments[0] if arguments else []
    return {key: value for key, value in pairs}


def _unknown_python_tag(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> str:
    return f"!!python/{suffix}"


ArgsLoader.add_constructor("tag:yaml.org,2002:python/tuple", _tuple)
ArgsLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)
ArgsLoader.add_multi_constructor("tag:yaml.org,2002:python/", _unknown_python_tag)


def load_args_yaml(path: str | os.PathLike[str]) -> dict[str, Any]:
    """An rl_zoo3 ``args.yml`` (or ``config.yml``) as a dict, without constructing Python objects.

    :raises ValueError: naming the file when it is not a YAML mapping.
    """
    with open(Path(path)) as handle:
        try:
            loaded = yaml.load(handle, Loader=ArgsLoader)
        except yaml.YAMLError as error:
            raise ValueError(f"{path}: not valid YAML ({error})") from error
    if not isinstance(loaded, dict):
        raise ValueError(f"{path}: expected a mapping of rl_zoo3 arguments, got {type(loaded).__name__}")
    return loaded
