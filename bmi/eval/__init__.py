"""Evaluation: rollouts of trained policies, motion metrics, MCAP logs, the paper's table."""
