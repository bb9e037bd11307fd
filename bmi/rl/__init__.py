"""Policy learning with rsl-rl-lib 5.5.1: PPO set-up, the training loop, checkpoints.

rsl-rl's configuration dict schema appears in this package only (``ppo.py``).
"""
