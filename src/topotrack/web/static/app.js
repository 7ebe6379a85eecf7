// topotrack's web app: the map on a canvas (pan with the mouse, zoom with the wheel), routes planned by
// clicking, missions simulated on the server and replayed. No framework, nothing from a CDN.
"use strict";

const $ = (id) => document.getElementById(id);
// Tables keyed by names from a map file have no prototype: a node or edge named "__proto__" or
// "toString" is a key like any other, not Object.prototype's.
const table = (entries) => Object.assign(Object.create(null), entries || {});
const S = { map: null, geo: null, track: table(), nodes: table(), edges: [], blocked: new Set(), route: null, run: null,
            fleet: null, obstacles: [],
            view: { s: 50, ox: 0, oy: 0 }, t: 0, playing: false, pickGoal: false };

async function api(path, body) {
  const r = await fetch(path, body === undefined ? {} :
    { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  const data = await r.json();
  if (!r.ok) throw new Error(data.error || r.statusText);
  return data;
}

// ---- the map ---------------------------------------------------------------------------------
async function loadMaps() {
  const maps = await api("/api/maps");
  $("map").innerHTML = maps.map((m) => `<option value="${esc(m.name)}">${esc(m.name)}</option>`).join("");
  S.counts = table(Object.fromEntries(maps.map((m) => [m.name, m])));
  await selectMap(maps[0].name);
}

function esc(s) { return String(s).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`); }

async function selectMap(name) {
  S.map = name;
  [S.geo, S.track] = await Promise.all([api(`/api/maps/${encodeURIComponent(name)}`),
                                        api(`/api/maps/${encodeURIComponent(name)}/track`).then((t) => table(t.edges))]);
  S.lineHalfWidth = S.lineHalfWidth || 0.01;
  S.nodes = table(); S.edges = []; S.blocked.clear(); S.route = null; S.run = null; S.fleet = null; S.obstacles = [];
  const byId = table();
  for (const f of S.geo.features) {
    const p = f.properties;
    if (f.geometry.type === "Point") {
      const n = (p.metadata && p.metadata.name) || String(p.id);
      byId[p.id] = n;
      S.nodes[n] = f.geometry.coordinates;
    }
  }
  const seen = table();
  for (const f of S.geo.features) {
    const p = f.properties;
    if (f.geometry.type === "Point") continue;
    const id = (p.metadata && p.metadata.name) || String(p.id);
    const dir = (p.metadata && p.metadata.direction) || "forward";
    const e = seen[id] || (seen[id] = { id, a: byId[p.startid], b: byId[p.endid], fw: null, bw: null });
    if (dir === "forward") e.fw = p.cost; else e.bw = p.cost;
    if (!S.edges.includes(e)) S.edges.push(e);
  }
  const c = S.counts[name];
  $("summary").textContent = `${name}: ${c.nodes} nodes, ${c.edges} edges`;
  const opts = Object.keys(S.nodes).map((n) => `<option>${esc(n)}</option>`).join("");
  $("start").innerHTML = opts; $("goal").innerHTML = opts;
  const names = Object.keys(S.nodes);
  $("goal").value = names[Math.min(names.length - 1, 4)];
  $("route").textContent = ""; $("status").textContent = ""; $("events").innerHTML = "";
  $("blocked").textContent = "none"; $("obstacles").textContent = "none";
  fit(); resetReplay(); draw();
}

function fit() {
  const xs = [], ys = [];
  for (const pts of Object.values(S.track)) for (const [x, y] of pts) { xs.push(x); ys.push(y); }
  for (const [x, y] of Object.values(S.nodes)) { xs.push(x); ys.push(y); }
  const cv = $("canvas"), pad = 40;
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const s = Math.min((cv.width - 2 * pad) / Math.max(x1 - x0, 1e-6), (cv.height - 2 * pad) / Math.max(y1 - y0, 1e-6));
  S.view = { s, ox: (cv.width - s * (x1 + x0)) / 2, oy: (cv.height + s * (y1 + y0)) / 2 };
}

const toScreen = ([x, y]) => [S.view.ox + S.view.s * x, S.view.oy - S.view.s * y];
const toWorld = (px, py) => [(px - S.view.ox) / S.view.s, (S.view.oy - py) / S.view.s];

function line(ctx, pts, colour, width) {
  ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.beginPath();
  pts.forEach((p, i) => { const [u, v] = toScreen(p); i ? ctx.lineTo(u, v) : ctx.moveTo(u, v); });
  ctx.stroke();
}

function draw() {
  const cv = $("canvas"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  ctx.lineCap = "round"; ctx.lineJoin = "round";
  const onRoute = new Set(S.route ? S.route.edges.map((e) => e.id) : []);
  for (const e of S.edges) {
    const pts = S.track[e.id] || [S.nodes[e.a], S.nodes[e.b]];
    // the painted line at its real width once zoomed in far enough to show it (6 px at the least)
    line(ctx, pts, S.blocked.has(e.id) ? "#d62728" : "#bbb", Math.max(6, 2 * S.lineHalfWidth * S.view.s));
    if (onRoute.has(e.id)) line(ctx, pts, "#ff9f1c", 3);
    // the preferred direction: an arrow at mid-edge along the cheaper way
    if (e.bw === null || e.fw < e.bw || e.bw < e.fw) {
      const k = Math.floor(pts.length / 2), fwd = e.bw === null || e.fw < e.bw;
      const [p, q] = fwd ? [pts[Math.max(k - 1, 0)], pts[k]] : [pts[k], pts[Math.max(k - 1, 0)]];
      arrow(ctx, p, q);
    }
    const [u, v] = toScreen(pts[Math.floor(pts.length / 2)]);
    ctx.fillStyle = "#888"; ctx.font = "11px system-ui"; ctx.fillText(e.id, u + 5, v - 5);
  }
  for (const [n, p] of Object.entries(S.nodes)) {
    const [u, v] = toScreen(p);
    const sel = n === $("start").value ? "#2ca02c" : n === $("goal").value ? "#d62728" : "#1f77b4";
    ctx.fillStyle = sel; ctx.beginPath(); ctx.arc(u, v, 6, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#123"; ctx.font = "bold 13px system-ui"; ctx.fillText(n, u + 8, v + 14);
  }
  for (const o of S.obstacles) {  // an obstacle: a red square on the line, where the bump switches will meet it
    const pts = S.track[o.id], [u, v] = toScreen(pts[o.k]), h = Math.max(4, 0.02 * S.view.s);
    ctx.fillStyle = "#d62728"; ctx.fillRect(u - h, v - h, 2 * h, 2 * h);
  }
  if (S.run) drawRobot(ctx);
  if (S.fleet) drawFleet(ctx);
}

// shift-click on an edge: an obstacle there (again: removed); sent as "EDGE@FRACTION" of the edge from its start
function toggleObstacle(id, px, py) {
  const pts = S.track[id];
  let k = 0, best = Infinity;
  pts.forEach((p, i) => { const [u, v] = toScreen(p), d = Math.hypot(u - px, v - py); if (d < best) { best = d; k = i; } });
  const near = S.obstacles.findIndex((o) => o.id === id && Math.abs(o.k - k) <= 3);
  if (near >= 0) S.obstacles.splice(near, 1);
  else S.obstacles.push({ id, k, f: pts.length > 1 ? k / (pts.length - 1) : 0.5 });
  $("obstacles").textContent = S.obstacles.map((o) => `${o.id}@${o.f.toFixed(2)}`).join(", ") || "none";
  draw();
}

function arrow(ctx, p, q) {
  const [a, b] = [toScreen(p), toScreen(q)];
  const ang = Math.atan2(b[1] - a[1], b[0] - a[0]);
  ctx.fillStyle = "#999"; ctx.beginPath();
  ctx.moveTo(b[0], b[1]);
  ctx.lineTo(b[0] - 9 * Math.cos(ang - 0.45), b[1] - 9 * Math.sin(ang - 0.45));
  ctx.lineTo(b[0] - 9 * Math.cos(ang + 0.45), b[1] - 9 * Math.sin(ang + 0.45));
  ctx.fill();
}

// ---- the robot's replay ------------------------------------------------------------------------
// the replayed run's clock: a mission's trace, or a fleet's replay
const times = () => (S.run ? S.run.trace.t : S.fleet ? S.fleet.replay.t : [0]);
const endTime = () => { const ts = times(); return ts[ts.length - 1] || 0; };

function indexAt(t) {
  const ts = times();
  let lo = 0, hi = ts.length - 1;
  while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid - 1; }
  return lo;
}

function drawRobot(ctx) {
  const tr = S.run.trace, i = indexAt(S.t);
  line(ctx, tr.x.slice(0, i + 1).map((x, k) => [x, tr.y[k]]), "#9467bd", 1.5);
  // the robot to scale (its outline, the profile's body disc), see-through so its sensor spots show
  const [u, v] = toScreen([tr.x[i], tr.y[i]]), th = tr.theta[i], r = Math.max(5, S.run.robot.body_radius_m * S.view.s);
  const colour = ["#2ca02c", "#ff7f0e", "#d62728", "#d62728"][tr.state[i]] || "#333";
  ctx.globalAlpha = 0.45; ctx.fillStyle = colour;
  ctx.beginPath(); ctx.arc(u, v, r, 0, 2 * Math.PI); ctx.fill();
  ctx.globalAlpha = 1; ctx.strokeStyle = colour; ctx.lineWidth = 1.5; ctx.stroke();
  // the two line sensors' spots, where the robot's profile puts them
  const lead = S.run.robot.sensor_lead_m, half = S.run.robot.sensor_half_spacing_m;
  for (const side of [-1, 1]) {
    const sx = tr.x[i] + lead * Math.cos(th) - side * half * Math.sin(th);
    const sy = tr.y[i] + lead * Math.sin(th) + side * half * Math.cos(th);
    const [a, b] = toScreen([sx, sy]);
    ctx.fillStyle = "#000"; ctx.fillRect(a - 1.5, b - 1.5, 3, 3);
  }
  ctx.strokeStyle = "#000"; ctx.beginPath(); ctx.moveTo(u, v);
  ctx.lineTo(u + 1.6 * r * Math.cos(th), v - 1.6 * r * Math.sin(th)); ctx.stroke();
  $("clock").textContent = `${S.t.toFixed(1)} s`;
}

// a fleet: every robot as a disc coloured by what it is doing, its number beside it, its path so far
const STATE_COLOURS = { idle: "#999", driving: "#2ca02c", waiting: "#ff7f0e", delayed: "#9467bd", failed: "#d62728" };

function drawFleet(ctx) {
  const rp = S.fleet.replay, i = indexAt(S.t), r = Math.max(4, S.fleet.body_radius_m * S.view.s);
  rp.robots.forEach((rb, k) => {
    const from = Math.max(0, i - 120);  // the last minute of its path
    line(ctx, rb.x.slice(from, i + 1).map((x, q) => [x, rb.y[from + q]]), "rgba(60,60,140,0.35)", 1.5);
    const [u, v] = toScreen([rb.x[i], rb.y[i]]);
    ctx.fillStyle = STATE_COLOURS[rp.states[rb.state[i]]] || "#333";
    ctx.beginPath(); ctx.arc(u, v, r, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#000"; ctx.font = "bold 11px system-ui"; ctx.fillText(String(k), u + r + 2, v - r);
  });
  $("clock").textContent = `${S.t.toFixed(1)} s`;
}

function drawPlot() {
  const cv = $("plot"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  ctx.fillStyle = "#555"; ctx.font = "11px system-ui"; ctx.fillText("lateral error [mm]", 6, 12);
  if (S.fleet) return drawFleetPlot(cv, ctx);
  if (!S.run) return;
  const tr = S.run.trace, T = tr.t[tr.t.length - 1] || 1;
  const edge = 1000 * S.run.robot.line_half_width_m;  // beyond it the robot has left the line
  // the scale fits the run (a 1 mm run is not a flat line); the line's edges drawn when in range
  const E = Math.max(0.5, 1.15 * Math.max(...tr.lateral_error_m.map((e) => Math.abs(e) * 1000)));
  const X = (t) => 40 + (cv.width - 50) * t / T, Y = (e) => (cv.height - 14) / 2 - ((cv.height - 14) / 2 - 16) * e / E;
  ctx.strokeStyle = "#ddd"; ctx.beginPath(); ctx.moveTo(40, Y(0)); ctx.lineTo(cv.width - 10, Y(0)); ctx.stroke();
  if (E >= edge) {
    ctx.strokeStyle = "#f4a6a6"; ctx.beginPath();
    for (const lim of [edge, -edge]) { ctx.moveTo(40, Y(lim)); ctx.lineTo(cv.width - 10, Y(lim)); }
    ctx.stroke(); ctx.fillText(`±${edge} (line's edge)`, 44, Y(edge) - 2);
  }
  ctx.fillText(`±${E.toFixed(E < 2 ? 2 : 1)}`, 4, Y(E) + 10);
  const step = [1, 2, 5, 10, 20, 30, 60, 120, 300, 600].find((s) => T / s <= 8) || 1200;
  for (let t = 0; t <= T + 1e-9; t += step) {  // the time axis
    ctx.fillText(`${t} s`, X(t) - 8, cv.height - 2);
    ctx.strokeStyle = "#eee"; ctx.beginPath(); ctx.moveTo(X(t), 16); ctx.lineTo(X(t), cv.height - 14); ctx.stroke();
  }
  ctx.strokeStyle = "#1f77b4"; ctx.beginPath();
  tr.t.forEach((t, k) => { const [u, v] = [X(t), Y(tr.lateral_error_m[k] * 1000)]; k ? ctx.lineTo(u, v) : ctx.moveTo(u, v); });
  ctx.stroke();
  ctx.strokeStyle = "#d62728"; ctx.beginPath(); ctx.moveTo(X(S.t), 14); ctx.lineTo(X(S.t), cv.height - 2); ctx.stroke();
}

// a fleet's plot: how many robots wait, over the shift
function drawFleetPlot(cv, ctx) {
  ctx.clearRect(0, 0, cv.width, cv.height);
  ctx.fillStyle = "#555"; ctx.font = "11px system-ui"; ctx.fillText("robots waiting", 6, 12);
  const rp = S.fleet.replay, T = endTime() || 1, K = rp.robots.length, w = rp.states.indexOf("waiting");
  const X = (t) => 40 + (cv.width - 50) * t / T, Y = (n) => cv.height - 8 - (cv.height - 26) * n / K;
  ctx.strokeStyle = "#ff7f0e"; ctx.beginPath();
  rp.t.forEach((t, q) => {
    const n = rp.robots.reduce((a, rb) => a + (rb.state[q] === w ? 1 : 0), 0);
    q ? ctx.lineTo(X(t), Y(n)) : ctx.moveTo(X(t), Y(n));
  });
  ctx.stroke();
  ctx.fillText(String(K), 24, Y(K) + 4); ctx.fillText("0", 24, Y(0) + 4);
  ctx.strokeStyle = "#d62728"; ctx.beginPath(); ctx.moveTo(X(S.t), 14); ctx.lineTo(X(S.t), cv.height - 2); ctx.stroke();
}

function resetReplay() {
  S.playing = false; S.t = 0;
  const none = !S.run && !S.fleet;
  $("play").textContent = "play"; $("play").disabled = none; $("time").disabled = none;
  $("time").value = 0; $("clock").textContent = "0.0 s"; drawPlot();
}

function setTime(t) {
  const T = endTime();
  S.t = Math.max(0, Math.min(T, t));
  $("time").value = Math.round(1000 * S.t / T);
  draw(); drawPlot();
}

function tick(prev) {
  requestAnimationFrame((now) => {
    if (!S.playing || !(S.run || S.fleet)) return;
    const T = endTime();
    setTime(S.t + (prev ? (now - prev) / 1000 : 0) * Math.max(1, T / 20));  // the whole run in ~20 s
    if (S.t >= T) { S.playing = false; $("play").textContent = "play"; return; }
    tick(now);
  });
}

// ---- planning and running ----------------------------------------------------------------------
async function plan() {
  const q = new URLSearchParams({ map: S.map, start: $("start").value, goal: $("goal").value });
  if (S.blocked.size) q.set("avoid", [...S.blocked].join(","));
  try {
    S.route = await api(`/api/plan?${q}`);
    $("route").textContent = `${S.route.nodes.join(" → ")}\ncost ${S.route.cost.toFixed(3)}\nedges ` +
      S.route.edges.map((e) => (e.reversed ? "-" : "") + e.id).join(" ") +
      (S.route.from_memory ? "\n(from the route memory)" : "");
  } catch (err) { S.route = null; $("route").textContent = `no route: ${err.message}`; }
  draw();
}

// what a mission that did not reach its goal ended with, in words
const ENDED = { lost: "ended — the line was lost (the robot stopped and alerted)",
                obstructed: "ended — obstructed, and no way around was left", no_route: "ended — no route to the goal" };

async function run() {
  const w = $("weights").value.split(",").map(Number);
  const body = { map: S.map, start: $("start").value, goal: $("goal").value, faults: $("faults").value,
                 mode: $("mode").value, seed: Number($("seed").value), k_r: Number($("kr").value), weights: w,
                 avoid: [...S.blocked], obstacles: S.obstacles.map((o) => `${o.id}@${o.f.toFixed(4)}`) };
  $("status").className = ""; $("status").textContent = "simulating …"; $("run").disabled = true;
  try {
    S.run = await api("/api/run", body); S.fleet = null; S.lineHalfWidth = S.run.robot.line_half_width_m;
    $("events").innerHTML = S.run.events.map((e) => `<li>${e.t_s !== undefined ? e.t_s.toFixed(1) + " s " : ""}` +
      `${esc(e.event)}${e.edge ? " " + esc(e.edge) : ""}</li>`).join("");
    $("status").className = S.run.reached ? "ok" : "bad";
    $("status").textContent = `${S.run.time_s.toFixed(1)} s, ${S.run.distance_m.toFixed(2)} m, max error ` +
      `${(S.run.max_error_m * 1000).toFixed(1)} mm\n${S.run.reached ? "done — goal reached" : ENDED[S.run.outcome] ||
        "ended — " + S.run.outcome}`;
    resetReplay(); setTime(0);
    S.playing = true; $("play").textContent = "pause"; tick();
  } catch (err) { $("status").className = "bad"; $("status").textContent = `error: ${err.message}`; }
  $("run").disabled = false;
}

async function runFleet() {
  const body = { map: S.map, robots: Number($("robots").value), minutes: Number($("minutes").value),
                 traffic: $("traffic").value, nu: $("nu").value, seed: Number($("seed").value), faults: $("faults").value };
  $("fleetstatus").className = ""; $("fleetstatus").textContent = "simulating the fleet …"; $("fleetrun").disabled = true;
  try {
    S.fleet = await api("/api/fleet", body); S.run = null;
    const f = S.fleet;
    $("fleetstatus").className = f.collisions ? "bad" : "ok";
    $("fleetstatus").textContent = `${f.jobs_done} of ${f.jobs_released} jobs, ${f.collisions} collisions, ` +
      `${f.deadlocks_detected} deadlocks (${f.deadlocks_resolved} resolved), waits ${f.wait_s_mean.toFixed(1)} s mean` +
      `\nfleet done — ${f.wall_s.toFixed(1)} s`;
    $("legend").innerHTML = Object.entries(STATE_COLOURS).map(([k, c]) =>
      `<span style="color:${c}">●</span> ${esc(k)}`).join(" ");
    resetReplay(); setTime(0);
    S.playing = true; $("play").textContent = "pause"; tick();
  } catch (err) { $("fleetstatus").className = "bad"; $("fleetstatus").textContent = `error: ${err.message}`; }
  $("fleetrun").disabled = false;
}

// ---- the mouse: pan, zoom, pick nodes and edges, hover weights -----------------------------------
function nearest(px, py) {
  let best = { d: 12, kind: null };
  for (const [n, p] of Object.entries(S.nodes)) {
    const [u, v] = toScreen(p), d = Math.hypot(u - px, v - py);
    if (d < best.d) best = { d, kind: "node", id: n };
  }
  if (best.kind) return best;
  for (const e of S.edges) {
    for (const p of S.track[e.id] || []) {
      const [u, v] = toScreen(p), d = Math.hypot(u - px, v - py);
      if (d < best.d) best = { d, kind: "edge", id: e.id, e };
    }
  }
  return best;
}

function wireMouse() {
  const cv = $("canvas");
  let drag = null;
  cv.addEventListener("mousedown", (ev) => { drag = { x: ev.offsetX, y: ev.offsetY, moved: false }; });
  cv.addEventListener("mousemove", (ev) => {
    if (drag) {
      const dx = ev.offsetX - drag.x, dy = ev.offsetY - drag.y;
      if (Math.abs(dx) + Math.abs(dy) > 2) drag.moved = true;
      S.view.ox += dx; S.view.oy += dy; drag.x = ev.offsetX; drag.y = ev.offsetY;
      if (drag.moved) draw();
      return;
    }
    const hit = nearest(ev.offsetX, ev.offsetY), tip = $("tip");
    if (hit.kind === "edge") {
      tip.hidden = false; tip.style.left = `${ev.offsetX + 14}px`; tip.style.top = `${ev.offsetY + 10}px`;
      tip.textContent = `${hit.id}: ${hit.e.a}→${hit.e.b} ${fmt(hit.e.fw)}, ${hit.e.b}→${hit.e.a} ${fmt(hit.e.bw)}`;
    } else tip.hidden = true;
  });
  cv.addEventListener("mouseup", (ev) => {
    const wasDrag = drag && drag.moved; drag = null;
    if (wasDrag) return;
    const hit = nearest(ev.offsetX, ev.offsetY);
    if (hit.kind === "node") {
      $(S.pickGoal ? "goal" : "start").value = hit.id; S.pickGoal = !S.pickGoal; draw();
    } else if (hit.kind === "edge" && ev.shiftKey) {
      toggleObstacle(hit.id, ev.offsetX, ev.offsetY);
    } else if (hit.kind === "edge") {
      S.blocked.has(hit.id) ? S.blocked.delete(hit.id) : S.blocked.add(hit.id);
      $("blocked").textContent = [...S.blocked].join(", ") || "none"; draw();
    }
  });
  cv.addEventListener("mouseleave", () => { drag = null; $("tip").hidden = true; });
  cv.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    const k = Math.exp(-ev.deltaY * 0.0015), [wx, wy] = toWorld(ev.offsetX, ev.offsetY);
    S.view.s *= k; S.view.ox = ev.offsetX - S.view.s * wx; S.view.oy = ev.offsetY + S.view.s * wy; draw();
  }, { passive: false });
}

