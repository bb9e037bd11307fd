# Profile "cpu" (the default, copied to params.yaml): sized for a 2-core laptop CPU, the
# whole DAG in about 70 minutes (67 measured); shows the paper's trends, not its numbers.
fetch:
  dataset: fld_mit_humanoid     # or "synthetic": 13 small generated motions, no download
  upstream_ref: main            # git ref of mit-biomimetics/fld; files are SHA-256 pinned
  timeout_s: 60
  synthetic:
    trajectories: 2
    steps: 120
    seed: 0

fetch_mocap:                    # the DeepMimic humanoid3d clips (bmi/retarget/fetch.py)
  mocap: deepmimic              # or "none": no clips, no retargeted motions
  upstream_ref: master          # git ref of xbpeng/DeepMimic; files are SHA-256 pinned
  timeout_s: 60

retarget:                       # human MoCap onto the robot (bmi/retarget/, docs/retargeting.md)
  clips: [run, jog, jump, kick, spinkick, backflip, cartwheel]
  motion_prefix: mocap_         # mocap_run, ... in every later stage (beside the dataset's run)
  trajectories: 10              # the dataset's shape: 10 x 240 frames at 50 Hz
  steps: 240
  dt: 0.02
  close_s: 0.3                  # kick (Loop "none") returns to its first pose over 0.3 s
  warmup_s: 1.0                 # solved and dropped: the solver starts from the default pose
  torso_blend: 0.0              # base orientation: the pelvis (0) .. the chest (1); 0.5 and 1
                                # put kick and jump further from FLD (docs/retargeting.md)
  stance:                       # contact clean-up (bmi/retarget/contacts.py)
    height: 0.03                # human sole below 3 cm ...
    speed: 1.0                  # ... moving slower than 1 m/s = standing
    release: 1.0                # > 1: standing goes on while below release x both (hysteresis;
                                # 1.5 measured no better on 14 clips: docs/retargeting.md)
    min_frames: 3
    blend_frames: 2
  ik:                           # mink, costs per m and per rad (bmi/retarget/solver.py)
    iterations: 10
    damping: 1.0e-3
    posture_cost: 0.005         # weak: only the redundancy (the legs' twist) follows it
    shoulder_posture_cost: 0.05 # keeps the arms in their branch (bmi/retarget/solver.py)
    base_position_cost: 1.0
    base_orientation_cost: 0.3
    foot_position_cost: 10.0    # feet first: held feet must not slide
    foot_orientation_cost: 0.3  # the robot's ankle only pitches: a stiff cost twists the legs
    knee_cost: 1.0
    elbow_cost: 0.5
    hand_cost: 0.5
    joint_ranges:               # human-like: elbows only flex, hips turn and spread as
      elbow: [-3.0, 0.0]        # far as FLD's motions do and a bit more (the robot's +-3 rad
      hip_yaw: [-1.5, 1.5]      # let the IK twist a leg through itself: docs/retargeting.md)
      hip_abad: [-0.6, 1.6]
  validate:                     # clip -> FLD's motion made from it by hand
    run: run
    jog: jog
    jump: jump
    kick: kick
    spinkick: spinkick
  extra_clips: []               # your own clips (docs/own_motions.md): - {name: hop, file:
                                # data/raw/clips/humanoid3d_hop.txt, character:
                                # data/raw/clips/character_humanoid3d.txt}

prepare:
  motions: [run, jog, step_fast, jump, spinkick, back, side_left, jog_slow, side_right,
            crossover, kick, stride, step]
  extra_sources: []             # your own motion files (docs/own_motions.md): - {name: my_walk,
                                # path: data/raw/extra/x.pt, use: train}  (or use: unseen)
  retargeted: unseen            # the retarget stage's motions: unseen (evaluated only, never
                                # trained on), train (trained on beside these) or none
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
    target_frame: 25            # the window frame that is the reference state: 50 is the last
                                # (the paper's), the edge of the convolutions' context; 25,
                                # the middle, is reconstructed best (bmi/latent/model.py)
  horizon: 50                   # N, multi-step prediction length (the paper's): references
                                # replay the latent dynamics for 20 s, and N = 10 held them
                                # for 0.2 s only (their kick faded to 0.58x the data's by 20 s)
  horizon_samples: 11           # windows per group in each loss: 0 and 10 of 1 .. N at random,
                                # an unbiased estimate of the N + 1 window sum at N = 10's cost
  decay: 1.0                    # alpha
  learning_rate: 1.0e-3         # paper: 1e-4 over ~100k updates; this schedule makes 360
  weight_decay: 5.0e-4
  iterations: 90
  epochs: 1
  minibatches: 4
  samples_per_iteration: 1024   # groups drawn per iteration (0 = all)
  eval_stride: 40               # errors measured on every 40th group of every trajectory
  fidelity:                     # decoded references measured after training (bmi/latent/fidelity.py);
    episodes_per_motion: 8        # evaluate's episodes and length: the same references
    episode_length_s: 20.0
  variants:
    fld: {beta: 0.0}
    scae: {beta: 1.0}

