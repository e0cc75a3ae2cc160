"""Module 3 of ARCS: fine-tuning the attacker with critical states (P~, pi~_O, R_ft)."""

from arcs.finetune.callback import CriticalStateCallback, RunningScale
from arcs.finetune.models import AuxiliaryModels, FitStats

__all__ = ["AuxiliaryModels", "CriticalStateCallback", "FitStats", "RunningScale"]
