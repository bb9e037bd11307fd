"""Kinematic replay of dataset motions and decoded latent samples (``bmi view``)."""
