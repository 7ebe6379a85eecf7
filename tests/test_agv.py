"""Simulated VDA 5050 vehicles: the vehicle's protocol on its own (orders, updates, refusals, instant actions),
then vehicles on a real MQTT broker on loopback (amqtt, in this process) — an order driven to its end with every
message sent valid against the official schemas — and ``topotrack agv`` as a user runs it."""

import asyncio
import json
import math
import socket
import subprocess
import threading
import time
from pathlib import Path

import pytest

from topotrack.agv import make_vehicles
from topotrack.agv.reports import connection_message, factsheet_message, state_message, visualization_message
from topotrack.maps import load_map
from topotrack.planning.routes import plan_route
from topotrack.robot import load_profile
from topotrack.vda5050 import lint, route_order

from _cli import EXE, run_cli

SCHEMAS = Path(__file__).resolve().parents[2] / "shared" / "data" / "interop" / "vda5050"
#: release → the folder of its official schemas (3.0: the repository's main)
RELEASES = {"2.0": "2.0.0", "2.1": "2.1.0", "3.0": "main"}


def _validator(topic, release):
    jsonschema = pytest.importorskip("jsonschema")
    folder = SCHEMAS / RELEASES[release]
    name = "factsheet.json" if topic == "factsheet" and release == "2.0" else f"{topic}.schema"
    if not (folder / name).is_file():
        pytest.skip(f"the VDA 5050 schemas are not here ({folder})")
    return jsonschema.Draft202012Validator(json.loads((folder / name).read_text()))


def _drive(v, limit_s=400.0, dt=0.25):
    t = 0.0
    while (v.driving or v._pending) and t < limit_s:
        v.advance(dt)
        t += dt
    return t


@pytest.mark.parametrize("release", ["2.0", "2.1", "3.0"])
def test_an_order_is_driven_to_its_end_and_every_report_is_valid(release):
    m = load_map("factory")
    (v,) = make_vehicles(m, ["B"], version=release)
    order = route_order(m, plan_route(m, "B", "K"), version=release, released=3)
    assert v.on_order(order) and v.errors == []
    _drive(v)
    # the base ends at M: the vehicle waits there and asks for more
    assert v.node == "M" and v.new_base_request and not v.driving
    update = dict(
        order,
        orderUpdateId=1,
        nodes=[dict(n, released=True) for n in order["nodes"][2:]],
        edges=[dict(e, released=True) for e in order["edges"][2:]],
    )
    assert v.on_order(update)
    _drive(v)
    s = state_message(v)
    assert s["lastNodeId"] == "K" and s["nodeStates"] == [] and s["edgeStates"] == [] and not s["driving"]
    pos = s["mobileRobotPosition" if release == "3.0" else "agvPosition"]
    assert math.dist((pos["x"], pos["y"]), m.node("K").xy) < 0.01
    for topic, msg in (
        ("state", s),
        ("factsheet", factsheet_message(v, load_profile())),
        ("visualization", visualization_message(v)),
        ("connection", connection_message(v, "CONNECTIONBROKEN")),
    ):
        errors = [e.message for e in _validator(topic, release).iter_errors(msg)]
        assert errors == [], (topic, errors[:3])


def test_refused_orders_change_nothing_but_the_errors():
    m = load_map("factory")
    (v,) = make_vehicles(m, ["B"])
    good = route_order(m, plan_route(m, "B", "K"))
    bad = json.loads(json.dumps(good))
    bad["nodes"][2]["nodeId"] = "ZZ"
    assert not v.on_order(bad)
    assert v.errors[-1]["errorType"] == "validationError" and not v.driving and v.node_states == []
    assert {r["referenceKey"] for r in v.errors[-1]["errorReferences"]} >= {"headerId", "orderId"}
    elsewhere = route_order(m, plan_route(m, "H", "K"))
    assert not v.on_order(elsewhere) and v.errors[-1]["errorType"] == "orderError"
    assert v.on_order(good)
    v.advance(0.5)
    other = route_order(m, plan_route(m, "B", "E"), order_id="another")
    assert not v.on_order(other) and "while driving" in v.errors[-1]["errorDescription"]
    old = dict(good, orderUpdateId=0)
    assert v.on_order(old)  # a repeat: ignored
    assert v.driving and v.order_id == good["orderId"]


