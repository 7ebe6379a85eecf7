"""MCAP and rosbag2 exports, read back with the `mcap` reader and `rosbags` as a user's tools would."""

import json
import math
from collections import Counter
from pathlib import Path

import pytest

from topotrack.maps import load_map
from topotrack.missions import MISSION_SIM, MissionOptions, run_transport

pytest.importorskip("foxglove", reason="the mcap extra (foxglove-sdk) is part of the test extra")
pytest.importorskip("rosbags", reason="the ros extra (rosbags) is part of the test extra")
from mcap.reader import make_reader  # noqa: E402
from mcap_protobuf.decoder import DecoderFactory  # noqa: E402
from rosbags.rosbag2 import Reader  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from _cli import run_cli

DONE_WHEN = [
    "run",
    "factory",
    "B",
    "K",
    "--mode",
    "dynamic",
    "--faults",
    "light",
    "--obstacle",
    "T13@0.5",
    "--seed",
    "4",
    "--no-memory",
    "--json",
]
#: the wall time given to simulated t = 0 (--start-time), and the same in ns since 1970
START_TIME, START_NS = "2026-05-04T09:00:00+02:00", 1_777_878_000 * 10**9
MCAP_TOPICS = {
    "/map": "foxglove.SceneUpdate",
    "/plan": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/odom": "foxglove.PoseInFrame",
    "/signals": "topotrack.Signals",
    "/events": "foxglove.Log",
    "/robot": "foxglove.SceneUpdate",
    "/obstacles": "foxglove.SceneUpdate",
}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    p = run_cli(
        *DONE_WHEN,
        "--mcap",
        str(d / "run.mcap"),
        "--rosbag",
        str(d / "bag"),
        "--foxglove-layout",
        str(d / "layout.json"),
        "--start-time",
        START_TIME,
        timeout=600,
    )
    assert p.returncode == 0, p.stderr
    return d, json.loads(p.stdout)  # exactly one JSON object on stdout


def _mcap_messages(path: Path):
    """(topic, schema name, log time [ns], decoded message) of every message."""
    pb = DecoderFactory()
    out = []
    with path.open("rb") as f:
        r = make_reader(f)
        for schema, ch, msg in r.iter_messages():
            dec = (
                json.loads(msg.data)
                if ch.message_encoding == "json"
                else pb.decoder_for(ch.message_encoding, schema)(msg.data)
            )
            out.append((ch.topic, schema.name, msg.log_time, dec))
        meta = {m.name: m.metadata for m in r.iter_metadata()}
    return out, meta


def test_run_prints_its_json_and_the_mcap_opens_as_foxglove_expects(exported):
    d, result = exported
    assert result["reached"] and result["blocked"] == ["T13"] and result["replans"] == 1
    msgs, meta = _mcap_messages(d / "run.mcap")
    assert {t: s for t, s, _, _ in msgs} == MCAP_TOPICS
    count = Counter(t for t, *_ in msgs)
    assert count["/tf"] == count["/odom"] == count["/signals"] >= 20 * result["time_s"]  # ≥ 20 Hz of simulated time
    assert count["/plan"] == 2 and count["/map"] == 2  # re-planned once; the map again when T13 was blocked
    start = int(meta["topotrack"]["start_time_ns"])  # a real epoch: --start-time (by default the run's start)
    assert start == START_NS and meta["topotrack"]["start_time"] == "2026-05-04T07:00:00+00:00"
    for topic in MCAP_TOPICS:  # log times monotone per topic, spanning the mission
        times = [t for tp, _, t, _ in msgs if tp == topic]
        assert times == sorted(times) and start <= times[0] and times[-1] - start <= result["time_s"] * 1e9 + 1
    tf = [t for tp, _, t, _ in msgs if tp == "/tf"]
    assert tf[0] == start and abs((tf[-1] - start) / 1e9 - result["time_s"]) < 0.05
    # the robot to scale in its own frame, and the obstacle where it was put (T13 at half its length)
    robot = next(m for tp, _, _, m in msgs if tp == "/robot").entities[0]
    assert robot.frame_id == "base_link" and len(robot.spheres) == 2
    ring = [(p.x, p.y) for p in robot.lines[0].points]
    assert max(math.hypot(x, y) for x, y in ring) == pytest.approx(0.08)
    (cube,) = next(m for tp, _, _, m in msgs if tp == "/obstacles").entities[0].cubes
    from topotrack.maps import track_network

    tr = track_network(load_map("factory"))["T13"]
    assert (cube.pose.position.x, cube.pose.position.y) == pytest.approx(tr.point_at(0.5 * tr.length_m))
    events = [m.message for tp, _, _, m in msgs if tp == "/events"]
    assert any("obstructed on T13" in e for e in events) and any("blocked" in e for e in events)
    assert any("re-planned" in e for e in events) and events[-1] == "reached the goal"
    # the blocked edge is drawn red in the second map update, grey in the first
    maps = [m for tp, _, _, m in msgs if tp == "/map"]
    colour = [{e.id: e.lines[0].color.r for e in mp.entities if e.id.startswith("edge:")} for mp in maps]
    assert colour[0]["edge:T13"] < 0.6 < colour[1]["edge:T13"] and colour[1]["edge:T3"] < 0.6
    names = {t.text for mp in maps[:1] for e in mp.entities for t in e.texts}
    assert {n.name for n in load_map("factory").nodes} == names
    sig = next(m for tp, _, _, m in msgs if tp == "/signals")
    assert {
        "lateral_error_m",
        "v_left_m_s",
        "v_right_m_s",
        "v_cmd_left_m_s",
        "v_cmd_right_m_s",
        "reading_left",
        "reading_right",
        "delta_s_m",
        "state",
        "duty_left",
        "duty_right",
    } <= set(sig)
    first_tf = next(m for tp, _, _, m in msgs if tp == "/tf")
    assert first_tf.parent_frame_id == "map" and first_tf.child_frame_id == "base_link"
    info = meta["topotrack"]
    assert info["map"] == "factory" and info["start"] == "B" and info["goal"] == "K" and info["seed"] == "4"
    assert json.loads(info["options"])["obstacles"] == ["T13@0.5"] and info["version"]


