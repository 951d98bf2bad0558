"""Seal physics: the bow finger seal and the stern bag seal.

Each seal is a few small numba kernels, scalar in and tuple out, that the seal
subsystems of :mod:`ses_sim.subsystems` call; this package knows nothing of the
integrator or the configuration.
"""
