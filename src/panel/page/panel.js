// The macsph panel: shows the run from /events (server-sent events) and sends each action as
// one command line to POST /command, the same commands the console takes.
"use strict";

const $ = (id) => document.getElementById(id);
const panel = { config: null, info: null, status: null, replies: [] };
// For tests and the curious: the last facts received and every reply to this page.
window.macsphPanel = panel;

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function logLine(text, cls) {
  const li = el("li", { class: cls }, text);
  const log = $("log");
  log.prepend(li);
  while (log.children.length > 300) log.lastChild.remove();
}

// Send one command; the reply (`ok …` or `error …`) goes to the log, errors in red.
async function send(line) {
  let reply;
  try {
    const r = await fetch("/command", {
      method: "POST",
      headers: { "Content-Type": "text/plain", "X-Macsph-Panel": "1" },
      body: line,
    });
    reply = (await r.text()).trim();
  } catch (e) {
    reply = "error the panel's server cannot be reached: " + e;
  }
  const ok = reply.startsWith("ok");
  panel.replies.push({ line, reply, ok });
  logLine("> " + line + " → " + reply, ok ? "reply-ok" : "error");
  return { ok, reply };
}

function num(x, digits) {
  return x === null || x === undefined ? "–" : Number(x).toFixed(digits);
}

function fieldNumber(input, what) {
  const t = input.value.trim();
  const v = Number(t);
  if (t === "" || !Number.isFinite(v)) throw new Error(what + " `" + t + "` is not a number");
  return v;
}

// --- sets and forces --------------------------------------------------------------------
let shownSets = [];

function forceLine(name, row, hold) {
  const d = ["dx", "dy", "dz"].map((k) => fieldNumber(row.querySelector("." + k), "direction " + k[1]));
  const len = Math.hypot(...d);
  if (len === 0) throw new Error("the direction is zero");
  const mag = fieldNumber(row.querySelector(".mag"), "magnitude");
  const unit = row.querySelector(".unit").value;
  const v = d.map((x) => String((x / len) * mag));
  let line = `force ${name} ${unit} ${v.join(" ")}`;
  if (!hold) {
    const dur = row.querySelector(".dur").value.trim();
    if (dur !== "" && Number(dur) !== 0) line += " for " + fieldNumber(row.querySelector(".dur"), "duration");
  }
  return line;
}

function tryForce(name, row, hold) {
  try {
    return send(forceLine(name, row, hold));
  } catch (e) {
    logLine("(not sent) " + e.message, "error");
    return Promise.resolve({ ok: false });
  }
}

function setRow(name) {
  const input = (cls, value, size) => el("input", { class: cls, value, size: String(size) });
  const unit = el("select", { class: "unit" }, el("option", { value: "accel" }, "m/s²"),
    el("option", { value: "newton" }, "N"));
  const row = el("tr", { id: "set-" + name, "data-set": name });
  // The push sent on press; the stop on release waits for its answer, so the two arrive in
  // order.
  let holding = null;
  const release = () => {
    if (!holding) return;
    const pushed = holding;
    holding = null;
    hold.classList.remove("held");
    pushed.then((r) => { if (r.ok) send(`stop ${name}`); });
  };
  const hold = el("button", {
    class: "hold",
    onpointerdown: (e) => {
      e.preventDefault();
      hold.classList.add("held");
      holding = tryForce(name, row, true);
    },
    onpointerup: release,
    onpointerleave: release,
    onpointercancel: release,
  }, "Hold");
  row.append(
    el("td", {}, name),
    el("td", { class: "num count" }, "–"),
    el("td", { class: "num centre" }, "–"),
    el("td", { class: "force" }, "none"),
    el("td", {}, input("dx", "0", 4), input("dy", "1", 4), input("dz", "0", 4)),
    el("td", {}, input("mag", "15", 5), unit),
    el("td", {}, input("dur", "0.2", 4)),
    el("td", {},
      el("button", { class: "push", onclick: () => tryForce(name, row, false) }, "Push"), " ",
      hold, " ",
      el("button", { class: "stop", onclick: () => send(`stop ${name}`) }, "Stop")),
  );
  return row;
}

function showSets(names) {
  if (names.join("\n") === shownSets.join("\n")) return;
  shownSets = names.slice();
  const body = $("sets").tBodies[0];
  body.replaceChildren(...names.map(setRow));
}

