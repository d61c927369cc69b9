"""The algorithms of the experiments and benchmarks, in one registry.

:data:`ALGORITHMS` maps every policy name the experiments accept to an :class:`Algorithm`: first the
algorithms of :mod:`sb3_hmcd` in the order of :data:`sb3_hmcd.zoo.ALGORITHM_NAMES` (the learners, then
``random``), then the scripted references of :data:`star_ris_uvaa.scripted.SCRIPTED_POLICIES` (``hover``,
``toward_ris``, ``best_scripted``). Tables and figures take their labels and colours from it; the commands their
choices and default orders (:data:`LEARNERS`, :data:`PAPER_ALGOS`, :data:`SWEEP_ALGOS`); ``benchmarks.bench_learner``
the learners it times.

An algorithm added to :data:`sb3_hmcd.zoo.ALGORITHM_NAMES` appears here as a learner labelled by its class
name; give it a colour in :data:`_COLOURS`.
"""

from __future__ import annotations

from dataclasses import dataclass

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_hmcd.zoo import ALGORITHM_NAMES, available_algorithms
from star_ris_uvaa.scripted import SCRIPTED_POLICIES

#: The policy that acts uniformly at random (:class:`sb3_hmcd.RandomAgent`): evaluated, never trained.
RANDOM = "random"
#: Colour of each algorithm in every figure (rl_zoo3 name -> matplotlib colour).
_COLOURS: dict[str, str] = {
    "hmcd": "tab:blue",
    "masac": "tab:orange",
    "maddpg": "tab:green",
    "sal": "tab:red",
    RANDOM: "tab:gray",
}


@dataclass(frozen=True)
class Algorithm:
    """One policy of the experiments.

    :ivar name: rl_zoo3 ``--algo`` name (or the scripted policy's name), the key of :data:`ALGORITHMS`.
    :ivar label: name in tables and figures (the :mod:`sb3_hmcd` class name; ``Random`` for RandomAgent).
    :ivar trained: whether it learns (the learners) or is only evaluated (Random, the scripted references).
    :ivar colour: matplotlib colour in the figures; None: the plotting defaults.
    :ivar class_name: the :mod:`sb3_hmcd` class; None for the scripted references.
    """

    name: str
    label: str
    trained: bool
    colour: str | None = None
    class_name: str | None = None


#: Every policy the experiments know, rl_zoo3 name -> :class:`Algorithm` (see the module docstring).
ALGORITHMS: dict[str, Algorithm] = {
    **{
        name: Algorithm(
            name,
            "Random" if name == RANDOM else class_name,
            trained=name != RANDOM,
            colour=_COLOURS.get(name),
            class_name=class_name,
        )
        for name, class_name in ALGORITHM_NAMES.items()
    },
    **{name: Algorithm(name, name, trained=False) for name in SCRIPTED_POLICIES},
}
#: rl_zoo3 name -> label in tables and figures.
LABELS: dict[str, str] = {name: algorithm.label for name, algorithm in ALGORITHMS.items()}
#: Label -> colour, for the figures (``colours=`` of :mod:`experiments.plotting`).
COLOURS: dict[str, str] = {a.label: a.colour for a in ALGORITHMS.values() if a.colour is not None}
#: The learners of the paper, in their order (HMCD, MASAC, MADDPG, SAL).
LEARNERS: tuple[str, ...] = tuple(name for name, algorithm in ALGORITHMS.items() if algorithm.trained)
#: Policies evaluated without training: the scripted references, then the random baseline.
UNTRAINED: tuple[str, ...] = (*SCRIPTED_POLICIES, RANDOM)
#: The paper's five (the learners and Random): :mod:`experiments.paper`'s choices, the claims' ranking.
PAPER_ALGOS: tuple[str, ...] = (*LEARNERS, RANDOM)
#: The strongest scripted reference: the parametrised family at its parameters found per scenario
#: (:class:`star_ris_uvaa.scripted.BestScriptedPolicy`, ``python -m experiments references``).
BEST_SCRIPTED = "best_scripted"
#: The sweeps' default policies: the paper's five, then the scripted references (``best_scripted`` among them,
#: so that the convergence gate counts the strongest one).
SWEEP_ALGOS: tuple[str, ...] = (*PAPER_ALGOS, *SCRIPTED_POLICIES)


def algorithm_class(name: str) -> type[BaseAlgorithm]:
    """The :mod:`sb3_hmcd` class of an rl_zoo3 name (:func:`sb3_hmcd.zoo.available_algorithms`).

    :raises KeyError: for a scripted reference or an unknown name.
    """
    return available_algorithms()[name]
