// Ride page: one recorded live ride - the commanded axes against their ranges, the compute-time
// histogram, the events; while it runs, its progress by SSE (GET /api/dashboard/rides/{id}/events).

import { getJSON } from "./api.js";
import { el, fmt, markNav, renderAssumptions, shortId, showError } from "./common.js";

const id = new URLSearchParams(location.search).get("id") || "";
const $ = (x) => document.getElementById(x);
const api = `/api/dashboard/rides/${encodeURIComponent(id)}`;
const AXES = ["A1", "A2", "A3", "A4", "A5", "A6"];
const PLOT_CONFIG = { responsive: true, displaylogo: false };
const PHASE_COLORS = { 0: "rgba(9,105,218,0.08)", 2: "rgba(191,135,0,0.12)", 3: "rgba(9,105,218,0.08)" };

function facts(pairs) {
  return el("table", { class: "facts" }, el("tbody", {}, pairs.map(([k, v]) =>
    el("tr", {}, el("th", { scope: "row", text: k }), el("td", { text: v })))));
}

function renderSummary(r) {
  const s = r.summary || {};
  const setup = s.setup || {};
  const c = s.counts || {};
  $("ride-title").textContent = `Ride ${shortId(r.id)} — ${r.mca} on ${r.input}, ${fmt(r.cycle_ms)} ms`;
  $("summary").replaceChildren(facts([
    ["status", r.status], ["MCA", `${r.mca} (${setup.mode || "live"})`], ["parameters", r.source],
    ["input", r.input], ["outer scale k", fmt(setup.k)], ["RSI cycle", `${fmt(r.cycle_ms)} ms`],
    ["cycles", fmt(s.cycles)], ["late answers", fmt(c.late_answers)], ["missed cycles", fmt(c.missed_cycles)],
    ["unparsable datagrams", fmt(c.unparsable)], ["priority", s.priority || "–"],
  ]));
  $("summary").dataset.status = r.status;
}

function phaseShapes(series) {
  const shapes = [];
  let start = 0;
  for (let i = 1; i <= series.phase.length; i++) {
    if (i === series.phase.length || series.phase[i] !== series.phase[start]) {
      const fill = PHASE_COLORS[series.phase[start]];
      if (fill) shapes.push({ type: "rect", xref: "x", yref: "paper", x0: series.t_s[start], x1: series.t_s[i - 1],
        y0: 0, y1: 1, fillcolor: fill, line: { width: 0 }, layer: "below" });
      start = i;
    }
  }
  return shapes;
}

function renderAxes(r) {
  const series = r.series;
  const limits = (r.summary || {}).limits || {};
  if (!series) return;
  const shapes = phaseShapes(series);
  const nodes = AXES.map((name, i) => {
    const node = el("div", { class: "plot", id: `axis-${name}`, role: "img", "aria-label": `${name} over the ride` });
    const t = series.t_s;
    const ends = [t[0], t[t.length - 1]];
    const traces = [{ x: t, y: series.axes_deg[i], name, line: { color: "#0550ae", width: 1.5 } }];
    for (const key of ["q_min", "q_max"]) {
      if (limits[key]) traces.push({ x: ends, y: [limits[key][i], limits[key][i]], name: key,
        line: { color: "#cf222e", dash: "dash", width: 1 } });
    }
    const lo = Math.min(...series.axes_deg[i]);
    const hi = Math.max(...series.axes_deg[i]);
    const pad = Math.max(1, (hi - lo) * 0.2);
    const title = `${name} [deg] (range ${fmt(limits.q_min?.[i])} … ${fmt(limits.q_max?.[i])}, ` +
      `nearest limit ${fmt(Math.min(lo - limits.q_min?.[i], limits.q_max?.[i] - hi), 3)} deg away)`;
    window.Plotly.react(node, traces, {
      title: { text: title, font: { size: 12 } },
      margin: { l: 52, r: 10, t: 30, b: 36 }, showlegend: false, shapes,
      xaxis: { title: { text: "t [s]" } }, yaxis: { range: [lo - pad, hi + pad] },
    }, PLOT_CONFIG);
    node.dataset.plotted = String(series.t_s.length);
    return node;
  });
  $("axes").replaceChildren(...nodes);
}