const fmt = (w) => (w === null || w === undefined ? "one-way" : Number(w).toFixed(3));

// ---- dropping a map file -------------------------------------------------------------------------
function wireDrop() {
  const zone = document.body;
  zone.addEventListener("dragover", (ev) => { ev.preventDefault(); $("drop").classList.add("over"); });
  zone.addEventListener("dragleave", () => $("drop").classList.remove("over"));
  zone.addEventListener("drop", async (ev) => {
    ev.preventDefault(); $("drop").classList.remove("over");
    const file = ev.dataTransfer.files[0];
    if (file) await validate(file.name, await file.text());
  });
}

async function validate(name, text) {
  $("dropname").textContent = name;
  try {
    const r = await api("/api/validate", { name, text });
    $("problems").innerHTML = r.problems.length ? r.problems.map((p) =>
      `<li class="${esc(p.severity)}">${esc(p.severity)}: ${esc(p.item)}: ${esc(p.message)}</li>`).join("") :
      "<li>no problems: the map is valid</li>";
  } catch (err) { $("problems").innerHTML = `<li class="error">${esc(err.message)}</li>`; }
}

// for scripts and tests: where a node or the middle of an edge is drawn, in canvas pixels
const nodeAt = (n) => toScreen(S.nodes[n]);
const edgeAt = (id) => { const pts = S.track[id]; return toScreen(pts[Math.floor(pts.length / 2)]); };
const edgePointAt = (id, f) => { const pts = S.track[id]; return toScreen(pts[Math.round(f * (pts.length - 1))]); };
window.topotrack = { validate, state: S, nodeAt, edgeAt, edgePointAt };

window.addEventListener("DOMContentLoaded", async () => {
  wireMouse(); wireDrop();
  $("map").addEventListener("change", (ev) => selectMap(ev.target.value));
  $("start").addEventListener("change", draw); $("goal").addEventListener("change", draw);
  $("plan").addEventListener("click", plan); $("run").addEventListener("click", run);
  $("fleetrun").addEventListener("click", runFleet);
  $("play").addEventListener("click", () => {
    S.playing = !S.playing; $("play").textContent = S.playing ? "pause" : "play";
    if (S.playing) { if (S.t >= endTime()) S.t = 0; tick(); }
  });
  $("time").addEventListener("input", (ev) => {
    S.playing = false; $("play").textContent = "play";
    setTime(endTime() * ev.target.value / 1000);
  });
  await loadMaps();
});
