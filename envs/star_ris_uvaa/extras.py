"""Imports of the optional dependencies, with an error that names the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["EXTRAS", "require"]

#: Extra of ``envs/pyproject.toml`` -> (distribution, what needs it).
EXTRAS = {
    "render": ("pillow matplotlib", 'drawing frames (render_mode="rgb_array" / "human")'),
    "view": ("plotly", "the HTML episode viewer (star_ris_uvaa.view)"),
}


def require(module: str, extra: str) -> ModuleType:
    """``importlib.import_module(module)``, or a ``ModuleNotFoundError`` that says which extra installs it.

    :param module: the module to import, e.g. ``"PIL.Image"``.
    :param extra: the extra of ``envs/pyproject.toml`` that installs it (a key of :data:`EXTRAS`).
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        top = module.partition(".")[0]
        if error.name not in (top, module):
            raise
        packages, purpose = EXTRAS[extra]
        raise ModuleNotFoundError(
            f"{purpose} needs the {extra!r} extra, which is not installed (no module named {top!r}): "
            f'pip install "./envs[{extra}]" from a clone of the repository (or pip install {packages})',
            name=error.name,
        ) from error
