"""The configurations the experiments cross with their seeds: scenario overrides shared by the experiments, the
ablation's variants and the learning study's (:data:`~experiments.variants.LEARNING_AB`), and the held-out sets
drawn from it.

A :data:`Variant` is ``(algorithm, scenario overrides, hyperparameter overrides)``; its label (the key) names
its result folder. :mod:`experiments.sweep_specs` declares the experiments that run them.
"""

from __future__ import annotations

from typing import Any

#: The blocked scenario: every direct UVAA-user link 10 dB weaker, the STAR-RIS path carries the rate.
BLOCKED: dict[str, Any] = {"direct_blockage_db": 10.0}
#: Constraints 17c-17e held by the flight controller's geofence (the default since the learning study) ...
GEOFENCE: dict[str, Any] = {"area_constraint": "geofence"}
#: ... or by eq. 21's penalty on a clipped move, as the paper writes it.
PENALTY: dict[str, Any] = {"area_constraint": "penalty"}
#: Constraint 17f held by the flight controller: a move that would end within D_min of another UAV is held
#: (the default since the separation study) ...
SEPARATION_HOLD: dict[str, Any] = {"separation_constraint": "hold"}
#: ... or by eq. 21's collision penalty alone, as the paper writes it.
SEPARATION_PENALTY: dict[str, Any] = {"separation_constraint": "penalty"}
#: A variant: (algorithm, scenario overrides, hyperparameter overrides).
Variant = tuple[str, dict[str, Any], dict[str, Any]]
#: Ablation variants by label.
ABLATION: dict[str, Variant] = {
    "hmcd": ("hmcd", {}, {}),
    "hmcd_no_attention": ("hmcd", {}, {"attention": False}),
    "hmcd_no_velocity": ("hmcd", {}, {"velocity_transition": False}),
    "hmcd_no_attention_no_velocity": ("hmcd", {}, {"attention": False, "velocity_transition": False}),
    "hmcd_ris_cophase": ("hmcd", {"ris_controller": "cophase"}, {}),
    "hmcd_ris_fixed": ("hmcd", {"ris_controller": "fixed"}, {}),
    "hover": ("hover", {}, {}),
    "toward_ris": ("toward_ris", {}, {}),
    "best_scripted": ("best_scripted", {}, {}),
    "random": ("random", {}, {}),
}
# The study ran with eq. 21's penalties at the box's faces and between UAVs, spelled out like the other open
# choices, and with eq. 29's zeta ramped over the whole run and eq. 23's targets unclamped (HMCD's variants, below).
_POLAR = {"horizontal_action": "polar", **PENALTY, **SEPARATION_PENALTY}
_CARTESIAN = {"horizontal_action": "cartesian", **PENALTY, **SEPARATION_PENALTY}
_HMCD_BEFORE_THE_STUDY = {"velocity_transition_fraction": 1.0, "clip_target_q": False}
_NET64, _NET256 = {"policy_kwargs": {"net_arch": [64, 64]}}, {"policy_kwargs": {"net_arch": [256, 256]}}
#: The actors' mean layer at zero (their deterministic action 0 until the first update), hidden [64, 64].
_ZERO_INIT = {"policy_kwargs": {"net_arch": [64, 64], "zero_action_init": True}}
_CRITIC_LOCAL = {"policy_kwargs": {"net_arch": [64, 64], "critic_observation": "local"}}
#: 17c-17e held by the geofence and 17f by the flight controller's separation hold.
_HOLD = {**_CARTESIAN, **GEOFENCE, **SEPARATION_HOLD}
#: zoo_configs/hmcd.yml's learner choices, spelled out.
_HMCD_TODAY = {**_NET64, "velocity_transition_fraction": 0.12, "clip_target_q": True}
#: The residual frame on best_scripted (star_ris_uvaa.residual) over today's default scenario.
_RESIDUAL = {**_HOLD, "residual_base": "best_scripted"}
_RESIDUAL_5MM = {**_RESIDUAL, "residual_offset_m": 0.005}
#: The buffer stores each agent's difference reward (the env's difference_rewards) as its critic's reward.
_DIFFERENCE = {"replay_buffer_kwargs": {"agent_rewards_key": "difference_rewards"}}
#: The learning study (docs/results.md, "learning_ab"): HMCD's open choices changed one at a time, each
#: variant spelling out the action frame, hidden sizes, eq. 29's ramp and eq. 23's clamp so that it does not
#: depend on the defaults.
_LEARNING_AB: dict[str, Variant] = {
    "hmcd_paper": ("hmcd", _POLAR, _NET256),
    "hmcd_no_vt": ("hmcd", _POLAR, {**_NET256, "velocity_transition": False}),
    "hmcd_add": ("hmcd", {**_POLAR, "infeasible_reward": "add"}, _NET256),
    "hmcd_net64": ("hmcd", _POLAR, _NET64),
    "hmcd_rs01_net64": ("hmcd", _POLAR, {**_NET64, "reward_scale": 0.1}),
    "hmcd_cart_net64": ("hmcd", _CARTESIAN, _NET64),
    "hmcd_cart_net256": ("hmcd", _CARTESIAN, _NET256),
    "hmcd_cart_net64_novt": ("hmcd", _CARTESIAN, {**_NET64, "velocity_transition": False}),
    "hmcd_cart_net64_gs2": ("hmcd", _CARTESIAN, {**_NET64, "gradient_steps": 2}),
    "hmcd_cart_rs01_net64": ("hmcd", _CARTESIAN, {**_NET64, "reward_scale": 0.1}),
    "hmcd_cart_net64_vt05": ("hmcd", _CARTESIAN, {**_NET64, "velocity_transition_fraction": 0.5}),
    "hmcd_cart_net64_local": ("hmcd", _CARTESIAN, {**_NET64, "actor_observation": "local"}),
    "hmcd_cart_net64_team": ("hmcd", _CARTESIAN, {**_NET64, "reward_credit": "team"}),
    "hmcd_cart_net64_autoalpha": ("hmcd", _CARTESIAN, {**_NET64, "ent_coef": "auto"}),
    # eq. 21's boundary-avoidance reference point xi at the STAR-RIS-side corner instead of the box centre
    "hmcd_cart_net64_xi_corner": ("hmcd", {**_CARTESIAN, "reference_point_m": (1500.0, 1449.0, 61.0)}, _NET64),
    # the learning_starts warm-up flown by toward_ris (with a little noise) instead of random actions
    "hmcd_cart_net64_warmup": (
        "hmcd",
        _CARTESIAN,
        {**_NET64, "warmup_policy": "toward_ris", "warmup_noise_std": 0.05},
    ),
    # eq. 27's encoder g_m on the UAV's own position and the users instead of the whole state
    "hmcd_cart_net64_critic_local": ("hmcd", _CARTESIAN, _CRITIC_LOCAL),
    # run with --timesteps 20000 (against convergence's hmcd)
    "hmcd_critic_local_20k": ("hmcd", _CARTESIAN, _CRITIC_LOCAL),
    # run with --timesteps 20000 (against convergence's hmcd): eq. 29's zeta at 1 after a tenth of the run
    "hmcd_vt01_20k": ("hmcd", _CARTESIAN, {**_NET64, "velocity_transition_fraction": 0.1}),
    # 17c-17e held by a geofence (the move clipped to the box, no O_m) instead of eq. 21's penalty
    "hmcd_cart_net64_geofence": ("hmcd", {**_CARTESIAN, **GEOFENCE}, _NET64),
    "hmcd_critic_local_geofence": ("hmcd", {**_CARTESIAN, **GEOFENCE}, _CRITIC_LOCAL),
    # 17f held by the flight controller too (a move into another UAV's D_min refused), against the geofence run
    "hmcd_geofence_hold": ("hmcd", _HOLD, _NET64),
    # the same for the other learners (their zoo configs), against uav_count's <algo>_N_M=8 (the default
    # scenario, 6,000 slots)
    "sal_geofence_hold": ("sal", _HOLD, _NET64),
    "masac_geofence_hold": ("masac", _HOLD, _NET64),
    "maddpg_geofence_hold": ("maddpg", _HOLD, _NET64),
    # run with --timesteps 50000 --eval-every 2500 (against convergence's hmcd, the default scenario)
    "hmcd_critic_local_50k": ("hmcd", {**_CARTESIAN, **GEOFENCE}, _CRITIC_LOCAL),
    # run with --timesteps 50000 --eval-every 2500: the hold without eq. 29, against convergence's hmcd (eq. 29's
    # zeta at 1 after 12% of the run)
    "hmcd_hold_no_vt_50k": ("hmcd", _HOLD, {**_NET64, "velocity_transition": False}),
    # run with --timesteps 50000 --eval-every 2500: today's hmcd.yml with eq. 23's targets clamped into the range
    # of returns the sampled rewards allow (clip_target_q), against convergence's hmcd
    "hmcd_hold_clip_targets_50k": (
        "hmcd",
        _HOLD,
        {**_NET64, "velocity_transition_fraction": 0.12, "clip_target_q": True},
    ),
    # run with --timesteps 20000: today's hmcd.yml on the default scenario, and the same with each UAV's phase
    # toward the users relative to the array's in its observation block (observe_phases)
    "hmcd_20k": ("hmcd", _HOLD, _HMCD_TODAY),
    "hmcd_phases_20k": ("hmcd", {**_HOLD, "observe_phases": True}, _HMCD_TODAY),
    # run with --timesteps 20000: the phases and the cubic velocity map (small actions move centimetres), and
    # the cubic map alone
    "hmcd_phases_cubic_20k": ("hmcd", {**_HOLD, "observe_phases": True, "velocity_exponent": 3.0}, _HMCD_TODAY),
    "hmcd_cubic_20k": ("hmcd", {**_HOLD, "velocity_exponent": 3.0}, _HMCD_TODAY),
    # run with --timesteps 20000: the gradient step's products in bfloat16 (update_precision), against hmcd_20k;
    # MASAC's zoo config with and without it
    "hmcd_bf16_20k": ("hmcd", _HOLD, {**_HMCD_TODAY, "update_precision": "bfloat16"}),
    "masac_20k": ("masac", _HOLD, _NET64),
    "masac_bf16_20k": ("masac", _HOLD, {**_NET64, "update_precision": "bfloat16"}),
    # run with --timesteps 20000: one gradient step every second slot (train_freq=2, half the updates and half
    # a slot's cost), against hmcd_20k and masac_20k
    "hmcd_tf2_20k": ("hmcd", _HOLD, {**_HMCD_TODAY, "train_freq": 2}),
    "masac_tf2_20k": ("masac", _HOLD, {**_NET64, "train_freq": 2}),
    # run with --timesteps 20000: each UAV's critic learns its difference reward (eq. 21 with its own share of
    # the sum rate, R - R_-m, as the rate term), alone and with the phases observed, against hmcd_20k
    "hmcd_difference_20k": ("hmcd", {**_HOLD, "difference_rewards": True}, {**_HMCD_TODAY, **_DIFFERENCE}),
    "hmcd_phases_difference_20k": (
        "hmcd",
        {**_HOLD, "observe_phases": True, "difference_rewards": True},
        {**_HMCD_TODAY, **_DIFFERENCE},
    ),
    # the same two changes for MASAC, SAL and MADDPG (their zoo configs), against masac_20k and sal_20k, maddpg_20k
    **{
        f"{algo}_phases_difference_20k": (
            algo,
            {**_HOLD, "observe_phases": True, "difference_rewards": True},
            {**_NET64, **_DIFFERENCE},
        )
        for algo in ("masac", "sal", "maddpg")
    },
    # run with --timesteps 20000: the residual frame (residual_base): every UAV's action a correction of at most
    # residual_offset_m (2 cm; _5mm: 5 mm) a slot to best_scripted's move, and of its excitation, each learner's
    # 20,000-slot configuration (HMCD's without eq. 29: a residual holds no speed to guide), against best_scripted
    # and <algo>_20k. best_scripted's neighbours fly 0.52 m apart, 2 cm over D_min, so two 2 cm residuals toward
    # each other meet the separation hold (the UAV stays put for the slot); 5 mm ones never do
    **{
        f"{algo}_residual{size}_20k": (
            algo,
            frame,
            {**_HMCD_TODAY, "velocity_transition": False} if algo == "hmcd" else _NET64,
        )
        for size, frame in (("", _RESIDUAL), ("_5mm", _RESIDUAL_5MM))
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    # the same 5 mm runs with no excitation residual (residual_excitation=0: best_scripted's excitation rule
    # flown as it is, the learners correct the moves only), against <algo>_residual_5mm_20k
    **{
        f"{algo}_residual_5mm_noexc_20k": (
            algo,
            {**_RESIDUAL_5MM, "residual_excitation": 0.0},
            {**_HMCD_TODAY, "velocity_transition": False} if algo == "hmcd" else _NET64,
        )
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    # the moves-only runs with each UAV's difference reward as its critic's reward and its phases toward the
    # users observed (the pair that lifted every learner in the absolute frame), against <algo>_residual_5mm_noexc_20k
    **{
        f"{algo}_residual_5mm_noexc_credit_20k": (
            algo,
            {**_RESIDUAL_5MM, "residual_excitation": 0.0, "observe_phases": True, "difference_rewards": True},
            {**({**_HMCD_TODAY, "velocity_transition": False} if algo == "hmcd" else _NET64), **_DIFFERENCE},
        )
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    # and the credit pair with the excitation residual (each UAV's difference reward is its share against its
    # silence, what an excitation choice changes), against <algo>_residual_5mm_20k and _noexc_credit
    **{
        f"{algo}_residual_5mm_credit_20k": (
            algo,
            {**_RESIDUAL_5MM, "observe_phases": True, "difference_rewards": True},
            {**({**_HMCD_TODAY, "velocity_transition": False} if algo == "hmcd" else _NET64), **_DIFFERENCE},
        )
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    # the credit pair on the excitation alone (residual_offset_m=0: best_scripted's moves flown as they are, the
    # learners correct each slot's excitation weights only), at the paper's gamma and at gamma = 0: with the moves
    # fixed an excitation choice changes nothing after its slot, so the task is a contextual bandit and gamma = 0
    # makes each critic learn the slot's expected reward (the causal oracle's objective), against
    # <algo>_residual_5mm_credit_20k and best_scripted
    **{
        f"{algo}_residual_exc_credit{suffix}_20k": (
            algo,
            {**_RESIDUAL, "residual_offset_m": 0.0, "observe_phases": True, "difference_rewards": True},
            {
                **({**_HMCD_TODAY, "velocity_transition": False} if algo == "hmcd" else _NET64),
                **_DIFFERENCE,
                **gamma,
            },
        )
        for suffix, gamma in (("", {}), ("_g0", {"gamma": 0.0}))
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    # the same 5 mm runs with the actors' mean layer started at zero (zero_action_init): each learner starts as
    # best_scripted itself, as residual policy learning does, against <algo>_residual_5mm_20k
    **{
        f"{algo}_residual_5mm_zero_20k": (
            algo,
            _RESIDUAL_5MM,
            {**_HMCD_TODAY, "velocity_transition": False, **_ZERO_INIT} if algo == "hmcd" else {**_NET64, **_ZERO_INIT},
        )
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    # and with the actors' first update after 5,000 gradient steps of the critics alone (actor_learning_starts,
    # residual policy learning's burn-in: the learner flies best_scripted until slot 6,000), against the above
    **{
        f"{algo}_residual_5mm_burnin_20k": (
            algo,
            _RESIDUAL_5MM,
            {
                **({**_HMCD_TODAY, "velocity_transition": False} if algo == "hmcd" else _NET64),
                **_ZERO_INIT,
                "actor_learning_starts": 5000,
            },
        )
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    "sal_20k": ("sal", _HOLD, _NET64),
    "maddpg_20k": ("maddpg", _HOLD, _NET64),
    # the strongest scripted reference on today's default scenario, for the variants run on it (the hold)
    "best_scripted": ("best_scripted", _HOLD, {}),
    "hover": ("hover", {**PENALTY, **SEPARATION_PENALTY}, {}),
    "toward_ris": ("toward_ris", {**PENALTY, **SEPARATION_PENALTY}, {}),
    "random": ("random", {**PENALTY, **SEPARATION_PENALTY}, {}),
}
#: HMCD's and MASAC's variants update after every slot (Algorithm 2's rate, ``train_freq=1``), spelled out: the
#: study compares its variants at one rate, whatever rate the zoo files ship.
_EVERY_SLOT = {"train_freq": 1}


def _study_params(algo: str, params: dict[str, Any]) -> dict[str, Any]:
    """A learning-study variant's hyperparameter overrides with what the study holds fixed spelled out."""
    if algo == "hmcd":
        return {**_EVERY_SLOT, **_HMCD_BEFORE_THE_STUDY, **params}
    if algo == "masac":
        return {**_EVERY_SLOT, **params}
    return params


LEARNING_AB: dict[str, Variant] = {
    label: (algo, scenario, _study_params(algo, params)) for label, (algo, scenario, params) in _LEARNING_AB.items()
}
#: The learning study's best variant on the held-out seeds (docs/learning.md): each UAV's own share of the
#: rate (the env's difference_rewards, read by the buffer) with its phases observed, against HMCD as shipped
#: (both at one update a slot) and the references.
CREDIT: dict[str, Variant] = {
    "hmcd": ("hmcd", {}, _EVERY_SLOT),  # HMCD as shipped, at the credit variant's update rate
    "hmcd_phases_difference_20k": LEARNING_AB["hmcd_phases_difference_20k"],
    **{name: ABLATION[name] for name in ("hover", "toward_ris", "best_scripted", "random")},
}


def _residual_learners(frame: str) -> dict[str, Variant]:
    """The four learners' ``<algo>_residual_5mm<frame>_20k`` variants of the learning study, then the references."""
    return {
        **{
            f"{algo}_residual_5mm{frame}_20k": LEARNING_AB[f"{algo}_residual_5mm{frame}_20k"]
            for algo in ("hmcd", "masac", "sal", "maddpg")
        },
        **{name: ABLATION[name] for name in ("hover", "toward_ris", "best_scripted", "random")},
    }


#: The four learners in the residual frame on best_scripted (5 mm residuals; docs/learning.md) on the held-out
#: seeds, against the references.
RESIDUAL = _residual_learners("")
#: The same with no excitation residual (``residual_excitation=0``): the learners correct best_scripted's moves only.
RESIDUAL_MOVES = _residual_learners("_noexc")
#: The moves-only residual learners with each UAV's difference reward and its phases observed (the credit pair).
RESIDUAL_CREDIT = _residual_learners("_noexc_credit")
#: The same learners with the excitation residual as well (the credit pair in the whole residual frame).
RESIDUAL_CREDIT_EXCITATION = _residual_learners("_credit")
#: The four learners on the excitation alone (``residual_offset_m=0``: best_scripted's moves flown as they are)
#: with the credit pair and gamma = 0, a contextual bandit whose critics learn each slot's expected reward (the
#: causal oracle's objective), against the references: the held-out set of ``<algo>_residual_exc_credit_g0_20k``.
RESIDUAL_EXCITATION: dict[str, Variant] = {
    **{
        f"{algo}_residual_exc_credit_g0_20k": LEARNING_AB[f"{algo}_residual_exc_credit_g0_20k"]
        for algo in ("hmcd", "masac", "sal", "maddpg")
    },
    **{name: ABLATION[name] for name in ("hover", "toward_ris", "best_scripted", "random")},
}
#: HMCD and MASAC with their zoo configurations at one gradient step a slot and at one every second slot
#: (``train_freq`` spelled out on both sides, so that the set does not follow the shipped value), on the default
#: scenario, against the references: the held-out check of the update rate (docs/performance.md).
UPDATE_RATE: dict[str, Variant] = {
    **{f"{algo}_tf{every}": (algo, {}, {"train_freq": every}) for algo in ("hmcd", "masac") for every in (1, 2)},
    **{name: ABLATION[name] for name in ("hover", "toward_ris", "best_scripted", "random")},
}
