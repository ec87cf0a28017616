"""Mamdani fuzzy control: a generic engine (data model :mod:`.model`, compiled inference :mod:`.inference`)
and the paper's controllers as data (:mod:`.paper`); universe scalings (:mod:`.scales`) and their search
(:mod:`.tuning`)."""

from .inference import triangular
from .model import FuzzyVariable, MamdaniController, RuleTable
from .paper import (
    FIG8_ALTITUDE_RULES,
    FIG12_ATTITUDE_RULES,
    paper_altitude_controller,
    paper_attitude_controller,
    three_terms,
)

__all__ = [
    "FuzzyVariable", "RuleTable", "MamdaniController", "triangular",
    "FIG8_ALTITUDE_RULES", "FIG12_ATTITUDE_RULES", "three_terms",
    "paper_altitude_controller", "paper_attitude_controller",
]
