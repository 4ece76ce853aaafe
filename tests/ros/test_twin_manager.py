"""The twin's lifecycle manager against a lost ~/change_state answer (Fast DDS drops a response
whose reader the server has not matched within 100 ms): the node's own transition event into
the goal state counts as the answer, and a transition that never happened still times out.

No DDS here: a fake node captures the manager's clients and its transition-event callback,
and a fake executor delivers the events a node would publish."""

import threading
from types import SimpleNamespace

import pytest

pytest.importorskip("lifecycle_msgs")

from wear_reducer.twin_manager import Manager  # noqa: E402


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


def _event(node, name, label):
    msg = SimpleNamespace(goal_state=SimpleNamespace(label=label))
    return lambda: node.callbacks[f"{name}/transition_event"](msg)


def _manager(timeout=2.0):
    node, ex = FakeNode(), FakeExecutor()
    m = Manager(node, ex, threading.Event(), service_timeout_s=timeout, transition_timeout_s=timeout)
    return m, node, ex


def test_an_answer_lost_after_the_transition_happened_counts_as_done():
    m, node, ex = _manager()
    t = m.remote("sim_node", lambda: None)
    fut = m._send(t, "activate")
    ex.actions = [_event(node, "sim_node", "activating"), _event(node, "sim_node", "active")]
    assert m._result(t, "activate", fut) is None
    assert m.lost_answers == 1 and node.clients["sim_node/change_state"].removed == [fut]


def test_an_answer_that_comes_is_used_and_not_counted_lost():
    m, node, ex = _manager()
    t = m.remote("sim_node", lambda: None)
    fut = m._send(t, "configure")
    ex.actions = [_event(node, "sim_node", "configuring"), _event(node, "sim_node", "inactive"),
                  lambda: fut.answer(True)]
    assert m._result(t, "configure", fut) is None
    assert m.lost_answers == 0


def test_a_failed_transition_is_still_a_failure():
    m, node, ex = _manager()
    t = m.remote("sim_node", lambda: None)
    fut = m._send(t, "configure")
    ex.actions = [_event(node, "sim_node", "configuring"), _event(node, "sim_node", "unconfigured"),
                  lambda: fut.answer(False)]
    assert "sim_node: configure failed" in m._result(t, "configure", fut)


def test_a_state_reached_before_the_request_does_not_count():
    """An event from before the request (the node was already inactive) is not the answer:
    without an answer or a new event the transition times out, named."""
    m, node, ex = _manager(timeout=0.3)
    t = m.remote("sim_node", lambda: None)
    _event(node, "sim_node", "inactive")()
    fut = m._send(t, "deactivate")
    assert m._result(t, "deactivate", fut) == "sim_node: no answer to deactivate after 0.3 s"
