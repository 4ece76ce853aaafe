"""The paper's published numbers, in one place (Shi et al., Mathematics 2025, 13, 2885).

Figures, CLI defaults and tests import them from here.  They are reference values, not
model inputs: where the model departs from them, docs/reproduction.md and
docs/mesh-physics.md say why (the guide in ../shared/docs/paper-guide.md lists the
paper's defects; none of these values is one of them).
"""

from __future__ import annotations

__all__ = ["K_SUN_PLANET_N_PER_M", "K_PLANET_RING_N_PER_M", "TABLE4_MEAN_STIFFNESS_N_PER_M", "TABLE5_BACKLASH",
           "WEAR_CHECKPOINTS"]

#: Table 3: mean mesh stiffness of the healthy sun-planet mesh [N/m]
K_SUN_PLANET_N_PER_M = 3.824e8
#: Table 3: mean mesh stiffness of the healthy planet-ring mesh [N/m]
K_PLANET_RING_N_PER_M = 7.922e8

#: The wear states of Tables 4 and 5, in mesh cycles
WEAR_CHECKPOINTS = (2e10, 2e11, 2e12)

#: Table 4: mean mesh stiffness (sun-planet, planet-ring) [N/m] after N mesh cycles (0: healthy)
TABLE4_MEAN_STIFFNESS_N_PER_M: dict[float, tuple[float, float]] = {
    0.0: (K_SUN_PLANET_N_PER_M, K_PLANET_RING_N_PER_M),
    2e10: (3.809e8, 7.901e8),
    2e11: (3.796e8, 7.880e8),
    2e12: (3.612e8, 7.691e8),
}

#: Table 5: dimensionless backlash b / b_d after N mesh cycles (0: healthy)
TABLE5_BACKLASH: dict[float, float] = {0.0: 1.0, 2e10: 1.1, 2e11: 1.2, 2e12: 2.0}