function renderTiming(r) {
  const s = r.summary || {};
  const rows = [["compute per cycle", s.compute], ["answer (receive → send)", s.answer]];
  $("timing-facts").replaceChildren(el("table", { class: "data", id: "timing" },
    el("thead", {}, el("tr", {}, ["", "p50 [ms]", "p99 [ms]", "p99.9 [ms]", "max [ms]"].map((h) => el("th", { text: h })))),
    el("tbody", {}, rows.map(([name, d]) => el("tr", {}, el("th", { scope: "row", text: name }),
      ["p50_ms", "p99_ms", "p999_ms", "max_ms"].map((k) => el("td", { class: "num", text: fmt(d?.[k], 3) })))))));
  const h = s.compute_histogram;
  if (!h || !h.counts || !h.counts.length) return;
  const mids = h.counts.map((_, i) => (h.edges_ms[i] + h.edges_ms[i + 1]) / 2);
  const node = $("histogram");
  window.Plotly.react(node, [{ type: "bar", x: mids, y: h.counts, marker: { color: "#0550ae" } }], {
    margin: { l: 56, r: 10, t: 10, b: 40 }, xaxis: { title: { text: "compute time per cycle [ms]" } },
    yaxis: { title: { text: "cycles" }, type: "log" }, bargap: 0.05,
  }, PLOT_CONFIG);
  node.dataset.plotted = String(h.counts.length);
}

function renderEvents(r) {
  const events = (r.summary || {}).events || [];
  if (!events.length) {
    $("events").replaceChildren(el("p", { text: "No events: nothing clamped, no washout before the end." }));
    return;
  }
  $("events").replaceChildren(el("table", { class: "data", id: "event-list" },
    el("thead", {}, el("tr", {}, ["cycle", "phase", "kind", "details"].map((h) => el("th", { text: h })))),
    el("tbody", {}, events.map((e) => {
      const { cycle, phase, kind, ...rest } = e;
      return el("tr", { dataset: { kind } }, el("td", { class: "num", text: fmt(cycle) }), el("td", { text: phase }),
        el("td", { text: kind }), el("td", { text: JSON.stringify(rest) }));
    }))));
}

function renderLive(snap) {
  const p = snap.progress;
  $("live").hidden = false;
  if (!p) {
    $("live-state").textContent = "Waiting for the controller's first cycle…";
    return;
  }
  $("live-state").textContent = `cycle ${p.cycle}, phase ${p.phase}`;
  $("live-state").dataset.cycle = String(p.cycle);
  $("live-axes").replaceChildren(el("table", { class: "data" },
    el("thead", {}, el("tr", {}, AXES.map((a) => el("th", { text: `${a} [deg]` })))),
    el("tbody", {}, el("tr", {}, p.axes_deg.map((q) => el("td", { class: "num", text: q.toFixed(3) }))))));
}

async function load() {
  try {
    const r = await getJSON(api);
    renderSummary(r);
    renderAxes(r);
    renderTiming(r);
    renderEvents(r);
    document.body.dataset.ready = "1";
    if (r.status === "running") follow();
  } catch (err) {
    showError($("summary"), err);
  }
}

function follow() {
  const source = new EventSource(`${api}/events`);
  source.addEventListener("progress", (ev) => renderLive(JSON.parse(ev.data)));
  const end = () => {
    source.close();
    $("live").hidden = true;
    load();
  };
  for (const name of ["done", "stopped", "failed", "no controller", "controller silent"]) {
    source.addEventListener(name, end);
  }
  source.addEventListener("timeout", () => source.close());
}

markNav();
load();
renderAssumptions(document.getElementById("assumptions"));
