"""Named scenario presets: the paper's modelling as written, beside this project's defaults.

The defaults differ from the paper's text in three choices that decide whether the learners learn
(docs/modelling.md, "The paper as written"): the UAV action frame and how constraints 17c-17f are held.
:data:`PAPER_SCENARIO` sets them back to the text:

- ``horizontal_action="polar"``: eq. 19's action ``(I_m, v_m, phi_m, omega_m)``, speed and heading;
- ``area_constraint="penalty"``: a move that would leave the flight box is clipped and penalised by eq. 21
  (constraints 17c-17e), rather than held by a geofence;
- ``separation_constraint="penalty"``: UAVs closer than ``D_min`` are penalised by eq. 21 (constraint
  17f), rather than the move being held.

Every other scenario field is the same in both. The Gymnasium id :data:`PAPER_ENV_ID` is ``StarRisUvaa-v0``
with :data:`PAPER_SCENARIO`, so ``gym.make(PAPER_ENV_ID)`` and rl_zoo3's ``--env StarRisUvaaPaper-v0`` (with
the zoo configs' sections for that id: the learners' text values) run the paper as written.
"""

from __future__ import annotations

from typing import Any

#: Scenario overrides that make the paper's modelling choices (see the module docstring).
PAPER_SCENARIO: dict[str, Any] = {
    "horizontal_action": "polar",
    "area_constraint": "penalty",
    "separation_constraint": "penalty",
}
#: The Gymnasium id of the paper's scenario.
PAPER_ENV_ID = "StarRisUvaaPaper-v0"
#: Preset name -> scenario overrides.
PRESETS: dict[str, dict[str, Any]] = {"default": {}, "paper": PAPER_SCENARIO}


def preset_scenario(name: str) -> dict[str, Any]:
    """The scenario overrides of a preset (a copy).

    :raises ValueError: for an unknown preset, naming the known ones.
    """
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}")
    return dict(PRESETS[name])
