"""Sphinx extension: resolve the docstrings' references to the project's objects as Python would, and check
that the API reference has a page for every module.

The docstrings name objects the way their module sees them: ``:class:`MultiAgentSAC``` where the class is
imported, ``:func:`ris_control.slot_configure``` relative to the package, ``:class:`sb3_hmcd.HMCD``` through a
re-export, ``:data:`TERM_NAMES``` for a constant without a doc comment. Sphinx's exact lookup misses those;
:func:`resolve_reference` looks the name up in the code and links to the object's entry (or, for an object
that autodoc leaves out: a constant without a doc comment, a private or an inherited name, to its module's
page). A name that exists nowhere in the code, or a short name
that fits several documented objects, stays unresolved, so the nitpicky build reports it.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from types import ModuleType
from typing import Any, cast

from docutils import nodes
from sphinx.addnodes import pending_xref
from sphinx.application import Sphinx
from sphinx.domains.python import PythonDomain
from sphinx.environment import BuildEnvironment
from sphinx.util import logging

logger = logging.getLogger(__name__)


def _packages(app: Sphinx) -> tuple[str, ...]:
    return tuple(app.config.project_xref_packages)


def _locate(dotted: str) -> tuple[ModuleType, Any] | None:
    """The module that holds ``dotted`` and the object it names (``None`` when no module has that name)."""
    parts = dotted.split(".")
    for split in range(len(parts), 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:split]))
        except ImportError:
            continue
        obj: Any = module
        for attr in parts[split:]:
            if not hasattr(obj, attr):
                return None
            obj = getattr(obj, attr)
        return module, obj
    return None


def _candidates(target: str, node: pending_xref, packages: tuple[str, ...]) -> list[str]:
    """Full names ``target`` may stand for: itself if absolute, else relative to the current class, module
    and each enclosing package, innermost first."""
    if target.split(".")[0] in packages:
        return [target]
    module = node.get("py:module") or ""
    scopes = [f"{module}.{node['py:class']}"] if module and node.get("py:class") else []
    parts = module.split(".") if module else []
    scopes += [".".join(parts[:i]) for i in range(len(parts), 0, -1)]
    return [f"{scope}.{target}" for scope in scopes]


def _python_domain(env: BuildEnvironment) -> PythonDomain:
    return cast(PythonDomain, env.get_domain("py"))


def _documented_name(domain: PythonDomain, full: str, module: ModuleType, obj: Any) -> str | None:
    """The domain entry of the object ``full`` names: its definition for a class or function, else the one
    documented entry under ``module`` with the same last name (a re-exported constant)."""
    defined = f"{getattr(obj, '__module__', '')}.{getattr(obj, '__qualname__', '')}"
    if defined in domain.objects:
        return defined
    if full in domain.objects:
        return full
    last = full.rsplit(".", 1)[-1]
    found = [name for name in domain.objects if name.startswith(module.__name__ + ".") and name.endswith("." + last)]
    same = [name for name in found if (located := _locate(name)) is not None and located[1] is obj]
    return same[0] if len(same) == 1 else None


def resolve_reference(app: Sphinx, env: BuildEnvironment, node: pending_xref, contnode: nodes.Element) -> Any:
    """``missing-reference`` handler: resolve a Python reference to a project object as described above."""
    if node.get("refdomain") != "py":
        return None
    domain = _python_domain(env)
    target = node["reftarget"].removeprefix("~").removeprefix(".").removesuffix("()")
    packages = _packages(app)
    for full in _candidates(target, node, packages):
        if full.split(".")[0] not in packages:
            continue
        located = _locate(full)
        if located is None:
            continue
        module, obj = located
        if isinstance(obj, ModuleType):
            name = obj.__name__
            return domain.resolve_xref(env, node["refdoc"], app.builder, "mod", name, node, contnode)
        documented = _documented_name(domain, full, module, obj)
        if documented is not None:
            return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], documented, node, contnode)
        if module.__name__ in domain.modules:  # in the code, but left out by autodoc: its module's page
            return domain.resolve_xref(env, node["refdoc"], app.builder, "mod", module.__name__, node, contnode)
    # A name the module does not import (prose, or a name imported for type checking only): the one documented
    # object that a module defines under that name.
    found = [
        name
        for name in domain.objects
        if name.endswith("." + target)
        and name[: -len(target) - 1] in domain.modules
        and not domain.objects[name].aliased
    ]
    if len(found) > 1:
        logger.warning("reference %r fits several objects: %s", target, ", ".join(sorted(found)), location=node)
    if len(found) != 1:
        return None
    return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"], found[0], node, contnode)


def unfactory_signature(
    app: Sphinx, what: str, name: str, obj: Any, options: Any, signature: str | None, annotation: str | None
) -> tuple[str | None, str | None]:
    """``autodoc-process-signature`` handler: a dataclass field's ``default_factory`` shows as ``<factory>``,
    which is not Python, so Sphinx would split the signature at every comma; show ``...`` instead."""
    if signature:
        signature = signature.replace("= <factory>", "= ...").replace("=<factory>", "=...")
    return signature, annotation


def skip_shadowed_function(app: Sphinx, what: str, name: str, obj: Any, skip: bool, options: Any) -> bool | None:
    """``autodoc-skip-member`` handler: leave out of a package's page a function that has the full name of a
    submodule (``star_ris_uvaa.parallel_env``); the module's entry keeps the name, and its page shows the
    function unindexed."""
    shadowed = f"{getattr(obj, '__module__', '')}.{name}"
    if what == "module" and callable(obj) and isinstance(sys.modules.get(shadowed), ModuleType):
        return True
    return None


def markdown_headings(app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    """``autodoc-process-docstring`` handler: the envs' docstrings have Gymnasium's Markdown section headings
    (``## Action Space``); render each as a rubric, set apart by blank lines."""
    for index in reversed(range(len(lines))):
        if lines[index].startswith("## "):
            lines[index : index + 1] = ["", ".. rubric:: " + lines[index][3:].strip(), ""]


def check_module_pages(app: Sphinx, env: BuildEnvironment) -> None:
    """``env-check-consistency`` handler: warn for each module of the documented packages without a page."""
    if not app.config.project_xref_check_pages:
        return
    documented = set(_python_domain(env).modules)
    for top in _packages(app):
        package = importlib.import_module(top)
        names = [top] + [info.name for info in pkgutil.walk_packages(package.__path__, top + ".")]
        for name in names:
            if name not in documented and not name.endswith(".__main__"):  # a command line, not an API
                logger.warning("module %s has no page in the API reference (docs/api/index.md)", name)


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_config_value("project_xref_packages", (), "env", types=(tuple, list))
    app.add_config_value("project_xref_check_pages", True, "env", types=(bool,))
    app.connect("missing-reference", resolve_reference)
    app.connect("autodoc-process-signature", unfactory_signature)
    app.connect("autodoc-process-docstring", markdown_headings)
    app.connect("autodoc-skip-member", skip_shadowed_function)
    app.connect("env-check-consistency", check_module_pages)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
