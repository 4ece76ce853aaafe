"""sim_node's outputs (a mixin of :class:`wear_reducer.sim_node.SimNode`): the messages of a
chunk, the ground truth on ``reducer/lyapunov_ground_truth`` (a separate integration from
a copy of the state) and the node's ``/diagnostics``."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from wear_reducer.messages.topics import (
    TOPIC_CLOCK,
    TOPIC_FORCES,
    TOPIC_OPERATING_POINT,
    TOPIC_POINCARE,
    TOPIC_SENSORS,
    TOPIC_STATE,
    TOPIC_TRUTH,
)

__all__ = ["SimReports"]

if TYPE_CHECKING:
    from sim_core.dynamics.stream import Chunk
    from wear_reducer.sim.state import SimNodeState as _Host
else:
    _Host = object  # a plain mixin at run time; for the type checker, SimNode's state


class SimReports(_Host):
    """Chunk messages, ground truth and diagnostics of sim_node; the node's state lives in SimNode."""

    def _publish(self, c: Chunk) -> None:
        from sim_core.dynamics.stream import SHAFT_NAMES
        from wear_reducer.messages.convert import (
            mesh_forces_to_msg,
            poincare_batch_to_msg,
            reducer_state_to_msg,
            stamp_from_seconds,
        )

        cfg = self._cfg
        s = c.samples
        n = len(s)
        if n:
            B = cfg["samples_per_message"]
            parts = max(1, math.ceil(n / B))
            edges = [round(i * n / parts) for i in range(parts + 1)]  # equal parts, fixed by n alone
            stiff = cfg["publish_stiffness"]
            for a, b in zip(edges[:-1], edges[1:]):
                sl = slice(a, b)
                self.pub_state.publish(reducer_state_to_msg(
                    s.t_s[sl], s.sun_planet_m[sl], s.sun_planet_m_s[sl], s.planet_ring_m[sl],
                    s.planet_ring_m_s[sl], s.shaft_rad[sl], s.shaft_rad_s[sl], SHAFT_NAMES,
                    c.motor_speed_rad_s, c.mesh_frequency_hz))
                self.published[TOPIC_STATE] += 1
                if cfg["publish_forces"]:
                    self.pub_forces.publish(mesh_forces_to_msg(
                        s.t_s[sl], c.sun_planet_force_n[sl], c.planet_ring_force_n[sl],
                        c.sun_planet_stiffness_n_per_m[sl] if stiff else None,
                        c.planet_ring_stiffness_n_per_m[sl] if stiff else None))
                    self.published[TOPIC_FORCES] += 1
            self.samples_published += n
        if self.sensors is not None and c.signals is not None:
            self._publish_sensors(c)
        every = cfg["poincare_every"]
        if every and len(c.poincare):
            keep = np.nonzero(c.poincare_period_index % every == 0)[0]
            if keep.size:
                from sim_core.dynamics.stream import StateSamples

                p = c.poincare
                pts = StateSamples(*(getattr(p, f)[keep] for f in StateSamples.__dataclass_fields__))
                self.pub_poincare.publish(poincare_batch_to_msg(
                    pts, int(c.poincare_period_index[keep[0]]), every, 1.0 / c.mesh_frequency_hz, 0.0,
                    SHAFT_NAMES, c.motor_speed_rad_s, c.mesh_frequency_hz, model_revision=self.model_revision,
                    model_since_period=self.model_since_period))
                self.published[TOPIC_POINCARE] += 1
        self.pub_clock.publish(self._Clock(clock=stamp_from_seconds(c.end_s)))
        self.published[TOPIC_CLOCK] += 1


    def _publish_sensors(self, c: Any) -> None:
        """The sensors' readings of the chunk (sim_core.monitoring.sensors) on reducer/sensors, batched as the state."""
        from sim_core.monitoring.sensors import SensorSamples
        from wear_reducer.messages.sensors import sensor_samples_to_msg

        bank = self.sensors
        assert bank is not None  # _publish calls this only with the sensors
        r = bank.measure(c.signals, c.planet_ring_force_n if bank.spec.housing is not None else None)
        n = len(r)
        if not n:
            return
        B = self._cfg["samples_per_message"]
        parts = max(1, math.ceil(n / B))
        edges = [round(i * n / parts) for i in range(parts + 1)]
        for a, b in zip(edges[:-1], edges[1:]):
            part = SensorSamples(*(getattr(r, f)[a:b] for f in SensorSamples.__dataclass_fields__))  # housing: [a:b] or empty
            self.pub_sensors.publish(sensor_samples_to_msg(part))
            self.published[TOPIC_SENSORS] += 1

    def _ground_truth(self, chunk: Any) -> None:
        """Ground truth independent of the live path: the model integrated separately from a copy
        of the current state (the run goes on unchanged), ``ground_truth_transient_periods`` to
        let a transient die, then the tangent-space (Benettin) exponent and the period of its
        own Poincare points over ``ground_truth_periods`` (sim_core's classify, as the sweep)."""
        from sim_core.analysis.classify import classify, motion_of
        from sim_core.analysis.tangent import benettin
        from sim_core.dynamics.stroboscopic import StroboscopicMap
        from wear_reducer.messages.convert import lyapunov_to_msg

        st = self.stepper
        cfg = self._cfg
        periods = cfg["ground_truth_periods"]
        try:
            smap = StroboscopicMap(st.dyn, st.op, self.settings)
            y = np.array(st.y)
            if cfg["ground_truth_transient_periods"]:
                y = smap.orbit(y, cfg["ground_truth_transient_periods"])[-1]
            pts = smap.orbit(y, periods)
            r = benettin(st.dyn, st.op, self.settings, periods=periods, transient_periods=0, y0=y)
            cls = classify(pts, r.per_period) if len(pts) >= 34 else None
            motion, period = motion_of(cls, r.per_period)
            T = 1.0 / self.mesh_frequency_hz
            per_s = cfg["lyapunov_units"] == "1/s"
            self.pub_truth.publish(lyapunov_to_msg(
                st.time_s, r.per_second if per_s else r.per_period, motion_class=motion, method="tangent_space",
                units="1/s" if per_s else "1/T_ex", window_duration=periods * T, window_samples=periods,
                signal="tangent vector of the model state (Benettin)", period=period))
            self.published[TOPIC_TRUTH] += 1
        except Exception as exc:  # noqa: BLE001 - e.g. divergence of the tangent run: report it
            self.get_logger().warning(f"ground truth failed: {exc}")

    def publish_diagnostics(self) -> None:
        """``/diagnostics`` now; at the end of a run (finished, diverged, failed) also the
        ``report_file``."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        from wear_reducer.messages.convert import stamp_from_seconds

        level, msg, vals = self.diagnostics_values()
        s = DiagnosticStatus(level=level, name=f"{self.get_name()}: integrator", message=msg,
                             hardware_id=self.get_fully_qualified_name(),
                             values=[KeyValue(key=k, value=v) for k, v in vals.items()])
        a = DiagnosticArray(status=[s])
        a.header.stamp = stamp_from_seconds(self.stepper.time_s)
        try:
            self.pub_diag.publish(a)
        except Exception:  # noqa: BLE001 - context shut down while closing
            pass
        from wear_reducer.messages.status import ENDED

        if self.status in ENDED:
            self.write_report()

    def write_report(self) -> None:
        """The diagnostics as JSON in ``report_file`` (written whole, then renamed): a
        latched /diagnostics sample dies with the process when a subscriber had not yet
        matched it (a short run on a loaded machine); a file does not."""
        import json
        import os
        import threading

        path = self._cfg.get("report_file", "")
        if not path:
            return
        level, msg, vals = self.diagnostics_values()
        tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"  # the timer and the integration thread both write
        try:
            with open(tmp, "w") as f:
                lv = int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)
                json.dump({**vals, "level": lv, "message": msg, "rejected": self.rejected.as_list()}, f, indent=1)
            os.replace(tmp, path)
        except OSError as exc:  # a full disk: no half file, no stray temporary one
            try:
                os.unlink(tmp)
            except OSError:
                pass
            self.get_logger().warning(f"report_file {path!r} not written: {exc}")

    def diagnostics_values(self) -> tuple[Any, str, dict[str, str]]:
        """(level as DiagnosticStatus takes it, message, key-value pairs) of the node's diagnostics."""
        from diagnostic_msgs.msg import DiagnosticStatus

        st = self.stepper
        cfg = self._cfg
        level = DiagnosticStatus.OK
        msg = self.status if not self.waiting else f"{self.status} ({self.waiting})"
        if self.error is not None:
            level, msg = DiagnosticStatus.ERROR, f"{self.status}, integration stopped: {self.error}"
        elif self.rejected.total:
            level, msg = DiagnosticStatus.WARN, f"{msg}; rejected {self.rejected.text()}"
        elif cfg["real_time_factor"] > 0 and self.status == "running" and \
                0 < self.real_time_factor < 0.8 * cfg["real_time_factor"]:
            level, msg = DiagnosticStatus.WARN, (f"running below the target real-time factor "
                                                 f"({self.real_time_factor:.3g} < {cfg['real_time_factor']:g})")
        vals = {
            "status": self.status, "waiting": self.waiting, "real_time_factor": f"{self.real_time_factor:.6g}",
            "target_real_time_factor": f"{cfg['real_time_factor']:g}", "sim_time_s": f"{st.time_s:.9g}",
            "duration_s": f"{cfg['duration_s']:g}",
            "omega_m": f"{st.op.omega_m:.9g}", "motor_speed_rpm": f"{self.motor_speed_rad_s * 30 / math.pi:.6g}",
            "mesh_frequency_hz": f"{self.mesh_frequency_hz:.9g}", "decimation": str(self.decimation),
            "sample_rate_hz": f"{self.mesh_frequency_hz * st.settings.steps_per_period / self.decimation:.9g}",
            "steps_per_period": str(st.settings.steps_per_period), "period_index": str(st.periods_total),
            "samples_published": str(self.samples_published),
            "messages_published": str(self.published[TOPIC_STATE]),
            "poincare_published": str(self.published[TOPIC_POINCARE]), "wear_blocks": str(self.wear_blocks),
            "wear_states_applied": str(self.wear_applied),
            "wear_updates_unmeasurable": str(self.wear_updates_unmeasurable),
            "model_revision": str(self.model_revision), "resets": str(self.resets),
            "reader_restarts": str(self.gate.restarts()),
            "wait_wall_s": ", ".join(f"{k} {v:.3f}" for k, v in self.wait_wall_s.items()),
            "wait_and_check_wall_s": ", ".join(f"{k} {v:.3f}" for k, v in self.check_wall_s.items()),
            "backlash_sun_planet": f"{st.dyn.backlash.sun_planet:.9g}",
            "backlash_planet_ring": f"{st.dyn.backlash.planet_ring:.9g}",
            "k_sun_planet_mean_n_per_m": f"{st.dyn.sun_planet.mean_n_per_m:.9g}",
            "k_planet_ring_mean_n_per_m": f"{st.dyn.planet_ring.mean_n_per_m:.9g}",
            "wear_mesh_cycles": f"{self._wear['mesh_cycles']:.6g}" if self._wear else "0",
            "start_wear_cycles": f"{self.start_wear_cycles:.6g}",
            **self.rejected.values(),
            "sealed": str(self.seal.enforced).lower(),
        }
        if cfg["operating_point_input"]:
            vals["operating_point_samples"] = str(self.input_received)
            vals["operating_point_dropped"] = str(self.input_buffer.dropped +
                                                  self.rejected.on(TOPIC_OPERATING_POINT))
            vals["operating_point_schedule_builds"] = str(self.input_buffer.builds)
            vals["operating_point_final_until_s"] = f"{self.input_buffer.final_until():.9g}"
        return level, msg, vals
