# BMI against its control and its start over fine-tuning seeds, on the cpu DAG's 13-motion
# policy (issue 39; docs/results.md, "Fine-tuning against its control, over three seeds"):
# per arm and seed, the fine-tuning runs (finetune@bmi, finetune@control) from the DAG's
# pretrained SCAE policy and the evaluations. FLD's and SCAE's pretraining and evaluations
# are the DAG's own (no key of theirs changes, so they are up to date in every experiment):
# their rows in Table 1 are one policy each, the same in every seed.
#   *_official   the official mechanics (params.yaml: decoder batch norms in train mode)
#   *_frozen_bn  the decoder's batch norms frozen during its update (the drift's mechanism)
# The kick-alone and jump-alone policies' sweep is sweeps/finetune_alone.yaml.
#   python tools/experiments.py queue sweeps/finetune_seeds.yaml --seeds 0,1,2
#   dvc queue start -j 1
#   python tools/experiments.py table sweeps/finetune_seeds.yaml
#   python tools/experiments.py table sweeps/finetune_seeds.yaml --table1 all13_official
target: [evaluate@fld, evaluate@scae, evaluate@bmi, evaluate@bmi_scae_refs, evaluate@control]
seed_key: finetune.seed
columns: finetune
set: []
arms:
  all13_official: []
  all13_frozen_bn: [finetune.decoder_batch_norm=frozen]
