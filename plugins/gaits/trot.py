"""The trot of Aboufazeli et al. 2023 (Sec. 3.1): diagonal pairs in antiphase."""

from .two_beat import TrotGait, TwoBeatSettings

__all__ = ["TrotGait", "TwoBeatSettings"]
