# BMI against its control and its start over fine-tuning seeds (issue 39; docs/results.md,
# "Fine-tuning against its control, over three seeds"): per arm and seed, the fine-tuning
# runs (finetune@bmi, finetune@control) from one pretrained SCAE policy and the four
# evaluations; the pretraining and the start's evaluation are restored from DVC's run cache
# where the same stage ran before (the DAG's, or the termination screen's kick_t025-s0 and
# jump_t025-s0), so an experiment costs the two fine-tuning runs and three evaluations.
#   *_official   the official mechanics (params.yaml: decoder batch norms in train mode)
#   *_frozen_bn  the decoder's batch norms frozen during its update (the drift's mechanism)
#   all13_*      the cpu DAG's 13-motion policy; kick_* / jump_* the kick-alone and
#                jump-alone policies of sweeps/terminations.yaml's kick_t025 / jump_t025
#   python tools/experiments.py queue sweeps/finetune_seeds.yaml --seeds 0,1,2
#   dvc queue start -j 1
#   python tools/experiments.py table sweeps/finetune_seeds.yaml
target: [evaluate@scae, evaluate@bmi, evaluate@bmi_scae_refs, evaluate@control]
seed_key: finetune.seed
columns: finetune
set: []
arms:
  all13_official: []
  all13_frozen_bn: [finetune.decoder_batch_norm=frozen]
  kick_official: [env.termination.tracking.curriculum.enabled=false, ++env.sampling.motion_weights.run=0,
                  ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
                  ++env.sampling.motion_weights.jump=0, ++env.sampling.motion_weights.spinkick=0,
                  ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
                  ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
                  ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.stride=0,
                  ++env.sampling.motion_weights.step=0]
  kick_frozen_bn: [env.termination.tracking.curriculum.enabled=false, ++env.sampling.motion_weights.run=0,
                  ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
                  ++env.sampling.motion_weights.jump=0, ++env.sampling.motion_weights.spinkick=0,
                  ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
                  ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
                  ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.stride=0,
                  ++env.sampling.motion_weights.step=0, finetune.decoder_batch_norm=frozen]
  jump_official: [env.termination.tracking.curriculum.enabled=false, ++env.sampling.motion_weights.run=0,
                  ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
                  ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                  ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0,
                  ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0,
                  ++env.sampling.motion_weights.kick=0, ++env.sampling.motion_weights.stride=0,
                  ++env.sampling.motion_weights.step=0]
  jump_frozen_bn: [env.termination.tracking.curriculum.enabled=false, ++env.sampling.motion_weights.run=0,
                  ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
                  ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                  ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0,
                  ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0,
                  ++env.sampling.motion_weights.kick=0, ++env.sampling.motion_weights.stride=0,
                  ++env.sampling.motion_weights.step=0, finetune.decoder_batch_norm=frozen]
