# Skills that leave the ground and turn (docs/results.md, "Flight and turning"): one SCAE
# pretraining of 700 PPO iterations (4.3M environment steps) per arm and seed, from the
# DAG's SCAE model and buffer, then its evaluation, on the jump alone (jump_*), the spin
# kick alone (spinkick_*), the kick alone (kick_*: it must keep what it learned) and the
# 13 motions (all13_*); "alone" sets every other motion's draw weight to 0. Against
# params.yaml (the cpu default), each arm adds what its name says:
#   base     nothing: params.yaml on that motion set
#   flight   the base height against the reference's (in contact or in ballistic flight),
#            tolerance 0.01 m^2 (ProtoMotions' exp(-100 dh^2)), weight 1; the base's
#            height threshold 0.1 m (the grounded follower is ended on every jump episode)
#   turn     the angular velocity split: roll/pitch rate (tolerance 5, weight 0.5) and yaw
#            rate (BeyondMimic's width 3.14 rad/s: tolerance 9.86, weight 0.5); the
#            heading against the reference's, tolerance 0.16 rad^2 (BeyondMimic's 0.4
#            rad), weight 1; a heading error above 1 rad ends the episode
#   explore  the action std falls linearly from 1.0 to 0.3 over the 700 iterations
#            instead of being learned (it rose to 1.4 in every earlier run)
#   residual PD targets around the decoded reference's joints (env.action_offset), not
#            around the default pose: at zero action the legs follow the take-off
#   vz       the base linear velocity split: horizontal (tolerance 5, weight 1) and
#            vertical (tolerance 0.5, weight 1): standing through a 2 m/s take-off keeps
#            exp(-4 / 0.5) of the vertical term, where the paper's tolerance 5 kept 0.45
#   feet     the feet's heights against the reference's (tolerance 0.01 m^2, weight 1)
#            and their threshold 0.1 m: the robot's base can follow a jump's height by
#            straightening its legs, its feet only by leaving the floor
#   scale1   action scale 1.0, not 0.5: a jump needs PD targets 2-4 rad past the joints
#            (Kp 30: the knee's 144 N m is 4.8 rad of error), 4-8 standard deviations of
#            the initial noise at 0.5 (BeyondMimic's 0.25 x effort / Kp is 1.2 at the knee)
#   python tools/experiments.py queue sweeps/flight.yaml --seeds 0,1 --arms jump_base,...
#   dvc queue start -j 1              # one experiment at a time (2 cores)
#   python tools/experiments.py table sweeps/flight.yaml
target: evaluate@scae
seed_key: pretrain.seed
columns: flight
set: []
groups:
  jump_alone: &jump_alone
    [++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
     ++env.sampling.motion_weights.step_fast=0, ++env.sampling.motion_weights.spinkick=0,
     ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
     ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
     ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.kick=0,
     ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  spinkick_alone: &spinkick_alone
    [++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
     ++env.sampling.motion_weights.step_fast=0, ++env.sampling.motion_weights.jump=0,
     ++env.sampling.motion_weights.back=0, ++env.sampling.motion_weights.side_left=0,
     ++env.sampling.motion_weights.jog_slow=0, ++env.sampling.motion_weights.side_right=0,
     ++env.sampling.motion_weights.crossover=0, ++env.sampling.motion_weights.kick=0,
     ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  kick_alone: &kick_alone
    [++env.sampling.motion_weights.run=0, ++env.sampling.motion_weights.jog=0,
     ++env.sampling.motion_weights.step_fast=0, ++env.sampling.motion_weights.jump=0,
     ++env.sampling.motion_weights.spinkick=0, ++env.sampling.motion_weights.back=0,
     ++env.sampling.motion_weights.side_left=0, ++env.sampling.motion_weights.jog_slow=0,
     ++env.sampling.motion_weights.side_right=0, ++env.sampling.motion_weights.crossover=0,
     ++env.sampling.motion_weights.stride=0, ++env.sampling.motion_weights.step=0]
  flight: &flight
    ["+env.rewards.track_base_height={weight: 1.0, params: {tolerance: 0.01}}",
     env.termination.tracking.height_error.base=0.1]
  turn: &turn
    [~env.rewards.track_ang_vel,
     "+env.rewards.track_ang_vel_xy={weight: 0.5, params: {tolerance: 5.0}}",
     "+env.rewards.track_ang_vel_z={weight: 0.5, params: {tolerance: 9.86}}",
     "+env.rewards.track_heading={weight: 1.0, params: {tolerance: 0.16}}",
     env.termination.tracking.heading_error=1.0]
  explore: &explore
    [pretrain.policy.noise=linear, pretrain.policy.final_noise_std=0.3,
     pretrain.policy.noise_iterations=700]
  vz: &vz
    [~env.rewards.track_lin_vel,
     "+env.rewards.track_lin_vel_xy={weight: 1.0, params: {tolerance: 5.0}}",
     "+env.rewards.track_lin_vel_z={weight: 1.0, params: {tolerance: 0.5}}"]
  feet: &feet
    ["+env.rewards.track_foot_height={weight: 1.0, params: {tolerance: 0.01}}",
     env.termination.tracking.height_error.feet=0.1]
  residual: &residual [env.action_offset=reference]
  scale1: &scale1 [env.action_scale=1.0]
arms:
  jump_base: [*jump_alone]
  jump_flight: [*jump_alone, *flight]
  jump_explore: [*jump_alone, *explore]
  jump_flight_explore: [*jump_alone, *flight, *explore]
  jump_flight_residual: [*jump_alone, *flight, *residual]
  jump_flight_scale1: [*jump_alone, *flight, *scale1]
  jump_flight_vz: [*jump_alone, *flight, *vz]
  jump_flight_feet: [*jump_alone, *flight, *feet]
  jump_flight_vz_feet: [*jump_alone, *flight, *vz, *feet]
  jump_flight_residual_explore: [*jump_alone, *flight, *residual, *explore]
  jump_flight_scale1_explore: [*jump_alone, *flight, *scale1, *explore]
  spinkick_base: [*spinkick_alone]
  spinkick_turn: [*spinkick_alone, *turn]
  spinkick_explore: [*spinkick_alone, *explore]
  spinkick_turn_explore: [*spinkick_alone, *turn, *explore]
  kick_base: [*kick_alone]
  kick_flight_turn_explore: [*kick_alone, *flight, *turn, *explore]
  all13_base: []
  all13_flight_turn_explore: [*flight, *turn, *explore]
