# Profile "cpu" (the default, copied to params.yaml): sized for a 2-core laptop CPU.
# fetch -> build_buffer in well under 15 minutes; shows the paper's trends, not its numbers.
fetch:
  dataset: fld_mit_humanoid     # or "synthetic": 13 small generated motions, no download
  upstream_ref: main            # git ref of mit-biomimetics/fld; files are SHA-256 pinned
  timeout_s: 60
  synthetic:
    trajectories: 2
    steps: 120
    seed: 0

prepare:
  motions: [run, jog, step_fast, jump, spinkick, back, side_left, jog_slow, side_right,
            crossover, kick, stride, step]
  extra_sources: []             # your own motions: - {name: my_walk, path: data/raw/extra/x.pt}
  dt: 0.02                      # frame time of the motion files (s)
  min_base_height: 0.2          # plausibility checks (m)
  max_base_height: 1.5
  quat_norm_tol: 0.001          # | |q| - 1 | allowed for quaternions and gravity vectors
  std_eps: 1.0e-6               # added to the normalisation std (FLD)

train_latent:
  seed: 0
  device: cpu
  model:
    window: 51                  # H
    latent_channels: 8          # c
    encoder_channels: [64, 64]
    decoder_channels: [64, 64]
  horizon: 10                   # N, multi-step prediction length (paper: 50)
  decay: 1.0                    # alpha
  learning_rate: 1.0e-4
  weight_decay: 5.0e-4
  iterations: 60
  epochs: 1
  minibatches: 4
  samples_per_iteration: 1024   # groups drawn per iteration (0 = all)
  eval_stride: 40               # errors measured on every 40th group of every trajectory
  variants:
    fld: {beta: 0.0}
    scae: {beta: 1.0}

build_buffer:
  stride: 1
  batch_size: 1024
  phase_figure_motions: [run, jog, step_fast, jump]
