"""The live fleet on an MQTT broker (``topotrack fleet --broker``): the traffic control (:class:`~.live.LiveFleet`)
reads every vehicle's ``state`` on ``<interface>/v<major>/<manufacturer>/<serial>/state`` and publishes its
orders on ``…/order`` — VDA 5050 vehicles, real ones or ``topotrack agv``'s, drive the jobs.

MQTT through paho-mqtt (the ``vda5050`` extra).
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Callable
from typing import Any

from ..vda5050.mqtt import paho, topic_root
from .live import LiveFleet

__all__ = ["FleetLink", "TICK_S"]

#: how often the traffic control looks again when no state came in [s of wall time]
TICK_S = 0.1


class FleetLink:
    """``fleet``'s MQTT client. ``sent``: every order published, in order, as ``(serial, message)``."""

    def __init__(
        self,
        fleet: LiveFleet,
        *,
        interface: str = "uagv",
        version: str = "2.1",
        manufacturer: str = "topotrack",
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.fleet, self.interface, self.version, self.manufacturer = fleet, interface, version, manufacturer
        self.log = log or (lambda s: None)
        self.inbox: queue.Queue = queue.Queue()
        self.sent: list[tuple[str, dict[str, Any]]] = []
        self.stop = threading.Event()
        self._serials = {r.serial for r in fleet.robots}

    def connect(self, host: str, port: int) -> None:
        mqtt = paho()
        self.client = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id=f"topotrack-fleet-{id(self):x}")
        ready = threading.Event()
        pattern = f"{topic_root(self.interface, self.version, self.manufacturer, '+')}/state"
        self.client.on_connect = lambda c, u, flags, rc, props: (c.subscribe(pattern, qos=1), ready.set())
        self.client.on_message = lambda c, u, m: self.inbox.put((m.topic.split("/")[-2], m.payload))
        self.client.connect(host, port)
        self.client.loop_start()
        if not ready.wait(10.0):
            raise ConnectionError(f"no answer from the MQTT broker at {host}:{port}")

    def _publish(self, orders: list[tuple[str, dict[str, Any]]]) -> None:
        for serial, msg in orders:
            root = topic_root(self.interface, self.version, self.manufacturer, serial)
            self.client.publish(f"{root}/order", json.dumps(msg), qos=1)
            self.sent.append((serial, msg))
            self.log(
                f"{serial}: order {msg['orderId']} update {msg['orderUpdateId']}: "
                f"{' - '.join(n['nodeId'] for n in msg['nodes'] if n['released'])}"
            )

    def run(self, duration_s: float, until_done: bool = False) -> float:
        """Control the fleet for ``duration_s`` wall seconds (``until_done``: or until every job is released
        and done); returns the wall time it ran [s]."""
        t0 = time.perf_counter()
        while not self.stop.is_set():
            t = time.perf_counter() - t0
            if t >= duration_s or (until_done and self._all_done()):
                break
            try:
                serial, payload = self.inbox.get(timeout=TICK_S)
            except queue.Empty:
                self._publish(self.fleet.step(time.perf_counter() - t0))
                continue
            if serial not in self._serials:
                continue
            try:
                msg = json.loads(payload)
            except (ValueError, UnicodeDecodeError):
                continue
            self._publish(self.fleet.on_state(serial, msg, time.perf_counter() - t0))
        return time.perf_counter() - t0

    def _all_done(self) -> bool:
        f = self.fleet
        return (
            not f.jobs
            and not f.pending
            and all(
                r.failed or (r.job is None and r.stretch is None and not r.route and r.target in (None, r.node))
                for r in f.robots
            )
        )

    def close(self) -> None:
        self.client.disconnect()
        self.client.loop_stop()
