"""The dynamic mesh load as a function of mesh phase, per flank (issue #13, item 3).

Archard wear per contact pass is linear in the pair's line load: with Hertz contact,
p_mean = pi p_0 / 4 = F' / (2 a_H) and the sliding distance is 2 a_H |U_1 - U_2| / U_1,
so dh = k_w F' |U_1 - U_2| / U_1 (sim_core.mesh.wear, Eqs. 11-15): a_H cancels.  The mean
wear per mesh cycle at a profile point is therefore the wear at the *mean* load that the
mesh carries at the phase when that point is in contact, up to the load sharing between
pairs, which is linear in the load only while no wear gap separates them.  So a block's
dynamic load enters the wear through one number per mesh-phase bin and flank: the mean
of max(F, 0) (drive flank) and of max(-F, 0) (coast flank) over the block's steps.

Phase: the model's tau in mesh cycles (from the drive pitch passage of planet 0; each
planet counted on its own mesh phase); a drive-flank contact position s of a mesh is in
contact at tau(s) = (s - s_pitch) / p_b + offset (mod 1), offset = 0 for the sun-planet
mesh and gamma_rs for the planet-ring mesh (sim_core.mesh.excitation).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from sim_core.mesh.geometry import MeshGeometry

__all__ = ["flank_load_sums", "phase_of_path", "load_on_path", "FlankLoadBlock"]


def flank_load_sums(force: npt.ArrayLike, phase_index: npt.ArrayLike, n_bins: int,
                    planet_phase_cycles: npt.ArrayLike = (0.0,),
                    steps_per_period: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per mesh-phase bin: the mesh-cycle weighted sums of max(F, 0) and of max(-F, 0)
    [units of F], shape (2, n_bins), and the mesh cycles counted in each bin, (n_bins,).

    force (steps, P): mesh forces of P planets (P = 1: all alike) at the step phase indices
    phase_index (steps,) of a period of ``steps_per_period`` = n steps (default n_bins), n >=
    n_bins; step index i lies in bin i n_bins // n; planet j's own bin is that bin less
    planet_phase_cycles[j] n_bins (rounded to the nearest bin, a half bin up, within 1e-9 of a
    bin so that a phase one ulp either side of it picks the same bin).

    Weights (Eq. PL1 of docs/wear-flanks.md): wear accrues per mesh cycle, so each period
    counts once in each bin whatever its step count: a sample weighs 1 / (the steps of a
    period in its bin).  The count is then the mesh cycles the bin saw, and sums / count the
    mesh-cycle mean load, also over chunks of different step counts (issue #20, item 6)."""
    f = np.asarray(force, dtype=float)
    if f.ndim == 1:
        f = f[:, None]
    k = np.asarray(phase_index, dtype=np.int64)
    ph = np.broadcast_to(np.asarray(planet_phase_cycles, dtype=float), (f.shape[1],))
    n = n_bins if steps_per_period is None else int(steps_per_period)
    if k.shape != (f.shape[0],):
        raise ValueError(f"phase_index {k.shape} is invalid: allowed one index per row of force {f.shape}")
    if n < n_bins:
        raise ValueError(f"steps_per_period = {n} is invalid: allowed >= n_bins = {n_bins}")
    if k.size and (k.min() < 0 or k.max() >= n):
        raise ValueError(f"phase_index is invalid: allowed indices in [0, {n - 1}] (steps_per_period)")
    bin_of_step = np.arange(n) * n_bins // n
    per_bin = np.bincount(bin_of_step, minlength=n_bins)  # steps of a period in each bin
    weight_of_step = 1.0 / per_bin[bin_of_step]
    shifts = np.floor(ph * n_bins + 0.5 + 1e-9).astype(np.int64) % n_bins
    return _flank_load_sums(np.ascontiguousarray(f), k, bin_of_step, weight_of_step, shifts, n_bins)


