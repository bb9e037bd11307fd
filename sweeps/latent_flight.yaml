# Does a longer latent schedule keep the jump's flight? (docs/flight.md, "What the
# references ask for"): one SCAE latent model per arm and seed (train_latent@scae alone,
# from the DAG's prepared motions), its decoded references measured as the evaluation
# measures them (train_latent.fidelity: 8 references per motion, 20 s each, replayed
# kinematically). Against params.yaml (90 iterations, 11 of the N + 1 = 51 windows per
# group in each loss):
#   latent_it180, _it360  2x and 4x the iterations (the long profile's 180; 360)
#   latent_h21, _h51  21 windows per group, or all 51 (horizon_samples 0: the paper's)
#   latent_it180_h21  both
# An arm's training time is in its log (`dvc queue logs <arm>-s<seed>`: "done in ...s").
#   python tools/experiments.py queue sweeps/latent_flight.yaml --seeds 0
#   dvc queue start -j 1
#   python tools/experiments.py table sweeps/latent_flight.yaml
target: train_latent@scae
seed_key: train_latent.seed
columns: latent
set: []
arms:
  latent_base: []
  latent_it180: [train_latent.iterations=180]
  latent_it360: [train_latent.iterations=360]
  latent_h21: [train_latent.horizon_samples=21]
  latent_h51: [train_latent.horizon_samples=0]
  latent_it180_h21: [train_latent.iterations=180, train_latent.horizon_samples=21]
