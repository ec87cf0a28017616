# SAC for QuadHover-v0 in rl-baselines3-zoo format (measured result below and in docs/ecosystem.md).
#
#   OMP_NUM_THREADS=1 python -m agents.zoo train --algo sac --env QuadHover-v0 \
#       -conf agents/hyperparams/sac.yml --log-folder logs --eval-freq -1 --save-freq 10000 --seed 0
#   python -m agents.zoo score --algo sac -f logs --scenario hover --episodes 5   # QuadHover's scorecard
#   (python -m rl_zoo3.train ... --gym-packages quadhover_env works the same; agents.zoo also runs
#   record_video, which has no --gym-packages)
#
# ppo.yml cannot be reused: SAC crashes on its n_epochs (tests/test_rl_zoo.py checks every key here
# against SAC's signature). On rl-zoo's defaults (1 env, 256x256 nets, one gradient step per env step)
# SAC ran 15-20 env-steps/s on this shared 2-core machine: 100 k steps would take ~1.5 h.
# Here: 4 envs, 2 gradient steps per 4 env steps (0.5 per sample), 64x64 nets, lr 1e-3, tau 0.01,
# entropy coefficient auto (it fell to ~0.01). Observations normalised, rewards not (they are in (0, 1]).
# One setting, one seed (0), `hover`, 100 k steps, no tuning sweep (no time on the shared CPU):
#   wall 65 min with ~7 other helpers' jobs (load average 7-23 on 2 cores; the process got ~7.5
#   CPU-min), 47,500 gradient steps.
#   training episodes (stochastic policy): mean length of the last 20 1749 of 2000 steps, return 798
#                    (16 full-length episodes in all); the first 20 k steps crash within ~1 s.
#   deterministic policy, `score`, 5 episodes (deterministic here):
#                    hover: 0/5 crashed, return 1319 (of 2000), IAE 3.69 m s, rise 0.53 s, overshoot
#                    20 %, then holds 0.18 m off the target (never within the 2 % settling band);
#                    gust: 0/5 crashed, IAE 5.52 m s, gust peak deviation 0.19 m.
#                    Untrained net: never leaves the ground (0 crashes, IAE 20.0 / 30.0 m s, return 244).
#                    Fuzzy controller: 0 crashes, IAE 1.17 / 2.32 m s, return 1882, settles in 7.7 s.
#                    So SAC learns to take off and hover without crashing in 100 k steps, but not yet
#                    on the set point: more steps (n_timesteps) would be the next thing to try.
QuadHover-v0:
  n_envs: 4
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 2
  policy_kwargs: "dict(net_arch=[64, 64])"
