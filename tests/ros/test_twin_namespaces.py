"""Two twins in two namespaces on one ROS domain: each keeps to its own topics.

``wear-reducer twin --namespace NS`` moves every node (and the recorder) under /NS and remaps
/clock and /diagnostics into it.  Two twins at different operating points run at the same
time on the same domain; each recording must hold only its own twin's messages, its clock
and its diagnostics included, and the replay must read it as a twin recording.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

RUN = ["--scenario", "steady", "--sim-duration", "0.4", "--no-progress", "--no-report",
       "--set", "analysis_node.window_periods=100", "--set", "analysis_node.estimate_every_periods=100"]


def _start(env, logs: Path, name: str, *extra):
    e = dict(env)
    e["WEAR_REDUCER_TWIN_ENV"] = "1"
    return subprocess.Popen([sys.executable, "-m", "wear_reducer.twin", "--logs", str(logs), "--run-name", name,
                             *extra], env=e, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def test_two_twins_in_two_namespaces_share_a_domain(ros_env, tmp_path):
    from mcap.reader import make_reader

    from wear_reducer.recording.read import decode_twin, read_recording

    omega = {"twin_a": 0.16, "twin_b": 0.30}
    # twin_b also passes ROS arguments through to its nodes: use_sim_time off (the twin's default is on)
    extra = {"twin_a": [], "twin_b": ["--ros-args", "-p", "use_sim_time:=false"]}
    procs = {ns: _start(ros_env, tmp_path, ns, *RUN, "--omega-m", str(om), "--namespace", ns, *extra[ns])
             for ns, om in omega.items()}
    for ns, p in procs.items():
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, (ns, out[-2000:], err[-2000:])
    freq = {}
    for ns in omega:
        from sim_core.dynamics.params import ReducerDynamics
        from sim_core.dynamics.scaling import scales

        freq[ns] = scales(ReducerDynamics()).mesh_frequency_rad_s(omega[ns]) / (2 * np.pi)
    for ns in omega:
        other = next(o for o in omega if o != ns)
        files = sorted((tmp_path / ns / "mcap").glob("*.mcap"))
        assert files
        topics, hardware, mesh_f, stamps = set(), set(), set(), []
        from mcap_ros2.decoder import DecoderFactory

        dec = DecoderFactory()
        for f in files:
            with open(f, "rb") as fh:
                for schema, ch, m in make_reader(fh).iter_messages():
                    topics.add(ch.topic)
                    if ch.topic.endswith("/diagnostics"):
                        msg = dec.decoder_for("cdr", schema)(m.data)
                        hardware.update(s.hardware_id for s in msg.status)
                        if any(s.hardware_id.endswith("/wear_node") for s in msg.status):
                            stamps.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
                    if ch.topic.endswith("/reducer/state"):
                        msg = dec.decoder_for("cdr", schema)(m.data)
                        mesh_f.add(round(msg.mesh_frequency, 6))
        # every recorded topic is this twin's, /clock and /diagnostics included
        assert all(t.startswith(f"/{ns}/") for t in topics), topics
        assert {f"/{ns}/clock", f"/{ns}/diagnostics", f"/{ns}/reducer/state", f"/{ns}/reducer/poincare",
                f"/{ns}/reducer/wear_state", f"/{ns}/reducer/lyapunov"} <= topics
        assert not any(other in t for t in topics)
        # diagnostics from every node of this twin, none from the other's
        assert {f"/{ns}/sim_node", f"/{ns}/wear_node", f"/{ns}/analysis_node"} <= hardware, hardware
        assert all(h.startswith(f"/{ns}/") for h in hardware), hardware
        # the nodes' clock: simulated time by default (a stamp within the run's 0.4 s), the wall
        # clock with the passed-through -p use_sim_time:=false
        assert stamps
        assert all(t < 10.0 for t in stamps) if ns == "twin_a" else all(t > 1e9 for t in stamps), stamps
        # its own operating point only
        assert mesh_f == {round(freq[ns], 6)}
        # the replay reads it as a twin recording, under its namespace
        d = decode_twin(read_recording(tmp_path / ns / "mcap"))
        assert d.state is not None and d.state["time"][0] > 0
        assert d.lyapunov.get("/reducer/lyapunov"), "the live verdicts, found under the namespace"
        assert abs(d.mesh_frequency - freq[ns]) < 1e-6 * freq[ns]


def test_namespace_is_validated(ros_env, tmp_path):
    p = _start(ros_env, tmp_path, "bad", *RUN, "--namespace", "9lives")
    _, err = p.communicate(timeout=60)
    assert p.returncode == 2 and "--namespace" in err and "allowed" in err
