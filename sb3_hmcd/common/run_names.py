"""Each algorithm's default TensorBoard run name, in one place."""

from __future__ import annotations

from typing import TypeVar

from stable_baselines3.common.type_aliases import MaybeCallback

from sb3_hmcd.common.model_files import CheckedFiles

__all__ = ["RunNamedAfterClass"]

SelfRunNamedAfterClass = TypeVar("SelfRunNamedAfterClass", bound="RunNamedAfterClass")


class RunNamedAfterClass(CheckedFiles):
    """
    Mixin for a Stable-Baselines3 algorithm (listed before it among the bases): ``learn``'s
    ``tb_log_name`` defaults to the class name, so HMCD logs to ``HMCD_1``, MASAC to ``MASAC_1`` and so
    on, as SB3's ``SAC`` logs to ``SAC_1``. Files are saved and loaded through
    :class:`~sb3_hmcd.common.model_files.CheckedFiles` (atomic writes, errors naming the file).
    """

    def learn(
        self: SelfRunNamedAfterClass,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfRunNamedAfterClass:
        """
        SB3's ``learn``.

        :param tb_log_name: Name of the TensorBoard run; ``None`` for the class name.
        """
        # The next class in the MRO is the concrete SB3 algorithm, not the abstract BaseAlgorithm.
        return super().learn(  # type: ignore[safe-super]
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=type(self).__name__ if tb_log_name is None else tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )
