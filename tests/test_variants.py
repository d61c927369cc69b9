"""The learning study's and the held-out sets' configurations (experiments.variants): each variant changes what
it says it changes against the variant it is compared with, and nothing else.
"""

from __future__ import annotations

from typing import Any

from experiments.sweep_specs import EXPERIMENTS
from experiments.trial import TrialSpec


def assert_changes_only(
    base: TrialSpec,
    variant: TrialSpec,
    env_kwargs: dict[str, Any] | None = None,
    hyperparams: dict[str, Any] | None = None,
) -> None:
    """``variant`` is ``base`` with the given scenario and hyperparameter fields set, and nothing else changed."""
    assert variant.env_kwargs == {**base.env_kwargs, **(env_kwargs or {})}, variant.label
    assert variant.hyperparams == {**base.hyperparams, **(hyperparams or {})}, variant.label


def test_the_learning_study_spells_out_what_it_compares() -> None:
    """Every learner variant of learning_ab names its action frame and hidden sizes (they must not follow the
    defaults, which this study changed), and the references are untrained."""
    specs = EXPERIMENTS["learning_ab"].specs([0], 600, eval_episodes=2)
    learners = [s for s in specs if s.trained]
    assert len(learners) == len(specs) - 4 and {s.algo for s in learners} == {"hmcd", "sal", "masac", "maddpg"}
    for spec in learners:
        assert spec.env_kwargs["horizontal_action"] in ("polar", "cartesian"), spec.label
        assert spec.hyperparams["policy_kwargs"]["net_arch"] in ([64, 64], [256, 256]), spec.label
    by_label = {s.label: s for s in specs}
    assert by_label["hmcd_add"].env_kwargs["infeasible_reward"] == "add"
    assert by_label["hmcd_cart_net64_vt05"].hyperparams["velocity_transition_fraction"] == 0.5
    assert by_label["hmcd_cart_net64_local"].hyperparams["actor_observation"] == "local"
    assert by_label["hmcd_cart_net64_critic_local"].hyperparams["policy_kwargs"]["critic_observation"] == "local"
    assert by_label["hmcd_cart_net64_warmup"].hyperparams["warmup_policy"] == "toward_ris"
    assert {by_label[name].timesteps for name in ("hover", "toward_ris", "random", "best_scripted")} == {0}
    assert {by_label[f"{algo}_tf2_20k"].hyperparams["train_freq"] for algo in ("hmcd", "masac")} == {2}
    for algo in ("hmcd", "masac", "sal", "maddpg"):  # the credit pair on the moves-only residual frame
        credit = by_label[f"{algo}_residual_5mm_noexc_credit_20k"]
        assert credit.env_kwargs["residual_excitation"] == 0.0 and credit.env_kwargs["observe_phases"]
        assert credit.env_kwargs["difference_rewards"], algo
        assert credit.hyperparams["replay_buffer_kwargs"]["agent_rewards_key"] == "difference_rewards"
        with_excitation = by_label[f"{algo}_residual_5mm_credit_20k"]
        assert "residual_excitation" not in with_excitation.env_kwargs and with_excitation.env_kwargs["observe_phases"]
        assert with_excitation.hyperparams["replay_buffer_kwargs"] == credit.hyperparams["replay_buffer_kwargs"]
        # the excitation alone (the moves best_scripted's), at the paper's gamma and at gamma = 0 (only gamma changed)
        excitation_only = by_label[f"{algo}_residual_exc_credit_20k"]
        assert_changes_only(with_excitation, excitation_only, env_kwargs={"residual_offset_m": 0.0})
        assert_changes_only(excitation_only, by_label[f"{algo}_residual_exc_credit_g0_20k"], hyperparams={"gamma": 0.0})
    # the study ran with eq. 21's penalty at the box's faces, spelled out since the default became the geofence
    constraints = {s.label: s.env_kwargs["area_constraint"] for s in specs}
    # today's hmcd.yml (eq. 29's ramp over 12% of the run, eq. 23's clamp) on today's scenario (the hold)
    today = [
        "hmcd_hold_clip_targets_50k",
        "hmcd_20k",
        "hmcd_phases_20k",
        "hmcd_phases_cubic_20k",
        "hmcd_cubic_20k",
        "hmcd_bf16_20k",
        "hmcd_tf2_20k",
        "hmcd_difference_20k",
        "hmcd_phases_difference_20k",
        "hmcd_residual_20k",
        "hmcd_residual_5mm_20k",
        "hmcd_residual_5mm_noexc_20k",
        "hmcd_residual_5mm_noexc_credit_20k",
        "hmcd_residual_5mm_credit_20k",
        "hmcd_residual_exc_credit_20k",
        "hmcd_residual_exc_credit_g0_20k",
        "hmcd_residual_5mm_zero_20k",
        "hmcd_residual_5mm_burnin_20k",
    ]
    held = {  # 17f held by the flight controller, 17c-17e by the geofence
        "hmcd_geofence_hold",
        "sal_geofence_hold",
        "masac_geofence_hold",
        "maddpg_geofence_hold",
        "hmcd_hold_no_vt_50k",
        "masac_20k",
        "masac_bf16_20k",
        "masac_tf2_20k",
        "masac_phases_difference_20k",
        "sal_20k",
        "sal_phases_difference_20k",
        "maddpg_20k",
        "maddpg_phases_difference_20k",
        *(
            f"{algo}_residual{size}_20k"
            for algo in ("hmcd", "masac", "sal", "maddpg")
            for size in (
                "",
                "_5mm",
                "_5mm_noexc",
                "_5mm_noexc_credit",
                "_5mm_credit",
                "_5mm_zero",
                "_5mm_burnin",
                "_exc_credit",
                "_exc_credit_g0",
            )
        ),
        *today,
    }
    assert {label for label, mode in constraints.items() if mode == "geofence"} == {
        "hmcd_cart_net64_geofence",
        "hmcd_critic_local_geofence",
        "hmcd_critic_local_50k",
        "best_scripted",
        *held,
    }
    # the residual start A/B: only the actors' mean layer's initialisation changed
    for algo in ("hmcd", "masac", "sal", "maddpg"):
        drawn, zeroed = by_label[f"{algo}_residual_5mm_20k"], by_label[f"{algo}_residual_5mm_zero_20k"]
        policy_kwargs = {**drawn.hyperparams["policy_kwargs"], "zero_action_init": True}
        assert_changes_only(drawn, zeroed, hyperparams={"policy_kwargs": policy_kwargs})
        moves_only = by_label[f"{algo}_residual_5mm_noexc_20k"]
        assert_changes_only(drawn, moves_only, env_kwargs={"residual_excitation": 0.0})
        burnin = by_label[f"{algo}_residual_5mm_burnin_20k"]
        assert_changes_only(zeroed, burnin, hyperparams={"actor_learning_starts": 5000})
    # the precision A/B: the same learner and scenario, only update_precision changed
    for full, low in (("hmcd_20k", "hmcd_bf16_20k"), ("masac_20k", "masac_bf16_20k")):
        assert by_label[low].env_kwargs == by_label[full].env_kwargs
        assert by_label[low].hyperparams == {**by_label[full].hyperparams, "update_precision": "bfloat16"}
    # the observation and velocity-map A/B: today's hmcd.yml with one scenario field changed at a time
    assert by_label["hmcd_20k"].hyperparams == by_label["hmcd_phases_20k"].hyperparams
    assert by_label["hmcd_phases_20k"].env_kwargs == {**by_label["hmcd_20k"].env_kwargs, "observe_phases": True}
    assert by_label["hmcd_cubic_20k"].env_kwargs == {**by_label["hmcd_20k"].env_kwargs, "velocity_exponent": 3.0}
    assert by_label["hmcd_phases_cubic_20k"].env_kwargs == {
        **by_label["hmcd_phases_20k"].env_kwargs,
        "velocity_exponent": 3.0,
    }
    # the credit A/B: the env reports the difference rewards and the buffer stores them, nothing else changed
    reads_differences = {"replay_buffer_kwargs": {"agent_rewards_key": "difference_rewards"}}
    for base, credited in (("hmcd_20k", "hmcd_difference_20k"), ("hmcd_phases_20k", "hmcd_phases_difference_20k")):
        assert by_label[credited].env_kwargs == {**by_label[base].env_kwargs, "difference_rewards": True}
        assert by_label[credited].hyperparams == {**by_label[base].hyperparams, **reads_differences}
    phases_and_differences = {"observe_phases": True, "difference_rewards": True}
    for algo in ("masac", "sal", "maddpg"):
        credited, base = by_label[f"{algo}_phases_difference_20k"], by_label[f"{algo}_20k"]
        assert credited.algo == base.algo == algo
        assert credited.env_kwargs == {**base.env_kwargs, **phases_and_differences}
        assert credited.hyperparams == {**base.hyperparams, **reads_differences}
    # the residual A/B: each learner's 20,000-slot configuration in the residual frame on best_scripted (HMCD without
    # eq. 29, which has no speed to guide there), at 2 cm and at 5 mm
    for algo in ("hmcd", "masac", "sal", "maddpg"):
        base = by_label[f"{algo}_20k"]
        for size, offset in (("", 0.02), ("_5mm", 0.005)):
            residual = by_label[f"{algo}_residual{size}_20k"]
            assert residual.algo == algo and residual.env_kwargs["residual_base"] == "best_scripted"
            assert {**residual.env_kwargs, "residual_offset_m": offset}.items() >= base.env_kwargs.items()
            assert residual.env_kwargs.get("residual_offset_m", 0.02) == offset
            no_eq_29 = {"velocity_transition": False} if algo == "hmcd" else {}
            assert residual.hyperparams == {**base.hyperparams, **no_eq_29}
    assert by_label["hmcd_geofence_hold"].env_kwargs["separation_constraint"] == "hold"
    assert by_label["hmcd_hold_no_vt_50k"].hyperparams["velocity_transition"] is False
    clipped = by_label["hmcd_hold_clip_targets_50k"].hyperparams
    assert clipped["clip_target_q"] is True and clipped["velocity_transition_fraction"] == 0.12
    # ... and with eq. 21's collision penalty and eq. 29's whole-run ramp, spelled out since those defaults changed
    hmcd = [s for s in learners if s.algo == "hmcd"]
    assert {s.hyperparams["velocity_transition_fraction"] for s in hmcd} == {1.0, 0.5, 0.1, 0.12}
    assert [s.label for s in hmcd if s.hyperparams["clip_target_q"]] == today
    assert {s.label for s in learners if s.env_kwargs["separation_constraint"] == "hold"} == held
    assert {s.env_kwargs["separation_constraint"] for s in specs} == {"penalty", "hold"}
    assert set(constraints.values()) == {"penalty", "geofence"}


def test_the_update_rate_check_changes_train_freq_alone() -> None:
    """update_rate: each learner's two configurations differ in train_freq (1 and 2) and nothing else, on the
    default scenario, with the four references beside them."""
    specs = {s.label: s for s in EXPERIMENTS["update_rate"].specs([100], 20000, eval_episodes=2)}
    assert set(specs) == {
        "hmcd_tf1",
        "hmcd_tf2",
        "masac_tf1",
        "masac_tf2",
        "hover",
        "toward_ris",
        "best_scripted",
        "random",
    }
    for algo in ("hmcd", "masac"):
        every_slot, every_second = specs[f"{algo}_tf1"], specs[f"{algo}_tf2"]
        assert every_slot.algo == every_second.algo == algo
        assert every_slot.env_kwargs == every_second.env_kwargs
        assert every_slot.hyperparams["train_freq"] == 1
        assert every_second.hyperparams == {**every_slot.hyperparams, "train_freq": 2}
    assert EXPERIMENTS["update_rate"].timesteps == 20000


def test_the_held_out_excitation_set_is_the_tuning_seeds_bandit() -> None:
    """residual_excitation: each learner's configuration is learning_ab's ``<algo>_residual_exc_credit_g0_20k``,
    the one the tuning seeds ran (moves best_scripted's, gamma 0), with the four references beside them."""
    held_out = {s.label: s for s in EXPERIMENTS["residual_excitation"].specs([100], 20000, eval_episodes=2)}
    tuning = {s.label: s for s in EXPERIMENTS["learning_ab"].specs([100], 20000, eval_episodes=2)}
    learners = [f"{algo}_residual_exc_credit_g0_20k" for algo in ("hmcd", "masac", "sal", "maddpg")]
    assert set(held_out) == {*learners, "hover", "toward_ris", "best_scripted", "random"}
    for label in learners:
        assert held_out[label] == tuning[label]
        assert held_out[label].env_kwargs["residual_offset_m"] == 0.0 and held_out[label].hyperparams["gamma"] == 0.0
    assert EXPERIMENTS["residual_excitation"].timesteps == 20000
