"""Topic names, types and QoS of the twin: the contract between its nodes and the recorder.

Every node publishes on these names; ``recorder_node`` records all of them by default.
QoS: "reliable" (reliable, volatile, keep-last), "latched" (reliable, transient-local:
late joiners get the last message), "sensor" (best effort, keep-last).

Names.  The specs hold *canonical* names ("/reducer/state"): the keys of counts, QoS and
the recordings' readers.  Nodes create their publishers and subscriptions on the
*relative* name (:func:`rel`: "reducer/state"), which ROS resolves under the node's
namespace, so ``-r __ns:=/twin_a`` moves a whole twin to /twin_a/reducer/...; a recording
made under a namespace holds "/twin_a/reducer/state", which :func:`canonical` maps back.
``/clock`` and ``/diagnostics`` stay absolute, as ROS tools expect them (REP 2003 for the
clock): right for a twin alone on its ROS domain.  Twins that share a domain remap them
into their namespace (``-r /clock:=/twin_a/clock -r /diagnostics:=/twin_a/diagnostics``,
what ``wear-reducer twin --namespace twin_a`` does), so that their clocks do not mix.
"""

from __future__ import annotations

from typing import NamedTuple


class TopicSpec(NamedTuple):
    name: str
    type: str  # pkg/msg/Type
    qos: str  # "reliable" | "latched" | "sensor"
    description: str
    writers: tuple[str, ...] = ()  # the twin's nodes that publish it (wear_reducer.seal names other writers)


TWIN_TOPIC_SPECS = (
    TopicSpec("/clock", "rosgraph_msgs/msg/Clock", "reliable", "simulation time, published by sim_node after each chunk",
              ("sim_node",)),
    TopicSpec("/reducer/state", "wear_reducer_interfaces/msg/ReducerState", "reliable",
              "mesh and shaft relative displacements/velocities, batched samples", ("sim_node",)),
    TopicSpec("/reducer/mesh_forces", "wear_reducer_interfaces/msg/MeshForces", "reliable",
              "dynamic mesh forces per mesh and planet", ("sim_node",)),
    TopicSpec("/reducer/poincare", "wear_reducer_interfaces/msg/PoincareBatch", "reliable",
              "Poincare-section points, one per excitation period, batched per integration chunk", ("sim_node",)),
    TopicSpec("/reducer/wear_load", "wear_reducer_interfaces/msg/WearLoad", "reliable",
              "mean mesh loads of each wear block (sim_node -> wear_node)", ("sim_node",)),
    TopicSpec("/reducer/wear_state", "wear_reducer_interfaces/msg/WearState", "latched",
              "meshing cycles, wear depth, stiffness harmonics and backlash per mesh", ("wear_node",)),
    TopicSpec("/reducer/lyapunov", "wear_reducer_interfaces/msg/LyapunovEstimate", "reliable",
              "live model-free MLE estimate (analysis_node)", ("analysis_node",)),
    TopicSpec("/reducer/lyapunov_ground_truth", "wear_reducer_interfaces/msg/LyapunovEstimate", "reliable",
              "tangent-space MLE (sim_node, optional)", ("sim_node",)),
    TopicSpec("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "latched",
              "real-time factor and health of the nodes"),
    TopicSpec("/reducer/operating_point", "wear_reducer_interfaces/msg/OperatingPoint", "latched",
              "motor speed and torque against simulation time, into sim_node (drive_cycle_node, a vehicle's bag)",
              ("drive_cycle_node",)),
    TopicSpec("/reducer/sensors", "wear_reducer_interfaces/msg/SensorSamples", "reliable",
              "what a car's sensors read (resolver, ABS wheel speed, torque estimate), batched (sim_node, optional)",
              ("sim_node",)),
    TopicSpec("/reducer/wear_estimate", "wear_reducer_interfaces/msg/WearEstimate", "latched",
              "the observer's clearance and wear estimate from reducer/sensors only (wear_observer_node)",
              ("wear_observer_node",)),
    TopicSpec("/reducer/condition", "wear_reducer_interfaces/msg/ConditionIndicators", "latched",
              "condition indicators (TSA, RMS, kurtosis, FM0, FM4, NA4, sidebands) per window (condition_node)",
              ("condition_node",)),
)

# Control traffic of the twin (flow control, wall-clock stamps): not recorded.
CONTROL_TOPIC_SPECS = (
    TopicSpec("/twin/reader_progress", "wear_reducer_interfaces/msg/ReaderProgress", "reliable",
              "readiness and messages taken by each gated reader (sim_node's back-pressure)",
              ("recorder", "wear_node", "analysis_node", "wear_observer_node", "condition_node", "rerun_sink")),
)

TWIN_TOPICS = {t.name: t.type for t in TWIN_TOPIC_SPECS}
WRITERS = {t.name: t.writers for t in (*TWIN_TOPIC_SPECS, *CONTROL_TOPIC_SPECS)}
TWIN_QOS = {t.name: t.qos for t in TWIN_TOPIC_SPECS}
ABSOLUTE = ("/clock", "/diagnostics")  # kept absolute (remapped into a namespace when twins share a domain)
_CANONICAL = [t.name for t in (*TWIN_TOPIC_SPECS, *CONTROL_TOPIC_SPECS)]


def rel(name: str) -> str:
    """The name a node creates its endpoint on: relative for the twin's own topics (resolved
    under the node's namespace), absolute for /clock and /diagnostics and for anything else."""
    if name in ABSOLUTE or name not in _CANONICAL:
        return name
    return name.lstrip("/")


def canonical(name: str) -> str:
    """The canonical twin topic of a resolved name ("/twin_a/reducer/state" -> "/reducer/state",
    "/twin_a/clock" -> "/clock"), or the name itself when it is none of the twin's."""
    for c in _CANONICAL:
        if name == c or name == c.lstrip("/") or name.endswith(c):
            return c
    return name


def namespace_remappings(namespace: str) -> list[tuple[str, str]]:
    """(from, to) remappings of the absolute topics into ``namespace`` (twins that share a
    ROS domain): [("/clock", "/NS/clock"), ("/diagnostics", "/NS/diagnostics")]; none for the
    root namespace."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return [(t, f"{ns}{t}") for t in ABSOLUTE] if ns else []


def namespace_args(namespace: str, shared_domain: bool = True) -> list[str]:
    """ROS arguments (after --ros-args) that move a node into ``namespace``: its relative
    topics follow the namespace; with ``shared_domain``, /clock and /diagnostics are remapped
    into it too.  Empty for the root namespace."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    if not ns:
        return []
    out = ["-r", f"__ns:={ns}"]
    if shared_domain:
        for a, b in namespace_remappings(ns):
            out += ["-r", f"{a}:={b}"]
    return out


def keep_last(depth: int, reliable: bool = True, transient_local: bool = False):
    """The one QoS builder of the package: keep-last ``depth``, reliable or best effort,
    transient-local or volatile (what the twin, the recorder and the player all use)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(1, int(depth)),
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE)


def qos_profile(kind: str, depth: int = 10):
    """The rclpy QoSProfile of a QoS kind of this module ("reliable", "latched", "sensor")."""
    if kind == "reliable":
        return keep_last(depth)
    if kind == "latched":
        return keep_last(depth, transient_local=True)
    if kind == "sensor":
        return keep_last(depth, reliable=False)
    raise ValueError(f"qos kind = {kind!r} is invalid: allowed 'reliable', 'latched' or 'sensor'")
