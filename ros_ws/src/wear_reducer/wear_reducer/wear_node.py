"""wear_node: Archard tooth wear of the reducer (sim_core.wear) driven by the simulation.

    wear_node [--ros-args -p wear_acceleration:=1e8 ...]

* Mesh cycles: from ``/reducer/state`` (each message's sample times and its
  ``mesh_frequency``), i.e. simulation time x mesh frequency, times
  ``wear_acceleration`` (worn mesh cycles per simulated mesh cycle), capped at
  ``max_cycles``.  A time that goes backwards (sim_node restarted) starts a new
  epoch; the wear already accumulated is kept.
* Load: the mean sun-planet mesh force seen on ``/reducer/mesh_forces`` since the last
  update (all planets and samples); the nominal load of sim_core
  (``nominal_mesh_load`` at ``sun_torque_nm``) when none arrived.
* Every ``update_period_s`` (wall clock) the accumulated cycles go through
  :func:`sim_core.wear.advance_wear` (``n_blocks`` blocks per update) and the new
  WearState is published on ``/reducer/wear_state`` with reliable, transient-local QoS
  (latched: a late joiner gets the current state).  Wear depths only grow.

Per mesh the message carries the wear summary, the TVMS mean and harmonics of
:func:`sim_core.excitation.planetary_excitation` at the worn state (the series the
dynamics use; the ring mesh's phases are counted from the sun mesh's pitch passage as
there) and the backlash of :func:`sim_core.backlash.worn_backlash`.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
from rclpy.node import Node

from wear_reducer.params import Param, ParamError, declare, on_set, run_standalone

__all__ = ["WearNode", "PARAMS", "main"]

NODE_NAME = "wear_node"

PARAMS = (
    Param("wear_acceleration", "float", 1e6, "wear acceleration factor: worn mesh cycles per simulated mesh cycle",
          1.0, 1e15, "1"),
    Param("max_cycles", "float", 0.0, "stop wearing at this many mesh cycles; 0 = no limit", 1.0, 1e16, "1",
          zero_ok=True),
    Param("update_period_s", "float", 1.0, "wall-clock period of the Archard update and of the publication",
          0.05, 3600.0, "s"),
    Param("n_blocks", "int", 1, "Archard blocks per update (load sharing recomputed per block)", 1, 1000, "1"),
    Param("n_harmonics", "int", 10, "TVMS harmonics published per mesh", 1, 200, "1", read_only=True),
    Param("coefficient_m2_per_n", "float", 1.3e-21, "Archard wear coefficient k = K/H", 0.0, 1e-12, "m^2/N"),
    Param("sun_torque_nm", "float", 1000.0 / 3.0, "sun torque of the nominal load used when no mesh forces arrive",
          1e-6, 1e6, "N m"),
    Param("use_measured_load", "bool", True, "wear under the mean mesh force seen on /reducer/mesh_forces "
          "(false: always the nominal load)"),
    Param("base_backlash_m", "float", 5e-6, "healthy half clearance b of both meshes (b_bar x b_d)", 0.0, 1e-2, "m"),
    Param("initial_cycles", "float", 0.0, "mesh cycles of the state the node starts from (0: healthy)", 0.0, 1e16,
          "1", read_only=True),
)


class WearNode(Node):
    """The wear node; ``overrides`` as SimNode's.  Runs on simulation time (/clock)."""

    def __init__(self, overrides: dict | None = None, node_name: str = NODE_NAME, **kw):
        from rclpy.parameter import Parameter

        kw.setdefault("parameter_overrides", [Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        super().__init__(node_name, **kw)
        from sim_core.params import PlanetarySet, WearParams
        from sim_core.wear import advance_wear, initial_wear_state
        from wear_reducer_interfaces.msg import MeshForces, ReducerState, WearState

        from wear_reducer.topics import qos_profile

        cfg = declare(self, PARAMS, overrides)
        self._cfg = cfg
        try:
            self._wp = self._wear_params(cfg)
        except ValueError as exc:
            raise ParamError(str(exc)) from None
        self.pset = PlanetarySet()
        self._lock = threading.Lock()
        self.state = initial_wear_state(self.pset, self._wp.n_profile_points)
        if cfg["initial_cycles"] > 0:
            self.state = advance_wear(self.pset, self.state, cfg["initial_cycles"], self._wp)
        self._pending_cycles = 0.0  # accelerated cycles not yet through advance_wear
        self._force_sum = 0.0
        self._force_n = 0
        self._last_time: float | None = None
        self.sim_time = 0.0
        self.updates = 0
        self.last_load_n = float("nan")
        self.load_source = "nominal"
        self.pub = self.create_publisher(WearState, "/reducer/wear_state", qos_profile("latched", 1))
        self.create_subscription(ReducerState, "/reducer/state", self._on_state, qos_profile("reliable", 1000))
        self.create_subscription(MeshForces, "/reducer/mesh_forces", self._on_forces, qos_profile("reliable", 1000))
        on_set(self, PARAMS, self._apply)
        self._busy = threading.Lock()
        self.publish_state()  # the healthy (or initial) state, latched for late joiners
        # Updates run in a worker thread (wall clock): the executor keeps taking messages meanwhile.
        self._stop = threading.Event()
        self._worker = threading.Thread(target=self._work, name="wear_node-archard", daemon=True)
        self._worker.start()

    def _work(self) -> None:
        while not self._stop.wait(self._cfg["update_period_s"]):
            try:
                self.update()
            except Exception as exc:  # noqa: BLE001 - keep the node alive, say why
                try:
                    self.get_logger().error(f"wear update failed: {type(exc).__name__}: {exc}")
                except Exception:  # noqa: BLE001 - context gone while closing
                    return

    def close(self) -> None:
        self._stop.set()
        if self._worker.is_alive() and threading.current_thread() is not self._worker:
            self._worker.join(timeout=10)

    @staticmethod
    def _wear_params(cfg):
        from sim_core.params import WearParams

        return WearParams(coefficient_m2_per_n=cfg["coefficient_m2_per_n"], sun_torque_nm=cfg["sun_torque_nm"],
                          n_blocks=cfg["n_blocks"])

    def _apply(self, changes: dict) -> str | None:
        cand = {**self._cfg, **changes}
        try:
            wp = self._wear_params(cand)
        except ValueError as exc:
            return str(exc)
        with self._lock:
            self._cfg = cand
            self._wp = wp
        return None

    # -- inputs --------------------------------------------------------------------------
    def _on_state(self, msg) -> None:
        n = int(msg.num_samples)
        if n == 0 or len(msg.time) < n:
            return
        t1 = float(msg.time[n - 1])
        f = float(msg.mesh_frequency)
        with self._lock:
            t0 = self._last_time
            self._last_time = t1
            self.sim_time = t1
            if t0 is None or t1 <= t0 or not math.isfinite(f) or f <= 0:
                # first message or a new epoch: count from here (the first batch's own span too)
                t0 = float(msg.time[0]) if t0 is None or t1 <= t0 else t1
                if t0 >= t1:
                    return
            self._pending_cycles += (t1 - t0) * f * self._cfg["wear_acceleration"]

    def _on_forces(self, msg) -> None:
        from wear_reducer.msg_convert import mesh_forces_from_msg

        try:
            d = mesh_forces_from_msg(msg)
        except ValueError:
            return
        F = d["sun_planet_force"]
        if F.size:
            with self._lock:
                self._force_sum += float(F.sum())
                self._force_n += int(F.size)

    # -- update --------------------------------------------------------------------------
    def load_n(self) -> tuple[float, str]:
        """Mean measured sun-planet force [N] since the last update, else the nominal load."""
        from sim_core.wear import nominal_mesh_load

        cfg = self._cfg
        if cfg["use_measured_load"] and self._force_n:
            return self._force_sum / self._force_n, "measured"
        return nominal_mesh_load(self.pset, cfg["sun_torque_nm"]), "nominal"

    def update(self) -> None:
        """Advance the wear by the cycles accumulated since the last update and publish."""
        from sim_core.wear import advance_wear

        if not self._busy.acquire(blocking=False):
            return
        try:
            with self._lock:
                cycles = self._pending_cycles
                self._pending_cycles = 0.0
                load, src = self.load_n()
                self._force_sum, self._force_n = 0.0, 0
                cap = self._cfg["max_cycles"]
                wp = self._wp
            if cap > 0:
                cycles = min(cycles, max(0.0, cap - self.state.mesh_cycles))
            if cycles <= 0:
                return
            self.last_load_n, self.load_source = load, src
            if load > 0:
                self.state = advance_wear(self.pset, self.state, cycles, wp, load_n=load)
            else:  # no compressive load on average (teeth apart): cycles pass without wear
                from dataclasses import replace

                self.state = replace(self.state, mesh_cycles=self.state.mesh_cycles + cycles)
            self.updates += 1
            self.publish_state()
        finally:
            self._busy.release()

    def wear_message(self):
        from sim_core.backlash import worn_backlash
        from sim_core.excitation import planetary_excitation

        from wear_reducer.msg_convert import wear_state_to_msg

        st = self.state
        cfg = self._cfg
        ex = planetary_excitation(self.pset, st if st.mesh_cycles > 0 else None, cfg["n_harmonics"])
        bl = worn_backlash(cfg["base_backlash_m"], st)
        summ = st.summary()
        meshes = []
        for key in ("sun_planet", "planet_ring"):
            s = summ[key]
            meshes.append(dict(mesh=key, planet_index=-1, harmonic_amplitude=np.asarray(ex[key].amplitudes_n_per_m),
                               harmonic_phase=np.asarray(ex[key].phases_rad),
                               driver_wear_mean=s["driver_mean_m"], driver_wear_max=s["driver_max_m"],
                               driven_wear_mean=s["driven_mean_m"], driven_wear_max=s["driven_max_m"],
                               gap_mean=s["gap_mean_m"], mean_stiffness=float(ex[key].mean_n_per_m),
                               backlash=float(bl[key])))
        return wear_state_to_msg(self.sim_time, st.mesh_cycles, meshes, cfg["wear_acceleration"],
                                 st.contacts(self.pset))

    def publish_state(self) -> None:
        self.pub.publish(self.wear_message())


def main(argv=None) -> int:
    return run_standalone(lambda: WearNode(), argv, NODE_NAME)


if __name__ == "__main__":
    import sys

    sys.exit(main())
