# The BMI pipeline. Paths live here only; each stage script takes them as arguments.
# Each stage depends on exactly the params keys and the project files it uses: every file
# its script imports, directly or transitively (tests/pipeline/test_deps.py checks this).
stages:
  fetch:
    cmd: python -m pipeline.fetch --out data/raw/fld_mit_humanoid
    deps:
      - pipeline/fetch.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/fetch.py
      - bmi/data/synthetic.py
      - bmi/errors.py
      - bmi/io.py
      - bmi/motion/__init__.py
      - bmi/motion/names.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/stage.py
    params:
      - fetch
    outs:
      - data/raw/fld_mit_humanoid

  fetch_mocap:
    cmd: python -m pipeline.fetch_mocap --out data/raw/mocap
    deps:
      - pipeline/fetch_mocap.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/fetch.py
      - bmi/errors.py
      - bmi/io.py
      - bmi/motion/__init__.py
      - bmi/motion/names.py
      - bmi/retarget/__init__.py
      - bmi/retarget/fetch.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/stage.py
    params:
      - fetch_mocap
    outs:
      - data/raw/mocap

  retarget:
    cmd: >-
      python -m pipeline.retarget --mocap data/raw/mocap --dataset data/raw/fld_mit_humanoid
      --out artifacts/retarget
    deps:
      - pipeline/retarget.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/fetch.py
      - bmi/data/format.py
      - bmi/errors.py
      - bmi/io.py
      - bmi/motion/__init__.py
      - bmi/motion/layout.py
      - bmi/motion/metrics.py
      - bmi/motion/names.py
      - bmi/motion/rotations.py
      - bmi/motion/state.py
      - bmi/retarget/__init__.py
      - bmi/retarget/character.py
      - bmi/retarget/clip.py
      - bmi/retarget/contacts.py
      - bmi/retarget/fetch.py
      - bmi/retarget/motion_data.py
      - bmi/retarget/plots.py
      - bmi/retarget/retarget.py
      - bmi/retarget/run.py
      - bmi/retarget/scaling.py
      - bmi/retarget/solver.py
      - bmi/retarget/validation.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/robot/kinematics.py
      - bmi/robot/mit_humanoid.xml
      - bmi/stage.py
      - data/raw/mocap
      - data/raw/clips
      - data/raw/fld_mit_humanoid
    params:
      - retarget
      - evaluate.kick_height
      - evaluate.jump_height
    outs:
      - artifacts/retarget

  prepare:
    cmd: >-
      python -m pipeline.prepare --dataset data/raw/fld_mit_humanoid
      --retargeted artifacts/retarget --out artifacts/prepare/train
      --unseen-out artifacts/prepare/unseen
    deps:
      - pipeline/prepare.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/fetch.py
      - bmi/data/format.py
      - bmi/data/motion_file.py
      - bmi/data/prepare.py
      - bmi/data/prepared_dataset.py
      - bmi/errors.py
      - bmi/io.py
      - bmi/motion/__init__.py
      - bmi/motion/names.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/stage.py
      - data/raw/fld_mit_humanoid
      - data/raw/extra
      - artifacts/retarget
    params:
      - prepare
    outs:
      - artifacts/prepare/train
      - artifacts/prepare/unseen

  train_latent:
    matrix:
      variant: [fld, scae]
    cmd: >-
      python -m pipeline.train_latent --variant ${item.variant}
      --prepared artifacts/prepare/train --out artifacts/train_latent/${item.variant}
    deps:
      - pipeline/train_latent.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/format.py
      - bmi/data/prepared_dataset.py
      - bmi/errors.py
      - bmi/eval/__init__.py
      - bmi/eval/dataset_metrics.py
      - bmi/io.py
      - bmi/latent/__init__.py
      - bmi/latent/buffer.py
      - bmi/latent/checkpoint.py
      - bmi/latent/dft_conv.py
      - bmi/latent/fidelity.py
      - bmi/latent/losses.py
      - bmi/latent/model.py
      - bmi/latent/sequence.py
      - bmi/latent/trainer.py
      - bmi/latent/windows.py
      - bmi/motion/__init__.py
      - bmi/motion/layout.py
      - bmi/motion/metrics.py
      - bmi/motion/names.py
      - bmi/motion/replay.py
      - bmi/motion/rotations.py
      - bmi/perf.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/robot/kinematics.py
      - bmi/robot/mit_humanoid.xml
      - bmi/stage.py
      - bmi/writer.py
      - artifacts/prepare/train
    params:
      - train_latent.seed
      - train_latent.device
      - train_latent.model
      - train_latent.horizon
      - train_latent.horizon_samples
      - train_latent.decay
      - train_latent.learning_rate
      - train_latent.weight_decay
      - train_latent.iterations
      - train_latent.epochs
      - train_latent.minibatches
      - train_latent.samples_per_iteration
      - train_latent.eval_stride
      - train_latent.fidelity
      - train_latent.variants.${item.variant}
      - env.decimation              # the decoded-reference metrics: the policy step
      - evaluate.kick_height        # and the evaluation's thresholds
      - evaluate.jump_height
    outs:
      - artifacts/train_latent/${item.variant}/model.pt
      - artifacts/train_latent/${item.variant}/config.yaml
    metrics:
      - artifacts/train_latent/${item.variant}/metrics.json
    plots:
      - artifacts/train_latent/${item.variant}/live/plots

  build_buffer:
    matrix:
      variant: [fld, scae]
    cmd: >-
      python -m pipeline.build_buffer --model artifacts/train_latent/${item.variant}/model.pt
      --prepared artifacts/prepare/train --unseen artifacts/prepare/unseen
      --out artifacts/build_buffer/${item.variant}
    deps:
      - pipeline/build_buffer.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/format.py
      - bmi/data/prepared_dataset.py
      - bmi/errors.py
      - bmi/io.py
      - bmi/latent/__init__.py
      - bmi/latent/buffer.py
      - bmi/latent/checkpoint.py
      - bmi/latent/dft_conv.py
      - bmi/latent/model.py
      - bmi/latent/plots.py
      - bmi/latent/windows.py
      - bmi/motion/__init__.py
      - bmi/motion/names.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/stage.py
      - artifacts/prepare/train
      - artifacts/prepare/unseen
      - artifacts/train_latent/${item.variant}/model.pt
    params:
      - build_buffer
    outs:
      - artifacts/build_buffer/${item.variant}

  pretrain:
    matrix:
      variant: [fld, scae]
    cmd: >-
      python -m pipeline.pretrain --variant ${item.variant}
      --model artifacts/train_latent/${item.variant}/model.pt
      --buffer artifacts/build_buffer/${item.variant}/buffer.pt
      --out artifacts/pretrain/${item.variant}
      --checkpoints artifacts/checkpoints/pretrain_${item.variant}
    deps:
      - pipeline/pretrain.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/format.py
      - bmi/data/prepared_dataset.py
      - bmi/env/__init__.py
      - bmi/env/adaptive_tolerance.py
      - bmi/env/latent_references.py
      - bmi/env/observations.py
      - bmi/env/reference_bodies.py
      - bmi/env/reset.py
      - bmi/env/rewards.py
      - bmi/env/sampling.py
      - bmi/env/terminations.py
      - bmi/env/tracking_env.py
      - bmi/errors.py
      - bmi/io.py
      - bmi/latent/__init__.py
      - bmi/latent/buffer.py
      - bmi/latent/checkpoint.py
      - bmi/latent/dft_conv.py
      - bmi/latent/model.py
      - bmi/latent/sequence.py
      - bmi/latent/windows.py
      - bmi/motion/__init__.py
      - bmi/motion/layout.py
      - bmi/motion/names.py
      - bmi/motion/rotations.py
      - bmi/motion/state.py
      - bmi/perf.py
      - bmi/rl/__init__.py
      - bmi/rl/bilevel.py
      - bmi/rl/bmi_decoder.py
      - bmi/rl/checkpoint.py
      - bmi/rl/distributed.py
      - bmi/rl/episodes.py
      - bmi/rl/monitored_ppo.py
      - bmi/rl/ppo.py
      - bmi/rl/ppo_iteration.py
      - bmi/rl/runner.py
      - bmi/rl/summary.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/robot/kinematics.py
      - bmi/robot/mit_humanoid.xml
      - bmi/sim/__init__.py
      - bmi/sim/make.py
      - bmi/sim/model_names.py
      - bmi/sim/mujoco_cpu.py
      - bmi/sim/mujoco_warp.py
      - bmi/sim/simulator.py
      - bmi/stage.py
      - bmi/writer.py
      - artifacts/train_latent/${item.variant}/model.pt
      - artifacts/build_buffer/${item.variant}/buffer.pt
    params:  # run settings (bmi.config.RUN_SETTINGS) left out
      - env.num_envs
      - env.backend
      - env.warp
      - env.decimation
      - env.episode_length_s
      - env.action_offset
      - env.action_scale
      - env.action_clip
      - env.only_positive_rewards
      - env.observation
      - env.domain_rand
      - env.termination
      - env.sampling
      - env.adaptive_tolerance
      - env.critic_target
      - env.rewards
      - pretrain.seed
      - pretrain.device
      - pretrain.nproc_per_node
      - pretrain.iterations
      - pretrain.num_steps_per_env
      - pretrain.policy
      - pretrain.ppo
    outs:
      - artifacts/pretrain/${item.variant}/policy.pt
      - artifacts/pretrain/${item.variant}/config.yaml
      - artifacts/pretrain/${item.variant}/tensorboard
    metrics:
      - artifacts/pretrain/${item.variant}/summary.json
    plots:
      - artifacts/pretrain/${item.variant}/live/plots

  finetune:
    matrix:
      run: [bmi, control]  # BMI, and its control: the same PPO budget, decoder fixed
    cmd: >-
      python -m pipeline.finetune --run ${item.run} --policy artifacts/pretrain/scae/policy.pt
      --model artifacts/train_latent/scae/model.pt
      --buffer artifacts/build_buffer/scae/buffer.pt --prepared artifacts/prepare/train
      --out artifacts/finetune/${item.run}
    deps:
      - pipeline/finetune.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/format.py
      - bmi/data/prepared_dataset.py
      - bmi/env/__init__.py
      - bmi/env/adaptive_tolerance.py
      - bmi/env/latent_references.py
      - bmi/env/observations.py
      - bmi/env/reference_bodies.py
      - bmi/env/reset.py
      - bmi/env/rewards.py
      - bmi/env/sampling.py
      - bmi/env/terminations.py
      - bmi/env/tracking_env.py
      - bmi/errors.py
      - bmi/eval/__init__.py
      - bmi/eval/dataset_metrics.py
      - bmi/io.py
      - bmi/latent/__init__.py
      - bmi/latent/buffer.py
      - bmi/latent/checkpoint.py
      - bmi/latent/dft_conv.py
      - bmi/latent/fidelity.py
      - bmi/latent/model.py
      - bmi/latent/sequence.py
      - bmi/latent/windows.py
      - bmi/motion/__init__.py
      - bmi/motion/layout.py
      - bmi/motion/metrics.py
      - bmi/motion/names.py
      - bmi/motion/replay.py
      - bmi/motion/rotations.py
      - bmi/motion/state.py
      - bmi/perf.py
      - bmi/rl/__init__.py
      - bmi/rl/bilevel.py
      - bmi/rl/bmi_decoder.py
      - bmi/rl/checkpoint.py
      - bmi/rl/decoder_drift.py
      - bmi/rl/distributed.py
      - bmi/rl/episodes.py
      - bmi/rl/monitored_ppo.py
      - bmi/rl/ppo.py
      - bmi/rl/ppo_iteration.py
      - bmi/rl/runner.py
      - bmi/rl/summary.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/robot/kinematics.py
      - bmi/robot/mit_humanoid.xml
      - bmi/sim/__init__.py
      - bmi/sim/make.py
      - bmi/sim/model_names.py
      - bmi/sim/mujoco_cpu.py
      - bmi/sim/mujoco_warp.py
      - bmi/sim/simulator.py
      - bmi/stage.py
      - bmi/writer.py
      - artifacts/pretrain/scae/policy.pt
      - artifacts/train_latent/scae/model.pt
      - artifacts/build_buffer/scae/buffer.pt
      - artifacts/prepare/train
    params:  # run settings (bmi.config.RUN_SETTINGS) left out
      - env.num_envs
      - env.backend
      - env.warp
      - env.decimation
      - env.episode_length_s
      - env.action_offset
      - env.action_scale
      - env.action_clip
      - env.only_positive_rewards
      - env.observation
      - env.domain_rand
      - env.termination
      - env.sampling
      - env.adaptive_tolerance
      - env.critic_target
      - env.rewards
      - pretrain.seed
      - pretrain.device
      - pretrain.nproc_per_node
      - pretrain.iterations
      - pretrain.num_steps_per_env
      - pretrain.policy
      - pretrain.ppo
      - finetune
      - evaluate.kick_height  # the drift figures' thresholds
      - evaluate.jump_height
    outs:
      - artifacts/finetune/${item.run}/policy.pt
      - artifacts/finetune/${item.run}/model.pt
      - artifacts/finetune/${item.run}/config.yaml
      - artifacts/finetune/${item.run}/tensorboard
    metrics:
      - artifacts/finetune/${item.run}/summary.json
    plots:
      - artifacts/finetune/${item.run}/live/plots

  evaluate:
    foreach:
      fld:
        policy: artifacts/pretrain/fld/policy.pt
        model: artifacts/train_latent/fld/model.pt
        buffer: artifacts/build_buffer/fld/buffer.pt
        unseen: artifacts/build_buffer/fld/unseen.pt
      scae:
        policy: artifacts/pretrain/scae/policy.pt
        model: artifacts/train_latent/scae/model.pt
        buffer: artifacts/build_buffer/scae/buffer.pt
        unseen: artifacts/build_buffer/scae/unseen.pt
      control:  # PPO continued for BMI's budget on the original references
        policy: artifacts/finetune/control/policy.pt
        model: artifacts/train_latent/scae/model.pt
        buffer: artifacts/build_buffer/scae/buffer.pt
        unseen: artifacts/build_buffer/scae/unseen.pt
      bmi:
        policy: artifacts/finetune/bmi/policy.pt
        model: artifacts/finetune/bmi/model.pt
        buffer: artifacts/build_buffer/scae/buffer.pt
        unseen: artifacts/build_buffer/scae/unseen.pt  # the encoder is not fine-tuned
      bmi_scae_refs:  # the BMI policy on the original decoder's references (official protocol)
        policy: artifacts/finetune/bmi/policy.pt
        model: artifacts/train_latent/scae/model.pt
        buffer: artifacts/build_buffer/scae/buffer.pt
        unseen: artifacts/build_buffer/scae/unseen.pt
    do:
      cmd: >-
        python -m pipeline.evaluate --name ${key} --policy ${item.policy}
        --model ${item.model} --buffer ${item.buffer} --unseen-buffer ${item.unseen}
        --prepared artifacts/prepare/train --unseen artifacts/prepare/unseen
        --out artifacts/evaluate/${key}
      deps:
        - pipeline/evaluate.py
        - bmi/__init__.py
        - bmi/config.py
        - bmi/data/__init__.py
        - bmi/data/convert.py
        - bmi/data/format.py
        - bmi/data/prepared_dataset.py
        - bmi/env/__init__.py
        - bmi/env/adaptive_tolerance.py
        - bmi/env/latent_references.py
        - bmi/env/observations.py
        - bmi/env/reference_bodies.py
        - bmi/env/reset.py
        - bmi/env/rewards.py
        - bmi/env/sampling.py
        - bmi/env/terminations.py
        - bmi/env/tracking_env.py
        - bmi/errors.py
        - bmi/eval/__init__.py
        - bmi/eval/beside.py
        - bmi/eval/dataset_metrics.py
        - bmi/eval/episode_files.py
        - bmi/eval/evaluation.py
        - bmi/eval/foxglove.py
        - bmi/eval/mcap_log.py
        - bmi/eval/rollout.py
        - bmi/io.py
        - bmi/latent/__init__.py
        - bmi/latent/buffer.py
        - bmi/latent/checkpoint.py
        - bmi/latent/dft_conv.py
        - bmi/latent/fidelity.py
        - bmi/latent/model.py
        - bmi/latent/sequence.py
        - bmi/latent/windows.py
        - bmi/motion/__init__.py
        - bmi/motion/layout.py
        - bmi/motion/metrics.py
        - bmi/motion/names.py
        - bmi/motion/replay.py
        - bmi/motion/rotations.py
        - bmi/motion/state.py
        - bmi/perf.py
        - bmi/rl/__init__.py
        - bmi/rl/checkpoint.py
        - bmi/rl/distributed.py
        - bmi/rl/monitored_ppo.py
        - bmi/rl/ppo.py
        - bmi/robot/__init__.py
        - bmi/robot/constants.py
        - bmi/robot/kinematics.py
        - bmi/robot/mit_humanoid.xml
        - bmi/sim/__init__.py
        - bmi/sim/make.py
        - bmi/sim/model_names.py
        - bmi/sim/mujoco_cpu.py
        - bmi/sim/mujoco_warp.py
        - bmi/sim/simulator.py
        - bmi/stage.py
        - bmi/view/__init__.py
        - bmi/view/render.py
        - bmi/view/show.py
        - artifacts/prepare/train
        - artifacts/prepare/unseen
        - ${item.policy}
        - ${item.model}
        - ${item.buffer}
        - ${item.unseen}
      params:  # run settings (bmi.config.RUN_SETTINGS) left out
        - env.num_envs
        - env.backend
        - env.warp
        - env.decimation
        - env.episode_length_s
        - env.action_offset
        - env.action_scale
        - env.action_clip
        - env.only_positive_rewards
        - env.observation
        - env.domain_rand
        - env.termination
        - env.sampling
        - env.adaptive_tolerance
        - env.critic_target
        - env.rewards
        - pretrain.seed
        - pretrain.device
        - pretrain.nproc_per_node
        - pretrain.iterations
        - pretrain.num_steps_per_env
        - pretrain.policy
        - pretrain.ppo
        - evaluate
      outs:
        - artifacts/evaluate/${key}/mcap
        - artifacts/evaluate/${key}/csv
        - artifacts/evaluate/${key}/video
      metrics:
        - artifacts/evaluate/${key}/metrics.json

  report:
    cmd: >-
      python -m pipeline.report --artifacts artifacts --prepared artifacts/prepare/train
      --unseen artifacts/prepare/unseen --out artifacts/report
    deps:
      - pipeline/report.py
      - bmi/__init__.py
      - bmi/config.py
      - bmi/data/__init__.py
      - bmi/data/convert.py
      - bmi/data/format.py
      - bmi/data/prepared_dataset.py
      - bmi/errors.py
      - bmi/eval/__init__.py
      - bmi/eval/dataset_metrics.py
      - bmi/eval/figures.py
      - bmi/eval/report.py
      - bmi/eval/results.py
      - bmi/eval/tables.py
      - bmi/io.py
      - bmi/latent/__init__.py
      - bmi/latent/buffer.py
      - bmi/latent/checkpoint.py
      - bmi/latent/dft_conv.py
      - bmi/latent/fidelity.py
      - bmi/latent/model.py
      - bmi/latent/sequence.py
      - bmi/latent/windows.py
      - bmi/markdown.py
      - bmi/motion/__init__.py
      - bmi/motion/layout.py
      - bmi/motion/metrics.py
      - bmi/motion/names.py
      - bmi/motion/replay.py
      - bmi/motion/rotations.py
      - bmi/robot/__init__.py
      - bmi/robot/constants.py
      - bmi/robot/kinematics.py
      - bmi/robot/mit_humanoid.xml
      - bmi/stage.py
      - artifacts/prepare/train
      - artifacts/prepare/unseen
      - artifacts/evaluate/fld/metrics.json
      - artifacts/evaluate/scae/metrics.json
      - artifacts/evaluate/control/metrics.json
      - artifacts/evaluate/bmi/metrics.json
      - artifacts/evaluate/bmi_scae_refs/metrics.json
      - artifacts/evaluate/fld/csv
      - artifacts/evaluate/scae/csv
      - artifacts/evaluate/control/csv
      - artifacts/evaluate/bmi/csv
      - artifacts/evaluate/bmi_scae_refs/csv
      - artifacts/pretrain/fld/live/plots
      - artifacts/pretrain/scae/live/plots
      - artifacts/pretrain/fld/summary.json
      - artifacts/pretrain/scae/summary.json
      - artifacts/pretrain/scae/config.yaml
      - artifacts/train_latent/fld/metrics.json
      - artifacts/train_latent/scae/metrics.json
      - artifacts/train_latent/fld/live/plots
      - artifacts/train_latent/scae/live/plots
      - artifacts/finetune/bmi/summary.json
      - artifacts/finetune/control/summary.json
      - artifacts/finetune/bmi/live/plots
      - artifacts/finetune/control/live/plots
      - artifacts/retarget
    params:
      - evaluate
    outs:
      - artifacts/report

