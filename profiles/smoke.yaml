# Profile "smoke": the whole DAG in minutes on small synthetic motions, for the tests.
#
# Only what differs from the default (bmi/default_params.yaml); `bmi profile apply smoke`
# writes the whole params.yaml.
fetch:
  dataset: synthetic            # 13 small generated motions, no download

fetch_mocap:
  mocap: none                   # no clips: the smoke DAG runs on synthetic motions only

retarget:
  clips: []
  validate: {}                  # clip -> FLD's motion made from it by hand
  trajectories: 1               # a clip of your own (extra_clips) retargets in seconds
  steps: 120

train_latent:
  model:
    encoder_channels: [16, 16]
    decoder_channels: [16, 16]
  horizon: 4                    # N, multi-step prediction length: short, for speed
  horizon_samples: 0            # windows per group in each loss (0 = all N + 1)
  learning_rate: 1.0e-4
  iterations: 2
  minibatches: 2
  samples_per_iteration: 64     # groups drawn per iteration (0 = all)
  eval_stride: 10               # errors measured on every 10th group of every trajectory
  fidelity:
    episodes_per_motion: 2      # evaluate's episodes and length: the same references
    episode_length_s: 0.4

build_buffer:
  stride: 2
  batch_size: 256

env:
  num_envs: 8
  episode_length_s: 0.4         # 20 policy steps: episodes end within a smoke run
  sampling:
    mode: uniform               # the paper's; adaptive: failure-driven (motion, phase bin)

pretrain:
  iterations: 3                 # 8 x 8 x 3 = 192 environment steps per policy
  num_steps_per_env: 8
  checkpoint_interval: 2        # iterations between resumable checkpoints
  policy:
    actor_hidden_dims: [32, 32]
    critic_hidden_dims: [32, 32]
  ppo:
    desired_kl: 0.01            # the paper's

finetune:
  iterations: 2                 # K outer iterations (official: 50, the paper's BMI table)
  drift_episodes: 2             # references per motion in them (each env.episode_length_s)

evaluate:
  episodes_per_motion: 2
  episode_length_s: 0.4
  beside_seconds: 0.2            # 10 steps, 5 frames drawn
