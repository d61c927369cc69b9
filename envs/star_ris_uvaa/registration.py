"""The Gymnasium registration of ``StarRisUvaa-v0`` and the wrapper that keeps ``max_episode_steps`` honest.

An episode of the env is ``horizon`` slots long (a :class:`~star_ris_uvaa.config.ScenarioConfig` field,
default 100): the env truncates it itself, since eq. 21's penalty ramp and the recorded episodes follow
``horizon``. So the registration has no ``max_episode_steps`` (``spec.max_episode_steps`` is None) and
``gym.make(ENV_ID, horizon=200)`` makes 200-slot episodes. ``gym.make(ENV_ID, max_episode_steps=K)`` is
accepted where ``K`` equals ``horizon`` and refused otherwise, saying to pass ``horizon=K``: Gymnasium's
``TimeLimit`` could only cut an episode short, never lengthen it, and a shorter cut would leave eq. 21's
ramp and the recorder on the longer horizon.
"""

from __future__ import annotations

from typing import Any

import gymnasium
from gymnasium.envs.registration import WrapperSpec
from gymnasium.utils import RecordConstructorArgs

__all__ = ["HorizonCheck", "register"]


class HorizonCheck(gymnasium.Wrapper, RecordConstructorArgs):
    """Refuses a ``TimeLimit`` below it whose ``max_episode_steps`` differs from the env's ``horizon``.

    :param env: ``StarRisUvaa-v0`` as ``gym.make`` built it (with its ``TimeLimit``, if any).
    """

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        RecordConstructorArgs.__init__(self)
        gymnasium.Wrapper.__init__(self, env)
        limit = env.spec.max_episode_steps if env.spec is not None else None
        horizon = int(env.unwrapped.config.horizon)  # type: ignore[attr-defined]
        if limit is not None and limit != horizon:
            raise ValueError(
                f"max_episode_steps={limit}: a StarRisUvaa-v0 episode is its horizon={horizon} slots long and the env "
                f"ends it itself; pass horizon={limit} instead (gym.make('StarRisUvaa-v0', horizon={limit}))"
            )


def register(env_id: str, kwargs: dict[str, Any] | None = None) -> None:
    """Register ``env_id`` (the centralised env, made with ``kwargs``: scenario overrides that the caller's
    own keywords override) with Gymnasium, with :class:`HorizonCheck` around it."""
    if env_id in gymnasium.registry:
        return
    check = WrapperSpec("HorizonCheck", f"{__name__}:HorizonCheck", kwargs={})
    gymnasium.register(
        id=env_id,
        entry_point="star_ris_uvaa.centralised:StarRisUvaaEnv",
        kwargs=dict(kwargs or {}),
        additional_wrappers=(check,),
    )
