// adaptix dashboard: the runs table, one experiment, an overlay; polls the read-only JSON API.
// Plots are plotly.js (served from the installed plotly package, loaded on first use). Every Plotly.react call keeps
// a constant layout.uirevision per view, so a user's zoom survives the refreshes.
"use strict";

const POLL_MS = 1000;          // a run written by another process shows within about a second
const MOVING_MEAN_BLOCKS = 10; // trailing window of the cost's moving mean
const MAX_DRAWN_POINTS = 2000; // longer series are thinned for drawing only (the CSV has every block)
const BAND_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"];

const state = {
  route: null,          // {view, id, unit, ids}
  runsVersion: null,    // the store version of the table shown
  runs: [],
  selected: new Set(),  // experiment ids ticked for the overlay
  exp: null,            // the experiment shown
  series: null,         // {key, blocks: [...], after}: the unit's block attempts received so far
  busy: false,
  logCost: localStorage.getItem("adaptix.logCost") === "1",
};

// ---------------------------------------------------------------- helpers

function $(sel, root = document) { return root.querySelector(sel); }

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
}

function fmt(x, digits = 4) {
  if (x === null || x === undefined || Number.isNaN(x)) return "";
  if (typeof x !== "number") return String(x);
  if (Number.isInteger(x) && Math.abs(x) < 1e6) return String(x);
  return Number(x.toPrecision(digits)).toString();
}

async function getJSON(url) {
  const response = await fetch(url, {cache: "no-store"});
  let body;
  try { body = await response.json(); } catch (e) { body = {error: `${response.status} ${response.statusText}`}; }
  if (!response.ok || body.error) throw new Error(body.error || `${response.status} ${response.statusText}`);
  return body;
}

function setLive(text, error = false) {
  const live = $("#live");
  live.textContent = text;
  live.classList.toggle("error", error);
}

function panel(id, title, {wide = false} = {}) {
  let node = document.getElementById(id);
  if (!node) {
    node = el("div", {class: "panel" + (wide ? " wide" : ""), id}, el("h3", {text: title}),
              el("div", {class: "panel-error"}), el("div", {class: "panel-body"}));
  }
  return node;
}

function panelError(node, error) {
  $(".panel-error", node).textContent = error ? `cannot show this: ${error.message || error}` : "";
}

function plotDiv(container, id, cls = "plot") {
  let div = document.getElementById(id);
  if (!div) { div = el("div", {id, class: cls}); $(".panel-body", container).append(div); }
  return div;
}

// Trailing mean over the last `window` values (fewer at the start).
function movingMean(values, window) {
  const out = [];
  let sum = 0;
  for (let i = 0; i < values.length; i++) {
    sum += values[i];
    if (i >= window) sum -= values[i - window];
    out.push(sum / Math.min(i + 1, window));
  }
  return out;
}

// Every k-th point plus the last, so a long series draws fast; the data kept are untouched.
function thin(xs, ...ys) {
  const n = xs.length;
  if (n <= MAX_DRAWN_POINTS) return [xs, ...ys, 1];
  const step = Math.ceil(n / MAX_DRAWN_POINTS);
  const keep = [];
  for (let i = 0; i < n; i += step) keep.push(i);
  if (keep[keep.length - 1] !== n - 1) keep.push(n - 1);
  return [keep.map(i => xs[i]), ...ys.map(y => keep.map(i => y[i])), step];
}

function layout(title, yTitle, uirevision, extra = {}) {
  return {
    title: {text: title, font: {size: 13}}, uirevision,
    margin: {l: 60, r: 20, t: 34, b: 40}, legend: {orientation: "h", y: -0.25},
    xaxis: {title: {text: "block"}}, yaxis: {title: {text: yTitle}}, ...extra,
  };
}

const PLOT_CONFIG = {displaylogo: false, responsive: true};

function costAxis(base) {
  return {...base, yaxis: {...base.yaxis, type: state.logCost ? "log" : "linear"}};
}

function unitLabel(name, units) {
  const unit = units && units[name];
  return unit ? `${name} (${unit})` : name;
}

// plotly.js (4.8 MB) loads when a view first draws, so the runs table does not wait for it.
let plotlyLoading = null;
function ensurePlotly() {
  if (!plotlyLoading) {
    plotlyLoading = new Promise((resolve, reject) => {
      const script = el("script", {src: "/static/plotly.min.js"});
      script.onload = () => { performance.mark("plotly-loaded"); resolve(); };
      script.onerror = () => { plotlyLoading = null; reject(new Error("plotly.js did not load")); };
      document.head.append(script);
    });
  }
  return plotlyLoading;
}

// --------------------------------------------------------------- routing

