"""Simulated vehicles on an MQTT broker (``topotrack agv``): each vehicle a VDA 5050 client on
``<interface>/v<major>/<manufacturer>/<serial>/…`` — it subscribes to ``order`` and ``instantActions``,
publishes ``connection`` (retained, ONLINE, with a retained CONNECTIONBROKEN as its last will, OFFLINE when
it stops), ``factsheet`` (retained), ``state`` (on every event and at least every second) and
``visualization`` — and one loop advancing every vehicle's simulation in windows of real time × speedup.

MQTT through paho-mqtt (the ``vda5050`` extra).
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..vda5050.mqtt import paho, topic_root
from .reports import connection_message, factsheet_message, state_message, visualization_message
from .vehicle import Vehicle

__all__ = ["Link", "AgvLoop", "topic_root"]

#: How often a vehicle's simulation advances [s of wall time], and how often it sends state and visualization.
WINDOW_S = 0.05
STATE_EVERY_S = 1.0
VISUALIZATION_EVERY_S = 0.2


@dataclass
class Link:
    """One vehicle's MQTT client; received messages wait in ``inbox`` as (wall time, subtopic, payload)."""

    vehicle: Vehicle
    root: str
    sent: list[tuple[str, dict[str, Any]]] = field(default_factory=list)
    inbox: queue.Queue = field(default_factory=queue.Queue)
    keep: bool = False  # record every message sent in ``sent`` (tests, the bench)
    wake: threading.Event = field(default_factory=threading.Event)  # set on every message received

    def connect(self, host: str, port: int, profile) -> None:
        mqtt = paho()
        self.client = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id=f"topotrack-{self.vehicle.serial}")
        will = connection_message(self.vehicle, "CONNECTIONBROKEN")
        self.client.will_set(f"{self.root}/connection", json.dumps(will), qos=1, retain=True)
        ready = threading.Event()
        self.client.on_connect = lambda c, u, flags, rc, props: (
            c.subscribe([(f"{self.root}/order", 1), (f"{self.root}/instantActions", 1)]),
            ready.set(),
        )
        self.client.on_message = lambda c, u, m: (
            self.inbox.put((time.perf_counter(), m.topic.rsplit("/", 1)[-1], m.payload)),
            self.wake.set(),
        )
        self.client.connect(host, port)
        self.client.loop_start()
        if not ready.wait(10.0):
            raise ConnectionError(f"no answer from the MQTT broker at {host}:{port}")
        self.publish("connection", connection_message(self.vehicle, "ONLINE"), retain=True)
        self.publish("factsheet", factsheet_message(self.vehicle, profile), retain=True)

    def publish(self, sub: str, msg: dict[str, Any], retain: bool = False):
        info = self.client.publish(f"{self.root}/{sub}", json.dumps(msg), qos=1 if retain else 0, retain=retain)
        if self.keep:
            self.sent.append((sub, msg))
        return info

    def close(self) -> None:
        """Say OFFLINE (waiting up to 2 s for the broker to have it), then disconnect: the network loop runs
        until the disconnection is sent, so the socket closes here and not when it is collected."""
        info = self.publish("connection", connection_message(self.vehicle, "OFFLINE"), retain=True)
        try:
            info.wait_for_publish(timeout=2.0)
        except (RuntimeError, ValueError):
            pass  # not connected any more: the broker has the last will instead
        self.client.disconnect()
        self.client.loop_stop()


class AgvLoop:
    """Advances every vehicle in windows of ``WINDOW_S`` wall seconds × ``speedup`` simulated, handling what
    each received first; ``latencies_s``: from an order's arrival to its vehicle's first simulated window."""

    def __init__(self, links: list[Link], speedup: float = 1.0, log: Callable[[str], None] | None = None):
        self.links, self.speedup, self.log = links, speedup, log or (lambda s: None)
        self.stop = threading.Event()
        self.latencies_s: list[float] = []
        self._last_state = {id(k): 0.0 for k in links}
        self._last_vis = {id(k): 0.0 for k in links}
        self._advanced: set[int] = set()

    def _handle(self, link: Link) -> bool:
        """The link's received messages; returns whether a state should be sent now."""
        v, send = link.vehicle, False
        while True:
            try:
                t_in, sub, payload = link.inbox.get_nowait()
            except queue.Empty:
                return send
            try:
                msg = json.loads(payload)
            except (ValueError, UnicodeDecodeError):
                msg = None
            send = True
            if sub == "order":
                ok = v.on_order(msg)
                self.log(
                    f"{v.serial}: order {msg.get('orderId') if isinstance(msg, dict) else '?'} "
                    f"{'accepted' if ok else 'refused: ' + v.errors[-1]['errorDescription']}"
                )
                if ok:
                    self._first_window(link, t_in)
            elif sub == "instantActions":
                v.on_instant_actions(msg)

    def _first_window(self, link: Link, t_in: float) -> None:
        """The accepted order's first window at once (its first wheel commands), not at the next tick."""
        link.vehicle.advance(WINDOW_S * self.speedup)
        self.latencies_s.append(time.perf_counter() - t_in)
        self._advanced.add(id(link))

    def step(self) -> None:
        """One window for every vehicle."""
        now = time.perf_counter()
        for link in self.links:
            v = link.vehicle
            send = self._handle(link)
            events = [] if id(link) in self._advanced else v.advance(WINDOW_S * self.speedup)
            self._advanced.discard(id(link))
            if events:
                self.log(f"{v.serial}: {', '.join(events)} at {v.node}")
            if send or events or now - self._last_state[id(link)] >= STATE_EVERY_S:
                link.publish("state", state_message(v))
                self._last_state[id(link)] = now
            if now - self._last_vis[id(link)] >= VISUALIZATION_EVERY_S:
                link.publish("visualization", visualization_message(v))
                self._last_vis[id(link)] = now

    def _early(self) -> None:
        """Messages handled as they arrive, between windows (an order's first window at once)."""
        for link in self.links:
            if self._handle(link):
                link.publish("state", state_message(link.vehicle))
                self._last_state[id(link)] = time.perf_counter()

    def run(self, duration_s: float | None = None) -> None:
        """Window after window until ``stop`` is set (or ``duration_s`` of wall time has passed), handling
        each message the moment it arrives."""
        wake = threading.Event()
        for link in self.links:
            link.wake = wake
        t0 = next_t = time.perf_counter()
        while not self.stop.is_set() and (duration_s is None or time.perf_counter() - t0 < duration_s):
            now = time.perf_counter()
            if now >= next_t:
                self.step()
                next_t = max(next_t + WINDOW_S, now)
            elif wake.wait(next_t - now):
                wake.clear()
                self._early()
