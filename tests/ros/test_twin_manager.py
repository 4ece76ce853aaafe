"""The twin's lifecycle manager against a lost ~/change_state answer (Fast DDS drops a response
whose reader the server has not matched within 100 ms): the node's own transition events after
the request tell the outcome (into the goal: done; anywhere else: failed), an older event does
not count, a shutdown is told only by its answer, and a transition that never happened still
times out.

No DDS here: a fake node captures the manager's clients and its transition-event callback,
and a fake executor delivers the events a node would publish."""

import threading
from types import SimpleNamespace

import pytest

pytest.importorskip("lifecycle_msgs")

from wear_reducer.orchestration.manager import Manager  # noqa: E402


class FakeFuture:
    def __init__(self):
        self._done, self._result = False, None

    def done(self):
        return self._done

    def result(self):
        return self._result

    def answer(self, success):
        self._done, self._result = True, SimpleNamespace(success=success)


class FakeClient:
    def __init__(self):
        self.sent, self.removed = [], []

    def call_async(self, req):
        f = FakeFuture()
        self.sent.append((req, f))
        return f

    def remove_pending_request(self, f):
        self.removed.append(f)

    def service_is_ready(self):
        return True


class FakeNode:
    def __init__(self):
        self.clients, self.callbacks = {}, {}

    def create_client(self, srv_type, name):
        return self.clients.setdefault(name, FakeClient())

    def create_subscription(self, msg_type, topic, cb, depth):
        self.callbacks[topic] = cb


class FakeExecutor:
    """Each spin_once runs the next scripted action (an event, an answer) if any."""

    def __init__(self):
        self.actions = []

    def spin_once(self, timeout_sec=None):
        if self.actions:
            self.actions.pop(0)()


def _event(node, name, start, goal):
    msg = SimpleNamespace(start_state=SimpleNamespace(label=start), goal_state=SimpleNamespace(label=goal))
    return lambda: node.callbacks[f"{name}/transition_event"](msg)


def _sent(what, timeout=2.0):
    """A manager with sim_node as a remote target, ``what`` sent to it: (m, node, ex, t, fut)."""
    node, ex = FakeNode(), FakeExecutor()
    m = Manager(node, ex, threading.Event(), service_timeout_s=timeout, transition_timeout_s=timeout)
    t = m.remote("sim_node", lambda: None)
    return m, node, ex, t, m._send(t, what)


def test_an_answer_lost_after_the_transition_happened_counts_as_done():
    m, node, ex, t, fut = _sent("activate")
    ex.actions = [_event(node, "sim_node", "inactive", "activating"), _event(node, "sim_node", "activating", "active")]
    assert m._result(t, "activate", fut) is None
    assert m.lost_answers == 1 and node.clients["sim_node/change_state"].removed == [fut]


def test_an_answer_that_comes_is_used_and_not_counted_lost():
    m, node, ex, t, fut = _sent("configure")
    ex.actions = [_event(node, "sim_node", "unconfigured", "configuring"),
                  _event(node, "sim_node", "configuring", "inactive"), lambda: fut.answer(True)]
    assert m._result(t, "configure", fut) is None
    assert m.lost_answers == 0


def test_a_failed_transition_is_still_a_failure():
    m, node, ex, t, fut = _sent("configure")
    ex.actions = [_event(node, "sim_node", "unconfigured", "configuring"),
                  _event(node, "sim_node", "configuring", "unconfigured"), lambda: fut.answer(False)]
    assert "sim_node: configure failed" in m._result(t, "configure", fut)


@pytest.mark.parametrize("goal", ["unconfigured", "errorprocessing"])
def test_a_failed_transition_whose_answer_is_lost_is_a_failure_at_once(goal):
    """The callback failed (back to unconfigured) or raised (errorprocessing): the events say
    so, without waiting for the transition timeout."""
    m, node, ex, t, fut = _sent("configure", timeout=30.0)
    ex.actions = [_event(node, "sim_node", "unconfigured", "configuring"), _event(node, "sim_node", "configuring", goal)]
    assert "sim_node: configure failed" in m._result(t, "configure", fut)
    assert m.lost_answers == 1


def test_events_from_before_the_request_do_not_count():
    """An older event still queued (configuring -> inactive, from the configure) is not the
    answer to a deactivate: without an answer or its own events it times out, named."""
    m, node, ex, t, fut = _sent("deactivate", timeout=0.3)
    ex.actions = [_event(node, "sim_node", "configuring", "inactive")]
    assert m._result(t, "deactivate", fut) == "sim_node: no answer to deactivate after 0.3 s"


def test_a_shutdown_is_not_told_by_its_events():
    """shutdown ends in finalized whether its callback succeeded or failed (rcl_lifecycle):
    only the answer tells."""
    m, node, ex, t, fut = _sent("shutdown", timeout=0.3)
    ex.actions = [_event(node, "sim_node", "inactive", "shuttingdown"),
                  _event(node, "sim_node", "shuttingdown", "finalized")]
    assert m._result(t, "shutdown", fut) == "sim_node: no answer to shutdown after 0.3 s"
