"""Shared helpers of the replay and Rerun tests (no tests here).

``write_twin_recording`` writes a twin recording in-process with the project's own MCAP
sink (ROS 2 profile, the same bytes the recorder writes): a synthetic run whose signals are
known, so the analysis can be checked against them:

* sun-planet displacement of planet p: A(t) (1 + M sin(2 pi F_C t)) sin(2 pi F_M t + p), a mesh
  frequency F_M carrier amplitude-modulated at the carrier rotation frequency F_C (sidebands
  at F_M +- F_C), A growing with wear;
* forces = stiffness x displacement; one Poincare sample per mesh period; wear states with
  growing wear, falling stiffness and growing backlash; live MLE estimates.
"""

from __future__ import annotations

__test__ = False  # helpers only

import math
from pathlib import Path

import numpy as np

__all__ = ["F_M", "F_C", "DT", "N_PLANETS", "MOTOR_SPEED", "write_twin_recording", "twin_messages"]

Z_S, Z_R = 48, 96  # sim_core.mesh.params.PlanetarySet's sun and ring teeth
F_M = 480.0  # mesh frequency [Hz]
F_C = F_M / Z_R  # carrier rotation frequency: 5 Hz
MOTOR_SPEED = 2 * np.pi * F_M * (Z_S + Z_R) / (Z_S * Z_R)  # sun speed [rad/s] of that mesh frequency
MOD = 0.3
DT = 2e-4
N_PLANETS = 3
QOS_YAML = ("- history: keep_last\n  depth: 1000\n  reliability: reliable\n  durability: {dur}\n"
            "  deadline: {{sec: 0, nsec: 0}}\n  lifespan: {{sec: 0, nsec: 0}}\n  liveliness: automatic\n"
            "  liveliness_lease_duration: {{sec: 0, nsec: 0}}\n  avoid_ros_namespace_conventions: false")

TOPIC_TYPES = {
    "/reducer/state": "wear_reducer_interfaces/msg/ReducerState",
    "/reducer/mesh_forces": "wear_reducer_interfaces/msg/MeshForces",
    "/reducer/poincare": "wear_reducer_interfaces/msg/PoincareSample",
    "/reducer/wear_state": "wear_reducer_interfaces/msg/WearState",
    "/reducer/lyapunov": "wear_reducer_interfaces/msg/LyapunovEstimate",
}


def amplitude(t):
    return 1e-6 * (1.0 + 0.5 * t)


def x_sp(t, p):
    return amplitude(t) * (1 + MOD * np.sin(2 * np.pi * F_C * t)) * np.sin(2 * np.pi * F_M * t + p)


def v_sp(t, p):
    return np.gradient(x_sp(t, p), t) if np.ndim(t) and np.size(t) > 1 else \
        amplitude(t) * 2 * np.pi * F_M * np.cos(2 * np.pi * F_M * t + p)


