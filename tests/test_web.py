"""`topotrack view`: the JSON API (every request validated) and the page, tested in a real Chromium."""

import json
import shutil
import threading
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from topotrack.web.api import MapRegistry
from topotrack.web.server import make_server

pytestmark = pytest.mark.slow  # a real Chromium

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def server():
    srv = make_server(MapRegistry(), port=0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    host, port = srv.server_address[:2]
    yield f"http://{host}:{port}"
    srv.shutdown()
    srv.server_close()


def call(url, body=None, raw=None):
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=120) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read())


def test_the_server_binds_this_machine_only(server):
    assert server.startswith("http://127.0.0.1:")


def test_the_api_answers_as_the_cli_does(server):
    status, maps = call(f"{server}/api/maps")
    assert status == 200 and {"name": "factory", "nodes": 13, "edges": 16} in maps
    status, geo = call(f"{server}/api/maps/factory")
    assert status == 200 and geo["type"] == "FeatureCollection"
    status, plan = call(f"{server}/api/plan?map=factory&start=B&goal=K&avoid=T13")
    assert status == 200 and plan["nodes"][0] == "B" and plan["nodes"][-1] == "K"
    assert "T13" not in [e["id"] for e in plan["edges"]] and plan["from_memory"] is False
    status, run = call(f"{server}/api/run", {"map": "office", "start": "M'", "goal": "B", "seed": 3})
    assert (
        status == 200
        and run["reached"]
        and list(run)[:9]
        == ["reached", "outcome", "route", "replans", "blocked", "time_s", "distance_m", "max_error_m", "rms_error_m"]
    )
    tr = run["trace"]
    assert set(tr) == {"t", "x", "y", "theta", "lateral_error_m", "state"}
    assert max(b - a for a, b in zip(tr["t"], tr["t"][1:])) <= 0.05 + 1e-9 and abs(tr["t"][-1] - run["time_s"]) < 0.1


@pytest.mark.parametrize(
    "path, body, raw, status, needle",
    [
        ("/api/maps/nowhere", None, None, 404, "unknown map 'nowhere'"),
        ("/api/elsewhere", None, None, 404, "no API"),
        ("/api/plan?map=factory&start=B", None, None, 400, "goal: a node name is needed"),
        ("/api/plan?map=factory&start=B&goal=Q", None, None, 400, "node 'Q' is not on map 'factory'"),
        ("/api/plan?map=factory&start=B&goal=K&avoid=T99", None, None, 400, "T99"),
        ("/api/run", None, b"{not json", 400, "not JSON"),
        ("/api/run", [1, 2], None, 400, "a JSON object"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "turbo": 1}, None, 400, "unknown key(s) 'turbo'"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "weights": [0, 0]}, None, 400, "weights"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "k_r": 1e308}, None, 400, "k_r"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "seed": -1}, None, 400, "seed"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "obstacles": ["T99@0.5"]}, None, 400, "T99"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "avoid": ["T99"]}, None, 400, "T99"),
        ("/api/run", {"map": "factory", "start": "B", "goal": "K", "avoid": "T13"}, None, 400, "avoid: a list"),
        ("/api/validate", {"text": "x"}, None, 400, '"name"'),
        ("/api/fleet", {"map": "factory", "robots": 9}, None, 400, "robots: a whole number from 1 to 8"),
        ("/api/fleet", {"map": "factory", "minutes": 600}, None, 400, "minutes"),
        ("/api/fleet", {"map": "factory", "traffic": "polite"}, None, 400, "traffic: one of"),
        ("/api/fleet", {"map": "factory", "nu": True}, None, 400, "nu: one of on, off"),
        ("/api/fleet", {"map": "factory", "jobs": []}, None, 400, "unknown key(s) 'jobs'"),
    ],
)
def test_bad_requests_get_a_clear_error(server, path, body, raw, status, needle):
    got, payload = call(f"{server}{path}", body, raw)
    assert got == status and set(payload) == {"error"} and needle in payload["error"], payload


