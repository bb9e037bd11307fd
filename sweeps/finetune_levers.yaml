# BMI's fine-tuning levers, one at a time, against the control, over fine-tuning seeds
# (issue 39; docs/results.md, "Fine-tuning against its control, over three seeds"; replaces
# benchmarks/finetune_levers.py): per arm and seed, finetune@bmi and finetune@control from
# the DAG's pretrained SCAE policy (pretrain@scae and its evaluation restored from DVC's run
# cache), then the evaluations of the BMI policy on its own references, on SCAE's, and of
# the control. Each arm adds one official mechanism to the one before:
#   before        100 outer iterations, the decoder's batch norms frozen, no weight decay,
#                 PPO's learning rate continued from pretraining
#   iterations    50 outer iterations (the official count)
#   batch_norm    the decoder's batch norms in train mode during its update (official)
#   weight_decay  Adam weight decay 5e-4 on the decoder (official)
#   official      PPO's learning rate restarted (official): the official mechanics
# (every arm sets all four keys, so that the arms hold whatever params.yaml's defaults are)
#   python tools/experiments.py queue sweeps/finetune_levers.yaml --seeds 0,1,2
#   dvc queue start -j 1
#   python tools/experiments.py table sweeps/finetune_levers.yaml
target: [evaluate@scae, evaluate@bmi, evaluate@bmi_scae_refs, evaluate@control]
seed_key: finetune.seed
columns: finetune
set: []
arms:
  before: [finetune.iterations=100, finetune.decoder_batch_norm=frozen,
           finetune.decoder_weight_decay=0.0, finetune.reset_learning_rate=false]
  iterations: [finetune.iterations=50, finetune.decoder_batch_norm=frozen,
               finetune.decoder_weight_decay=0.0, finetune.reset_learning_rate=false]
  batch_norm: [finetune.iterations=50, finetune.decoder_batch_norm=train,
               finetune.decoder_weight_decay=0.0, finetune.reset_learning_rate=false]
  weight_decay: [finetune.iterations=50, finetune.decoder_batch_norm=train,
                 finetune.decoder_weight_decay=0.0005, finetune.reset_learning_rate=false]
  official: [finetune.iterations=50, finetune.decoder_batch_norm=train,
             finetune.decoder_weight_decay=0.0005, finetune.reset_learning_rate=true]
