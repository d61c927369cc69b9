# HMCD (attention critic + adaptive velocity transition, ATSO STAR-RIS agent in the env) on the
# STAR-RIS-assisted UVAA scenario, in rl-zoo format. Keys are the env id; every value names its source:
#   paper = Sec. VI-A of Liang et al., "STAR-RIS-assisted Collaborative Beamforming for Low-altitude
#   Wireless Networks"; REF = docs/modelling.md; choice = not in the
#   paper, chosen here (documented in docs/training.md).
#
# Full run (the paper's budget, 3000 episodes of 100 slots):
#   python -m sb3_hmcd.train --algo hmcd --conf-file zoo_configs/hmcd.yml -P
# Short CPU smoke variant (small scenario, a few hundred steps), the same file with overrides:
#   python -m sb3_hmcd.train --algo hmcd --conf-file zoo_configs/hmcd.yml -n 400 --eval-freq 200 \
#     --env-kwargs n_uavs:2 ris_rows:2 ris_cols:3 horizon:20 -params learning_starts:100 batch_size:64
StarRisUvaa-v0: &defaults
  n_timesteps: 300000          # paper: N_E = 3000 episodes x 100 slots (REF sec. 1: 1 s slots, horizon 100)
  policy: MlpPolicy            # sb3_hmcd policy alias (per-UAV actors, attention critic)
  learning_rate: !!float 7e-4  # paper: "learning rate 0.0007"
  gamma: 0.90                  # paper: discount factor gamma = 0.90 (Fig. 2b)
  tau: 0.005                   # paper: target network update coefficient tau = 0.005 (eq. 26)
  batch_size: 256              # paper: batch size N_B = 256
  ent_coef: 0.01               # paper: temperature parameter alpha = 0.01 (fixed, eq. 22)
  buffer_size: 300000          # choice: holds every transition of the 3000-episode run
  learning_starts: 1000        # choice: 10 episodes of random actions before the first update
  train_freq: 2                # choice: one update every second slot, half a slot's cost (Algorithm 2 updates
                               # every slot; learning level with it on held-out seeds, docs/performance.md)
  gradient_steps: 1            # paper Algorithm 2: N_U gradient step(s) per update; N_U is not given, 1 here
  policy_kwargs: "dict(net_arch=[64, 64])"  # choice: hidden sizes not in the paper (docs/learning.md)
  velocity_transition_fraction: 0.12  # choice: eq. 29's zeta reaches 1 after 12% of the run, not all of it
                               # (docs/learning.md, "Bounded targets" and eq. 29)
  clip_target_q: true          # choice: eq. 23's targets clamped into the range of returns the sampled rewards
                               # allow (docs/learning.md, "Bounded targets")
  callback:
    - sb3_hmcd.callbacks.DomainMetricsCallback   # rollout/rate_mbps, energy_kj, qos_rate, ... per episode
    - sb3_hmcd.callbacks.OptionalWandbCallback   # wandb's WandbCallback when --track is on, else nothing

# The paper as written: `python -m sb3_hmcd.train --algo hmcd --env StarRisUvaaPaper-v0`. That env id sets
# eq. 19's polar actions and eq. 21's penalties (star_ris_uvaa.presets.PAPER_SCENARIO); this section sets the
# learner's text values over the defaults above (docs/modelling.md, "The paper as written").
StarRisUvaaPaper-v0:
  <<: *defaults                # the section above, with the paper's values below
  train_freq: 1                # paper Algorithm 2: updates after every slot
  policy_kwargs: "dict(net_arch=[64, 64], n_critics=1)"  # paper: one critic per agent (eqs. 23-24)
  velocity_transition_fraction: 1.0  # paper: eq. 29's zeta = n / N_E ramps over the whole run
  clip_target_q: false         # paper: eq. 23's targets as written, unclamped
