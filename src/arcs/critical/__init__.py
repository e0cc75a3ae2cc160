"""Module 2 of ARCS: the critical-state mask policy and perturbation validation."""

from arcs.critical.lagrangian import DualState, dg_dn, g1, g2
from arcs.critical.mask import MaskEnv, MaskPolicy, MaskTrainResult, train_mask
from arcs.critical.perturbation import validate_perturbation

__all__ = ["DualState", "MaskEnv", "MaskPolicy", "MaskTrainResult", "dg_dn", "g1", "g2", "train_mask",
           "validate_perturbation"]
