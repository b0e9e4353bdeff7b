"""The test's own rclpy node in a context and domain of its own, and what it waits on."""
from __future__ import annotations

import threading
import time


class Inbox:
    """Messages of one subscription, waited on with a predicate."""

    def __init__(self):
        self.messages: list = []
        self._condition = threading.Condition()

    def __call__(self, msg) -> None:
        with self._condition:
            self.messages.append(msg)
            self._condition.notify_all()

    def wait_for(self, predicate=lambda msg: True, timeout: float = 20.0, after: int = 0):
        """First message (from index ``after`` on) satisfying ``predicate``, or fail."""
        deadline = time.monotonic() + timeout
        with self._condition:
            while True:
                for msg in self.messages[after:]:
                    if predicate(msg):
                        return msg
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(f"no matching message within {timeout} s "
                                         f"({len(self.messages) - after} others arrived)")
                self._condition.wait(remaining)

    def mark(self) -> int:
        with self._condition:
            return len(self.messages)


class Probe:
    """The test's own rclpy node, in its own context on the test's domain, spun in a thread."""

    def __init__(self, domain: int):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node("fibration_test_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()


    def subscribe(self, msg_type, topic: str, qos=10) -> Inbox:
        inbox = Inbox()
        self.node.create_subscription(msg_type, topic, inbox, qos)
        return inbox

    def publisher(self, msg_type, topic: str, qos=10):
        publisher = self.node.create_publisher(msg_type, topic, qos)
        deadline = time.monotonic() + 10.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)  # publishing before discovery completes would drop the message
        return publisher

    def call(self, srv_type, name: str, request=None, timeout: float = 60.0):
        client = self.node.create_client(srv_type, name)
        try:
            assert client.wait_for_service(timeout_sec=20.0), f"service {name} not available"
            done = threading.Event()
            future = client.call_async(request if request is not None else srv_type.Request())
            future.add_done_callback(lambda _: done.set())
            assert done.wait(timeout), f"service {name} did not answer within {timeout} s"
            return future.result()
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        import rclpy

        self.executor.shutdown(timeout_sec=5.0)
        # the spin thread may be inside spin_once still: destroying the node under it raised
        # InvalidHandle from the thread at the end of a benchmark run
        self._thread.join(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)



def fresh_call(probe: "Probe", index: int, timeout: float = 60.0, prefix: str = "client",
               node: str = "/fibration_planner"):
    """One ~/plan call from a client node of its own, spun by an executor of its own (a node
    destroyed while a shared executor spins it can kill that executor's thread): (response or
    None, seconds)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    client_node = rclpy.create_node(f"{prefix}_{index}", context=probe.context)
    executor = SingleThreadedExecutor(context=probe.context)
    executor.add_node(client_node)
    client = client_node.create_client(Trigger, f"{node}/plan")
    try:
        if not client.wait_for_service(timeout_sec=60.0):
            return None, float("nan")
        began = time.monotonic()
        future = client.call_async(Trigger.Request())
        executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            return None, time.monotonic() - began
        return future.result(), time.monotonic() - began
    finally:
        executor.shutdown()
        client_node.destroy_client(client)
        client_node.destroy_node()



def repeat_while(probe: Probe, publisher, msg, period: float = 0.1):
    """Publish msg every period until the returned timer is cancelled: one best-effort sample
    may be lost, a stream of them is not."""
    publisher.publish(msg)
    return probe.node.create_timer(period, lambda: publisher.publish(msg))

