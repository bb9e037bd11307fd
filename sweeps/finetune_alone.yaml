# BMI against its control and its start over fine-tuning seeds, on policies trained on one
# motion (issue 39; docs/results.md, "Fine-tuning policies that kick"): per arm and seed,
# the fine-tuning runs (finetune@bmi, finetune@control) from one pretrained SCAE policy and
# the four evaluations; the pretraining and the start's evaluation are restored from DVC's
# run cache where the same stage ran before (the termination screen's kick_t025-s0 and
# jump_t025-s0 in sweeps/terminations.yaml), so an experiment costs the two fine-tuning runs
# and three evaluations. FLD is not pretrained on one motion (its evaluation in these
# experiments is the 13-motion DAG's, so it has no row here).
#   *_official   the official mechanics (params.yaml: decoder batch norms in train mode)
#   *_frozen_bn  the decoder's batch norms frozen during its update (the drift's mechanism)
#   *_frozen_bn_slow  and the decoder's rate a tenth of the official 1e-5: does a smaller
#                step along the decoder's update help, or only hurt less?
#   *_frozen_bn_angvel  and the base's angular velocity weighted 0.1 in the decoder's loss
#                (finetune.decoder_state_weights): the term that is most of the loss, the
#                robot's wobble against a smooth reference, down to the leg joints' size
#   kick_* / jump_*  the kick-alone and jump-alone policies (every sampling weight but one
#                0, tracking terminations at 0.25 m from the start)
#   python tools/experiments.py queue sweeps/finetune_alone.yaml --seeds 0,1,2
#   dvc queue start -j 1
#   python tools/experiments.py table sweeps/finetune_alone.yaml
#   python tools/experiments.py table sweeps/finetune_alone.yaml --table1 kick_official
target: [evaluate@scae, evaluate@bmi, evaluate@bmi_scae_refs, evaluate@control]
seed_key: finetune.seed
columns: finetune
set: []
arms:
  kick_official: [env.termination.tracking.curriculum.enabled=false,
                  ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
                  ++env.sampling.motion_weights.step_fast=0, ++env.sampling.motion_weights.jump=0,
                  ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                  ++env.sampling.motion_weights.side_left=0,
                  ++env.sampling.motion_weights.jog_slow=0,
                  ++env.sampling.motion_weights.side_right=0,
                  ++env.sampling.motion_weights.crossover=0,
                  ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  kick_frozen_bn: [env.termination.tracking.curriculum.enabled=false,
                   ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
                   ++env.sampling.motion_weights.step_fast=0, ++env.sampling.motion_weights.jump=0,
                   ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                   ++env.sampling.motion_weights.side_left=0,
                   ++env.sampling.motion_weights.jog_slow=0,
                   ++env.sampling.motion_weights.side_right=0,
                   ++env.sampling.motion_weights.crossover=0,
                   ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0,
                   finetune.decoder_batch_norm=frozen]
  kick_frozen_bn_slow: [env.termination.tracking.curriculum.enabled=false,
                        ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
                        ++env.sampling.motion_weights.step_fast=0,
                        ++env.sampling.motion_weights.jump=0,
                        ++env.sampling.motion_weights.spinkick=0,
                        ++env.sampling.motion_weights.back=0,
                        ++env.sampling.motion_weights.side_left=0,
                        ++env.sampling.motion_weights.jog_slow=0,
                        ++env.sampling.motion_weights.side_right=0,
                        ++env.sampling.motion_weights.crossover=0,
                        ++env.sampling.motion_weights.stride=0,
                        ++env.sampling.motion_weights.step=0, finetune.decoder_batch_norm=frozen,
                        finetune.decoder_learning_rate=1.0e-6]
  kick_frozen_bn_angvel: [env.termination.tracking.curriculum.enabled=false,
                          ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
                          ++env.sampling.motion_weights.step_fast=0,
                          ++env.sampling.motion_weights.jump=0,
                          ++env.sampling.motion_weights.spinkick=0,
                          ++env.sampling.motion_weights.back=0,
                          ++env.sampling.motion_weights.side_left=0,
                          ++env.sampling.motion_weights.jog_slow=0,
                          ++env.sampling.motion_weights.side_right=0,
                          ++env.sampling.motion_weights.crossover=0,
                          ++env.sampling.motion_weights.stride=0,
                          ++env.sampling.motion_weights.step=0, finetune.decoder_batch_norm=frozen,
                          ++finetune.decoder_state_weights.ang_vel=0.1]
  jump_official: [env.termination.tracking.curriculum.enabled=false,
                  ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
                  ++env.sampling.motion_weights.step_fast=0,
                  ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                  ++env.sampling.motion_weights.side_left=0,
                  ++env.sampling.motion_weights.jog_slow=0,
                  ++env.sampling.motion_weights.side_right=0,
                  ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.kick=0,
                  ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  jump_frozen_bn: [env.termination.tracking.curriculum.enabled=false,
                   ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
                   ++env.sampling.motion_weights.step_fast=0,
                   ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                   ++env.sampling.motion_weights.side_left=0,
                   ++env.sampling.motion_weights.jog_slow=0,
                   ++env.sampling.motion_weights.side_right=0,
                   ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.kick=0,
                   ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0,
                   finetune.decoder_batch_norm=frozen]