function parseRoute() {
  const parts = location.hash.replace(/^#\/?/, "").split("/").filter(Boolean).map(decodeURIComponent);
  if (parts[0] === "exp" && parts[1]) return {view: "exp", id: Number(parts[1]), unit: parts[3] || null};
  if (parts[0] === "overlay" && parts[1]) return {view: "overlay", ids: parts[1].split(",").map(Number)};
  return {view: "runs"};
}

function show(view) {
  for (const v of ["runs", "exp", "overlay"]) document.getElementById(`view-${v}`).hidden = v !== view;
}

function onRoute() {
  performance.mark("route");
  stopPlayer();
  state.route = parseRoute();
  state.exp = null;
  state.series = null;
  state.viewVersion = null;
  const {view} = state.route;
  show(view);
  if (view === "exp") {
    $("#view-exp").replaceChildren(el("h2", {text: `experiment ${state.route.id}`}),
                                   el("p", {class: "muted", text: "reading the store…"}));
  }
  if (view === "overlay") { $("#view-overlay").replaceChildren(); }
  refresh(true);
}

// One refresh at a time: a refresh asked for while one runs (a new route, the timer) runs after it.
async function refresh(force = false) {
  if (state.busy) { state.again = state.again || force; return; }
  state.busy = true;
  try {
    const {view} = state.route;
    if (view === "runs") await refreshRuns();
    else if (await storeChanged(force)) {
      if (view === "exp") await refreshExperiment();
      else if (view === "overlay") await refreshOverlay();
    }
    setLive(`live · ${new Date().toLocaleTimeString()}`);
  } catch (error) {
    setLive(`cannot reach the store: ${error.message}`, true);
  } finally {
    state.busy = false;
  }
  if (state.again) { state.again = false; refresh(true); }
}

// A view is redrawn only when a writer committed to the store since it was drawn, or while a
// live run's blocks come from its folder (which the store's version does not see).
async function storeChanged(force) {
  const {version} = await getJSON("/api/version");
  const live = state.exp && state.exp.kind === "run" && state.exp.status === "running"; // its folder may grow
  if (!force && !live && version === state.viewVersion) return false;
  state.viewVersion = version;
  return true;
}

// ------------------------------------------------------------ the runs table

async function refreshRuns() {
  const version = state.runsVersion ? `?version=${encodeURIComponent(state.runsVersion)}` : "";
  const body = await getJSON(`/api/experiments${version}`);
  if (body.unchanged) return;
  state.runsVersion = body.version;
  state.runs = body.experiments;
  $("#store-path").textContent = body.store;
  renderRuns();
}

function runRow(r) {
  const units = r.units_planned ? `${r.units_complete}/${r.units_planned}` : String(r.units_complete);
  const failed = r.units_failed ? ` (${r.units_failed} failed)` : "";
  const name = r.name.includes("/") ? r.name.split("/").filter(Boolean).pop() : r.name;
  const cells = [
    `<td><input type="checkbox" class="pick" data-id="${r.id}"${state.selected.has(r.id) ? " checked" : ""}></td>`,
    `<td class="num"><a href="#/exp/${r.id}">${r.id}</a></td>`,
    `<td>${esc(r.kind)}</td>`,
    `<td class="name" title="${esc(r.name)}"><a href="#/exp/${r.id}">${esc(name)}</a></td>`,
    `<td>${esc(r.plant ?? "")}</td>`, `<td>${esc(r.gait ?? "")}</td>`, `<td>${esc(r.adapter)}</td>`,
    `<td class="cond" title="${esc(r.conditions)}">${esc(r.conditions)}</td>`,
    `<td class="num">${units}${failed}</td>`, `<td class="num">${r.blocks}</td>`,
    `<td class="num">${fmt(r.best_cost)}</td>`, `<td class="num">${fmt(r.final_cost)}</td>`,
    `<td class="status-${esc(r.status)}">${esc(r.status)}</td>`,
    `<td>${esc(r.created_at.slice(0, 19).replace("T", " "))}</td>`,
  ];
  return `<tr class="run-row" data-id="${r.id}">${cells.join("")}</tr>`;
}

function esc(text) {
  return String(text).replace(/[&<>"']/g, c => ({"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}[c]));
}

function renderRuns() {
  const tbody = $("#runs-table tbody");
  tbody.innerHTML = state.runs.map(runRow).join("");
  applyFilter();
  performance.mark("runs-table-drawn"); // bench/bench_dashboard.py reads these marks
  setTimeout(() => ensurePlotly().catch(() => {}), 0); // while the user reads the table; a view retries
}

