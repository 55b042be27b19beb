"""The keys every critical-pressure record carries (no heavy imports: used at start-up)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class PcContract:
    """The keys every critical-pressure record carries (the JSON contract of `shellbuckle pc`)."""

    tbar: float
    gamma: float
    criterion: str
    pc_ratio: float | None
    q_star_over_q_el: float | None
    l_star_over_l_el: float | None
    l_star_over_R0: float | None
    boundary: bool | None
