"""The generic Mamdani engine, in two modules: the data model (:mod:`.model`) and the inference (:mod:`.inference`).

This module re-exports both for ``from baselines.fuzzy.engine import ...``.
"""

from __future__ import annotations

from .inference import TERM_COLUMNS, infer_one, triangular, workspace
from .model import FuzzyVariable, MamdaniController, RuleTable

__all__ = ["FuzzyVariable", "RuleTable", "MamdaniController", "triangular", "infer_one", "workspace", "TERM_COLUMNS"]
