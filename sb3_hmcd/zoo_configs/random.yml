# Random baseline (uniform joint UAV actions; the ATSO STAR-RIS agent still acts in the env), rl-zoo format.
# Nothing is learned: "training" only steps the env so that rl_zoo3 saves a model for enjoy/evaluation.
#   python -m sb3_hmcd.train --algo random --conf-file sb3_hmcd/zoo_configs/random.yml -n 1000 --eval-freq -1
StarRisUvaa-v0:
  n_timesteps: 1000            # choice: 10 episodes of 100 slots, enough for the logged metrics
  policy: MlpPolicy            # sb3_hmcd RandomPolicy
  buffer_size: 1               # choice: the (unused) replay buffer needs one slot only
  callback:
    - sb3_hmcd.callbacks.DomainMetricsCallback   # rollout/rate_mbps, energy_kj, qos_rate, ... per episode
    - sb3_hmcd.callbacks.OptionalWandbCallback   # wandb's WandbCallback when --track is on, else nothing