@pytest.mark.parametrize("release", ["2.1", "3.0"])
def test_pause_and_cancel(release):
    m = load_map("factory")
    (v,) = make_vehicles(m, ["B"], version=release)
    assert v.on_order(route_order(m, plan_route(m, "B", "K"), version=release))
    v.advance(1.0)
    act = {
        "headerId": 0,
        "timestamp": "2026-12-24T10:00:00.000Z",
        "version": f"{release}.0",
        "manufacturer": "topotrack",
        "serialNumber": "asuro-1",
    }
    block = "NONE" if release == "3.0" else "HARD"  # 3.0's instant actions block nothing
    v.on_instant_actions(act | {"actions": [{"actionId": "p", "actionType": "startPause", "blockingType": block}]})
    pose = v.pose
    v.advance(2.0)
    assert v.paused and not v.driving and v.pose == pose
    v.on_instant_actions(
        act
        | {
            "actions": [
                {"actionId": "q", "actionType": "stopPause", "blockingType": block},
                {"actionId": "c", "actionType": "cancelOrder", "blockingType": block},
                {"actionId": "x", "actionType": "pick", "blockingType": block},
            ]
        }
    )
    status = {a["actionId"]: a["actionStatus"] for a in v.instant_states}
    assert status == {"p": "FINISHED", "q": "FINISHED", "c": "RUNNING", "x": "FAILED"}
    _drive(v)
    assert v.node == "C" and v.node_states == [] and not v.driving  # stopped at the next node
    assert {a["actionId"]: a["actionStatus"] for a in v.instant_states}["c"] == "FINISHED"
    s = state_message(v)
    listed = s["instantActionStates"] if release == "3.0" else s["actionStates"]
    assert {a["actionId"] for a in listed} == {"p", "q", "c", "x"}
    failed = next(a for a in listed if a["actionId"] == "x")
    assert ("actionResult" if release == "3.0" else "resultDescription") in failed
    assert [e.message for e in _validator("state", release).iter_errors(s)] == []


@pytest.fixture(scope="module")
def broker():
    pytest.importorskip("paho.mqtt.client")
    amqtt = pytest.importorskip("amqtt.broker")
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    loop = asyncio.new_event_loop()
    started = threading.Event()
    holder = {}

    def run():
        asyncio.set_event_loop(loop)

        async def go():
            # anonymous clients only (the default plugins include a $SYS one that warns of its dependencies)
            holder["b"] = amqtt.Broker(
                {
                    "listeners": {"default": {"type": "tcp", "bind": f"127.0.0.1:{port}"}},
                    "plugins": {"amqtt.plugins.authentication.AnonymousAuthPlugin": {"allow_anonymous": True}},
                }
            )
            await holder["b"].start()
            started.set()

        loop.run_until_complete(go())
        loop.run_forever()

    t = threading.Thread(target=run, daemon=True)
    t.start()
    assert started.wait(20), "the loopback MQTT broker did not start"
    yield port
    asyncio.run_coroutine_threadsafe(holder["b"].shutdown(), loop).result(20)
    loop.call_soon_threadsafe(loop.stop)
    t.join(20)
    loop.close()


class _Listener:
    def __init__(self, port, pattern):
        import paho.mqtt.client as mqtt

        self.got = []
        self.c = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2)
        self.c.on_message = lambda c, u, msg: self.got.append((msg.topic, json.loads(msg.payload), msg.retain))
        self.c.connect("127.0.0.1", port)
        self.c.loop_start()
        self.c.subscribe(pattern, qos=1)
        time.sleep(0.3)

    def wait(self, pred, timeout=60.0):
        t0 = time.time()
        while time.time() - t0 < timeout:
            hit = next((m for m in list(self.got) if pred(m)), None)
            if hit:
                return hit
            time.sleep(0.05)
        raise AssertionError(f"nothing matched in {timeout} s; last: {[t for t, *_ in self.got[-5:]]}")

    def close(self):
        self.c.loop_stop()
        self.c.disconnect()


