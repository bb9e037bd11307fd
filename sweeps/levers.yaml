# The imitation-lever screen (docs/results.md, "Imitation levers"): one SCAE pretraining of
# 300 PPO iterations (1.8M environment steps) per arm and seed, from the DAG's SCAE model and
# buffer, then its evaluation. Each arm changes one thing against params.yaml with the paper's
# target KL 0.01 (the screen's base; an arm's override replaces a common one of its key):
#   python tools/experiments.py queue sweeps/levers.yaml --seeds 0,1
#   dvc queue start -j 1              # one experiment at a time (2 cores)
#   python tools/experiments.py table sweeps/levers.yaml
target: evaluate@scae
seed_key: pretrain.seed
set: [pretrain.iterations=300, pretrain.ppo.desired_kl=0.01]
arms:
  base: []
  residual: [env.action_offset=reference]
  refobs: ["env.observation.reference_frames=[0,1,2,3]"]
  noise: [pretrain.policy.init_noise_std=0.5]
  kl_update: [pretrain.ppo.schedule=kl_per_update]
  entropy: [pretrain.ppo.entropy_coef=0.001]
  curriculum: [env.termination.tracking.curriculum.enabled=true,
               env.termination.tracking.curriculum.length_from=0.05,
               env.termination.tracking.curriculum.length_to=0.3]
  heights: ["+env.rewards.track_body_height={weight: 1.0, params: {tolerance: 0.09}}",
            "+env.rewards.track_foot_height={weight: 1.0, params: {tolerance: 0.01}}"]
  share: [++env.sampling.motion_weights.kick=3.0, ++env.sampling.motion_weights.jump=3.0]
  kl02: [pretrain.ppo.desired_kl=0.02]
  kl04: [pretrain.ppo.desired_kl=0.04]
  kl02_uniform: [pretrain.ppo.desired_kl=0.02, env.sampling.mode=uniform]
  kl02_uniform_residual: [pretrain.ppo.desired_kl=0.02, env.sampling.mode=uniform,
                          env.action_offset=reference]
  kl02_uniform_refobs: [pretrain.ppo.desired_kl=0.02, env.sampling.mode=uniform,
                        "env.observation.reference_frames=[0,1,2,3]"]
  falls_only: [env.termination.tracking.enabled=false]
  uniform: [env.sampling.mode=uniform]