function applyFilter() {
  const words = $("#filter").value.toLowerCase().split(/\s+/).filter(Boolean);
  let shown = 0;
  for (const row of $("#runs-table tbody").rows) {
    const text = row.textContent.toLowerCase() + " " + (row.cells[3].title || "").toLowerCase();
    row.hidden = !words.every(w => text.includes(w));
    if (!row.hidden) shown++;
  }
  $("#runs-count").textContent = `${shown} of ${state.runs.length} experiments`;
  $("#overlay-button").disabled = state.selected.size === 0;
}

// --------------------------------------------------------- one experiment

async function refreshExperiment() {
  await ensurePlotly();
  const {id} = state.route;
  const root = $("#view-exp");
  const route = state.route;
  let exp;
  try {
    exp = await getJSON(`/api/experiments/${id}`);
  } catch (error) {
    if (state.route === route) {
      root.replaceChildren(el("h2", {text: `experiment ${id}`}), el("p", {class: "panel-error", text: error.message}));
    }
    return;
  }
  if (state.route !== route) return; // the user went elsewhere while this was on its way
  const first = !state.exp;
  state.exp = exp;
  if (first) buildExperiment(root, exp);
  updateHeader(exp);
  const unit = state.route.unit || (exp.kind === "run" ? "run" : null);
  const jobs = [];
  if (unit) jobs.push(guard("panel-cost", () => refreshUnit(exp, unit)));
  if (exp.kind === "sweep") jobs.push(guard("panel-sweep", () => drawSweep(exp)));
  if ((exp.kind === "montecarlo" || exp.kind === "compare") && !state.route.unit) {
    jobs.push(guard("panel-band", () => refreshBand(exp)));
  }
  if (exp.kind === "run") ensurePlayer(exp);
  if (exp.kind !== "run") drawUnits(exp);
  drawStatistics(exp);
  drawConfig(exp);
  await Promise.all(jobs);
}

// A panel's failure shows in that panel; the rest of the page goes on.
async function guard(panelId, job) {
  const node = document.getElementById(panelId);
  try {
    await job();
    if (node) panelError(node, null);
  } catch (error) {
    if (node) panelError(node, error);
  }
}

function buildExperiment(root, exp) {
  const title = el("h2", {id: "exp-title"});
  const links = el("p", {},
    el("a", {class: "button", id: "csv-blocks", href: `/api/experiments/${exp.id}/export.csv?what=blocks`,
             download: `experiment-${exp.id}-blocks.csv`, text: "CSV: blocks"}),
    el("a", {class: "button", id: "csv-units", href: `/api/experiments/${exp.id}/export.csv?what=units`,
             download: `experiment-${exp.id}-units.csv`, text: "CSV: units"}),
    el("span", {class: "note", text: "exactly `adaptix runs export` (every block; the plots thin series longer than "
                + `${MAX_DRAWN_POINTS} points)`}));
  const panels = el("div", {class: "panels", id: "exp-panels"});
  const unit = state.route.unit || (exp.kind === "run" ? "run" : null);
  if (unit) {
    if (state.route.unit) {
      links.append(el("a", {class: "button", href: `#/exp/${exp.id}`, text: `back to experiment ${exp.id}`}));
    }
    panels.append(panel("panel-cost", "Cost per block (told to the adapter) and its moving mean"),
                  panel("panel-params", "Adapted parameters per block (working units)"));
  }
  if (exp.kind === "sweep") panels.append(panel("panel-sweep", "Mean cost on the grid, local minima marked (Figure 3)", {wide: true}));
  if ((exp.kind === "montecarlo" || exp.kind === "compare") && !state.route.unit) {
    panels.append(panel("panel-band", exp.kind === "compare"
      ? "Adapters side by side: mean cost per block, band = one standard deviation"
      : "Mean cost per block over the runs, band = one standard deviation (Figure 5)", {wide: true}));
  }
  panels.append(panel("panel-stats", exp.kind === "montecarlo" ? "Steady-state statistics (Table 2's columns)"
                : exp.kind === "compare" ? "Adapters compared (as adaptix compare prints them)" : "Statistics",
                       {wide: exp.kind === "compare"}));
  if (exp.kind !== "run") panels.append(panel("panel-units", "Work units"));
  panels.append(panel("panel-config", "Config and provenance", {wide: true}));
  if (exp.kind === "run" && !(exp.recordings || []).length) {
    panels.append(el("p", {class: "note panel wide", text: "This run recorded no block: `adaptix run --record-blocks "
      + "1,300` records blocks, which this page then plays back in 3-D (`adaptix animate` makes a GIF of one)."}));
  }
  root.replaceChildren(title, links, panels);
}

function updateHeader(exp) {
  const title = $("#exp-title");
  const unit = state.route.unit ? ` · unit ${state.route.unit}` : "";
  title.replaceChildren(`${exp.kind} ${exp.id}${unit} `,
    el("span", {class: `status-${exp.status}`, text: exp.status}),
    el("span", {class: "muted", text: `  ${exp.name}`}));
}

