# TD3 for QuadHover-v0 in rl-baselines3-zoo format (measured result below and in docs/ecosystem.md).
#
#   OMP_NUM_THREADS=1 python -m agents.zoo train --algo td3 --env QuadHover-v0 \
#       -conf agents/hyperparams/td3.yml --log-folder logs --eval-freq -1 --save-freq 10000 --seed 0
#   python -m agents.zoo score --algo td3 -f logs --scenario hover --episodes 5   # QuadHover's scorecard
#   (python -m rl_zoo3.train ... --gym-packages quadhover_env works the same; agents.zoo also runs
#   record_video, which has no --gym-packages)
#
# ppo.yml cannot be reused: SAC/TD3 crash on its n_epochs (tests/test_rl_zoo.py checks every key here
# against TD3's signature). On rl-zoo's defaults (1 env, 256x256 nets, one gradient step per env step)
# TD3 and SAC ran 15-20 env-steps/s on this shared 2-core machine: 100 k steps would take ~1.5 h.
# Here: 4 envs, 2 gradient steps per 4 env steps (0.5 per sample), 64x64 nets, lr 1e-3.
# One setting, one seed (0), `hover`, 100 k steps, no tuning sweep (no time on the shared CPU):
#   wall 54 min with ~7 other helpers' jobs (load average 15-23 on 2 cores; the process got ~4.3 CPU-min),
#   47,500 gradient steps.
#   training episodes (with the exploration noise): mean length of the last 20 1685 of 2000 steps,
#                    return 779 (16 full-length episodes in all); the first 10 k steps crash within ~1 s.
#   deterministic policy, `score` on hover/gust, 5 episodes (hover is deterministic):
#                    takes off and flies, tilt RMS 0.04 rad, but sinks back and hits the ground at
#                    11.1 s (5/5 crashed, IAE 1.69 m s over those 11 s); the untrained net never
#                    leaves the ground (0 crashes, IAE 20.0 m s = 1 m x 20 s); the fuzzy controller:
#                    0 crashes, IAE 1.17 m s, settles in 7.7 s. So TD3 learns, but 100 k steps is not
#                    enough to hold the hover: give it more (n_timesteps) if you have the CPU.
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
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"
