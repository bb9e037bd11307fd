"""Motion facts every other package builds on: motion names, the latent state's layout,
quaternion rotations, the robot state from MuJoCo coordinates, kinematic replay of latent
states, and the kick and jump metrics.

The leaf of ``bmi``: it imports ``bmi.robot`` and nothing else of the package, so that
params, data, the env, retargeting, training and evaluation all import it downward.
"""