async function refreshUnit(exp, unit) {
  const key = `${exp.id}/${unit}`;
  if (!state.series || state.series.key !== key) state.series = {key, blocks: [], after: 0};
  const s = state.series;
  const after = s.after;
  const body = await getJSON(`/api/experiments/${exp.id}/blocks?unit=${encodeURIComponent(unit)}&after=${after}`);
  if (state.series !== s) return; // another view or unit since
  if (!body.blocks.length && s.drawn === body.source) return; // nothing new to draw
  // the page asks only for blocks after the last one told; a retried block's attempts come together
  s.blocks = s.blocks.filter(b => b.block <= after).concat(body.blocks);
  const told = s.blocks.filter(b => b.told_cost !== null);
  if (told.length) s.after = told[told.length - 1].block;
  s.drawn = body.source;
  drawUnit(exp, s.blocks, told, body.source);
}

function drawUnit(exp, blocks, told, source) {
  const xs = told.map(b => b.block);
  const costs = told.map(b => b.told_cost);
  const mean = movingMean(costs, MOVING_MEAN_BLOCKS);
  const [dx, dy, dm, step] = thin(xs, costs, mean);
  const thinned = step > 1 ? ` (drawn: every ${step}th of ${xs.length})` : "";
  const live = source === "folder" ? " · live from the run's folder" : "";
  const costPanel = document.getElementById("panel-cost");
  Plotly.react(plotDiv(costPanel, "cost-plot"), [
    {x: dx, y: dy, name: "told cost", mode: "lines+markers", marker: {size: 4}, line: {width: 1}},
    {x: dx, y: dm, name: `moving mean (${MOVING_MEAN_BLOCKS} blocks)`, mode: "lines", line: {width: 2}},
  ], costAxis(layout(`${told.length} blocks${thinned}${live}`, "cost", `cost-${exp.id}-${state.logCost}`)), PLOT_CONFIG);
  performance.mark("cost-plot-drawn");

  const paramPanel = document.getElementById("panel-params");
  const names = told.length ? Object.keys(told[0].values) : [];
  names.forEach((name, i) => {
    const [px, py] = thin(xs, told.map(b => b.values[name]));
    Plotly.react(plotDiv(paramPanel, `param-plot-${i}`, "plot small"), [
      {x: px, y: py, name, mode: "lines", line: {width: 1.5}},
    ], layout(unitLabel(name, exp.parameters), unitLabel(name, exp.parameters), `param-${exp.id}-${name}`), PLOT_CONFIG);
  });

  if (exp.on_sweep) drawPath(exp, told);

  // Eq. 5's parts of the motors' average power where the block rows have them (extras eq5_<part>_w, summed
  // over the motors, and eq5_<part>_w_<i> per motor, hidden until picked in the legend), then the other extras
  const extras = [...new Set(blocks.flatMap(b => Object.keys(b.extras || {})))];
  const perMotor = k => /_w_\d+$/.test(k);
  const power = extras.filter(k => k.endsWith("_w") || perMotor(k));
  const other = extras.filter(k => !power.includes(k));
  for (const [id, title, keys] of [["panel-power", "Power parts per block (Eq. 5), W", power],
                                   ["panel-extras", "Other block records (the plant's extras)", other]]) {
    if (!keys.length) continue;
    let node = document.getElementById(id);
    if (!node) { node = panel(id, title); $("#exp-panels").insertBefore(node, document.getElementById("panel-stats")); }
    Plotly.react(plotDiv(node, `${id}-plot`), keys.map(k => {
      const [ex, ey] = thin(xs, told.map(b => (b.extras || {})[k] ?? null));
      return {x: ex, y: ey, name: k, mode: "lines", line: {width: 1}, visible: perMotor(k) ? "legendonly" : true};
    }), layout("", id === "panel-power" ? "W" : "", `${id}-${exp.id}`), PLOT_CONFIG);
  }
}

function drawSweep(exp) {
  const div = plotDiv(document.getElementById("panel-sweep"), "sweep-plot");
  drawGrid(div, exp.sweep, exp.parameters, `sweep-${exp.id}`);
}

