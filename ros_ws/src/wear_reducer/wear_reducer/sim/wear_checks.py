"""What sim_node takes as a WearState, even from its own wear node (issue #24 item 2).

A WearState changes the plant: its stiffness harmonics and worn gaps enter the model
(gear_set.dynamics_from_wear_message).  So a state is checked against the wear node's own
sequence before it is held for its block, and what fails is rejected and counted
(wear_reducer.messages.seal.Rejected), never applied and never a silent fallback:

* its block is one sim_node asked for: -1 (the starting state) or 0 <= b < the number of
  WearLoads published so far (wear_node answers a WearLoad with the state of that block);
* one state per block: a second one for a block that has one is rejected, as is one for a
  block already applied (a replay);
* wear only grows: the mesh cycles and each flank's largest wear depth are at least those
  of the last state taken for an earlier block (Archard's increments are >= 0, so a sum of
  them never falls; no tolerance is needed);
* the numbers are physical: finite; depths in [0, module] (a tooth worn deeper than a module
  has lost its working flank); the mean worn gap within [0, the two flanks' largest depths];
  backlash in [0, module]; the mean stiffness in (0, 2 x healthy] with finite harmonics of
  amplitude >= 0.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

__all__ = ["wear_state_problem"]

_DEPTHS = ("driver_wear_mean", "driver_wear_max", "driven_wear_mean", "driven_wear_max", "coast_driver_wear_mean",
           "coast_driver_wear_max", "coast_driven_wear_mean", "coast_driven_wear_max")
_MAXIMA = ("driver_wear_max", "driven_wear_max", "coast_driver_wear_max", "coast_driven_wear_max")


def _mesh_problem(key: tuple, w: Mapping[str, Any], module_m: float, healthy_mean_n_per_m: float) -> str:
    import numpy as np

    name = f"{key[0]}"
    for k in _DEPTHS:
        v = w.get(k, math.nan)
        if not (math.isfinite(v) and 0.0 <= v <= module_m):
            return f"{name}.{k} = {v!r} m: allowed [0, {module_m:g}] (the module)"
    gap = w.get("gap_mean", math.nan)
    if not (math.isfinite(gap) and 0.0 <= gap <= w["driver_wear_max"] + w["driven_wear_max"]):
        return (f"{name}.gap_mean = {gap!r} m: allowed [0, driver_wear_max + driven_wear_max = "
                f"{w['driver_wear_max'] + w['driven_wear_max']:.6g}]")
    b = w.get("backlash", math.nan)
    if not (math.isfinite(b) and 0.0 <= b <= module_m):
        return f"{name}.backlash = {b!r} m: allowed [0, {module_m:g}] (the module)"
    k_mean = w.get("mean_stiffness", math.nan)
    if not (math.isfinite(k_mean) and 0.0 < k_mean <= 2.0 * healthy_mean_n_per_m):
        return f"{name}.mean_stiffness = {k_mean!r} N/m: allowed (0, {2.0 * healthy_mean_n_per_m:.6g}] (2 x healthy)"
    amp, ph = np.asarray(w.get("harmonic_amplitude", ())), np.asarray(w.get("harmonic_phase", ()))
    if not (np.all(np.isfinite(amp)) and np.all(amp >= 0.0) and np.all(np.isfinite(ph))):
        return f"{name}: stiffness harmonics not finite or with a negative amplitude"
    fl = w.get("flanks")
    if fl:
        for fk, fv in fl.items():
            if not _finite(fv):
                return f"{name}.flanks.{fk}: not finite"
    return ""


def _finite(v: Any) -> bool:
    """Every number in ``v`` (a number, an array, or tuples, lists and dicts of them) is finite."""
    import numpy as np

    if isinstance(v, dict):
        return all(_finite(x) for x in v.values())
    if isinstance(v, (tuple, list)):
        return all(_finite(x) for x in v)
    return bool(np.all(np.isfinite(np.asarray(v, dtype=float))))


def wear_state_problem(d: Mapping[str, Any], *, blocks_published: int | None, held: Mapping[int, Any],
                       applied_through: int, last: Mapping[str, Any] | None, module_m: float,
                       healthy_means: Mapping[str, float]) -> str:
    """'' when the WearState ``d`` (messages.fields.wear_state_fields) may be held for its
    block, else why not (module docstring).  ``blocks_published``: WearLoads sim_node has
    published (None before its stream starts: no sequence yet, only the content is checked);
    ``held``: states held by block, not yet applied; ``applied_through``: the last block
    applied (-1: none); ``last``: the last state taken for an earlier block."""
    b = d["block_index"]
    if b < -1:
        return f"block_index = {b}: allowed -1 (the start) or a block >= 0"
    if b >= 0 and blocks_published is not None:
        if b >= blocks_published:
            return f"block {b}: no WearLoad of it was published (blocks 0 to {blocks_published - 1} so far)"
        if b in held or b <= applied_through:
            return f"a second WearState for block {b}"
    c = d["mesh_cycles"]
    if not (math.isfinite(c) and c >= 0.0):
        return f"mesh_cycles = {c!r}: allowed a finite count >= 0"
    if not (math.isfinite(d["wear_acceleration"]) and d["wear_acceleration"] > 0.0):
        return f"wear_acceleration = {d['wear_acceleration']!r}: allowed > 0"
    for key, w in d["meshes"].items():
        why = _mesh_problem(key, w, module_m, healthy_means.get(key[0], math.inf))
        if why:
            return why
    if last is not None and b > last["block_index"]:
        if c < last["mesh_cycles"]:
            return f"mesh_cycles {c:.9g} below the {last['mesh_cycles']:.9g} of block {last['block_index']}"
        for key, w in d["meshes"].items():
            prev = last["meshes"].get(key)
            if prev is None:
                continue
            for k in _MAXIMA:
                if w[k] < prev[k]:
                    return (f"{key[0]}.{k} {w[k]:.6g} m below the {prev[k]:.6g} m of block {last['block_index']}: "
                            "wear does not heal")
    return ""
