# Profile "long": the cpu profile with larger budgets, for a 2-core machine left running
# for two hours or so (sized for about 130 minutes, from the cpu profile's stage times):
# 2x the latent iterations, 2200 PPO iterations per policy (13.5M environment steps, 3.1x
# the cpu profile's; still 256 envs: 1/22 of the paper's samples; on the 13-motion
# steps-to-skill curve the kick holds a sixth to a quarter of its reference's whole-episode
# time from 10M steps on (8.8 to 12.7 % against 52.5 %; 23.4 % once, at 18M) and the jump
# not by 20M: docs/results.md, "Steps to skill"), the official 50 BMI
# iterations (100 drifted the decoder further and kicked less: docs/results.md), 2x the
# evaluation episodes.
#
# Only what differs from the default (bmi/default_params.yaml); `bmi profile apply long`
# writes the whole params.yaml.
train_latent:
  iterations: 180
  fidelity:
    episodes_per_motion: 16     # evaluate's episodes and length: the same references

pretrain:
  iterations: 2200              # 256 x 24 x 2200 = 13.5M environment steps per policy

evaluate:
  episodes_per_motion: 16