def test_the_rosbag_replays_with_standard_messages(exported):
    d, result = exported
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(d / "bag") as r:
        types = {c.topic: c.msgtype for c in r.connections}
        assert types["/tf"] == "tf2_msgs/msg/TFMessage" and types["/odom"] == "nav_msgs/msg/Odometry"
        assert types["/plan"] == "nav_msgs/msg/Path" and types["/route_graph"] == "visualization_msgs/msg/MarkerArray"
        assert (
            types["/rosout"] == "rcl_interfaces/msg/Log" and types["/signals/lateral_error_m"] == "std_msgs/msg/Float64"
        )
        count, decoded, last = Counter(), {}, {}
        for c, t, raw in r.messages():
            count[c.topic] += 1
            assert t >= last.get(c.topic, 0)
            last[c.topic] = t
            if c.msgtype not in decoded or c.topic == "/rosout":
                decoded.setdefault(c.msgtype, []).append(ts.deserialize_cdr(raw, c.msgtype))
    assert count["/tf"] == count["/odom"] >= 20 * result["time_s"] and count["/plan"] == 2
    assert min(last.values()) >= START_NS and max(last.values()) - START_NS <= result["time_s"] * 1e9 + 1
    import yaml

    info = yaml.safe_load((d / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert json.loads(info["custom_data"]["topotrack"])["start_time_ns"] == str(START_NS)
    tf0 = decoded["tf2_msgs/msg/TFMessage"][0].transforms[0].header.stamp
    assert tf0.sec * 10**9 + tf0.nanosec == START_NS  # header stamps on the same clock as the bag's
    assert any("obstructed on T13" in m.msg for m in decoded["rcl_interfaces/msg/Log"])
    graph = decoded["visualization_msgs/msg/MarkerArray"][0]
    assert len(graph.markers) == 16 + 2 * 13  # a strip per edge, a sphere and a label per node
    tf = decoded["tf2_msgs/msg/TFMessage"][0].transforms[0]
    assert tf.header.frame_id == "map" and tf.child_frame_id == "base_link"
    with (d / "bag" / "bag.mcap").open("rb") as f:  # storage-level zstd: chunks compressed, the file plain MCAP
        assert {ci.compression for ci in make_reader(f).get_summary().chunk_indexes} == {"zstd"}
    assert "storage_identifier: mcap" in (d / "bag" / "metadata.yaml").read_text()


def test_the_layout_shows_topics_the_file_has(exported):
    d, _ = exported
    layout = json.loads((d / "layout.json").read_text())
    msgs, _ = _mcap_messages(d / "run.mcap")
    topics = {t for t, *_ in msgs}
    three_d = next(v for k, v in layout["configById"].items() if k.startswith("3D!"))
    assert set(three_d["topics"]) <= topics
    plotted = {
        p["value"].split(".")[0] for k, v in layout["configById"].items() if k.startswith("Plot!") for p in v["paths"]
    }
    assert plotted == {"/signals"}
    fields = {
        p["value"].split(".", 1)[1]
        for k, v in layout["configById"].items()
        if k.startswith("Plot!")
        for p in v["paths"]
    }
    assert fields <= set(next(m for t, _, _, m in msgs if t == "/signals"))


def test_several_robots_get_a_namespace_each(tmp_path):
    from topotrack.export import write_missions

    m = load_map("office")
    opts = MissionOptions(sim=MISSION_SIM, faults="light")
    results = run_transport(m, "M'", "B", seeds=[1, 2], options=opts)
    (path,) = write_missions(m, results, mcap=tmp_path / "two.mcap")
    msgs, meta = _mcap_messages(path)
    topics = {t for t, *_ in msgs}
    assert {"/robot_1/tf", "/robot_2/tf", "/robot_1/signals", "/robot_2/events"} <= topics and "/tf" not in topics
    frames = {m.child_frame_id for t, _, _, m in msgs if t.endswith("/tf")}
    assert frames == {"robot_1/base_link", "robot_2/base_link"} and json.loads(meta["topotrack"]["seeds"]) == [1, 2]


def test_a_simulation_result_writes_its_robots(tmp_path):
    from topotrack.experiments.protocol import test_track
    from topotrack.simulation import SimConfig, simulate

    m, path, plan = test_track("straight")
    res = simulate(plan, path, seeds=[3, 4], faults="light", config=SimConfig(record_every_s=0.02))
    out = res.to_mcap(tmp_path / "sim.mcap", m, plan)
    msgs, _ = _mcap_messages(out)
    assert {"/robot_3/tf", "/robot_4/plan", "/robot_4/map"} <= {t for t, *_ in msgs}


def test_a_missing_extra_is_one_line_naming_it_before_any_work(tmp_path):
    hide = tmp_path / "hide"
    hide.mkdir()
    (hide / "foxglove.py").write_text("raise ImportError('hidden for the test')\n")
    (hide / "rosbags.py").write_text("raise ImportError('hidden for the test')\n")
    for option, extra in (("--mcap", "topotrack[mcap]"), ("--rosbag", "topotrack[ros]")):
        out = tmp_path / "out"
        p = run_cli(*DONE_WHEN, option, str(out), timeout=120, env={"PYTHONPATH": str(hide), "PATH": "/usr/bin:/bin"})
        assert p.returncode == 1 and p.stdout == ""
        assert extra in p.stderr and len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
        assert not out.exists()
