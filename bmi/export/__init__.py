"""Policies a user can take away: ONNX export and a torch-free controller loop.

``bmi.export.exporter`` (torch) writes an export folder from a trained policy, its latent
model and buffer; ``bmi.export.controller`` (numpy, MuJoCo and onnxruntime only) runs it.
"""
