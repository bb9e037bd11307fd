"""The latent-conditioned tracking environment (an rsl-rl-lib 5.5.1 ``VecEnv``)."""
