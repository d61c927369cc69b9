"""The figure registry of :mod:`experiments.paper`: one :class:`Figure` per subcommand.

Each entry names the paper's figure, the function of :mod:`experiments.paper_figures` that makes it and its
CPU-sized defaults; :mod:`experiments.paper` builds its command line (subcommands, help, defaults) from
:data:`FIGURES` and runs the figure with :func:`run_figure`. A new figure is a function in
:mod:`experiments.paper_figures` and one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from experiments.algorithms import PAPER_ALGOS
from experiments.paper_figures import (
    Settings,
    convergence,
    discount,
    learning_rate,
    ris_size,
    trajectory,
    uav_count,
)


@dataclass(frozen=True)
class Figure:
    """One figure of the paper: its subcommand, what it reproduces, the function that makes it, its defaults.

    The figure writes ``<out>/<name>/<name>.png`` and ``<out>/<name>/results.json`` (and, for
    ``trajectory``, ``<name>.html`` with its episode file) through :func:`experiments.paper.main`.

    :ivar name: subcommand of :mod:`experiments.paper` and output folder.
    :ivar paper: the paper's figure (``Fig. 2(c)``).
    :ivar summary: what it shows (the subcommand's help, after ``paper``).
    :ivar run: trains, evaluates and plots; returns the report (``png`` and a printable ``table`` included).
    :ivar timesteps: CPU-sized default of the slots per training run.
    :ivar seeds: default training seeds (``--quick``: the first).
    :ivar algos: default algorithms (rl_zoo3 names).
    :ivar values: default swept values; ``quick_values`` those of ``--quick``.
    :ivar takes_model: whether the subcommand plots a given model (``--model``, ``--eval-seed``).
    """

    name: str
    paper: str
    summary: str
    run: Callable[[Settings], dict[str, Any]]
    timesteps: int
    seeds: tuple[int, ...]
    algos: tuple[str, ...]
    values: tuple[float, ...] = ()
    quick_values: tuple[float, ...] = ()
    takes_model: bool = False

    @property
    def help(self) -> str:
        """One line: the paper's figure and what it shows."""
        return f"{self.paper}: {self.summary}"


_CONVERGENCE = "training episode reward of HMCD, MASAC, MADDPG, SAL (Random evaluated)"
#: Every figure by subcommand. The learners start learning after the configs' ``learning_starts`` = 1,000
#: random slots, so the default budgets give 2-10 learning episodes.
FIGURES: dict[str, Figure] = {
    figure.name: figure
    for figure in (
        Figure("convergence", "Fig. 2(c)", _CONVERGENCE, convergence, 2000, (0, 1), PAPER_ALGOS),
        Figure(
            "lr",
            "Fig. 2(a)",
            "HMCD convergence for several learning rates",
            learning_rate,
            2000,
            (0, 1),
            ("hmcd",),
            (7e-4, 3e-3, 1e-4),
            (7e-4, 3e-3, 1e-4),
        ),
        Figure(
            "gamma",
            "Fig. 2(b)",
            "HMCD convergence for several discount factors",
            discount,
            2000,
            (0, 1),
            ("hmcd",),
            (0.90, 0.99, 0.999),
            (0.90, 0.99, 0.999),
        ),
        Figure(
            "uav_count",
            "Figs. 3-4",
            "average sum rate and total UAV energy per episode against the number of UAVs N_M",
            uav_count,
            1200,
            (0,),
            PAPER_ALGOS,
            (4, 8, 12, 16),
            (2, 3),
        ),
        Figure(
            "ris_size",
            "Fig. 5",
            "average sum rate against the number of STAR-RIS elements N_S",
            ris_size,
            1200,
            (0,),
            PAPER_ALGOS,
            (60, 70, 80, 90, 100),
            (6, 9),
        ),
        Figure(
            "trajectory",
            "Fig. 6",
            "3D and top-view UAV trajectories of one evaluation episode (and an HTML viewer)",
            trajectory,
            2000,
            (0,),
            ("hmcd",),
            takes_model=True,
        ),
    )
}


def run_figure(settings: Settings) -> dict[str, Any]:
    """Run the figure named by ``settings.figure``."""
    return FIGURES[settings.figure].run(settings)