// A sweep's mean cost over its grid with the global and local minima marked (Figure 3), plus
// `extra` traces drawn over it (a run's path: Figure 4).
function drawGrid(div, sweep, units, uirevision, extra = []) {
  const names = Object.keys(sweep.axes);
  div.style.height = "460px";
  const axisTitle = name => unitLabel(name, units);
  const z = sweep.mean_cost;
  const global = sweep.minima.slice(0, 1), local = sweep.minima.slice(1);
  const title = `${sweep.done} of ${z.length} points done; ${sweep.minima.length} local minima`;
  if (names.length === 1) {
    const xs = sweep.axes[names[0]];
    Plotly.react(div, [
      {x: xs, y: z, mode: "lines+markers", name: "mean cost"},
      {x: global.map(m => m[names[0]]), y: global.map(m => m.cost), mode: "markers", name: "global minimum",
       marker: {symbol: "star", size: 14, color: "#d62728"}},
      {x: local.map(m => m[names[0]]), y: local.map(m => m.cost), mode: "markers", name: "local minimum",
       marker: {symbol: "circle-open", size: 12, color: "#d62728"}},
    ], costAxis(layout(title, "mean cost", `${uirevision}-${state.logCost}`, {xaxis: {title: {text: axisTitle(names[0])}}})),
    PLOT_CONFIG);
    return;
  }
  // two axes on the plane; more are reduced to the lowest cost over the others
  const xs = sweep.axes[names[0]], ys = sweep.axes[names[1]];
  const rest = z.length / (xs.length * ys.length);
  const grid = ys.map((_, j) => xs.map((_, i) => {
    let best = null;
    for (let k = 0; k < rest; k++) {
      const v = z[(i * ys.length + j) * rest + k];
      if (v !== null && (best === null || v < best)) best = v;
    }
    return best;
  }));
  const reduced = names.length > 2 ? ` (lowest over ${names.slice(2).join(", ")})` : "";
  Plotly.react(div, [
    {type: "heatmap", x: xs, y: ys, z: grid, colorscale: "Viridis", colorbar: {title: {text: "mean cost"}},
     hovertemplate: `${names[0]} %{x}<br>${names[1]} %{y}<br>cost %{z:.4g}<extra></extra>`},
    {x: global.map(m => m[names[0]]), y: global.map(m => m[names[1]]), mode: "markers", name: "global minimum",
     marker: {symbol: "star", size: 16, color: "#ff2d2d", line: {color: "#fff", width: 1}}},
    {x: local.map(m => m[names[0]]), y: local.map(m => m[names[1]]), mode: "markers", name: "local minimum",
     marker: {symbol: "circle-open", size: 13, color: "#ff2d2d", line: {width: 2}}},
    ...extra,
  ], layout(title + reduced, axisTitle(names[1]), uirevision, {xaxis: {title: {text: axisTitle(names[0])}}}),
  PLOT_CONFIG);
}

// The run's parameters block by block over the sweep of its landscape (Figure 4).
function drawPath(exp, told) {
  const sweep = exp.on_sweep;
  const names = Object.keys(sweep.axes);
  if (names.length < 2 || !told.length || !names.slice(0, 2).every(n => n in told[0].values)) return;
  let node = document.getElementById("panel-path");
  if (!node) {
    node = panel("panel-path", `The run's path on sweep ${sweep.id}'s heat map (Figure 4)`, {wide: true});
    $("#exp-panels").insertBefore(node, document.getElementById("panel-stats"));
  }
  const [x, y] = thin(told.map(b => b.values[names[0]]), told.map(b => b.values[names[1]]));
  drawGrid(plotDiv(node, "path-plot"), sweep, exp.parameters, `path-${exp.id}`, [
    {x, y, mode: "lines", name: "the run, block by block", line: {color: "#ff9f1c", width: 1.5}},
    {x: x.slice(0, 1), y: y.slice(0, 1), mode: "markers", name: "block 1",
     marker: {color: "#fff", size: 10, symbol: "square", line: {color: "#000", width: 1}}},
    {x: x.slice(-1), y: y.slice(-1), mode: "markers", name: `block ${told[told.length - 1].block}`,
     marker: {color: "#00d5ff", size: 12, symbol: "diamond", line: {color: "#000", width: 1}}},
  ]);
}

function bandTraces(group, color, series) {
  const upper = series.mean.map((m, i) => m + series.std[i]);
  const lower = series.mean.map((m, i) => m - series.std[i]);
  const [x, m, u, l] = thin(series.blocks, series.mean, upper, lower);
  return [
    {x, y: u, mode: "lines", line: {width: 0}, showlegend: false, hoverinfo: "skip"},
    {x, y: l, mode: "lines", line: {width: 0}, fill: "tonexty", fillcolor: color + "33", showlegend: false, hoverinfo: "skip"},
    {x, y: m, mode: "lines", line: {color, width: 2}, name: group},
  ];
}