plots:
  - motion_reconstruction_error:
      title: Motion reconstruction error (paper Fig. 3b)
      x: step
      y:
        artifacts/train_latent/fld/live/plots/metrics/eval/motion_error.tsv: motion_error
        artifacts/train_latent/scae/live/plots/metrics/eval/motion_error.tsv: motion_error
  - latent_reconstruction_error:
      title: Latent reconstruction error (paper Fig. 3a)
      x: step
      y:
        artifacts/train_latent/fld/live/plots/metrics/eval/latent_error.tsv: latent_error
        artifacts/train_latent/scae/live/plots/metrics/eval/latent_error.tsv: latent_error
  - artifacts/build_buffer/fld/phase_circles.png
  - artifacts/build_buffer/scae/phase_circles.png
  - artifacts/build_buffer/fld/latent_manifold.png
  - artifacts/build_buffer/scae/latent_manifold.png
  - pretrain_mean_reward:
      title: Pretraining, mean episode reward
      x: step
      y:
        artifacts/pretrain/fld/live/plots/metrics/mean_reward.tsv: mean_reward
        artifacts/pretrain/scae/live/plots/metrics/mean_reward.tsv: mean_reward
  - pretrain_mean_episode_length:
      title: Pretraining, mean episode length (policy steps)
      x: step
      y:
        artifacts/pretrain/fld/live/plots/metrics/mean_episode_length.tsv: mean_episode_length
        artifacts/pretrain/scae/live/plots/metrics/mean_episode_length.tsv: mean_episode_length
  - finetune_decoder_loss:
      title: BMI decoder update, both terms of eq. 5
      x: step
      y:
        artifacts/finetune/bmi/live/plots/metrics/decoder/motion.tsv: motion
        artifacts/finetune/bmi/live/plots/metrics/decoder/latent.tsv: latent
  - finetune_decoded_kick_time:
      title: Fine-tuning, decoded kick time (%) of the references the policy tracks
      x: step
      y:
        artifacts/finetune/bmi/live/plots/metrics/drift/kick/kick_time_pct.tsv: kick_time_pct
        artifacts/finetune/control/live/plots/metrics/drift/kick/kick_time_pct.tsv: kick_time_pct
  - finetune_decoded_kick_peak:
      title: Fine-tuning, decoded kicking-foot peak (m)
      x: step
      y:
        artifacts/finetune/bmi/live/plots/metrics/drift/kick/kick_foot_peak.tsv: kick_foot_peak
        artifacts/finetune/control/live/plots/metrics/drift/kick/kick_foot_peak.tsv: kick_foot_peak
  - finetune_decoded_jump_time:
      title: Fine-tuning, decoded jump time (%)
      x: step
      y:
        artifacts/finetune/bmi/live/plots/metrics/drift/jump/jump_time_pct.tsv: jump_time_pct
        artifacts/finetune/control/live/plots/metrics/drift/jump/jump_time_pct.tsv: jump_time_pct
  - finetune_motion_distance:
      title: Fine-tuning, decoded targets' distance from the original decoder
      x: step
      y:
        artifacts/finetune/bmi/live/plots/metrics/drift/motion_distance.tsv: motion_distance
  - finetune_mean_reward:
      title: Fine-tuning, mean episode reward (BMI and the control)
      x: step
      y:
        artifacts/finetune/bmi/live/plots/metrics/mean_reward.tsv: mean_reward
        artifacts/finetune/control/live/plots/metrics/mean_reward.tsv: mean_reward
  - artifacts/report/kick_foot_heights.png
  - artifacts/report/training_curves.png