@njit(cache=True)
def _flank_load_sums(f: np.ndarray, k: np.ndarray, bin_of_step: np.ndarray, weight_of_step: np.ndarray,
                     shifts: np.ndarray, n_bins: int) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """One pass of flank_load_sums (its docstring): per planet, the bins' sums in row order,
    then added to the totals, the order of the numpy bincounts it replaces (the same bits):
    sim_node calls it on every chunk, where six bincounts per planet and mesh cost 11 % of
    the node's time."""
    sums = np.zeros((2, n_bins))
    count = np.zeros(n_bins)
    tmp = np.zeros((3, n_bins))
    for j in range(f.shape[1]):
        tmp[:] = 0.0
        s = shifts[j]
        for i in range(f.shape[0]):
            b = bin_of_step[k[i]] - s
            if b < 0:
                b += n_bins
            w = weight_of_step[k[i]]
            x = f[i, j]
            tmp[0, b] += w * (x if x > 0.0 else 0.0)
            tmp[1, b] += w * (-x if -x > 0.0 else 0.0)
            tmp[2, b] += w
        for b in range(n_bins):
            sums[0, b] += tmp[0, b]
            sums[1, b] += tmp[1, b]
            count[b] += tmp[2, b]
    return sums, count


def phase_of_path(geom: MeshGeometry, s: npt.ArrayLike, offset_cycles: float = 0.0,
                  flank: str = "drive") -> np.ndarray:
    """tau(s) in [0, 1): the model's mesh phase at which position s of the flank's line of
    action is in contact.  Drive: (s - s_pitch) / p_b + offset.  Coast: the pairs run the
    other way (from s_end), and the coast pitch passage is
    sim_core.dynamics.coupling.COAST_PITCH_OFFSET_CYCLES after the drive one:
    (s_pitch - s) / p_b + 1/2 + offset."""
    x = (np.asarray(s, dtype=float) - geom.s_pitch) / geom.base_pitch
    if flank == "coast":
        x = -x + 0.5
    elif flank != "drive":
        raise ValueError(f"flank = {flank!r} is invalid: allowed 'drive' or 'coast'")
    return np.asarray((x + offset_cycles) % 1.0)


def load_on_path(geom: MeshGeometry, s: npt.ArrayLike, phase_load: npt.ArrayLike,
                 offset_cycles: float = 0.0, flank: str = "drive") -> np.ndarray:
    """The mesh load [N] on ``flank`` at the instants when each position s of its line of
    action is in contact: ``phase_load`` (n_bins,) on the bins k / n_bins of the model's
    mesh cycle, read periodically (linear between bins)."""
    w = np.asarray(phase_load, dtype=float)
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("phase_load is invalid: allowed a 1-D sequence of >= 2 finite loads >= 0 N")
    tau = phase_of_path(geom, s, offset_cycles, flank)
    x = np.arange(w.size) / w.size
    return np.interp(tau, x, w, period=1.0)


class FlankLoadBlock:
    """The per-phase flank loads of one wear block, accumulated over its chunks.

    :meth:`add` takes a chunk's sums and weights (:func:`flank_load_sums`, as
    :class:`sim_core.dynamics.stream.Chunk` carries them); :meth:`means` gives the mean load per
    bin over the block's mesh cycles, {"sun_planet": (2, n_bins), "planet_ring": ...} [N],
    the ``phase_load_n`` of :func:`sim_core.mesh.wear.wear_rates`.  Every chunk of a block must
    use the same bins."""

    def __init__(self) -> None:
        self._sp: np.ndarray | None = None
        self._rp: np.ndarray | None = None
        self._count: np.ndarray | None = None

    def add(self, sun_planet_sums: np.ndarray, planet_ring_sums: np.ndarray, count: np.ndarray) -> None:
        if self._sp is None or self._rp is None or self._count is None:
            self._sp = np.array(sun_planet_sums, dtype=float)
            self._rp = np.array(planet_ring_sums, dtype=float)
            self._count = np.array(count, dtype=float)
            return
        if np.shape(sun_planet_sums) != self._sp.shape or np.shape(planet_ring_sums) != self._rp.shape or \
                np.shape(count) != self._count.shape:
            raise ValueError(f"flank load bins {np.shape(sun_planet_sums)}, {np.shape(planet_ring_sums)}, "
                             f"{np.shape(count)} are invalid: allowed the block's {self._sp.shape}, {self._rp.shape}, "
                             f"{self._count.shape}")
        self._sp += sun_planet_sums
        self._rp += planet_ring_sums
        self._count += count

    @property
    def mesh_cycles(self) -> float:
        """Mesh cycles summed over bins / bins (per planet counted), 0 when empty."""
        return 0.0 if self._count is None else float(self._count.mean())

    def means(self) -> dict[str, np.ndarray]:
        if self._sp is None or self._rp is None or self._count is None:
            raise ValueError("flank load block is empty: allowed means() after one add()")
        c = np.where(self._count > 0, self._count, 1.0)
        return {"sun_planet": self._sp / c, "planet_ring": self._rp / c}