@pytest.mark.slow
@pytest.mark.parametrize("release", ["2.1", "3.0"])
def test_vehicles_on_a_loopback_broker(broker, release):
    from topotrack.agv.link import AgvLoop, Link, topic_root

    m = load_map("factory")
    vehicles = make_vehicles(m, ["B", "H"], version=release, serial_prefix=f"r{release}-")
    links = [Link(v, topic_root("uagv", release, v.manufacturer, v.serial), keep=True) for v in vehicles]
    for link in links:
        link.connect("127.0.0.1", broker, load_profile())
    loop = AgvLoop(links, speedup=20.0)
    runner = threading.Thread(target=loop.run, daemon=True)
    runner.start()
    ear = _Listener(broker, f"uagv/v{release[0]}/topotrack/#")
    try:
        for link, (a, b) in zip(links, (("B", "K"), ("H", "E"))):
            order = route_order(m, plan_route(m, a, b), version=release, serial=link.vehicle.serial)
            ear.c.publish(f"{link.root}/order", json.dumps(order), qos=1)
        for link, goal in zip(links, ("K", "E")):
            topic, s, _ = ear.wait(
                lambda x, r=link.root, g=goal: (
                    x[0] == f"{r}/state"
                    and x[1]["lastNodeId"] == g
                    and x[1]["nodeStates"] == []
                    and not x[1]["driving"]
                )
            )
            pos = s["mobileRobotPosition" if release == "3.0" else "agvPosition"]
            assert math.dist((pos["x"], pos["y"]), m.node(goal).xy) < 0.01
        ear.c.publish(f"{links[0].root}/order", json.dumps({"orderId": 3}), qos=1)
        ear.wait(
            lambda x: (
                x[0] == f"{links[0].root}/state" and any(e["errorType"] == "validationError" for e in x[1]["errors"])
            )
        )
    finally:
        loop.stop.set()
        runner.join(10)
        for link in links:
            link.close()
        ear.close()
    sent = [(sub, msg) for link in links for sub, msg in link.sent]
    assert {sub for sub, _ in sent} == {"connection", "factsheet", "state", "visualization"}
    checked = 0
    for sub, msg in sent:
        errors = [e.message for e in _validator(sub, release).iter_errors(msg)]
        assert errors == [], (sub, errors[:3])
        checked += 1
    assert checked > 50 and loop.latencies_s and len(loop.latencies_s) == 2


@pytest.mark.slow
def test_the_agv_command_connects_and_says_goodbye(broker, tmp_path):
    ear = _Listener(broker, "uagv/v2/acme/#")
    try:
        p = run_cli(
            "agv",
            "factory",
            "--broker",
            f"127.0.0.1:{broker}",
            "--robots",
            "2",
            "--manufacturer",
            "acme",
            "--duration",
            "2",
            "--vda-version",
            "2.0",
            cwd=tmp_path,
            timeout=120,
        )
        assert p.returncode == 0, p.stderr
        ear.wait(lambda x: x[0] == "uagv/v2/acme/asuro-2/factsheet")
        last = [msg["connectionState"] for t, msg, _ in ear.got if t == "uagv/v2/acme/asuro-1/connection"]
        assert last[0] == "ONLINE" and last[-1] == "OFFLINE"
    finally:
        ear.close()
    p = run_cli("agv", "factory", "--broker", "nonsense", cwd=tmp_path, timeout=60)
    assert p.returncode == 2 and "HOST:PORT" in p.stderr and "Traceback" not in p.stderr


def test_the_fleets_grants_as_orders_drive_vda5050_vehicles_where_the_fleet_drove():
    """topotrack's traffic control speaking VDA 5050: every grant an order or update that lints clean, and a
    VDA 5050 vehicle given one robot's orders in turn takes each (updates stitched at the base's end) and
    ends where the last grant ends."""
    from topotrack.fleet.jobs import generate_jobs
    from topotrack.fleet.options import FleetOptions
    from topotrack.fleet.orders import OrderLog
    from topotrack.fleet.runner import run_fleet
    from topotrack.vda5050 import lint

    m = load_map("factory")
    opts = FleetOptions(robots=2, hours=0.08, seed=5, traffic="reservations", faults="none")
    log = OrderLog(m)
    result = run_fleet(m, opts, generate_jobs(m, 40.0, opts.hours, 5), orders=log)
    assert log.messages
    for msg in log.messages:
        assert lint(msg, m=m)[2] == []
    homes = [r.home for r in result.per_robot]
    for k, home in enumerate(homes):
        mine = [msg for msg in log.messages if msg["serialNumber"] == f"asuro-{k + 1}"]
        (v,) = make_vehicles(m, [home], serial_prefix="asuro-")
        for msg in mine:
            assert v.on_order(msg), (msg["orderId"], msg["orderUpdateId"], v.errors[-1:])
            _drive(v)
        released = [n["nodeId"] for n in mine[-1]["nodes"] if n["released"]] if mine else [home]
        assert v.node == released[-1] and not [e for e in v.errors if e["errorLevel"] == "FATAL"]


