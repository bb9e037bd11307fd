"""The periodic latent dynamics model (FLD / SCAE): model, losses, trainer, latent buffer.

This package never imports a simulator (``bmi.sim``); ``fidelity`` replays decoded states
kinematically with MuJoCo, as evaluation measures the dataset.
"""