async function refreshBand(exp) {
  const body = await getJSON(`/api/experiments/${exp.id}/band`);
  const node = document.getElementById("panel-band");
  const groups = Object.entries(body.groups);
  if (!groups.length) { $(".panel-body", node).textContent = "no complete run yet"; return; }
  const traces = groups.flatMap(([g, s], i) => bandTraces(`${g} (${s.runs} runs)`, BAND_COLORS[i % BAND_COLORS.length],
                                                          {blocks: s.blocks, ...s.cost}));
  Plotly.react(plotDiv(node, "band-plot"), traces,
               costAxis(layout("", "cost", `band-${exp.id}-${state.logCost}`)), PLOT_CONFIG);
  const names = Object.keys(groups[0][1]).filter(k => !["runs", "blocks", "cost"].includes(k));
  names.forEach((name, n) => {
    const t = groups.flatMap(([g, s], i) => bandTraces(g, BAND_COLORS[i % BAND_COLORS.length], {blocks: s.blocks, ...s[name]}));
    Plotly.react(plotDiv(node, `band-param-${n}`, "plot small"), t,
                 layout(unitLabel(name, body.parameters), unitLabel(name, body.parameters), `band-${exp.id}-${name}`), PLOT_CONFIG);
  });
}

function flatten(obj, prefix = "", out = []) {
  for (const [k, v] of Object.entries(obj || {})) {
    const key = prefix ? `${prefix}.${k}` : k;
    if (v && typeof v === "object" && !Array.isArray(v)) flatten(v, key, out);
    else if (Array.isArray(v)) out.push([key, v.map(x => (x && typeof x === "object") ? JSON.stringify(x) : fmt(x)).join(", ")]);
    else out.push([key, fmt(v)]);
  }
  return out;
}

function keyValueTable(rows) {
  const table = el("table", {class: "kv"});
  for (const [k, v] of rows) table.append(el("tr", {}, el("th", {text: k}), el("td", {text: v})));
  return table;
}

// A markdown table (as adaptix compare prints it) as an HTML table.
function markdownTable(text) {
  const lines = text.trim().split("\n").filter(l => !/^\|[-| ]+\|$/.test(l));
  const cells = line => line.replace(/^\||\|$/g, "").split("|").map(c => c.trim());
  const table = el("table", {id: "compare-table"});
  lines.forEach((line, i) => table.append(el("tr", {}, ...cells(line).map(c => el(i ? "td" : "th", {text: c})))));
  return table;
}

function drawStatistics(exp) {
  const node = document.getElementById("panel-stats");
  const rows = flatten(exp.statistics);
  const parts = [];
  if (exp.compare_table) {
    parts.push(markdownTable(exp.compare_table),
               el("p", {class: "note", text: "median (interquartile range) over the runs; regret against the "
                        + `sweep optimum ${fmt(exp.statistics.optimum)}`}));
  } else if (rows.length) {
    parts.push(keyValueTable(rows));
  } else {
    parts.push(el("p", {class: "muted", text: "none yet: the store records them when the experiment ends"}));
  }
  $(".panel-body", node).replaceChildren(...parts);
}

function drawUnits(exp) {
  const node = document.getElementById("panel-units");
  if (!node) return;
  const table = el("table", {id: "units-table"},
    el("tr", {}, ...["unit", "status", "attempts", "finished (UTC)", "error"].map(t => el("th", {text: t}))));
  for (const u of exp.units) {
    const link = el("a", {href: `#/exp/${exp.id}/unit/${encodeURIComponent(u.unit_key)}`, text: u.unit_key});
    table.append(el("tr", {}, el("td", {}, exp.kind === "sweep" ? u.unit_key : link),
      el("td", {class: `status-${u.status}`, text: u.status}), el("td", {class: "num", text: String(u.attempts)}),
      el("td", {text: (u.finished_at || "").slice(0, 19).replace("T", " ")}), el("td", {text: u.error || ""})));
  }
  $(".panel-body", node).replaceChildren(table);
}

function drawConfig(exp) {
  const node = document.getElementById("panel-config");
  const provenance = [["experiment", `${exp.kind} ${exp.id}: ${exp.name}`], ["status", exp.status],
    ["seed", String(exp.seed)], ["created (UTC)", exp.created_at], ["updated (UTC)", exp.updated_at],
    ["conditions", exp.conditions || "(the plant's defaults)"],
    ...Object.entries(exp.versions).map(([k, v]) => [`version of ${k}`, v])];
  const text = JSON.stringify(exp.config, null, 2);
  const pre = $("pre", node);
  if (pre && pre.textContent === text) return; // keep the reader's scroll position
  $(".panel-body", node).replaceChildren(keyValueTable(provenance), el("pre", {id: "config-json", text}));
}

// ------------------------------------------------------ a recorded block in 3-D

// The colours of adaptix animate (adaptix/sim/animation.py's KIND_STYLE); a foot on the ground is red.
const KIND_STYLE = {trunk: ["#222222", 5], thigh: ["#1f77b4", 6], shank: ["#ff7f0e", 7], piston: ["#7f7f7f", 4],
                    foot: ["#9ecf9e", 7]};