def test_validate_lists_every_problem_of_a_dropped_file(server):
    text = Path(__file__).parent.parent.joinpath("src/topotrack/data/maps/factory.toml").read_text()
    status, ok = call(f"{server}/api/validate", {"name": "factory.toml", "text": text})
    assert status == 200 and ok == {"problems": [], "ok": True}
    bad = text.replace('start = "B"', 'start = "ZZ"', 1)
    status, r = call(f"{server}/api/validate", {"name": "mine.toml", "text": bad})
    assert status == 200 and not r["ok"] and any("ZZ" in p["message"] for p in r["problems"])


@pytest.fixture(scope="module")
def page(server):
    if CHROMIUM is None:
        pytest.skip("Chromium is not installed (apt-get install -y chromium; .ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is part of the test extra")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        pg = browser.new_page(viewport={"width": 1300, "height": 900})
        errors = []
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.goto(server)
        yield pg, errors
        browser.close()


def _click_canvas(pg, where):
    box = pg.locator("#canvas").bounding_box()
    x, y = pg.evaluate(where)
    pg.mouse.click(box["x"] + x, box["y"] + y)


def test_the_page_plans_by_clicking_and_replays_a_run(page, tmp_path):
    pg, errors = page
    pg.wait_for_function("document.getElementById('summary').textContent.includes('13 nodes')")
    assert pg.text_content("#summary") == "factory: 13 nodes, 16 edges"
    _click_canvas(pg, "topotrack.nodeAt('B')")  # first click: the start, second: the goal
    _click_canvas(pg, "topotrack.nodeAt('K')")
    assert pg.input_value("#start") == "B" and pg.input_value("#goal") == "K"
    _click_canvas(pg, "topotrack.edgeAt('T13')")  # block T13
    assert pg.text_content("#blocked") == "T13"
    pg.click("#plan")
    pg.wait_for_function("document.getElementById('route').textContent.includes('cost')")
    route = pg.text_content("#route")
    assert route.startswith("B →") and route.split("\n")[0].endswith("→ K") and "T13" not in route
    pg.click("#run")
    pg.wait_for_function("document.getElementById('status').textContent.includes('done —')", timeout=120_000)
    assert pg.text_content("#status").endswith("done — goal reached")
    driven = pg.evaluate("topotrack.state.run.route")  # the blocked edge is avoided by the run too
    assert driven[0] == "B" and driven[-1] == "K" and {"M", "J"} not in [set(p) for p in zip(driven, driven[1:])]
    assert pg.is_enabled("#time") and pg.is_enabled("#play")
    pg.fill("#time", "500")
    pg.dispatch_event("#time", "input")
    assert float(pg.text_content("#clock").split()[0]) > 0
    pg.screenshot(path=str(tmp_path / "page.png"))
    assert not errors, errors


def test_an_obstacle_placed_on_the_page_is_met_and_driven_around(page, tmp_path):
    pg, errors = page
    pg.select_option("#map", "factory")
    pg.wait_for_function("document.getElementById('summary').textContent.startsWith('factory')")
    pg.select_option("#start", "B")
    pg.select_option("#goal", "K")
    box = pg.locator("#canvas").bounding_box()
    x, y = pg.evaluate("topotrack.edgePointAt('T13', 0.5)")
    pg.keyboard.down("Shift")
    pg.mouse.click(box["x"] + x, box["y"] + y)
    pg.keyboard.up("Shift")
    placed = pg.text_content("#obstacles")
    assert placed.startswith("T13@") and abs(float(placed[4:]) - 0.5) < 0.03 and pg.text_content("#blocked") == "none"
    pg.click("#run")
    pg.wait_for_function("document.getElementById('status').textContent.includes('done —')", timeout=120_000)
    run = pg.evaluate("topotrack.state.run")
    assert run["reached"] and run["replans"] >= 1 and "T13" in run["blocked"]
    assert any(e["event"] == "obstructed" for e in run["events"])
    pg.screenshot(path=str(tmp_path / "obstacle.png"))
    assert not errors, errors


