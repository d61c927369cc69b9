"""The learners' networks through ``torch.compile`` (the ``compile_networks`` option), with a clean fallback.

Only the networks are compiled: each critic's ``forward`` and each stochastic actor's
``get_action_dist_params`` (a deterministic actor's ``forward``). Sampling, losses, backward passes and the
optimizers stay eager, so the random draws are those of the eager path and the compiled networks differ from
the eager ones only by the order of float sums (``tests/test_algo_compile.py`` holds the two within a
tolerance). The wrappers are attributes of the modules, not of their state dicts: a saved model holds no
compiled code, and the learner wraps its networks again when it is built or loaded. Inductor keeps its
compiled kernels in its on-disk cache, so a second process with the same networks compiles faster.

Where inductor cannot run (no C++ compiler on the CPU, a compile error at the first call), the networks
run eagerly and one :class:`CompileFallbackWarning` says why.
"""

from __future__ import annotations

import os
import shutil
import warnings
from collections.abc import Callable
from typing import Any

import torch as th
from torch import nn

__all__ = ["CompileFallbackWarning", "compile_modules", "compiler_missing"]


class CompileFallbackWarning(UserWarning):
    """``compile_networks=True`` could not compile; the networks run eagerly."""


def compiler_missing(device: th.device) -> str | None:
    """Why inductor cannot compile for ``device`` here (no C++ compiler for the CPU), or ``None``."""
    if device.type != "cpu":
        return None
    names = [os.environ.get("CXX", ""), "c++", "g++", "clang++"]
    if not any(name and shutil.which(name) for name in names):
        return "no C++ compiler on the PATH (inductor's CPU backend needs one; set CXX or install g++)"
    return None


class _CompiledOrEager:
    """``compiled(*args)``, or ``eager(*args)`` for good once the compiled call has failed (with a warning)."""

    def __init__(self, eager: Callable[..., Any], label: str) -> None:
        self.eager = eager
        self.label = label
        self.compiled: Callable[..., Any] | None = th.compile(eager, dynamic=False)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if self.compiled is not None:
            try:
                return self.compiled(*args, **kwargs)
            except Exception as error:  # inductor and its C++ toolchain can fail in many ways
                warnings.warn(
                    f"torch.compile of {self.label} failed ({type(error).__name__}: {str(error)[:300]}); "
                    "it runs eagerly from now on.",
                    CompileFallbackWarning,
                    stacklevel=2,
                )
                self.compiled = None
        return self.eager(*args, **kwargs)


def compile_modules(modules: dict[str, nn.Module | None], device: th.device) -> list[str]:
    """
    Wrap each module's network method (``get_action_dist_params`` where it has one, else ``forward``) with
    ``torch.compile``, in place; a module already wrapped is left as it is.

    :param modules: Name (for messages) -> module, or ``None`` for an absent one (no target actor).
    :param device: The device the modules run on.
    :return: The names of the modules wrapped; empty, with a :class:`CompileFallbackWarning`, where
        :func:`compiler_missing` gives a reason.
    """
    reason = compiler_missing(device)
    if reason is not None:
        warnings.warn(f"compile_networks=True: {reason}; the networks run eagerly.", CompileFallbackWarning, 2)
        return []
    wrapped = []
    for name, module in modules.items():
        if module is None:
            continue
        method = "get_action_dist_params" if hasattr(module, "get_action_dist_params") else "forward"
        if isinstance(module.__dict__.get(method), _CompiledOrEager):
            continue
        setattr(module, method, _CompiledOrEager(getattr(module, method), f"{name}.{method}"))
        wrapped.append(name)
    return wrapped