const CONTACT_COLOUR = "#d62728";
let player = null; // {rec, groups, div, timer, started, playing}

function stopPlayer() {
  if (player) clearInterval(player.timer);
  player = null;
}

function ensurePlayer(exp) {
  if (!exp.recordings || !exp.recordings.length || document.getElementById("panel-play")) return;
  const node = panel("panel-play", "A recorded block played back (3-D; drag to turn, scroll to zoom)", {wide: true});
  const select = el("select", {id: "play-block"});
  for (const b of exp.recordings) select.append(el("option", {value: String(b), text: String(b)}));
  select.value = String(exp.recordings[exp.recordings.length - 1]);
  const button = el("button", {id: "play-button", text: "pause"});
  $(".panel-body", node).append(el("p", {}, "block ", select, " ", button, " ", el("span", {id: "play-time", class: "note"})));
  $("#exp-panels").insertBefore(node, document.getElementById("panel-stats"));
  select.addEventListener("change", () => loadRecording(exp, Number(select.value)));
  button.addEventListener("click", () => {
    if (!player) return;
    player.playing = !player.playing;
    button.textContent = player.playing ? "pause" : "play";
    if (player.playing) player.started = performance.now() - 1000 * player.rec.t_s[player.frame];
  });
  loadRecording(exp, Number(select.value));
}

// Segment groups of one frame: one trace per segment kind, feet on the ground apart.
function frameGroups(rec, i, names) {
  const out = Object.fromEntries(names.map(n => [n, {x: [], y: [], z: []}]));
  let foot = -1;
  rec.segment_kinds.forEach((kind, j) => {
    if (kind === "foot") foot++;
    const name = kind === "foot" && rec.contacts && rec.contacts[i][foot] ? "foot on the ground" : kind;
    const [a, b] = rec.segments[i][j];
    for (const [axis, k] of [["x", 0], ["y", 1], ["z", 2]]) out[name][axis].push(a[k], b[k], null);
  });
  return names.map(n => out[n]);
}

async function loadRecording(exp, block) {
  const node = document.getElementById("panel-play");
  try {
    const rec = await getJSON(`/api/experiments/${exp.id}/recordings/${block}`);
    stopPlayer();
    const names = [...new Set(rec.segment_kinds)];
    if (rec.contacts) names.push("foot on the ground");
    const points = rec.segments.flat(2);
    const range = k => {
      const v = points.map(p => p[k]);
      return [Math.min(...v) - 0.05, Math.max(...v) + 0.05];
    };
    const [xr, yr, zr] = [range(0), range(1), range(2)];
    const span = Math.max(xr[1] - xr[0], yr[1] - yr[0], zr[1] - zr[0]);
    const traces = frameGroups(rec, 0, names).map((g, n) => {
      const [color, width] = names[n] === "foot on the ground" ? [CONTACT_COLOUR, 8] : (KIND_STYLE[names[n]] || ["#999999", 4]);
      return {type: "scatter3d", mode: "lines", name: names[n], ...g, line: {color, width}, hoverinfo: "skip"};
    });
    if (rec.ground_x) {
      traces.push({type: "scatter3d", mode: "lines", name: "ground", x: rec.ground_x, y: rec.ground_x.map(() => 0),
                   z: rec.ground_z, line: {color: "#8c6d46", width: 3}, hoverinfo: "skip"});
    }
    const div = plotDiv(node, "play-plot");
    div.style.height = "440px";
    Plotly.react(div, traces, {
      uirevision: `play-${exp.id}`, margin: {l: 0, r: 0, t: 10, b: 0}, legend: {orientation: "h"},
      scene: {uirevision: `play-${exp.id}`, aspectmode: "manual",
              aspectratio: {x: (xr[1] - xr[0]) / span * 2, y: (yr[1] - yr[0]) / span * 2, z: (zr[1] - zr[0]) / span * 2},
              xaxis: {title: {text: "x (m)"}, range: xr}, yaxis: {title: {text: "y (m)"}, range: yr},
              zaxis: {title: {text: "z (m)"}, range: zr}, camera: {eye: {x: 0.15, y: -1.2, z: 0.35}}},
    }, PLOT_CONFIG);
    player = {rec, names, div, frame: 0, playing: true, started: performance.now()};
    const groupIndices = names.map((_, n) => n);
    player.timer = setInterval(() => {
      if (!player || !player.playing) return;
      const t = (performance.now() - player.started) / 1000;
      const times = player.rec.t_s, duration = times[times.length - 1] - times[0];
      const into = times[0] + (duration > 0 ? t % duration : 0);
      let frame = times.findIndex(x => x > into) - 1;
      if (frame < 0) frame = times.length - 1;
      if (frame === player.frame) return;
      player.frame = frame;
      const groups = frameGroups(player.rec, frame, player.names);
      Plotly.restyle(player.div, {x: groups.map(g => g.x), y: groups.map(g => g.y), z: groups.map(g => g.z)}, groupIndices);
      player.div.dataset.frame = String(frame);
      $("#play-time").textContent = `t = ${(times[frame] - times[0]).toFixed(2)} s of ${duration.toFixed(2)} s`;
    }, 40);
    panelError(node, null);
  } catch (error) {
    panelError(node, error);
  }
}