// --- state ------------------------------------------------------------------------------
function showStatus(s) {
  panel.status = s;
  const st = $("state");
  st.textContent = `step ${s.step} · t = ${num(s.time, 4)} s · ${num(s.steps_per_s, 0)} steps/s · ${s.paused ? "paused" : "running"}`;
  st.className = "state " + (s.paused ? "paused" : "running");
  st.dataset.step = s.step;
  st.dataset.paused = s.paused;
  showSets(s.sets.map((x) => x.name));
  for (const x of s.sets) {
    const row = $("set-" + x.name);
    if (!row) continue;
    row.querySelector(".count").textContent = x.count;
    row.querySelector(".centre").textContent = num(x.centre_y, 4);
    row.dataset.centreY = x.centre_y;
    const f = s.forces.find((f) => f.set === x.name);
    row.querySelector(".force").textContent = f
      ? `[${f.accel.map((a) => num(a, 2)).join(", ")}] m/s² ${f.until}` : "none";
  }
  showParams(s.params);
  draw();
}

// --- parameters -------------------------------------------------------------------------
let paramsShown = "";

function showParams(params) {
  const info = panel.info;
  if (!info) return;
  const key = params.map((p) => p.name + (p.value === null ? "-" : "+")).join(",");
  if (key !== paramsShown) {
    paramsShown = key;
    $("params").replaceChildren(...params.map((p) => {
      const def = info.params.find((d) => d.name === p.name);
      if (p.value === null || !def) {
        return el("label", { class: "off" }, el("span", {}, p.name),
          el("span", {}, "not declared by the scene"), el("span", {}));
      }
      const step = (def.hi - def.lo) / 1000;
      const lo = def.lo_included ? def.lo : def.lo + step;
      const out = el("output", {}, String(p.value));
      const slider = el("input", {
        type: "range", id: "param-" + p.name, min: String(lo), max: String(def.hi),
        step: String(step), value: String(p.value),
        oninput: () => { out.textContent = slider.value; },
        onchange: () => send(`set ${p.name} ${slider.value}`),
      });
      return el("label", { title: def.field }, p.name, slider, out);
    }));
  }
  for (const p of params) {
    const s = $("param-" + p.name);
    if (s && document.activeElement !== s) {
      s.value = String(p.value);
      s.nextSibling.textContent = String(p.value);
    }
  }
}

// --- select: views of the container -----------------------------------------------------
// Each view maps two world axes onto the canvas: top = (x, z), side = (x, y).
const views = { top: { a: 0, b: 2, flip: false }, side: { a: 0, b: 1, flip: true } };
let drag = null;

function frame(view, canvas) {
  const c = panel.info.container;
  const pad = 10;
  const w = c.max[view.a] - c.min[view.a], h = c.max[view.b] - c.min[view.b];
  const s = Math.min((canvas.width - 2 * pad) / w, (canvas.height - 2 * pad) / h);
  return {
    toPx: (u, v) => [pad + (u - c.min[view.a]) * s,
      view.flip ? canvas.height - pad - (v - c.min[view.b]) * s : pad + (v - c.min[view.b]) * s],
    toWorld: (x, y) => [c.min[view.a] + (x - pad) / s,
      view.flip ? c.min[view.b] + (canvas.height - pad - y) / s : c.min[view.b] + (y - pad) / s],
    s,
  };
}

function region() {
  const ids = isSphere() ? ["cx", "cy", "cz", "r"] : ["x0", "y0", "z0", "x1", "y1", "z1"];
  const raw = ids.map((k) => $("sel-" + k).value.trim());
  if (raw.some((t) => t === "")) return null;
  const v = raw.map(Number);
  return v.every(Number.isFinite) ? v : null;
}

function isSphere() {
  return document.querySelector("input[name=sel-shape]:checked").value === "sphere";
}

function draw() {
  if (!panel.info) return;
  for (const [id, view] of Object.entries(views)) {
    const canvas = $(id);
    const g = canvas.getContext("2d");
    const f = frame(view, canvas);
    const c = panel.info.container;
    g.clearRect(0, 0, canvas.width, canvas.height);
    const [x0, y0] = f.toPx(c.min[view.a], c.min[view.b]);
    const [x1, y1] = f.toPx(c.max[view.a], c.max[view.b]);
    g.strokeStyle = "#333";
    g.strokeRect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
    if (id === "side" && panel.status) {
      g.fillStyle = "#1d3557";
      g.font = "11px sans-serif";
      for (const s of panel.status.sets) {
        const [px, py] = f.toPx(c.min[0], s.centre_y);
        g.fillRect(px, py - 1, 6, 2);
        g.fillText(s.name, px + 8, py + 4);
      }
    }
    const r = region();
    if (r) {
      g.strokeStyle = "#e76f51";
      g.lineWidth = 2;
      if (isSphere()) {
        const [px, py] = f.toPx(r[view.a], r[view.b]);
        g.beginPath();
        g.arc(px, py, r[3] * f.s, 0, 2 * Math.PI);
        g.stroke();
      } else {
        const [ax, ay] = f.toPx(r[view.a], r[view.b]);
        const [bx, by] = f.toPx(r[3 + view.a], r[3 + view.b]);
        g.strokeRect(Math.min(ax, bx), Math.min(ay, by), Math.abs(bx - ax), Math.abs(by - ay));
      }
      g.lineWidth = 1;
    }
  }
}

