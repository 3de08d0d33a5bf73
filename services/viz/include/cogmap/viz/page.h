#pragma once
// The viewer's single page (embedded: nothing to install). It polls /api/state every 100 ms,
// reloads a panel's image only when its topic has a new sample (one load in flight per panel),
// and measures its own rates on the wall clock (performance.now). Every panel exposes
// data-frame / data-updates / data-loaded, <body> exposes data-polls-per-s / data-frames-per-s,
// and once a second the page posts all of it to /api/report (for tests and /api/stats).

namespace cogmap::viz {

inline constexpr const char* kPage = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>cogmap-viz</title>
<style>
 body { font: 13px "DejaVu Sans", sans-serif; margin: 0; background: #1d1f23; color: #ddd; }
 header { padding: 6px 12px; background: #2b2e34; display: flex; gap: 24px; align-items: baseline; }
 header h1 { font-size: 17px; margin: 0; color: #fff; }
 #status b { color: #9fdf9f; }
 main { display: grid; grid-template-columns: 620px 330px 1fr; gap: 8px; padding: 8px; }
 .panel { background: #2b2e34; border-radius: 4px; padding: 6px; }
 .panel h2 { font-size: 13px; margin: 0 0 4px 0; color: #fff; font-weight: normal; }
 .panel h2 span { color: #999; }
 .panel img { display: block; max-width: 100%; image-rendering: pixelated; }
 #p-camera img, #p-map img { image-rendering: auto; }
 #p-camera img { width: 100%; }
 #p-hd img { width: 100%; height: 190px; }
 #p-place img, #p-bvc img { width: 320px; height: 320px; }
 .grids div { color: #aaa; font-size: 12px; }
 .meta { color: #aaa; font-size: 12px; margin-top: 3px; min-height: 15px; }
 .grids { display: grid; grid-template-columns: repeat(3, 1fr); gap: 6px; }
 .grids img { width: 100%; aspect-ratio: 1; }
 table { border-collapse: collapse; width: 100%; font-size: 12px; }
 td, th { padding: 1px 4px; text-align: right; }
 th { color: #aaa; font-weight: normal; } td:first-child, th:first-child { text-align: left; }
 tr.stale td { color: #e88; }
 .span2 { grid-row: span 2; }
</style></head>
<body data-polls-per-s="0" data-frames-per-s="0" data-frame="-1">
<header><h1>cogmap-viz</h1>
 <div id="status">waiting for the pipeline&hellip;</div></header>
<main>
 <div class="panel" id="p-camera" data-topic="stereo"><h2>Camera (left) <span></span></h2>
  <img data-panel="camera" alt="camera"><div class="meta"></div></div>
 <div class="panel" id="p-hd" data-topic="hd"><h2>HD activity: &theta; across, &nu; down (tick: readout) <span></span></h2>
  <img data-panel="hd" alt="HD"><div class="meta"></div></div>
 <div class="panel span2" id="p-map" data-topic="map"><h2>Experience map <span></span></h2>
  <img data-panel="map" alt="map"><div class="meta"></div></div>
 <div class="panel" id="p-grid" data-topic="grid0"><h2>Grid sheets (top) and conjunctive slices by velocity cell (bottom) <span></span></h2>
  <div class="grids"><div>module 0</div><div>module 1</div><div>module 2</div>
   <img data-panel="grid0" alt="grid 0"><img data-panel="grid1" alt="grid 1"><img data-panel="grid2" alt="grid 2">
   <img data-panel="grid0_conj" alt="grid 0 slices"><img data-panel="grid1_conj" alt="grid 1 slices"><img data-panel="grid2_conj" alt="grid 2 slices">
  </div><div class="meta"></div></div>
 <div class="panel" id="p-place" data-topic="place"><h2>DG place code 80 &times; 80 (top units circled) <span></span></h2>
  <img data-panel="place" alt="place code"><div class="meta"></div></div>
 <div class="panel" id="p-bvc" data-topic="bvc"><h2>Boundary vector cells: the last stored code around the agent (N up, rings 2&ndash;30 m) <span></span></h2>
  <img data-panel="bvc" alt="BVC code"><div class="meta"></div></div>
 <div class="panel" id="p-health" data-topic="health" style="grid-column: span 3"><h2>Region health <span></span></h2>
  <table><thead><tr><th>region</th><th>state</th><th>frames</th><th>last frame</th><th>dropped</th>
  <th>bad msgs</th><th>step p50 ms</th><th>step p99 ms</th><th>heartbeat age s</th></tr></thead>
  <tbody></tbody></table><div class="meta"></div></div>
</main>
<script>
"use strict";
const POLL_MS = 100;
const imgs = {};   // panel name -> {el, topic, version, loading, shown, loads: [t]}
for (const el of document.querySelectorAll("img[data-panel]")) {
  const name = el.dataset.panel;
  const topic = name.startsWith("grid") ? name.slice(0, 5) : ({camera: "stereo"}[name] || name);
  imgs[name] = {el, topic, version: 0, loading: false, shown: 0, frame: -1, width: 0, loads: []};
  el.dataset.updates = "0"; el.dataset.frame = "-1"; el.dataset.loaded = "0";
}
const panels = {};
for (const el of document.querySelectorAll(".panel")) {
  panels[el.id] = {el, updates: 0, frame: -1};
  el.dataset.updates = "0"; el.dataset.frame = "-1"; el.dataset.loaded = "0";
}
const polls = [], newFrames = [];
let polls_total = 0;
let lastFrame = -1, state = null;

function recent(list, now) { while (list.length && now - list[0] > 1000) list.shift(); return list.length; }
function fmt(v, d) { return v === null || v === undefined ? "-" : Number(v).toFixed(d); }

function markPanel(id, frame) {
  const p = panels[id]; if (!p) return;
  p.updates++; p.frame = Math.max(p.frame, frame);
  p.el.dataset.updates = String(p.updates); p.el.dataset.frame = String(p.frame);
  p.el.dataset.loaded = "1";
  p.el.querySelector("h2 span").textContent = "frame " + p.frame;
}

function refreshImage(name) {
  const im = imgs[name], t = state.topics[im.topic];
  if (!t || t.updates === 0 || t.updates === im.version || im.loading) return;
  im.loading = true;
  const version = t.updates, frame = t.frame;
  im.el.onload = () => {
    im.loading = false; im.version = version; im.shown++; im.frame = frame;
    im.width = im.el.naturalWidth;  // read here: it is 0 again while the next image loads
    im.loads.push(performance.now());
    im.el.dataset.updates = String(im.shown); im.el.dataset.frame = String(frame);
    im.el.dataset.loaded = im.el.naturalWidth > 0 ? "1" : "0";
    markPanel(im.el.closest(".panel").id, frame);
  };
  im.el.onerror = () => { im.loading = false; };
  im.el.src = "/panel/" + name + "?v=" + version;
}

function meta(id, text) { document.querySelector("#" + id + " .meta").textContent = text; }

function render() {
  const s = state;
  for (const name in imgs) refreshImage(name);
  const o = s.odometry, v = s.view, hd = s.hd, p = s.place, m = s.map;
  if (o && v) meta("p-camera", "v " + fmt(o.v, 2) + " m/s, \u03c9 " + fmt(o.omega, 3) + " rad/s, VO status " + o.status +
      (o.oracle ? " (oracle)" : "") + " | view " + v.view_id + (v.novel ? " (novel)" : "") + ", score " + fmt(v.score, 3));
  if (hd) meta("p-hd", "heading \u03c8 " + fmt(hd.heading, 3) + " rad, \u03c9 " + fmt(hd.omega, 3) + " rad/s" + (hd.calibrated ? ", calibrated" : ""));
  meta("p-grid", s.grid.map((g, i) => g ? "module " + i + ": phase (" + fmt(g.phase_x, 2) + ", " + fmt(g.phase_y, 2) +
      "), peak slice " + g.peak_slice.join(",") + (g.calibrated ? " cal" : "") : "module " + i + ": -").join(" | "));
  if (p) meta("p-place", p.active + " active (" + p.impl + "), sparsity " + fmt(p.sparsity, 4) + "; top " +
      p.top.map(u => u[0] + ":" + fmt(u[1], 2)).join(" "));
  const b = s.bvc;
  if (b) meta("p-bvc", b.n_points + " boundary cells; " + (b.matched ? "recognised frame " + b.match_frame +
      ", fitness " + fmt(b.fitness, 2) + ", margin " + fmt(b.margin, 3) : b.tried + " candidates tried, none accepted"));
  if (m) meta("p-map", m.vertices + " vertices, " + m.links + " links, " + m.loops + " loop closures; pose (" +
      fmt(m.x, 1) + ", " + fmt(m.y, 1) + ") m, vertex " + m.current_vertex);
  renderHealth(s);
}

function renderHealth(s) {
  const rows = [];
  let maxFrame = -1;
  for (const [src, h] of Object.entries(s.health)) {
    maxFrame = Math.max(maxFrame, h.last_frame);
    rows.push("<tr" + (h.age_s > 3 ? " class=stale" : "") + "><td>" + src + "</td><td>" + h.state + "</td><td>" +
      h.frames_processed + "</td><td>" + h.last_frame + "</td><td>" + h.frames_dropped + "</td><td>" + h.bad_messages +
      "</td><td>" + fmt(h.step_ms_p50, 2) + "</td><td>" + fmt(h.step_ms_p99, 2) + "</td><td>" + fmt(h.age_s, 1) + "</td></tr>");
  }
  const t = s.topics;
  const gaps = Object.entries(t).filter(([k]) => k !== "map").map(([k, x]) => x.gaps).reduce((a, b) => a + b, 0);
  rows.push("<tr><td>viz (this viewer)</td><td>" + fmt(s.viewer.polls_per_s, 1) + " polls/s</td><td>" + t.done.updates +
    "</td><td>" + t.done.frame + "</td><td>" + gaps + "</td><td>" + s.viewer.bad_messages + "</td><td></td><td></td><td></td></tr>");
  document.querySelector("#p-health tbody").innerHTML = rows.join("");
  if (rows.length > 1) markPanel("p-health", maxFrame);
  meta("p-health", "viz row: samples the viewer skipped (best-effort, never back-pressures the pipeline)");
}

function status(now) {
  const pps = recent(polls, now), fps = recent(newFrames, now);
  document.body.dataset.pollsPerS = String(pps);
  document.body.dataset.framesPerS = String(fps);
  document.body.dataset.frame = String(lastFrame);
  const cam = imgs.camera ? recent(imgs.camera.loads, now) : 0;
  document.getElementById("status").innerHTML = "frame <b>" + lastFrame + "</b> &nbsp; page updates <b>" + pps +
    "</b>/s &nbsp; new frames <b>" + fps + "</b>/s &nbsp; camera refreshes <b>" + cam + "</b>/s";
}

async function poll() {
  const t0 = performance.now();
  try {
    const r = await fetch("/api/state", {cache: "no-store"});
    state = await r.json();
    const now = performance.now();
    polls.push(now); polls_total++;
    const f = state.topics.done.frame >= 0 ? state.topics.done.frame : state.topics.stereo.frame;
    if (f !== lastFrame) { newFrames.push(now); lastFrame = f; }
    render();
    status(now);
  } catch (e) {
    document.getElementById("status").textContent = "viewer unreachable: " + e;
  }
  setTimeout(poll, Math.max(0, POLL_MS - (performance.now() - t0)));
}

function report() {
  const now = performance.now();
  // t: the page's wall clock (ms), so that rates can be taken between two reports.
  const r = {t: Math.round(now), polls_per_s: recent(polls, now), frames_per_s: recent(newFrames, now),
             frame: lastFrame, polls: polls_total, panels: {}, images: {}};
  for (const id in panels) r.panels[id] = {frame: panels[id].frame, updates: panels[id].updates};
  for (const name in imgs) {
    const im = imgs[name];
    r.images[name] = {frame: im.frame, updates: im.shown, per_s: recent(im.loads, now),
                      width: im.width};
  }
  fetch("/api/report", {method: "POST", body: JSON.stringify(r)}).catch(() => {});
}

poll();
setInterval(report, 1000);
</script></body></html>
)HTML";

}  // namespace cogmap::viz
