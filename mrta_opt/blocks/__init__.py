"""The building blocks the methods are made of: clustering, robot-to-cluster assignment,
construction, the paper's GAs, local search, the exact models and the fire scenario's learner.
They import only :mod:`mrta_opt.core`."""
