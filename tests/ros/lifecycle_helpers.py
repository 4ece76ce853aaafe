"""A lifecycle client for the tests (importable from tests/ros, which conftest puts on the path):
a node on its own context, spun in a thread, driving nodes through lifecycle_msgs'
~/change_state and ~/get_state over DDS."""

import threading
import time

from sim_node_helpers import until


class Client:
    """A node of this test process on its own context, spun in a thread."""

    def __init__(self, domain_id=None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = rclpy.create_node("lifecycle_client", context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self._done = threading.Event()
        self._lock = threading.Lock()
        self.th = threading.Thread(target=self._loop, daemon=True)
        self.th.start()

    def _loop(self):
        while not self._done.is_set():
            with self._lock:
                self.ex.spin_once(timeout_sec=0.02)

    def call(self, srv_type, name, req, timeout=60.0, proc=None):
        with self._lock:
            cli = self.node.create_client(srv_type, name)
        until(cli.service_is_ready, 30, f"the service {name}")
        fut = cli.call_async(req)
        t0 = time.monotonic()
        while not fut.done():
            assert time.monotonic() - t0 < timeout, f"no answer from {name}"
            assert proc is None or proc.poll() is None, "the node process exited"
            time.sleep(0.02)
        return fut.result()

    def change(self, node, transition, proc=None) -> bool:
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        ids = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE}
        req = ChangeState.Request()
        if transition in ids:
            req.transition.id = ids[transition]
        else:  # by label, as `ros2 lifecycle set NODE shutdown`
            req.transition.label = transition
        return bool(self.call(ChangeState, f"/{node}/change_state", req, proc=proc).success)

    def state(self, node, proc=None) -> str:
        from lifecycle_msgs.srv import GetState

        return self.call(GetState, f"/{node}/get_state", GetState.Request(), proc=proc).current_state.label

    def close(self):
        import rclpy

        self._done.set()
        self.th.join(timeout=5)
        self.ex.shutdown(timeout_sec=1)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)