def twin_messages(batches: int = 200, samples: int = 100, wear_every: int = 10):
    """(topic, log_time_ns, message) of a synthetic run, in publication order."""
    from wear_reducer.messages import convert as mc

    out = []
    p = np.arange(N_PLANETS)
    ns = 1_000_000_000
    period = 1.0 / F_M
    next_poincare = 0
    for b in range(batches):
        t = (b * samples + np.arange(samples)) * DT
        xs = np.column_stack([x_sp(t, q) for q in p])
        vs = np.column_stack([amplitude(t) * 2 * np.pi * F_M * np.cos(2 * np.pi * F_M * t + q) for q in p])
        xr, vr = -0.8 * xs, -0.8 * vs
        k = 5e8 * (1 - 1e-3 * b / batches)
        shafts = np.column_stack([np.full(samples, 1e-3), np.full(samples, -2e-3)])  # twist rates [rad/s]
        log = int(round(t[-1] * ns)) + 1
        out.append(("/reducer/state", log, mc.reducer_state_to_msg(
            t, xs, vs, xr, vr, np.cumsum(shafts, axis=0) * DT, shafts, ["input", "output"],
            motor_speed=MOTOR_SPEED, mesh_frequency=F_M)))
        out.append(("/reducer/mesh_forces", log + 1, mc.mesh_forces_to_msg(
            t, 1e3 + k * xs, 2e3 + k * 1.1 * (-xr), np.full_like(xs, k), np.full_like(xs, 1.1 * k))))
        while next_poincare * period <= t[-1]:
            tp = next_poincare * period
            out.append(("/reducer/poincare", int(round(tp * ns)) + 2, mc.poincare_to_msg(
                tp, next_poincare, period, 0.0, [float(x_sp(tp, q)) for q in p],
                [amplitude(tp) * 2 * np.pi * F_M * np.cos(q) for q in p], [-0.8 * x_sp(tp, q) for q in p],
                [0.0] * N_PLANETS, mesh_frequency=F_M)))
            next_poincare += 1
        if b % wear_every == wear_every - 1:
            i = b // wear_every + 1
            cyc = 1e11 * i
            meshes = [dict(mesh="sun_planet", driver_wear_mean=1e-7 * i, driver_wear_max=2e-7 * i,
                           driven_wear_mean=0.5e-7 * i, driven_wear_max=1e-7 * i, gap_mean=1e-7 * i,
                           mean_stiffness=5e8 - 1e6 * i, backlash=1e-5 + 1e-7 * i,
                           harmonic_amplitude=[5e7, 1e7], harmonic_phase=[0.0, 0.5]),
                      dict(mesh="planet_ring", driver_wear_mean=0.5e-7 * i, driver_wear_max=1e-7 * i,
                           driven_wear_mean=0.2e-7 * i, driven_wear_max=0.4e-7 * i, gap_mean=0.5e-7 * i,
                           mean_stiffness=6e8 - 5e5 * i, backlash=1e-5 + 0.5e-7 * i,
                           harmonic_amplitude=[3e7], harmonic_phase=[1.0])]
            out.append(("/reducer/wear_state", log + 3, mc.wear_state_to_msg(t[-1], cyc, meshes, wear_acceleration=1e8)))
            out.append(("/reducer/lyapunov", log + 4, mc.lyapunov_to_msg(
                t[-1], -0.5 + 0.01 * i, motion_class="periodic", window_duration=0.1, window_samples=1000,
                signal="sun_planet_displacement[0]", embedding_dimension=5, embedding_delay=DT, period=1)))
    return out


def write_twin_recording(folder: Path, batches: int = 200, samples: int = 100, chunk_size: int = 1 << 20) -> dict:
    """Write the synthetic run to folder/<name>_0.mcap; returns {"path", "counts", "messages"}."""
    from rclpy.serialization import serialize_message

    from wear_reducer.messages.ros2msg import schema_text
    from wear_reducer.recorder.mcap_sink import ChannelInfo, McapSink

    sink = McapSink(folder, chunk_size=chunk_size)
    for topic, ty in TOPIC_TYPES.items():
        dur = "transient_local" if topic == "/reducer/wear_state" else "volatile"
        sink.set_channel(ChannelInfo(topic, ty, schema_text(ty), offered_qos_profiles=QOS_YAML.format(dur=dur)))
    msgs = twin_messages(batches, samples)
    for topic, log, m in msgs:
        sink.write(topic, log, serialize_message(m))
    sink.close()
    counts = {}
    for topic, _, _ in msgs:
        counts[topic] = counts.get(topic, 0) + 1
    return {"path": sink.files[0], "counts": counts, "messages": msgs}


def write_foreign_mcap(path: Path, n: int = 20) -> None:
    """An MCAP from another source: profile '', json messages with a jsonschema schema."""
    import json

    from mcap.writer import Writer

    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="some-other-tool")
        sid = w.register_schema(name="example.Pose", encoding="jsonschema",
                                data=json.dumps({"type": "object", "properties": {"x": {"type": "number"}}}).encode())
        cid = w.register_channel(topic="/pose", message_encoding="json", schema_id=sid)
        for i in range(n):
            w.add_message(cid, log_time=i * 1000, publish_time=i * 1000, data=json.dumps({"x": i}).encode())
        w.finish()


def rrd_rows(path) -> dict:
    """Rows per entity path of an .rrd, read back with rerun's own reader (static chunks apart)."""
    from rerun.chunk import RrdReader

    rows, static = {}, {}
    for chunk in RrdReader(str(path)).stream():
        d = static if chunk.is_static else rows
        d[chunk.entity_path] = d.get(chunk.entity_path, 0) + chunk.num_rows
    return {"rows": rows, "static": static}


def rerun_cli() -> str:
    """The rerun executable itself (not the Python wrapper script, which does not pass signals on)."""
    import shutil
    import sys

    try:
        import rerun_cli as _cli

        exe = Path(_cli.__file__).resolve().parent / "rerun"
        if exe.is_file():
            return str(exe)
    except ImportError:
        pass
    exe = Path(sys.executable).with_name("rerun")
    return str(exe) if exe.exists() else (shutil.which("rerun") or "rerun")


def no_traceback(text: str) -> bool:
    return "Traceback (most recent call last)" not in text


def isclose(a, b, rel=1e-9):
    return math.isclose(a, b, rel_tol=rel)
