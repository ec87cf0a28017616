"""Wind models by name: the inverse of ``model.name`` for the default configuration of each model.

    wind_from_name("step_gust+dryden_moderate") == StepGust() + DrydenTurbulence("moderate")
"""

from __future__ import annotations

from collections.abc import Callable

from .base import WindModel
from .compose import make_wind
from .discrete import OneMinusCosineGust
from .dryden import W20_KNOTS, DrydenTurbulence
from .steady import NoWind, StepGust

WIND_MODELS: dict[str, Callable[[], WindModel]] = {
    "none": NoWind,
    "step_gust": StepGust,
    "one_minus_cosine": OneMinusCosineGust,
    **{f"dryden_{intensity}": (lambda i=intensity: DrydenTurbulence(i)) for intensity in W20_KNOTS},
}
"""Name (a model's ``name``) -> the model with its default fields."""


def wind_from_name(name: str) -> WindModel:
    """The wind model called ``name`` (default fields); ``"a+b"`` is the sum of ``a`` and ``b``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"wind name must be a non-empty string, got {name!r}; valid: {', '.join(WIND_MODELS)}")
    parts = name.split("+")
    unknown = [p for p in parts if p not in WIND_MODELS]
    if unknown:
        raise ValueError(f"unknown wind model {unknown[0]!r} in {name!r}; valid: {', '.join(WIND_MODELS)} "
                         "(join several with '+')")
    return make_wind(*(WIND_MODELS[p]() for p in parts))
