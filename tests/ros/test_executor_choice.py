"""The executor of a node process (wear_reducer.framework.runtime.make_executor, issue #20 item 8).

wear_node and analysis_node run on rclpy's EventsExecutor (no Python wait-set rebuild per
callback); sim_node and the recorder keep the SingleThreadedExecutor (async services, MessageInfo);
WEAR_REDUCER_EXECUTOR=single forces it everywhere.  What the two nodes rely on is checked here on
an EventsExecutor in this process: a managed node configured and activated through its own
lifecycle, a sealed (raw) subscription fed by a sealed publisher, and a wall timer.  That the
whole twin records the same physics either way is test_twin_time's two-layout comparison (the
processes layout puts the two nodes on the EventsExecutor, the single layout runs everything on
one SingleThreadedExecutor).
"""

from __future__ import annotations

import time


def test_the_choice_and_its_override(ros_domain, monkeypatch):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from wear_reducer.framework.runtime import EXECUTOR_ENV, make_executor

    rclpy.init()
    try:
        monkeypatch.delenv(EXECUTOR_ENV, raising=False)
        ev = make_executor(events=True)
        assert not isinstance(ev, SingleThreadedExecutor) and type(ev).__name__ == "EventsExecutor"
        ev.shutdown()
        for ex in (make_executor(), make_executor(events=False)):
            assert isinstance(ex, SingleThreadedExecutor)
            ex.shutdown()
        monkeypatch.setenv(EXECUTOR_ENV, "single")
        ex = make_executor(events=True)
        assert isinstance(ex, SingleThreadedExecutor)
        ex.shutdown()
    finally:
        rclpy.shutdown()


def test_a_sealed_stream_timers_and_lifecycle_work_on_the_events_executor(ros_domain, monkeypatch):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn

    from wear_reducer.framework.runtime import EXECUTOR_ENV, make_executor, wall_timer
    from wear_reducer.messages.seal import ENV_KEY, new_key, sealed_publisher, sealed_subscription

    monkeypatch.delenv(EXECUTOR_ENV, raising=False)
    monkeypatch.setenv(ENV_KEY, new_key())
    rclpy.init()
    got: list[str] = []
    ticks: list[float] = []

    class Node(LifecycleNode):
        def on_configure(self, state):  # noqa: ARG002 - rclpy's signature
            self.sub = sealed_subscription(self, DiagnosticArray, "/executor_test/sealed",
                                           lambda m: got.append(m.header.frame_id), 10)
            self.timer = wall_timer(self, 0.02, lambda: ticks.append(time.monotonic()))
            return TransitionCallbackReturn.SUCCESS

    node = Node("executor_test")
    ex = make_executor(events=True)
    ex.add_node(node)
    try:
        node.trigger_configure()
        node.trigger_activate()
        pub = sealed_publisher(node, node.create_publisher(DiagnosticArray, "/executor_test/sealed", 10), "/executor_test/sealed")
        t_end = time.monotonic() + 10.0
        sent = 0
        while time.monotonic() < t_end and (len(got) < 5 or len(ticks) < 5):
            if sent < 5:
                pub.publish(DiagnosticArray())
                sent += 1
            ex.spin_once(timeout_sec=0.05)
        assert len(got) >= 5, got  # sealed on the way out, checked on the raw bytes on the way in
        assert all(f.startswith("seal1:") for f in got)  # the seal travels in header.frame_id
        assert len(ticks) >= 5
        assert node._state_machine.current_state[1] == "active"
    finally:
        ex.remove_node(node)
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown()
