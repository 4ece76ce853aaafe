"""Per-period excitation tables of the reducer models (sim_core.dynamics.equations).

The RK4 step divides the excitation period exactly (h = T_ex / n, T_ex = 2 pi /
Omega_m in tau), so every excitation (TVMS, transmission error, profile errors) is read
from a per-period table at the 2n half-step phases k / (2n) of the period instead of
being recomputed by trigonometry.  One table row is a :data:`sim_core.dynamics.equations.SYM_ROW`
(kappa_sp, kappa_rp, E sin_sp, E sin_rp, the coast stiffnesses and the four flank errors)
for the symmetric model, a (12, N) block of :data:`sim_core.dynamics.equations.GEN_ROWS` per planet for
the general model.  Without ``ReducerDynamics.flanks`` (the paper's model) the coast
stiffness is the drive one and the errors are 0.  The model objects (sim_core.dynamics.models)
choose between them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from sim_core.dynamics.params import ReducerDynamics
from sim_core.dynamics.scaling import Scales, scales, stiffness_ratio
from sim_core.mesh.fourier import cosine_series

if TYPE_CHECKING:
    from sim_core.dynamics.params import StiffnessSeries

__all__ = ["sym_excitation_at", "gen_excitation_at", "sym_tables", "gen_tables", "table_phases"]


def _kappa(series: StiffnessSeries, s: Scales, phase: npt.ArrayLike) -> np.ndarray:
    m, a, ph = stiffness_ratio(series, s)
    return cosine_series(m, a, ph, phase)


def _flanks(dyn: ReducerDynamics, mesh: str, drive: StiffnessSeries, s: Scales,
            phase: np.ndarray, kd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kappa_coast, e_drive / b_d, e_coast / b_d) of one mesh at ``phase``; ``kd`` the
    drive kappa already evaluated (the coast one without flanks: the same array)."""
    fl = getattr(dyn.flanks, mesh) if dyn.flanks is not None else None
    zero = np.zeros(phase.shape)
    if fl is None:
        return kd, zero, zero
    kc = kd if fl.coast_stiffness is None else _kappa(fl.coast_stiffness, s, phase)
    b_d = dyn.displacement_scale_m
    ed = zero if fl.drive_error.is_zero else fl.drive_error.evaluate(phase) / b_d
    ec = zero if fl.coast_error.is_zero else fl.coast_error.evaluate(phase) / b_d
    return kc, ed, ec


def sym_excitation_at(dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
    """Rows (..., 10) = SYM_ROW at mesh-cycle phases."""
    s = scales(dyn)
    phase = np.asarray(phase, dtype=float)
    te = dyn.transmission_error
    out = np.empty(phase.shape + (10,))
    out[..., 0] = _kappa(dyn.sun_planet, s, phase)
    out[..., 1] = _kappa(dyn.planet_ring, s, phase)
    out[..., 2] = te.amplitude * np.sin(2 * np.pi * phase + te.phase_sun_rad)
    out[..., 3] = te.amplitude * np.sin(2 * np.pi * phase + te.phase_ring_rad)
    out[..., 4], out[..., 6], out[..., 7] = _flanks(dyn, "sun_planet", dyn.sun_planet, s, phase, out[..., 0])
    out[..., 5], out[..., 8], out[..., 9] = _flanks(dyn, "planet_ring", dyn.planet_ring, s, phase, out[..., 1])
    return out


def gen_excitation_at(dyn: ReducerDynamics, phase: npt.ArrayLike) -> np.ndarray:
    """Blocks (..., 12, N) = GEN_ROWS of the general model at mesh-cycle phases of planet 0
    (the flank data of dyn.flanks on each planet's own mesh phase)."""
    s = scales(dyn)
    phase = np.asarray(phase, dtype=float)
    te = dyn.transmission_error
    pm = dyn.planet_meshes()
    out = np.empty(phase.shape + (12, len(pm)))
    for j, m in enumerate(pm):
        ph = phase - m["phase_cycles"]
        out[..., 0, j] = _kappa(m["sun_planet"], s, ph)
        out[..., 1, j] = _kappa(m["planet_ring"], s, ph)
        out[..., 2, j] = te.amplitude * np.sin(2 * np.pi * ph + te.phase_sun_rad)
        out[..., 3, j] = te.amplitude * np.cos(2 * np.pi * ph + te.phase_sun_rad)
        out[..., 4, j] = te.amplitude * np.sin(2 * np.pi * ph + te.phase_ring_rad)
        out[..., 5, j] = te.amplitude * np.cos(2 * np.pi * ph + te.phase_ring_rad)
        out[..., 6, j], out[..., 8, j], out[..., 9, j] = _flanks(dyn, "sun_planet", m["sun_planet"], s, ph,
                                                                 out[..., 0, j])
        out[..., 7, j], out[..., 10, j], out[..., 11, j] = _flanks(dyn, "planet_ring", m["planet_ring"], s, ph,
                                                                   out[..., 1, j])
    return out


def table_phases(n_steps: int) -> np.ndarray:
    """The 2n + 1 half-step phases k / (2n), k = 0..2n, of one period."""
    return np.arange(2 * n_steps + 1) / (2.0 * n_steps)


def sym_tables(dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
    """(2n+1, 10) table at phases k/(2n), k = 0..2n (the last row repeats the first)."""
    return np.ascontiguousarray(sym_excitation_at(dyn, table_phases(n_steps)))


def gen_tables(dyn: ReducerDynamics, n_steps: int) -> np.ndarray:
    """(2n+1, 12, N) table of the general model."""
    return np.ascontiguousarray(gen_excitation_at(dyn, table_phases(n_steps)))


_phases = table_phases
