"""Bi-Level Motion Imitation (BMI) for humanoid robots, as a DVC pipeline on MuJoCo."""

__version__ = "0.1.0"
