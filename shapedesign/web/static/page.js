// The tuning page: inputs -> /api jobs -> figure, candidates, config. Every number shown is
// read from the JSON `shapedesign tune --json` writes for the same inputs (the server runs
// the command's own tune); this script only draws it.
"use strict";

const $ = (id) => document.getElementById(id);
let loadPlotly;
const plotlyReady = new Promise((resolve, reject) => {
  loadPlotly = () => {
    const tag = document.createElement("script");
    tag.src = "/static/plotly.min.js";
    tag.addEventListener("load", () => { document.body.dataset.plotly = "ready"; resolve(window.Plotly); });
    tag.addEventListener("error", () => reject(new Error("error: could not load /static/plotly.min.js")));
    document.head.appendChild(tag);
  };
});
const state = { source: null, tuneJob: null, generation: 0, tradeoff: null, scv: 5.0 };

function setStatus(text, cls) {
  const el = $("status");
  el.textContent = text;
  el.className = cls || "";
}

async function api(url, options) {
  const resp = await fetch(url, options);
  let body = null;
  try { body = await resp.json(); } catch (e) { body = null; }
  if (!resp.ok) {
    const msg = body && (body.error || body.detail);
    throw new Error(typeof msg === "string" ? msg : `error: ${resp.status} ${resp.statusText}`);
  }
  return body;
}

function fillSelect(el, values, labels) {
  for (const [i, v] of values.entries()) {
    const opt = document.createElement("option");
    opt.value = v;
    opt.textContent = labels ? labels[i] : v;
    el.appendChild(opt);
  }
}

async function poll(jobId, onProgress) {
  for (;;) {
    const job = await api(`/api/jobs/${jobId}`);
    if (job.state !== "running") return job;
    onProgress(job);
    await new Promise((r) => setTimeout(r, 250));
  }
}

function request() {
  const bound = $("max-smoothing").value.trim();
  return {
    source: state.source,
    firmware: $("firmware").value,
    axis: $("axis").value,
    max_smoothing: bound === "" ? null : Number(bound),
    scv: state.scv,
  };
}

function clearResult() {
  $("candidates").querySelector("tbody").replaceChildren();
  $("config").textContent = "";
  $("copy").disabled = true;
  $("download").classList.add("disabled");
  $("download").removeAttribute("href");
  $("tradeoff-start").disabled = true;
  clearTradeoff();
  if (window.Plotly) Plotly.purge($("psd"));
}

function clearTradeoff() {
  state.tradeoff = null;
  $("tradeoff-point").replaceChildren();
  $("tradeoff-point").disabled = true;
  $("tradeoff-progress").value = 0;
  $("tradeoff-status").textContent = "";
  if (window.Plotly) Plotly.purge($("tradeoff"));
}

async function tune() {
  if (!state.source) return;
  const gen = ++state.generation;
  clearResult();
  const req = request();
  setStatus(`tuning ${state.sourceName} for ${req.firmware} (${req.axis})...`, "busy");
  let job;
  try {
    const { job: id } = await api("/api/tune", {
      method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(req),
    });
    job = await poll(id, (j) => {
      if (gen === state.generation) setStatus(`tuning ${state.sourceName}: ${j.progress}`, "busy");
    });
  } catch (e) {
    if (gen === state.generation) setStatus(e.message, "error");
    return;
  }
  if (gen !== state.generation) return;
  if (job.state === "error") { setStatus(job.error, "error"); return; }
  state.tuneJob = job.id;
  // The numbers first; the figure follows once Plotly has run (a first visit's few seconds).
  const drawn = show(job.result, `/api/jobs/${job.id}/json`);
  drawn.catch((e) => setStatus(e.message, "error"));
  $("tradeoff-start").disabled = false;
  const r = job.result.result;
  const head = `${state.sourceName}, ${r.firmware}, axis ${r.axis}: `;
  if (job.result.succeeded) {
    setStatus(`${head}tuned in ${job.elapsed.toFixed(1)} s: vibrations ` +
      `${(100 * r.vibrations).toFixed(3)} %, smoothing ${r.smoothing.toFixed(4)} mm ` +
      `(bound ${r.max_smoothing.toFixed(4)} mm)`, "done");
  } else {
    setStatus(`${head}failed: ${r.message}`, "failed");
  }
}

function fmt(v, digits) { return v === null || v === undefined ? "" : Number(v).toFixed(digits); }

