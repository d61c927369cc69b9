# Random baseline (uniform joint UAV actions; the ATSO STAR-RIS agent still acts in the env), rl-zoo format.
# Nothing is learned: "training" only steps the env so that rl_zoo3 saves a model for enjoy/evaluation.
#   python -m sb3_hmcd.train --algo random --conf-file zoo_configs/random.yml -n 1000 --eval-freq -1
StarRisUvaa-v0: &defaults
  n_timesteps: 1000            # choice: 10 episodes of 100 slots, enough for the logged metrics
  policy: MlpPolicy            # sb3_hmcd RandomPolicy
  buffer_size: 1               # choice: the (unused) replay buffer needs one slot only
  callback:
    - sb3_hmcd.callbacks.DomainMetricsCallback   # rollout/rate_mbps, energy_kj, qos_rate, ... per episode
    - sb3_hmcd.callbacks.OptionalWandbCallback   # wandb's WandbCallback when --track is on, else nothing

# The paper as written: `python -m sb3_hmcd.train --algo random --env StarRisUvaaPaper-v0`. That env id sets
# eq. 19's polar actions and eq. 21's penalties (star_ris_uvaa.presets.PAPER_SCENARIO); this section sets the
# learner's text values over the defaults above (docs/modelling.md, "The paper as written").
StarRisUvaaPaper-v0:
  <<: *defaults                # the section above, with the paper's values below
