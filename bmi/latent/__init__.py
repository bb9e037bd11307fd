"""The periodic latent dynamics model (FLD / SCAE): model, losses, trainer, latent buffer.

This package never imports a simulator.
"""
