# Profile "paper": the paper's appendix tables verbatim (SCAE training table). Needs a GPU.
#
# Only what differs from the default (bmi/default_params.yaml); `bmi profile apply paper`
# writes the whole params.yaml.
train_latent:
  device: cuda
  model:
    target_frame: 50            # the window frame that is the reference state: the last (the
                                # paper's); the cpu profile takes the middle (bmi/latent/model.py)
  horizon_samples: 0            # windows per group in each loss (0 = all N + 1)
  learning_rate: 1.0e-4         # the paper's, over ~100k updates
  iterations: 5000
  epochs: 5
  samples_per_iteration: 0      # all groups, every iteration
  eval_stride: 1                # errors measured on every group
  fidelity:
    episodes_per_motion: 32     # evaluate's episodes and length: the same references

env:
  num_envs: 4096
  backend: warp                 # MuJoCo Warp on the GPU (bmi.sim.mujoco_warp); cpu: MuJoCo's rollout
  termination:
    tracking:
      enabled: false            # the paper ends episodes on falls only
  sampling:
    mode: uniform               # the paper's; adaptive: failure-driven (motion, phase bin)
    motion_weights: {}          # every motion drawn alike (the paper's)

pretrain:
  device: cuda
  iterations: 3000              # 4096 x 24 x 3000 = 295M environment steps per policy
  checkpoint_interval: 50       # iterations between resumable checkpoints
  ppo:
    desired_kl: 0.01            # the paper's

evaluate:
  episodes_per_motion: 32
