"""Measure the VDA 5050 vehicle targets of issue #29 on a loopback MQTT broker (amqtt, in this process):

1. each of the thesis' seven transports sent as an order to a simulated vehicle: the time from the
   order's receipt to the vehicle's first simulated window (its first wheel commands) at --speedup 1,
   then driven to its end (at 20x, to save time): nodeStates empty, the vehicle at the last node, its
   distance from it;
2. many vehicles taking random orders for a while: every message they send checked against the
   official JSON schema of its release (``../shared/data/interop/vda5050``).

    .venv/bin/python tools/agv_targets.py [--md bench/AGV.md] [--seconds 100] [--robots 16]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import random
import socket
import statistics
import threading
import time
from pathlib import Path

from topotrack.agv import make_vehicles
from topotrack.agv.link import AgvLoop, Link, topic_root
from topotrack.maps import load_map
from topotrack.outputs import atomic_text
from topotrack.planning.routes import plan_route
from topotrack.robot import load_profile
from topotrack.vda5050 import route_order

SCHEMAS = Path(__file__).resolve().parents[2] / "shared" / "data" / "interop" / "vda5050"
TRANSPORTS = (
    ("office", "M'", "B"),
    ("office", "J", "A5"),
    ("piping", "L", "C"),
    ("piping", "I", "T"),
    ("factory", "B", "K"),
    ("factory", "B", "H"),
    ("factory", "B", "E"),
)


def broker() -> int:
    from amqtt.broker import Broker

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    loop = asyncio.new_event_loop()
    up = threading.Event()

    def run():
        asyncio.set_event_loop(loop)

        async def go():
            b = Broker(
                {
                    "listeners": {"default": {"type": "tcp", "bind": f"127.0.0.1:{port}"}},
                    "plugins": {"amqtt.plugins.authentication.AnonymousAuthPlugin": {"allow_anonymous": True}},
                }
            )
            await b.start()
            up.set()

        loop.run_until_complete(go())
        loop.run_forever()

    threading.Thread(target=run, daemon=True).start()
    up.wait(20)
    return port


def client(port: int):
    import paho.mqtt.client as mqtt

    c = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2)
    c.connect("127.0.0.1", port)
    c.loop_start()
    return c


def transports(port: int) -> list[dict]:
    out = []
    sender = client(port)
    for name, a, b in TRANSPORTS:
        m = load_map(name)
        (v,) = make_vehicles(m, [a], mode="dynamic", faults="light")
        link = Link(v, topic_root("uagv", "2.1", v.manufacturer, v.serial))
        link.connect("127.0.0.1", port, load_profile())
        loop = AgvLoop([link], speedup=1.0)
        runner = threading.Thread(target=loop.run, daemon=True)
        runner.start()
        sender.publish(f"{link.root}/order", json.dumps(route_order(m, plan_route(m, a, b))), qos=1)
        t0 = time.time()
        while not loop.latencies_s and time.time() - t0 < 10:
            time.sleep(0.01)
        loop.speedup = 20.0
        while (v.driving or v._pending) and time.time() - t0 < 120:
            time.sleep(0.05)
        loop.stop.set()
        runner.join(5)
        link.close()
        out.append(
            {
                "case": f"{name} {a}→{b}",
                "latency_s": loop.latencies_s[0] if loop.latencies_s else None,
                "finished": v.node == b and not v.node_states and not v.errors,
                "error_m": math.dist(v.pose[:2], m.node(b).xy),
            }
        )
    sender.loop_stop()
    return out


def messages(port: int, robots: int, seconds: float) -> dict:
    import jsonschema

    m = load_map("office")
    names = [n.name for n in m.nodes]
    rng = random.Random(29)
    homes = rng.sample(names, robots)
    out = {}
    for version in ("2.0", "2.1", "3.0"):
        vehicles = make_vehicles(m, homes, version=version, serial_prefix=f"v{version}-")
        links = [Link(v, topic_root("uagv", version, v.manufacturer, v.serial), keep=True) for v in vehicles]
        for link in links:
            link.connect("127.0.0.1", port, load_profile())
        loop = AgvLoop(links, speedup=4.0)
        runner = threading.Thread(target=loop.run, daemon=True)
        runner.start()
        sender = client(port)
        t0 = time.time()
        while time.time() - t0 < seconds / 2:
            for link in links:
                v = link.vehicle
                if not v.driving and not v._pending:
                    goal = rng.choice([n for n in names if n != v.node])
                    order = route_order(
                        m, plan_route(m, v.node, goal), version=version, order_id=f"{v.serial}-{time.time():.3f}"
                    )
                    sender.publish(f"{link.root}/order", json.dumps(order), qos=1)
            time.sleep(0.5)
        loop.stop.set()
        runner.join(5)
        for link in links:
            link.close()
        sender.loop_stop()
        folder = SCHEMAS / {"2.0": "2.0.0", "2.1": "2.1.0", "3.0": "main"}[version]
        validators = {}
        bad = total = 0
        for link in links:
            for sub, msg in link.sent:
                name = "factsheet.json" if sub == "factsheet" and version == "2.0" else f"{sub}.schema"
                if sub not in validators:
                    validators[sub] = jsonschema.Draft202012Validator(json.loads((folder / name).read_text()))
                total += 1
                bad += any(True for _ in validators[sub].iter_errors(msg))
        out[version] = {
            "messages": total,
            "invalid": bad,
            "by_topic": {t: sum(s == t for link in links for s, _ in link.sent) for t in validators},
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--md", type=Path, default=None)
    ap.add_argument("--seconds", type=float, default=100.0)
    ap.add_argument("--robots", type=int, default=16)
    args = ap.parse_args()
    port = broker()
    rows = transports(port)
    msgs = messages(port, args.robots, args.seconds)
    lat = [r["latency_s"] for r in rows if r["latency_s"] is not None]
    lines = [
        "# VDA 5050 vehicles: measured targets (issue #29)",
        "",
        f"`tools/agv_targets.py` on a loopback amqtt broker, {time.strftime('%Y-%m-%d')}, this machine.",
        "",
        "| transport | order receipt → first window | finished (nodeStates empty, at the goal) | "
        "distance from the goal |",
        "| --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r['case']} | {r['latency_s'] * 1000:.1f} ms | {'yes' if r['finished'] else 'no'} | "
        f"{r['error_m'] * 1000:.1f} mm |"
        for r in rows
    ]
    lines += [
        "",
        f"Latency over the seven: median {statistics.median(lat) * 1000:.1f} ms, max {max(lat) * 1000:.1f} ms "
        "(--speedup 1, dynamic mode, light faults; the order's plan is made in that time).",
        "",
    ]
    for v, r in msgs.items():
        lines.append(
            f"- release {v}: {r['messages']} messages from {args.robots} vehicles taking random orders on the "
            f"office for {args.seconds / 2:g} s, {r['invalid']} invalid against the official schema ("
            + ", ".join(f"{t} {n}" for t, n in r["by_topic"].items())
            + ")"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if args.md:
        atomic_text(args.md, text)


if __name__ == "__main__":
    main()
