"""Retargeting raw human MoCap (DeepMimic's humanoid3d clips) onto the MIT Humanoid."""
