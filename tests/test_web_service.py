"""`topotrack view` is a local service other pages can reach: it checks Host and Origin, bounds each
request's time and the connections served, answers every request with JSON (issue #25)."""

import concurrent.futures
import http.client
import json
import socket
import threading
import time

import pytest

import topotrack.web.server as server_mod
from topotrack.web.api import MapRegistry
from topotrack.web.server import make_server


@pytest.fixture(scope="module")
def srv():
    s = make_server(MapRegistry(), port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    yield s.server_address[:2]
    s.shutdown()
    s.server_close()


def request(addr, method, path, body=None, headers=None, raw=None):
    host, port = addr
    c = http.client.HTTPConnection(host, port, timeout=120)
    h = {"Host": f"{host}:{port}", "Content-Type": "application/json"} | (headers or {})
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    c.request(method, path, body=data, headers=h)
    r = c.getresponse()
    payload = json.loads(r.read())
    c.close()
    return r.status, payload


@pytest.mark.parametrize(
    "raw, needle",
    [
        (b'{"map": "office", "map": "factory"}', "given twice"),
        (b"[" * 100_000 + b"]" * 100_000, "nested"),
        (b'{"map": "office", "start": "M\'", "goal": "B", "k_r": NaN}', "NaN"),
        (b'{"map": "office", "start": "M\'", "goal": "B", "faults": ["light"]}', "faults"),
        (b'{"map": "office", "start": "M\'", "goal": "B", "k_r": 1' + b"0" * 400 + b"}", "k_r"),
        (b'{"map": "office", "start": "M\'", "goal": "B", "seed": 1' + b"0" * 5000 + b"}", "digits"),
        (b'{"map": ["office"]}', "unknown map"),
    ],
)
def test_a_hostile_run_body_gets_a_400_with_a_json_error(srv, raw, needle):
    status, payload = request(srv, "POST", "/api/run", raw=raw)
    assert status in (400, 404) and needle in payload["error"]  # 404: a map that is not served


def test_validate_answers_a_huge_integer_as_a_problem_of_the_text(srv):
    status, payload = request(srv, "POST", "/api/validate", {"name": "m.toml", "text": "v = 1" + "0" * 5001})
    assert status in (200, 400) and ("4 300 digits" in json.dumps(payload))


def test_a_repeated_query_parameter_is_refused(srv):
    status, payload = request(srv, "GET", "/api/plan?map=factory&start=B&goal=K&goal=C")
    assert status == 400 and "twice" in payload["error"]


@pytest.mark.parametrize(
    "headers, status",
    [
        ({"Host": "evil.example:8765"}, 421),
        ({"Host": "rebind.attacker.test"}, 421),
        ({"Origin": "http://evil.example"}, 403),
        ({"Origin": "null"}, 403),
        ({"Sec-Fetch-Site": "cross-site"}, 403),
        ({"Content-Type": "text/plain"}, 415),
    ],
)
def test_requests_from_other_sites_are_refused(srv, headers, status):
    got, payload = request(srv, "POST", "/api/validate", {"name": "m.toml", "text": ""}, headers=headers)
    assert got == status and "error" in payload


def test_the_page_itself_may_write(srv):
    host, port = srv
    for h in (f"127.0.0.1:{port}", f"localhost:{port}"):
        got, _ = request(
            srv,
            "POST",
            "/api/validate",
            {"name": "m.toml", "text": ""},
            headers={"Host": h, "Origin": f"http://{h}", "Sec-Fetch-Site": "same-origin"},
        )
        assert got == 200


def test_a_half_sent_request_does_not_hold_a_thread(monkeypatch):
    monkeypatch.setattr(server_mod, "REQUEST_TIMEOUT_S", 0.5)
    s = make_server(MapRegistry(), port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    try:
        sock = socket.create_connection(s.server_address[:2], timeout=10)
        sock.sendall(b"GET /api/maps HTTP/1.1\r\nHost: 127.0.0.1\r\n")  # never finished
        t0 = time.perf_counter()
        assert sock.recv(100) == b""  # the server cut it off
        assert time.perf_counter() - t0 < 5
        sock.close()
    finally:
        s.shutdown()
        s.server_close()


def test_many_runs_at_once_are_answered_never_reset(srv):
    body = {"map": "office", "start": "M'", "goal": "B", "mode": "kinematic"}

    def one(_):
        return request(srv, "POST", "/api/run", body)[0]

    with concurrent.futures.ThreadPoolExecutor(40) as pool:
        statuses = list(pool.map(one, range(40)))
    assert statuses == [200] * 40  # the ones over MAX_CONNECTIONS waited their turn


def test_past_the_queue_a_request_gets_503_with_json(monkeypatch):
    monkeypatch.setattr(server_mod, "MAX_CONNECTIONS", 1)
    monkeypatch.setattr(server_mod, "QUEUE_WAIT_S", 0.1)
    s = make_server(MapRegistry(), port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    try:
        hold = socket.create_connection(s.server_address[:2], timeout=10)
        hold.sendall(b"GET /api/maps HTTP/1.1\r\n")  # takes the one slot until it times out
        time.sleep(0.2)
        status, payload = request(s.server_address[:2], "POST", "/api/validate", {"name": "m.toml", "text": ""})
        assert status == 503 and "busy" in payload["error"]
        hold.close()
    finally:
        s.shutdown()
        s.server_close()


def test_a_browser_that_goes_away_leaves_no_traceback(srv, capfd):
    host, port = srv
    for _ in range(5):
        sock = socket.create_connection((host, port))
        sock.sendall(f"GET /api/maps/factory/track HTTP/1.1\r\nHost: {host}:{port}\r\n\r\n".encode())
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
        sock.close()  # reset at once, before the answer is read
    time.sleep(1.0)
    assert "Traceback" not in capfd.readouterr().err


PROTO_MAP = """name = "proto"
nodes = [ { name = "__proto__", x = 0.0, y = 0.0 }, { name = "toString", x = 1.0, y = 0.0 },
          { name = "constructor", x = 1.0, y = 1.0 } ]
[[edges]]
id = "__proto__"
start = "__proto__"
end = "toString"
forward_weight = 1.0
backward_weight = 1.0
[[edges]]
id = "hasOwnProperty"
start = "toString"
end = "constructor"
forward_weight = 1.0
backward_weight = 1.0
"""


def test_the_page_draws_nodes_and_edges_named_like_object_properties(tmp_path):
    import shutil

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("Chromium is not installed (apt-get install -y chromium; .ci/run installs it)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is part of the test extra")
    (tmp_path / "proto.toml").write_text(PROTO_MAP)
    s = make_server(MapRegistry([tmp_path / "proto.toml"]), port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    host, port = s.server_address[:2]
    try:
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
            pg = browser.new_page(viewport={"width": 1100, "height": 800})
            errors = []
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.goto(f"http://{host}:{port}/")
            pg.wait_for_function("document.getElementById('summary').textContent.length > 0")
            pg.select_option("#map", "proto")
            pg.wait_for_function("document.getElementById('summary').textContent.startsWith('proto')")
            assert pg.locator("#start option").all_text_contents() == ["__proto__", "toString", "constructor"]
            pg.select_option("#start", "__proto__")
            pg.select_option("#goal", "constructor")
            pg.click("#plan")
            pg.wait_for_function("document.getElementById('route').textContent.includes('cost')")
            assert pg.text_content("#route").startswith("__proto__ → toString → constructor")
            pg.screenshot(path=str(tmp_path / "proto.png"))
            browser.close()
        assert not errors, errors
    finally:
        s.shutdown()
        s.server_close()
