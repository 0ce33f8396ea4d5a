// Stand-alone pendant: real press and release over the websocket (/api/stream).
// Each pointer or key holds its own press; the server releases everything this page
// holds when the connection drops (dead man), and the page releases on blur.
"use strict";

const $ = (id) => document.getElementById(id);
let ws = null;
const active = new Map(); // pointerId or key -> {axis, direction, unit}

function unitFor(axis) {
  if (axis === "bridge") return "both";
  const v = $(axis + "-unit").value;
  return v === "both" ? "both" : Number(v);
}

function send(msg) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg));
}

function press(id, axis, direction) {
  if (active.has(id)) return;
  const cmd = { axis, direction, unit: unitFor(axis) };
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

$("estop").addEventListener("click", () => send({ type: "estop" }));
$("reset").addEventListener("click", () => send({ type: "reset" }));

function show(s) {
  const a = s.axes;
  $("mode").textContent = s.pendant.mode;
  $("x").textContent = a.bridge.position.toFixed(2);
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

function connect() {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  ws = new WebSocket(`${proto}://${location.host}/api/stream`);
  ws.onopen = () => { $("link").textContent = "connected"; $("link").className = "ok"; };
  ws.onmessage = (e) => {
    const m = JSON.parse(e.data);
    if (m.type === "snapshot") show(m.data);
  };
  ws.onclose = () => {
    $("link").textContent = "disconnected: retrying";
    $("link").className = "bad";
    active.clear(); // the server already released our holds
    setTimeout(connect, 1000);
  };
}
connect();
