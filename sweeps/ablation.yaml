# The policy levers, one at a time (issue 39 item 3; docs/results.md, "Ablation: the policy
# levers, one at a time"; replaces benchmarks/ablation.py): one SCAE pretraining of 300 PPO
# iterations (1.8M environment steps) per arm and seed, from the DAG's SCAE model and buffer,
# then its evaluation with 4 episodes per motion. The arms, against params.yaml:
#   previous            the defaults before the ablation: joint velocity noise 0.75 (the
#                       paper table's), falls-only terminations, uniform sampling
#   noise               previous, joint velocity noise 0.075 (FLD's and BMI's code)
#   tracking            noise, tracking terminations on (uniform sampling)
#   sampling            tracking, failure-driven sampling: params.yaml's own sampling
#   adaptive_tolerance  sampling, PBHC's adaptive tracking tolerances
#   fld_rewards         sampling, FLD's code's seven tracking terms (left and right legs and
#                       arms apart) in place of the two joint terms
#   critic_target       sampling, the decoded target state in the critic's observation
#   python tools/experiments.py queue sweeps/ablation.yaml --seeds 0,1
#   dvc queue start -j 1
#   python tools/experiments.py table sweeps/ablation.yaml
target: evaluate@scae
seed_key: pretrain.seed
columns: ablation
set: [pretrain.iterations=300, evaluate.episodes_per_motion=4]
arms:
  previous: [env.observation.joint_vel_noise=0.75, env.termination.tracking.enabled=false,
             env.sampling.mode=uniform]
  noise: [env.observation.joint_vel_noise=0.075, env.termination.tracking.enabled=false,
          env.sampling.mode=uniform]
  tracking: [env.observation.joint_vel_noise=0.075, env.termination.tracking.enabled=true,
             env.sampling.mode=uniform]
  sampling: [env.observation.joint_vel_noise=0.075, env.termination.tracking.enabled=true,
             env.sampling.mode=adaptive]
  adaptive_tolerance: [env.adaptive_tolerance.enabled=true]
  fld_rewards: ["~env.rewards.track_joint_pos_leg", "~env.rewards.track_joint_pos_arm",
                "+env.rewards.track_joint_pos_leg_l={weight: 1.0, params: {tolerance: 1.0}}",
                "+env.rewards.track_joint_pos_leg_r={weight: 1.0, params: {tolerance: 1.0}}",
                "+env.rewards.track_joint_pos_arm_l={weight: 1.0, params: {tolerance: 1.0}}",
                "+env.rewards.track_joint_pos_arm_r={weight: 1.0, params: {tolerance: 1.0}}"]
  critic_target: [env.critic_target=true]
