# The termination and sampling screen (issue 38, docs/results.md "Standing through a kick"):
# one SCAE pretraining of 700 PPO iterations (4.3M environment steps) per arm and seed, from
# the DAG's SCAE model and buffer, then its evaluation, on four settings: the 13 motions
# (all13_*), the kick alone (kick_*), the jump alone (jump_*) and the spin kick alone
# (spinkick_*: every other motion's draw weight 0). The screen ran before its winner became
# the default, so `set` restores the defaults it started from (every height threshold 0.5 m,
# tightened to 0.25 m by the curriculum; every motion drawn alike; failures counted 1 at any
# early end), and each arm changes what its name says against those:
#   today      the defaults before the screen
#   t025       0.25 m for the base, feet and hands from the start (mjlab's; no curriculum)
#   feet015    the feet at 0.15 m: the legs-down robot is ended on every jump episode
#   horizon5   the sampler's failure signal graded by time alive (5 s)
#   dyn3       kick, spinkick and jump drawn 3x as often (dyn6, dyn10: 6x, 10x); the
#              winner, params.yaml's default since (all13_dyn3 is the cpu default's arm)
#   *_curr     the curriculum kept (every body from 0.5 m), tightening to the arm's thresholds
#   python tools/experiments.py queue sweeps/terminations.yaml --seeds 0,1
#   dvc queue start -j 1              # one experiment at a time (2 cores)
#   python tools/experiments.py table sweeps/terminations.yaml
target: evaluate@scae
seed_key: pretrain.seed
set: [pretrain.iterations=700, env.termination.tracking.curriculum.enabled=true,
      ++env.sampling.motion_weights.kick=1.0, ++env.sampling.motion_weights.jump=1.0,
      ++env.sampling.motion_weights.spinkick=1.0]
arms:
  all13_today: []
  all13_t025: [env.termination.tracking.curriculum.enabled=false]
  all13_feet015: [env.termination.tracking.curriculum.enabled=false,
                  env.termination.tracking.height_error.feet=0.15]
  all13_horizon5: [env.termination.tracking.curriculum.enabled=false,
                   env.sampling.failure_horizon_s=5.0]
  all13_dyn3: [env.termination.tracking.curriculum.enabled=false,
               ++env.sampling.motion_weights.kick=3.0, ++env.sampling.motion_weights.jump=3.0,
               ++env.sampling.motion_weights.spinkick=3.0]
  all13_dyn6: [env.termination.tracking.curriculum.enabled=false,
               ++env.sampling.motion_weights.kick=6.0, ++env.sampling.motion_weights.jump=6.0,
               ++env.sampling.motion_weights.spinkick=6.0]
  all13_dyn10: [env.termination.tracking.curriculum.enabled=false,
                ++env.sampling.motion_weights.kick=10.0, ++env.sampling.motion_weights.jump=10.0,
                ++env.sampling.motion_weights.spinkick=10.0]
  all13_feet015_horizon5: [env.termination.tracking.curriculum.enabled=false,
                           env.termination.tracking.height_error.feet=0.15,
                           env.sampling.failure_horizon_s=5.0]
  all13_feet015_horizon5_dyn3: [env.termination.tracking.curriculum.enabled=false,
                                env.termination.tracking.height_error.feet=0.15,
                                env.sampling.failure_horizon_s=5.0,
                                ++env.sampling.motion_weights.kick=3.0,
                                ++env.sampling.motion_weights.jump=3.0,
                                ++env.sampling.motion_weights.spinkick=3.0]
  all13_feet015_curr: [env.termination.tracking.height_error.feet=0.15]
  all13_feet015_curr_dyn3: [env.termination.tracking.height_error.feet=0.15,
                            ++env.sampling.motion_weights.kick=3.0,
                            ++env.sampling.motion_weights.jump=3.0,
                            ++env.sampling.motion_weights.spinkick=3.0]
  kick_today: [++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
              ++env.sampling.motion_weights.jump=0, ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
              ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
              ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  kick_t025: [env.termination.tracking.curriculum.enabled=false,
              ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
              ++env.sampling.motion_weights.jump=0, ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
              ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
              ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  kick_feet015: [env.termination.tracking.curriculum.enabled=false,
                 env.termination.tracking.height_error.feet=0.15,
                 ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
                 ++env.sampling.motion_weights.jump=0, ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
                 ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
                 ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  jump_today: [++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
              ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
              ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0,
              ++env.sampling.motion_weights.kick=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  jump_t025: [env.termination.tracking.curriculum.enabled=false,
              ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
              ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
              ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0,
              ++env.sampling.motion_weights.kick=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  jump_feet015: [env.termination.tracking.curriculum.enabled=false,
                 env.termination.tracking.height_error.feet=0.15,
                 ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0,
                 ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
                 ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0,
                 ++env.sampling.motion_weights.kick=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  spinkick_t025: [env.termination.tracking.curriculum.enabled=false,
                  ++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0, ++env.sampling.motion_weights.step_fast=0, ++env.sampling.motion_weights.jump=0, ++env.sampling.motion_weights.back=0,
                  ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.kick=0, ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