def test_the_page_replays_a_fleet(page, tmp_path):
    pg, errors = page
    pg.select_option("#map", "factory")
    pg.wait_for_function("document.getElementById('summary').textContent.startsWith('factory')")
    pg.fill("#robots", "4")
    pg.fill("#minutes", "3")
    pg.click("#fleetrun")
    pg.wait_for_function("document.getElementById('fleetstatus').textContent.includes('fleet done —')", timeout=120_000)
    status = pg.text_content("#fleetstatus")
    assert " 0 collisions" in status, status
    assert pg.evaluate("topotrack.state.fleet.replay.robots.length") == 4
    pg.fill("#time", "600")
    pg.dispatch_event("#time", "input")
    assert 100 < float(pg.text_content("#clock").split()[0]) < 180
    pg.screenshot(path=str(tmp_path / "fleet.png"))
    assert not errors, errors


def test_dropping_a_map_file_lists_its_problems(page):
    pg, errors = page
    pg.evaluate("""() => {
        const dt = new DataTransfer();
        dt.items.add(new File(['name = "m"\\n[[nodes]]\\nname = "A"\\nx = 0\\ny = 0\\n'
                               + '[[edges]]\\nid = "E"\\nstart = "A"\\n'
                               + 'end = "Q"\\nforward_weight = 1\\none_way = true\\npoints = [[0, 0], [1, 0]]\\n'],
                              'mine.toml'));
        document.body.dispatchEvent(new DragEvent('drop', {dataTransfer: dt, bubbles: true, cancelable: true}));
    }""")
    pg.wait_for_function("document.getElementById('problems').children.length > 0")
    items = pg.locator("#problems li").all_text_contents()
    assert pg.text_content("#dropname") == "mine.toml" and any("'Q'" in t for t in items), items
    assert not errors, errors


def test_the_map_chooser_switches_maps(page):
    pg, errors = page
    pg.select_option("#map", "office")
    pg.wait_for_function("document.getElementById('summary').textContent.startsWith('office')")
    assert pg.text_content("#summary") == "office: 47 nodes, 50 edges"
    assert pg.locator("#start option").count() == 47
    assert not errors, errors


def test_view_serves_on_a_free_port_and_prints_its_url(tmp_path):
    import subprocess
    import sys

    exe = Path(sys.executable).parent / "topotrack"
    mine = tmp_path / "mine.toml"
    mine.write_text(
        Path(__file__)
        .parent.parent.joinpath("src/topotrack/data/maps/factory.toml")
        .read_text()
        .replace('name = "factory"', 'name = "my-factory"', 1)
    )
    proc = subprocess.Popen(
        [str(exe), "view", str(mine), "--port", "0", "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and url.endswith("/")
        status, maps = call(f"{url}api/maps")
        assert status == 200 and {"name": "my-factory", "nodes": 13, "edges": 16} in maps
        with urllib.request.urlopen(url, timeout=30) as r:
            page = r.read().decode()
        assert (
            '<select id="map">' in page and '<script src="/app.js">' in page and "http" not in page.split("<body>")[1]
        )
    finally:
        proc.terminate()
        proc.communicate(timeout=30)  # reaps it and closes its pipes


def test_runs_asked_at_once_are_all_answered(server):
    from concurrent.futures import ThreadPoolExecutor

    body = {"map": "office", "start": "M'", "goal": "B", "mode": "kinematic"}
    with ThreadPoolExecutor(4) as pool:
        answers = list(pool.map(lambda s: call(f"{server}/api/run", body | {"seed": s}), range(4)))
    assert all(status == 200 and r["reached"] for status, r in answers)
