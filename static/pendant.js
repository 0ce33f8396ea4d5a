// Stand-alone pendant: real press and release over the websocket (/api/stream).
// Each pointer or key holds its own press. Every hold has a lease on the server: it
// lapses 0.5 s after this page's last message, so while anything is held the page
// sends a heartbeat every 100 ms. The page watches the link from its side too: the
// server sends a snapshot at least every 100 ms, and after 0.3 s without one the
// link turns red and the page lets go of everything (a stalled link is a release).
"use strict";

const $ = (id) => document.getElementById(id);
const HEARTBEAT_MS = 100;
const STALE_MS = 300;
let ws = null;
let lastSnapshot = 0; // performance.now() of the last server snapshot
const active = new Map(); // pointerId or key -> {axis, direction, unit}
// a page opened with ?token=... shows it to the websocket too
const TOKEN = new URLSearchParams(location.search).get("token");

function linkFresh() {
  return ws && ws.readyState === WebSocket.OPEN && performance.now() - lastSnapshot <= STALE_MS;
}

function unitFor(axis) {
  if (axis === "bridge") return "both";
  const v = $(axis + "-unit").value;
  return v === "both" ? "both" : Number(v);
}

function send(msg) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg));
}

let mode = "hold"; // the server's, as the last snapshot said

function press(id, axis, direction) {
  if (active.has(id) || !linkFresh()) return; // no driving over a stale link
  const cmd = { axis, direction, unit: unitFor(axis) };
  if (mode === "step") { // a push is one fixed-step move: nothing is held
    send({ type: "step", ...cmd });
    return;
  }
  active.set(id, cmd);
  send({ type: "press", ...cmd });
}

function release(id) {
  const cmd = active.get(id);
  if (!cmd) return;
  active.delete(id);
  // keep the axis held if another finger or key still holds it
  for (const other of active.values()) {
    if (other.axis === cmd.axis && other.direction === cmd.direction) return;
  }
  send({ type: "release", axis: cmd.axis, unit: cmd.unit });
}

function releaseAll() {
  for (const id of [...active.keys()]) release(id);
}

document.querySelectorAll("button.jog").forEach((b) => {
  const axis = b.dataset.axis;
  const dir = Number(b.dataset.dir);
  b.addEventListener("pointerdown", (e) => {
    b.setPointerCapture(e.pointerId);
    b.classList.add("held");
    press("p" + e.pointerId, axis, dir);
  });
  const up = (e) => {
    b.classList.remove("held");
    release("p" + e.pointerId);
  };
  b.addEventListener("pointerup", up);
  b.addEventListener("pointercancel", up);
  b.addEventListener("lostpointercapture", up);
  b.addEventListener("contextmenu", (e) => e.preventDefault());
});

const KEYS = {
  ArrowLeft: ["bridge", -1], ArrowRight: ["bridge", 1],
  ArrowDown: ["trolley", -1], ArrowUp: ["trolley", 1],
  PageUp: ["hoist", 1], PageDown: ["hoist", -1],
};

window.addEventListener("keydown", (e) => {
  if (e.code === "Space") { send({ type: "estop" }); e.preventDefault(); return; }
  if (e.key === "r" || e.key === "R") { send({ type: "reset" }); return; }
  const k = KEYS[e.key];
  if (!k) return;
  e.preventDefault();
  if (!e.repeat) press("k" + e.key, k[0], k[1]);
});
window.addEventListener("keyup", (e) => release("k" + e.key));
window.addEventListener("blur", releaseAll);
document.addEventListener("visibilitychange", () => { if (document.hidden) releaseAll(); });

$("mode-select").addEventListener("change", (e) => send({ type: "mode", mode: e.target.value }));
$("estop").addEventListener("click", () => send({ type: "estop" }));
$("reset").addEventListener("click", () => send({ type: "reset" }));

function show(s) {
  const a = s.axes;
  mode = s.pendant.mode;
  if (document.activeElement !== $("mode-select")) $("mode-select").value = mode;
  // a light per axis: shaping on, off, or hidden (null during a blind study trial)
  for (const [axis, ch] of [["bridge", "bridge"], ["trolley", "trolley_1"], ["hoist", "hoist_1"]]) {
    const on = a[ch].shaping;
    $("shape-" + axis).className = "light " + (on === null ? "hidden" : (on ? "on" : "off"));
  }
  $("x").textContent = a.bridge.position.toFixed(2);
  // where the bridge and trolleys stop if let go now (shaped axes coast for seconds)
  const known = [a.bridge, a.trolley_1, a.trolley_2].every((d) => d.stop_at != null);
  const mid = (k) => 0.5 * (a.trolley_1[k] + a.trolley_2[k]);
  const moving = known && (Math.abs(a.bridge.stop_at - a.bridge.position) > 0.005 ||
    Math.abs(mid("stop_at") - mid("position")) > 0.005);
  $("stop").textContent = moving
    ? `stops at x ${a.bridge.stop_at.toFixed(2)} m, y ${mid("stop_at").toFixed(2)} m` : "";
  $("stop").dataset.x = known ? String(a.bridge.stop_at) : "";
  $("stop").dataset.held = String(s.pendant.held.length); // the prediction is "if let go now"
  $("y").textContent = a.trolley_1.position.toFixed(2) + " / " + a.trolley_2.position.toFixed(2);
  $("l").textContent = a.hoist_1.position.toFixed(2) + " / " + a.hoist_2.position.toFixed(2);
  const g = s.angles_deg;
  $("sway").textContent = Math.max(Math.abs(g.phi_1), Math.abs(g.phi_2), Math.abs(g.theta_1)).toFixed(1);
  $("pushes").textContent = s.pendant.button_pushes;
  const f = $("fault");
  const msg = s.estop ? "E-STOP latched: press reset" : (s.status !== "ok" ? "fault: " + s.status : "");
  f.hidden = !msg;
  f.textContent = msg;
  document.body.classList.toggle("stopped", !!s.estop);
}

function dropHolds() {
  active.clear();
  document.querySelectorAll("button.jog.held").forEach((b) => b.classList.remove("held"));
}

// heartbeat: the server's lease on our holds lasts 0.5 s past our last message
setInterval(() => {
  if (active.size && linkFresh()) send({ type: "heartbeat" });
}, HEARTBEAT_MS);

// the link's age, every 50 ms; stale -> red and stop
setInterval(() => {
  const link = $("link");
  if (!ws || ws.readyState !== WebSocket.OPEN) return;
  const age = Math.round(performance.now() - lastSnapshot);
  const stale = age > STALE_MS;
  link.textContent = stale ? `link lost: no update for ${age} ms` : `link ${age} ms`;
  link.className = stale ? "bad" : "ok";
  link.dataset.age = String(age);
  if (stale && active.size) {
    for (const id of [...active.keys()]) release(id); // reaches the server if it still can
    dropHolds();
  }
}, 50);

function connect() {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const q = TOKEN ? `?token=${encodeURIComponent(TOKEN)}` : "";
  ws = new WebSocket(`${proto}://${location.host}/api/stream${q}`);
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.type === "snapshot") {
      lastSnapshot = performance.now();
      show(m.data);
    }
  };
  ws.onclose = () => {
    $("link").textContent = "disconnected: retrying";
    $("link").className = "bad";
    dropHolds(); // the server already released our holds
    setTimeout(connect, 1000);
  };
}
connect();
