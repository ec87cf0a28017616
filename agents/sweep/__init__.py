"""``quadhover sweep``: grids and Optuna searches of ``quadhover train`` trials on Ray Tune.

Modules: :mod:`.spec` (the spec file and its checks), :mod:`.trial` (one train + evaluate run),
:mod:`.runner` (Ray, the Tuner, resume, the command), :mod:`.aggregate` (IQM, stratified bootstrap,
performance profiles, probability of improvement) and :mod:`.report` (sweep.md, CSV, JSON, PNG).
Ray, Ray Tune and Optuna are the optional ``sweep`` extra, imported only when a sweep runs.
"""

from .runner import SweepConfig, run

__all__ = ["SweepConfig", "run"]