function setField(k, v) {
  $("sel-" + k).value = String(Math.round(v * 1000) / 1000);
}

function axisName(i) {
  return ["x", "y", "z"][i];
}

function dragged(view, start, end) {
  const c = panel.info.container;
  const axes = [view.a, view.b];
  const other = [0, 1, 2].find((i) => !axes.includes(i));
  if (isSphere()) {
    const r = Math.hypot(end[0] - start[0], end[1] - start[1]);
    setField("c" + axisName(view.a), start[0]);
    setField("c" + axisName(view.b), start[1]);
    if ($("sel-c" + axisName(other)).value === "") setField("c" + axisName(other), (c.min[other] + c.max[other]) / 2);
    setField("r", r);
  } else {
    axes.forEach((ax, k) => {
      setField(axisName(ax) + "0", Math.min(start[k], end[k]));
      setField(axisName(ax) + "1", Math.max(start[k], end[k]));
    });
    if ($("sel-" + axisName(other) + "0").value === "") {
      setField(axisName(other) + "0", c.min[other]);
      setField(axisName(other) + "1", c.max[other]);
    }
  }
  draw();
}

for (const [id, view] of Object.entries(views)) {
  const canvas = $(id);
  const at = (e) => {
    const b = canvas.getBoundingClientRect();
    return frame(view, canvas).toWorld((e.clientX - b.left) * canvas.width / b.width,
      (e.clientY - b.top) * canvas.height / b.height);
  };
  canvas.addEventListener("pointerdown", (e) => {
    if (!panel.info) return;
    drag = { view, start: at(e) };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", (e) => {
    if (drag && drag.view === view) dragged(view, drag.start, at(e));
  });
  canvas.addEventListener("pointerup", (e) => {
    if (drag && drag.view === view) dragged(view, drag.start, at(e));
    drag = null;
  });
}

for (const r of document.querySelectorAll("input[name=sel-shape]")) {
  r.addEventListener("change", () => {
    $("sel-box").hidden = isSphere();
    $("sel-sphere").hidden = !isSphere();
    draw();
  });
}
for (const i of document.querySelectorAll(".select-form input[size]")) i.addEventListener("input", draw);

$("select").addEventListener("click", () => {
  const name = $("sel-name").value.trim();
  const r = region();
  if (!name) return logLine("(not sent) the new set needs a name", "error");
  if (!r) return logLine("(not sent) fill in every number of the region, or drag on a view", "error");
  send(`select ${name} ${isSphere() ? "sphere" : "box"} ${r.join(" ")}`);
});

// --- run controls -----------------------------------------------------------------------
$("pause").addEventListener("click", () => send("pause"));
$("resume").addEventListener("click", () => send("resume"));
$("step").addEventListener("click", () => send(`step ${$("step-n").value.trim() || 1}`));
$("step-stages").addEventListener("click", () => send("step --stages"));
$("checkpoint").addEventListener("click", () => send("checkpoint"));
$("stop-all").addEventListener("click", () => send("stop"));

// --- the event stream -------------------------------------------------------------------
function showViewer(v) {
  if (!v) return;
  const host = location.hostname.includes(":") ? `[${location.hostname}]` : location.hostname;
  const url = `http://${host}:${v.web_port}/?url=` +
    encodeURIComponent(`rerun+http://${host}:${v.grpc_port}/proxy`);
  $("viewer-box").hidden = false;
  $("viewer-link").href = url;
  if (!$("viewer").src) $("viewer").src = url;
}

const events = new EventSource("/events");
events.addEventListener("config", (e) => {
  panel.config = JSON.parse(e.data);
  showViewer(panel.config.viewer);
});
events.addEventListener("info", (e) => {
  panel.info = JSON.parse(e.data);
  $("scene").textContent = `${panel.info.scene} (${panel.info.mode})`;
  if (!panel.status) showSets(panel.info.sets);
  draw();
});
events.addEventListener("status", (e) => showStatus(JSON.parse(e.data)));
events.addEventListener("log", (e) => {
  const l = JSON.parse(e.data);
  const at = l.step === null ? "" : `step ${l.step}, t = ${num(l.time, 4)} s: `;
  logLine(at + l.text, l.level);
});
events.addEventListener("ended", () => {
  $("state").textContent += " · run ended";
  $("state").className = "state lost";
  events.close();
});
events.onerror = () => {
  if (events.readyState === EventSource.CLOSED) return;
  $("state").className = "state lost";
};