// ----------------------------------------------------------------- overlay

async function refreshOverlay() {
  await ensurePlotly();
  const route = state.route;
  const root = $("#view-overlay");
  if (!root.childElementCount) {
    root.append(el("h2", {text: `overlay of experiments ${state.route.ids.join(", ")}`}),
                el("p", {}, el("a", {class: "button", href: "#/", text: "back to the runs"})),
                el("div", {class: "panels", id: "overlay-panels"},
                   panel("overlay-cost", "Cost per block", {wide: true}),
                   panel("overlay-params", "Parameters per block (working units)", {wide: true})));
  }
  const curves = [];
  const notes = [];
  let units = {};
  for (const id of state.route.ids) {
    try {
      const exp = await getJSON(`/api/experiments/${id}`);
      units = {...units, ...exp.parameters};
      if (exp.kind === "run") {
        const body = await getJSON(`/api/experiments/${id}/blocks?unit=run&after=0`);
        const told = body.blocks.filter(b => b.told_cost !== null);
        const names = told.length ? Object.keys(told[0].values) : [];
        curves.push({label: `${id}: run ${exp.adapter}`, blocks: told.map(b => b.block), cost: told.map(b => b.told_cost),
                     params: Object.fromEntries(names.map(n => [n, told.map(b => b.values[n])]))});
      } else if (exp.kind === "montecarlo" || exp.kind === "compare") {
        const band = await getJSON(`/api/experiments/${id}/band`);
        for (const [group, s] of Object.entries(band.groups)) {
          const names = Object.keys(s).filter(k => !["runs", "blocks", "cost"].includes(k));
          curves.push({label: `${id}: ${exp.kind} ${group} (mean of ${s.runs})`, blocks: s.blocks, cost: s.cost.mean,
                       params: Object.fromEntries(names.map(n => [n, s[n].mean]))});
        }
      } else {
        notes.push(`${id} is a ${exp.kind}: it has no per-block curve`);
      }
    } catch (error) {
      notes.push(`${id}: ${error.message}`);
    }
  }
  if (state.route !== route) return;
  const costNode = document.getElementById("overlay-cost");
  $(".panel-error", costNode).textContent = notes.join("; ");
  Plotly.react(plotDiv(costNode, "overlay-cost-plot"), curves.map(c => {
    const [x, y] = thin(c.blocks, c.cost);
    return {x, y, name: c.label, mode: "lines", line: {width: 1.5}};
  }), costAxis(layout("", "cost", `overlay-${state.logCost}`)), PLOT_CONFIG);
  const names = [...new Set(curves.flatMap(c => Object.keys(c.params)))];
  const paramNode = document.getElementById("overlay-params");
  names.forEach((name, i) => {
    Plotly.react(plotDiv(paramNode, `overlay-param-${i}`, "plot small"), curves.filter(c => c.params[name]).map(c => {
      const [x, y] = thin(c.blocks, c.params[name]);
      return {x, y, name: c.label, mode: "lines", line: {width: 1.5}};
    }), layout(unitLabel(name, units), unitLabel(name, units), `overlay-${name}`), PLOT_CONFIG);
  });
}

// -------------------------------------------------------------------- start

function start() {
  $("#filter").addEventListener("input", applyFilter);
  $("#runs-table tbody").addEventListener("change", event => {
    if (!event.target.classList.contains("pick")) return;
    const id = Number(event.target.dataset.id);
    if (event.target.checked) state.selected.add(id); else state.selected.delete(id);
    applyFilter();
  });
  $("#overlay-button").addEventListener("click", () => {
    location.hash = `#/overlay/${[...state.selected].sort((a, b) => a - b).join(",")}`;
  });
  const log = $("#log-cost");
  log.checked = state.logCost;
  log.addEventListener("change", () => {
    state.logCost = log.checked;
    localStorage.setItem("adaptix.logCost", log.checked ? "1" : "0");
    if (state.series) state.series.drawn = null; // redraw the same blocks on the new axis
    refresh(true);
  });
  window.addEventListener("hashchange", onRoute);
  onRoute();
  setInterval(refresh, POLL_MS);
}

start();
