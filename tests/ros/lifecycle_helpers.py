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
        self._clients = {}
        self.th = threading.Thread(target=self._loop, daemon=True)
        self.th.start()

    def _loop(self):
        while not self._done.is_set():
            with self._lock:
                self.ex.spin_once(timeout_sec=0.02)

    def _client(self, srv_type, name):
        """One client per service, kept: a new client's response reader has to be discovered
        by the server again, and Fast DDS drops a response whose reader it has not matched
        within 100 ms ("client will not receive response"): a busy machine loses answers."""
        key = (srv_type, name)
        with self._lock:
            if key not in self._clients:
                self._clients[key] = self.node.create_client(srv_type, name)
            return self._clients[key]

    def call(self, srv_type, name, req, timeout=60.0, proc=None, resend_s=None):
        """The service's answer.  ``resend_s``: an idempotent request (get_state) is sent
        again when no answer came within that many seconds (its response may have been
        dropped, above); a transition is sent once (see :meth:`change`)."""
        cli = self._client(srv_type, name)
        until(cli.service_is_ready, 30, f"the service {name}")
        fut = cli.call_async(req)
        t0 = t_sent = time.monotonic()
        while not fut.done():
            now = time.monotonic()
            assert now - t0 < timeout, f"no answer from {name}"
            assert proc is None or proc.poll() is None, "the node process exited"
            if resend_s is not None and now - t_sent > resend_s:
                with self._lock:
                    cli.remove_pending_request(fut)
                fut, t_sent = cli.call_async(req), now
            time.sleep(0.02)
        return fut.result()

    def change(self, node, transition, proc=None, seal=None) -> bool:
        """Request ``transition`` of ``node``; ``seal``: a wear_reducer.messages.seal.Seal with the twin's
        run key, for a twin's node (which takes only sealed requests)."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        from wear_reducer.orchestration.manager import GOAL

        ids = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE, "cleanup": Transition.TRANSITION_CLEANUP}
        req = ChangeState.Request()
        if transition in ids:
            req.transition.id = ids[transition]
        else:  # by label, as `ros2 lifecycle set NODE shutdown`
            req.transition.label = transition
        if seal is not None:
            req.transition.label = seal.token(node.rsplit("/", 1)[-1], req.transition.id, time.time_ns())
        goal = GOAL.get(transition)
        cli = self._client(ChangeState, f"/{node}/change_state")
        until(cli.service_is_ready, 30, f"the service /{node}/change_state")
        start = self.state(node, proc)  # its get_state answered: the node is up and discovered
        fut = cli.call_async(req)
        t0, back = time.monotonic(), None
        while not fut.done():
            now = time.monotonic()
            assert now - t0 < 60, f"no answer from /{node}/change_state"
            assert proc is None or proc.poll() is None, "the node process exited"
            if now - t0 > 5:  # no answer yet: it may have been lost (see _client); ask the state
                s = self.state(node, proc)
                done = goal is not None and start != goal and s == goal
                back = (back or now) if s == start else None  # failed: back where it started
                if done or (back is not None and now - back > 3):
                    with self._lock:
                        cli.remove_pending_request(fut)
                    return done
                time.sleep(0.5)
            time.sleep(0.02)
        return bool(fut.result().success)

    def state(self, node, proc=None) -> str:
        from lifecycle_msgs.srv import GetState

        return self.call(GetState, f"/{node}/get_state", GetState.Request(), proc=proc,
                         resend_s=2.0).current_state.label

    def close(self):
        import rclpy

        self._done.set()
        self.th.join(timeout=5)
        self.ex.shutdown(timeout_sec=1)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)
