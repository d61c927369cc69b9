"""The names a scenario's ``ris_controller`` may take, and the factory behind each.

The built-in controllers (``atso``, ``cophase``, ``random``, ``fixed``) are registered by
:mod:`star_ris_uvaa.ris_control`; :func:`register_controller` adds a user's own::

    from star_ris_uvaa.ris_control import register_controller

    register_controller("half", lambda config: FixedController(split=0.5))
    env = gymnasium.make("StarRisUvaa-v0", ris_controller="half")

A factory takes the :class:`~star_ris_uvaa.config.ScenarioConfig` and returns a fresh object with the
:class:`~star_ris_uvaa.ris_control.base.RisController` interface (``name``, ``reset``, ``configure``);
every env builds its own. ``ScenarioConfig`` validates ``ris_controller`` against
:data:`CONTROLLER_NAMES`, a live view of this registry. Registration is per process: a controller used
by ``SubprocVecEnv`` workers started with ``spawn`` (or named in an rl_zoo3 ``--env-kwargs``) must be
registered by a module they import, e.g. one passed to ``--gym-packages``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Any, overload

from .base import RisController

__all__ = [
    "CONTROLLER_NAMES",
    "ControllerFactory",
    "controller_factory",
    "register_controller",
    "unregister_controller",
]

#: ``factory(config) -> controller``.
ControllerFactory = Callable[[Any], RisController]

_FACTORIES: dict[str, ControllerFactory] = {}
_BUILT_IN: set[str] = set()


def register_controller(name: str, factory: ControllerFactory, *, overwrite: bool = False) -> None:
    """Make ``ris_controller=name`` build its STAR-RIS agent with ``factory(config)``.

    :param name: the value of ``ScenarioConfig.ris_controller`` (a non-empty string).
    :param factory: called with the scenario's config once per env.
    :param overwrite: replace a user controller of the same name (built-ins are never replaced).
    :raises ValueError: for an empty name, a built-in's name, or a taken name without ``overwrite``.
    :raises TypeError: when ``factory`` is not callable.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"a controller name must be a non-empty string, got {name!r}")
    if not callable(factory):
        raise TypeError(f"factory of {name!r} must be callable (config -> controller), got {factory!r}")
    if name in _BUILT_IN:
        raise ValueError(f"{name!r} is a built-in STAR-RIS controller; register yours under another name")
    if name in _FACTORIES and not overwrite:
        raise ValueError(f"a STAR-RIS controller named {name!r} is registered already; pass overwrite=True")
    _FACTORIES[name] = factory


def unregister_controller(name: str) -> None:
    """Remove a user controller (``KeyError`` if none has that name; built-ins stay)."""
    if name in _BUILT_IN:
        raise ValueError(f"{name!r} is a built-in STAR-RIS controller and cannot be removed")
    del _FACTORIES[name]


def controller_factory(name: str) -> ControllerFactory:
    """The factory registered under ``name``; ``ValueError`` listing the known names otherwise."""
    try:
        return _FACTORIES[name]
    except KeyError:
        raise ValueError(f"ris_controller must be one of {list(_FACTORIES)}, got {name!r}") from None


def _register_built_in(name: str, factory: ControllerFactory) -> None:
    _FACTORIES[name] = factory
    _BUILT_IN.add(name)


class _RegisteredNames(Sequence[str]):
    """The registered controller names, always current (a ``Sequence``: ``in``, iteration, ``len``)."""

    def __contains__(self, name: object) -> bool:
        return name in _FACTORIES

    def __iter__(self) -> Iterator[str]:
        return iter(list(_FACTORIES))

    def __len__(self) -> int:
        return len(_FACTORIES)

    @overload
    def __getitem__(self, index: int) -> str: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[str]: ...

    def __getitem__(self, index: int | slice) -> str | Sequence[str]:
        return list(_FACTORIES)[index]

    def __repr__(self) -> str:
        return repr(tuple(_FACTORIES))


#: Every name ``ScenarioConfig.ris_controller`` accepts now (built-ins first, then the user's).
CONTROLLER_NAMES: Sequence[str] = _RegisteredNames()