build_buffer:
  stride: 1
  batch_size: 1024
  phase_figure_motions: [run, jog, step_fast, jump]

env:
  num_envs: 256
  backend: cpu                  # simulator: cpu (MuJoCo's threaded rollout) or warp (MuJoCo Warp)
  nthread: 0                    # physics threads of the cpu backend; 0 = one per core
  warp:                         # the warp backend (pip install '.[gpu]'); unused by cpu
    device: cuda                # Warp device: cuda, cuda:N; cpu only for tests (slow)
    nconmax: 32                 # contacts per robot (feet, torso, limbs on the floor)
    njmax: 256                  # constraint rows per robot: a fall peaked at 66 on the cpu
    cuda_graph: true            # replay the decimation loop as one captured CUDA graph
  decimation: 4                 # physics steps (dt 0.005 s) per policy step: 50 Hz
  episode_length_s: 20.0
  action_offset: default        # PD target offset: the default pose (the paper's) or
                                # reference: the current target's joints (residual)
  action_scale: 0.5             # PD target = offset + action_scale * action (legged_gym)
  action_clip: 100.0            # actions are clipped to +-this (legged_gym's clip_actions)
  only_positive_rewards: true   # total reward clipped at 0 per step (legged_gym, FLD)
  observation:                  # paper appendix, observation table; noise in scaled units
    lin_vel_scale: 2.0
    ang_vel_scale: 0.25
    joint_vel_scale: 0.05
    lin_vel_noise: 0.2
    ang_vel_noise: 0.05
    gravity_noise: 0.05
    joint_pos_noise: 0.01
    joint_vel_noise: 0.075        # the paper's table prints 0.75, but FLD's and BMI's code apply
                                  # legged_gym's 1.5 x 0.05 = 0.075, and the table's other four
                                  # levels equal that code's; 0.75 (+-15 rad/s) drowns the signal
    clip: 100.0
    reference_frames: []        # decoded reference frames in the actor's observation,
                                # after the target frame (0 = the target); []: the paper's
  domain_rand:                  # FLD's MIT Humanoid settings
    observation_noise: true
    added_base_mass: [-1.0, 1.0]  # kg, uniform, drawn once per robot
    push_interval_s: 15.0       # every robot's base gets a random xy velocity this often
    max_push_vel: 0.5           # m/s
  termination:
    base_contact: true          # the torso touches anything
    min_base_height: 0.3        # m
    max_tilt: 1.0               # rad between the base z axis and the vertical
    tracking:                   # the robot stopped following its reference (mjlab, ASAP)
      enabled: true
      gravity_z_error: 0.8      # |g_z - g_z ref| above this ends an episode (mjlab's)
      heading_error: 0.0        # rad: |heading - heading ref| above this ends an episode; 0: never
      height_error:             # m: |z - z ref| above this ends an episode (mjlab's tracking
        base: 0.25              # task: 0.25 for anchor, feet and hands, from the start)
        feet: 0.25
        hands: 0.25
      curriculum:               # every threshold starts looser and tightens to height_error
        enabled: false          # off: height_error from the start (the screen's choice,
                                # docs/results.md; from 0.5 m the robot stood through kicks)
        start: 0.5              # m, every body, while the mean episode length is below ...
        length_from: 0.3        # ... 30 % of its maximum; tightening ends at ...
        length_to: 0.8          # ... 80 %
        length_ema: 0.01        # weight of each finished episode in that mean
  sampling:                     # which references new episodes get (bmi/env/sampling.py)
    mode: adaptive              # failure-driven (motion, phase bin); uniform: the paper's
    phase_bins: 4
    failure_ema: 0.05           # weight of each finished episode in its cell's failure rate
    uniform_floor: 0.1          # share of draws spread evenly over the cells (mjlab's)
    motion_weights:             # motion -> multiplier of its share of the draws (the
      kick: 3.0                 # screen's dyn3: survived 0.66 against 0.59 without them)
      jump: 3.0
      spinkick: 3.0
    failure_horizon_s: 0.0      # 0: an early end is a failure (1); > 0: 1 - time alive / this
  adaptive_tolerance:           # PBHC's adaptive tracking tolerances (off: the rewards' fixed ones)
    enabled: false
    ema: 0.001                  # per step
  critic_target: false          # the decoded target state in the critic's observation
  rewards:                      # paper appendix: weights per second; tracking terms are
                                # exp(-|error|^2 / tolerance), the paper's sigma = 1 / tolerance
                                # (it multiplies the squared error: sigma 0.2 = tolerance 5.0)
    track_lin_vel: {weight: 1.0, params: {tolerance: 5.0}}
    track_ang_vel: {weight: 1.0, params: {tolerance: 5.0}}
    track_gravity: {weight: 1.0, params: {tolerance: 1.0}}
    track_joint_pos_leg: {weight: 1.0, params: {tolerance: 1.0}}
    track_joint_pos_arm: {weight: 1.0, params: {tolerance: 1.0}}
    action_rate: {weight: -0.01, params: {}}
    joint_acc: {weight: -2.5e-7, params: {}}
    torque: {weight: -1.0e-5, params: {}}

