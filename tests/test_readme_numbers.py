"""The numbers the README's prose quotes are the committed result files' (the table is generated, the prose is not)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def _held_out_mean(experiment: str, label: str, metric: str = "episode_reward", seeds: int = 5) -> float:
    """Mean over the held-out seeds (100 to 100 + ``seeds`` - 1, evaluation episodes from 200000) of one
    configuration's files, which must be exactly those seeds."""
    values = []
    folder = ROOT / "results" / experiment / label
    found = sorted(int(path.name.removeprefix("seed_")) for path in folder.glob("seed_*"))
    assert found == list(range(100, 100 + seeds)), f"{experiment}/{label}: seeds {found}"
    for seed in found:
        result = json.loads((folder / f"seed_{seed}" / "result.json").read_text())
        assert result["spec"]["eval_seed_start"] == 200000, folder / f"seed_{seed}"
        values.append(result["summary"][metric])
    return float(np.mean(values))


def _reference_mean(scenario: str, name: str) -> float:
    data = json.loads((ROOT / "results" / "references" / f"{scenario}.json").read_text())
    return float(np.mean(data["references"][name]["episode_reward"]))


QUOTED = [
    # the paper as written on the held-out seeds
    ("HMCD (143.6)", lambda: _held_out_mean("convergence_paper", "hmcd")),
    ("MASAC (135.7)", lambda: _held_out_mean("convergence_paper", "masac")),
    ("MADDPG (114.3)", lambda: _held_out_mean("convergence_paper", "maddpg")),
    ("SAL at 214.3", lambda: _held_out_mean("convergence_paper", "sal")),
    # the exact array model
    ("below `toward_ris`: 270.7", lambda: _held_out_mean("convergence_exact", "hmcd")),
    ("against 307.8", lambda: _held_out_mean("convergence_exact", "toward_ris")),
    # the references' 20 held-out episodes
    ("it earns 1159.6", lambda: _reference_mean("default", "best_scripted")),
    ("`toward_ris`'s 285.8", lambda: _reference_mean("default", "toward_ris")),
    # the difference rewards with the phases observed
    ("HMCD ends at 390.9", lambda: _held_out_mean("credit", "hmcd_phases_difference_20k")),
    # the residual frame on best_scripted
    ("HMCD\nends at 1042.1", lambda: _held_out_mean("residual", "hmcd_residual_5mm_20k")),
    ("MASAC at 1034.8", lambda: _held_out_mean("residual", "masac_residual_5mm_20k")),
    ("SAL at 1050.7", lambda: _held_out_mean("residual", "sal_residual_5mm_20k")),
    ("MADDPG at 1003.3", lambda: _held_out_mean("residual", "maddpg_residual_5mm_20k")),
    # ... with best_scripted's excitation flown as it is (moves only)
    ("HMCD ends at 1065.5", lambda: _held_out_mean("residual_moves", "hmcd_residual_5mm_noexc_20k")),
    # ... and with the credit pair (difference rewards, phases observed)
    ("HMCD ends at 1073.2", lambda: _held_out_mean("residual_credit", "hmcd_residual_5mm_noexc_credit_20k")),
    ("MASAC at 1074.1", lambda: _held_out_mean("residual_credit", "masac_residual_5mm_noexc_credit_20k")),
    # ... and with the direct links weakened (direct_blockage_db=10)
    ("frame ends at 391.4", lambda: _held_out_mean("residual_credit_blocked", "hmcd_residual_5mm_noexc_credit_20k")),
    ("(HMCD), 391.6", lambda: _held_out_mean("residual_credit_blocked", "masac_residual_5mm_noexc_credit_20k")),
    ("(SAL) and 388.2", lambda: _held_out_mean("residual_credit_blocked", "maddpg_residual_5mm_noexc_credit_20k")),
    ("(MASAC),\n391.1", lambda: _held_out_mean("residual_credit_blocked", "sal_residual_5mm_noexc_credit_20k")),
    ("`best_scripted` at 392.2", lambda: _held_out_mean("residual_credit_blocked", "best_scripted")),
    # best_scripted before and with its separation yield (the residual frames' base, and today's)
    ("separation yield (1075.0", lambda: _held_out_mean("residual", "best_scripted")),
    ("it earns 1109.1", lambda: _held_out_mean("lr", "best_scripted")),
    # ... and on the excitation alone, best_scripted's moves flown as they are
    ("SAL ends at 1108.7", lambda: _held_out_mean("residual_excitation", "sal_residual_exc_credit_g0_20k")),
    ("HMCD at 1109.1", lambda: _held_out_mean("residual_excitation", "hmcd_residual_exc_credit_g0_20k")),
    ("MASAC at 1109.0", lambda: _held_out_mean("residual_excitation", "masac_residual_exc_credit_g0_20k")),
    ("MADDPG at 1108.5", lambda: _held_out_mean("residual_excitation", "maddpg_residual_exc_credit_g0_20k")),
]


@pytest.mark.parametrize(("quote", "measured"), QUOTED, ids=[quote.split()[-1] for quote, _ in QUOTED])
def test_the_readme_quotes_the_result_files(quote: str, measured) -> None:
    assert quote in README, f"the README no longer says {quote!r}; update this test with it"
    quoted = float(quote.split()[-1].strip("()`'s"))
    assert quoted == round(measured(), 1), f"{quote!r}: the result files give {measured():.2f}"