function showTable(r) {
  const body = $("candidates").querySelector("tbody");
  body.replaceChildren();
  for (const c of r.candidates) {
    const tr = document.createElement("tr");
    tr.className = c.kind === "designed" ? "designed" : "built-in";
    tr.dataset.name = c.name;
    tr.dataset.vibrations = c.vibrations;
    tr.dataset.smoothing = c.smoothing;
    tr.dataset.maxAccel = c.max_accel;
    tr.dataset.impulses = c.impulses;
    const mark = c.kind === "built-in" && c.name === r.recommended ? " *" : "";
    const cells = [c.name + mark, fmt(c.frequency, 1), fmt(c.damping_ratio, 3),
      fmt(100 * c.vibrations, 3), fmt(c.smoothing, 4), fmt(c.max_accel, 0), String(c.impulses)];
    for (const text of cells) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
}

async function showFigure(payload) {
  const Plotly = await plotlyReady;
  const f = payload.figure, r = payload.result;
  const traces = [
    { x: f.frequencies, y: f.psd, name: `PSD (${r.axis}) / (f + 0.1)`, line: { color: "black", width: 2 } },
    { x: [0, Math.max(...f.frequencies)], y: [f.threshold, f.threshold], name: "threshold (max / 20)",
      line: { color: "grey", dash: "dot", width: 1 }, hoverinfo: "skip" },
  ];
  f.curves.forEach((c, i) => {
    const cand = r.candidates[i];
    traces.push({
      x: f.curve_frequencies, y: c.vibration, yaxis: "y2",
      name: `${c.name}: vibr ${(100 * cand.vibrations).toFixed(2)} %, sm ${cand.smoothing.toFixed(3)}`,
      line: { width: c.kind === "designed" ? 3 : 1.2, dash: c.kind === "designed" ? "solid" : "dash" },
    });
  });
  const layout = {
    margin: { t: 30, r: 60, b: 45, l: 70 },
    title: { text: `${r.firmware} shapers at smoothing <= ${r.max_smoothing.toFixed(3)} mm`, font: { size: 14 } },
    xaxis: { title: { text: "frequency (Hz)" }, range: [0, Math.max(...f.frequencies)] },
    yaxis: { title: { text: "PSD / (f + 0.1), as the calibration divides it" }, exponentformat: "power", rangemode: "tozero" },
    yaxis2: { title: { text: "shaper vibration (worst over damping)" }, overlaying: "y", side: "right",
      range: [0, 1.05], tickmode: "auto", showgrid: false, zeroline: false },
    legend: { font: { size: 10 }, x: 1.08, xanchor: "left" },
  };
  await Plotly.react($("psd"), traces, layout, { responsive: true, displaylogo: false });
}

function show(payload, downloadUrl) {
  const r = payload.result;
  showTable(r);
  $("config").textContent = (r.config || "").replace(/\s+$/, "");
  $("copy").disabled = !r.config;
  $("download").href = downloadUrl;
  $("download").classList.remove("disabled");
  return showFigure(payload);
}

async function upload(file) {
  state.source = null;
  state.generation++;
  clearResult();
  $("measurement").value = "";
  setStatus(`reading ${file.name}...`, "busy");
  try {
    const q = new URLSearchParams({ name: file.name, axis: $("axis").value });
    const res = await api(`/api/upload?${q}`, { method: "POST", body: file });
    state.source = `upload:${res.id}`;
    state.sourceName = res.name;
  } catch (e) {
    setStatus(e.message, "error");
    return;
  }
  $("tune").disabled = false;
  await tune();
}

async function tradeoff() {
  if (!state.tuneJob) return;
  const gen = state.generation;
  const base = state.tuneJob;
  clearTradeoff();
  $("tradeoff-start").disabled = true;
  const req = { base };
  let job;
  try {
    const { job: id } = await api("/api/tradeoff", {
      method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(req),
    });
    job = await poll(id, (j) => {
      if (gen !== state.generation) return;
      $("tradeoff-progress").max = j.total;
      $("tradeoff-progress").value = j.done;
      $("tradeoff-status").textContent = j.progress;
    });
  } catch (e) {
    $("tradeoff-status").textContent = e.message;
    return;
  } finally {
    if (gen === state.generation) $("tradeoff-start").disabled = false;
  }
  if (gen !== state.generation) return;
  if (job.state === "error") { $("tradeoff-status").textContent = job.error; return; }
  state.tradeoff = job;
  $("tradeoff-progress").max = job.total;
  $("tradeoff-progress").value = job.total;
  $("tradeoff-status").textContent = `${job.result.points.length} bounds in ${job.elapsed.toFixed(1)} s`;
  await showTradeoff(job);
}

async function showTradeoff(job) {
  const pts = job.result.points;
  const sel = $("tradeoff-point");
  sel.replaceChildren();
  fillSelect(sel, pts.map((_, i) => String(i)), pts.map((p) =>
    `<= ${p.bound.toFixed(4)} mm: ${p.vibrations === null ? "none" : (100 * p.vibrations).toFixed(3) + " %"}`));
  sel.disabled = false;
  sel.value = String(Math.max(0, pts.findIndex((p) => p.factor === 1)));
  const ok = pts.filter((p) => p.vibrations !== null);
  state.tradeoffShown = ok.map((p) => pts.indexOf(p));
  const Plotly = await plotlyReady;
  await Plotly.react($("tradeoff"), [{
    x: ok.map((p) => p.bound), y: ok.map((p) => 100 * p.vibrations), mode: "lines+markers",
    marker: { size: 10, color: markerColors(Number(sel.value)) }, name: "best loadable shaper",
    customdata: ok.map((p) => pts.indexOf(p)),
    hovertemplate: "bound %{x:.4f} mm<br>vibrations %{y:.3f} %<extra></extra>",
  }], {
    margin: { t: 20, r: 20, b: 45, l: 70 },
    xaxis: { title: { text: "smoothing bound (mm)" } },
    yaxis: { title: { text: "vibrations (%)" }, rangemode: "tozero" },
  }, { responsive: true, displaylogo: false });
  $("tradeoff").removeAllListeners("plotly_click");
  $("tradeoff").on("plotly_click", (ev) => pickPoint(ev.points[0].customdata));
}

function markerColors(picked) {
  return (state.tradeoffShown || []).map((i) => (i === picked ? "#d62728" : "#1f77b4"));
}

async function pickPoint(index) {
  // The point's shaper, candidates, config and JSON: a tune of its own at that bound.
  const job = state.tradeoff;
  if (!job) return;
  const p = job.result.points[index];
  $("tradeoff-point").value = String(index);
  plotlyReady.then((Plotly) => Plotly.restyle($("tradeoff"), { "marker.color": [markerColors(index)] }));
  const drawn = show(p.payload, `/api/jobs/${job.id}/json?point=${index}`);
  const r = p.payload.result;
  setStatus(`${state.sourceName}, ${r.firmware}: the point at smoothing <= ${p.bound.toFixed(4)} mm: ` +
    (r.success ? `vibrations ${(100 * r.vibrations).toFixed(3)} %, smoothing ${r.smoothing.toFixed(4)} mm`
      : `failed: ${r.message}`), r.success ? "done" : "failed");
  await drawn;
}

async function copyConfig() {
  const text = $("config").textContent;
  try {
    await navigator.clipboard.writeText(text);
  } catch (e) {
    const range = document.createRange();
    range.selectNodeContents($("config"));
    getSelection().removeAllRanges();
    getSelection().addRange(range);
    document.execCommand("copy");
  }
  $("copy").textContent = "Copied";
  setTimeout(() => { $("copy").textContent = "Copy"; }, 1500);
}

async function start() {
  let opts;
  try {
    opts = await api("/api/options");
  } catch (e) {
    setStatus(e.message, "error");
    return;
  }
  fillSelect($("firmware"), opts.targets.map((t) => t.name));
  fillSelect($("axis"), opts.axes);
  fillSelect($("measurement"), opts.measurements);
  $("upload").addEventListener("change", (ev) => { if (ev.target.files.length) upload(ev.target.files[0]); });
  $("measurement").addEventListener("change", (ev) => {
    if (!ev.target.value) return;
    $("upload").value = "";
    state.source = `shipped:${ev.target.value}`;
    state.sourceName = ev.target.value;
    $("tune").disabled = false;
    tune();
  });
  for (const id of ["firmware", "axis"]) $(id).addEventListener("change", tune);
  $("tune").addEventListener("click", tune);
  $("copy").addEventListener("click", copyConfig);
  $("tradeoff-start").addEventListener("click", tradeoff);
  $("tradeoff-point").addEventListener("change", (ev) => pickPoint(Number(ev.target.value)));
  setTimeout(loadPlotly, 0);
  setStatus("ready: upload a resonance measurement (Klipper's TEST_RESONANCES CSV) or pick a shipped one", "ready");
  const pre = opts.preload;
  if (pre) {
    $("measurement").value = pre.source.slice("shipped:".length);
    $("firmware").value = pre.firmware;
    $("axis").value = pre.axis;
    if (pre.max_smoothing !== null && pre.max_smoothing !== undefined) $("max-smoothing").value = pre.max_smoothing;
    state.source = pre.source;
    state.scv = pre.scv;
    state.sourceName = $("measurement").value;
    $("tune").disabled = false;
    tune();
  }
}

document.addEventListener("DOMContentLoaded", start);