pretrain:                       # PPO (rsl-rl-lib 5.5.1), paper appendix values
  seed: 0
  device: cpu
  nproc_per_node: 1             # processes (GPUs) training together with torchrun; G > 1:
                                # each simulates num_envs / G robots (bmi.rl.distributed)
  iterations: 700               # 256 x 24 x 700 = 4.3M environment steps per policy
  num_steps_per_env: 24
  checkpoint_interval: 25       # iterations between resumable checkpoints
  policy:
    actor_hidden_dims: [128, 128, 128]
    critic_hidden_dims: [128, 128, 128]
    activation: elu
    init_noise_std: 1.0
    noise: learned              # the action std: learned by PPO from init_noise_std (rsl-rl's),
                                # fixed at it, or linear: from it to final_noise_std over
    final_noise_std: 0.5        # noise_iterations PPO iterations, then held (linear only)
    noise_iterations: 700
    obs_normalization: true
  ppo:
    learning_rate: 1.0e-3
    schedule: adaptive
    desired_kl: 0.02               # paper 0.01; 0.02 measured better at 256 robots (docs/results.md)
    min_learning_rate: 1.0e-5      # the adaptive schedules' bounds (rsl-rl's fixed ones)
    max_learning_rate: 1.0e-2
    num_learning_epochs: 5
    num_mini_batches: 4
    gamma: 0.99
    lam: 0.95
    clip_param: 0.2
    entropy_coef: 0.01
    value_loss_coef: 1.0
    max_grad_norm: 1.0
    use_clipped_value_loss: true

finetune:                       # BMI, Algorithm 1 (paper appendix, BMI table)
  seed: 0
  iterations: 50                # K outer iterations (official: 50, the paper's BMI table)
  ppo_iterations: 1             # M1 PPO iterations per outer iteration, filling D
  decoder_epochs: 1             # M2 = decoder_epochs x decoder_minibatches decoder updates
  decoder_minibatches: 2
  decoder_learning_rate: 1.0e-5
  decoder_weight_decay: 5.0e-4  # official: Adam weight_decay 5e-4 (boi_humanoid_config.py)
  decoder_batch_norm: train     # official: decoder.train() during its update, eval() after
  decoder_state_weights: {}     # group (lin_vel, ang_vel, gravity, leg_joints, arm_joints) ->
                                # its weight in the decoder's loss; none named: the official 1s
  reset_learning_rate: true     # official: PPO restarts at its config's 1e-3
  beta: 200.0
  decoder_stop_loss: 5.0        # the decoder freezes for good once its robot-state loss (the
                                # first term of eq. 5, de-normalised units) falls below this:
                                # BMI's official runner, on the same scale; 0 = never
  drift_interval: 10            # outer iterations between decoded kick/jump measurements
  drift_episodes: 8             # references per motion in them (each env.episode_length_s)
  runs:                         # finetune@<run>
    bmi: {update_decoder: true}  # Algorithm 1
    control: {update_decoder: false}  # same PPO budget, references fixed

evaluate:                       # every motion, deterministic policy (bmi/motion/metrics.py)
  seed: 0
  episodes_per_motion: 8
  episode_length_s: 20.0
  added_base_mass: 5.0          # kg on the base: the robustness variant
  observation_noise: false
  kick_height: 0.10             # m: kicking foot's sole above this = kicking (steps stay below)
  jump_height: 0.05             # m: both soles above this = airborne (step: 0 %, jump: 32 %)
  saturation: 0.99              # |torque| >= this fraction of the limit = saturated
  video: false                  # a GIF per motion per policy (needs EGL or OSMesa)
  beside_motions: [kick]        # their first episode beside its reference: video/<m>_beside.*
  beside_seconds: 4.0           # s of it drawn (the README's strip; skipped without GL)