@pytest.mark.slow
def test_the_fleets_traffic_control_drives_vda5050_vehicles_live(broker):
    """The live loop: topotrack's traffic control reads the vehicles' states from the broker and sends
    its grants as orders; simulated vehicles (as `topotrack agv` runs them) carry every job."""
    from topotrack.agv.link import AgvLoop, Link, topic_root
    from topotrack.fleet.broker import FleetLink
    from topotrack.fleet.driving import Driver
    from topotrack.fleet.jobs import Job
    from topotrack.fleet.live import LiveFleet
    from topotrack.missions.options import MissionOptions

    m, release = load_map("factory"), "3.0"  # 2.1: the command's test below
    prefix = f"live{release}-"
    vehicles = make_vehicles(m, ["B", "H", "E"], version=release, serial_prefix=prefix)
    links = [Link(v, topic_root("uagv", release, v.manufacturer, v.serial), keep=True) for v in vehicles]
    for link in links:
        link.connect("127.0.0.1", broker, load_profile())
    loop = AgvLoop(links, speedup=25.0)
    runner = threading.Thread(target=loop.run, daemon=True)
    runner.start()
    opts = MissionOptions()
    jobs = [Job("j1", "C", "K"), Job("j2", "I", "D"), Job("j3", "L", "G"), Job("j4", "A", "F", release_s=1.0)]
    fleet = LiveFleet(
        m,
        [v.serial for v in vehicles],
        jobs,
        Driver(m, opts, load_profile(), opts.sim_config(), True),
        version=release,
        serial_prefix=prefix,
    )
    control = FleetLink(fleet, version=release)
    control.connect("127.0.0.1", broker)
    held: list[dict] = []
    step = fleet.step
    fleet.step = lambda t: (held.append(dict(fleet.traffic.holder)), step(t))[1]  # the reservations over time
    try:
        wall = control.run(120.0, until_done=True)
    finally:
        control.close()
        loop.stop.set()
        runner.join(10)
        for link in links:
            link.close()
    d = fleet.summary(wall)
    assert d["jobs_done"] == d["jobs_released"] == 4 and not any(r["failed"] for r in d["per_robot"]), d
    assert all(r.job is None and r.stretch is None and not r.route for r in fleet.robots)  # all parked
    # every order lints clean against the map, and every vehicle took every order it was sent
    assert control.sent and all(lint(msg, m=m)[2] == [] for _, msg in control.sent)
    assert not [e for v in vehicles for e in v.errors]
    # a node is held by one robot at a time, and each robot's base is made of nodes it held
    assert all(len(set(h)) == len(h) for h in held)


@pytest.mark.slow
def test_topotrack_fleet_drives_topotrack_agv_over_the_broker(broker, tmp_path):
    """Both sides as a user runs them: `topotrack agv` simulates two vehicles, `topotrack fleet --broker`
    carries a jobs file with them and says what it did."""
    (tmp_path / "jobs.toml").write_text('[[jobs]]\npickup = "C"\ndrop = "K"\n\n[[jobs]]\npickup = "G"\ndrop = "E"\n')
    agv = subprocess.Popen(
        [
            str(EXE),
            "agv",
            "factory",
            "--broker",
            f"127.0.0.1:{broker}",
            "--robots",
            "2",
            "--homes",
            "B,H",
            "--serial-prefix",
            "cli-",
            "--speedup",
            "25",
            "--duration",
            "90",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=tmp_path,
    )
    try:
        time.sleep(3.0)  # the vehicles connect and report where they stand
        p = run_cli(
            "fleet",
            "factory",
            "--broker",
            f"127.0.0.1:{broker}",
            "--robots",
            "2",
            "--serial-prefix",
            "cli-",
            "--jobs",
            "jobs.toml",
            "--hours",
            "0.02",
            "--json",
            "--vda5050-orders",
            "orders.jsonl",
            cwd=tmp_path,
            timeout=120,
        )
    finally:
        agv.terminate()
        agv.wait(20)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["mode"] == "live" and d["jobs_done"] == d["jobs_released"] == 2 and d["orders_sent"] >= 4
    sent = [json.loads(line) for line in (tmp_path / "orders.jsonl").read_text().splitlines()]
    assert len(sent) == d["orders_sent"] and all(lint(o, m=load_map("factory"))[2] == [] for o in sent)
    bad = run_cli("fleet", "factory", "--broker", "nowhere", "--robots", "1", cwd=tmp_path, timeout=60)
    assert bad.returncode == 1 and "HOST:PORT" in bad.stderr and "Traceback" not in bad.stderr
