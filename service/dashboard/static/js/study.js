// Study page: convergence, Tab. B.11 criteria bits, Fig. 5.15 panels, Fig. 5.12 track,
// parameters with bounds, downloads, a ride set's MF per ride; follows a running study by SSE until it ends.

import { ApiError, getJSON } from "./api.js";
import { el, fmt, levelOf, markNav, meta, renderAssumptions, scaleLabel, shortId, showError } from "./common.js";

const id = new URLSearchParams(location.search).get("id");
const $ = (x) => document.getElementById(x);
const api = `/api/studies/${encodeURIComponent(id || "")}`;
const dash = `/api/dashboard/studies/${encodeURIComponent(id || "")}`;
const TERMINAL = ["done", "failed", "cancelled"];
const PLOT_CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["lasso2d", "select2d"] };
const COLORS = { simulated: "#0550ae", target: "#8c959f", threshold: "#1b1f24" };

let levels = [];
let rendered = { ride: false, track: false };

function baseLayout(title, xTitle, yTitle) {
  return {
    title: { text: title, font: { size: 13 }, x: 0.02, xanchor: "left" },
    margin: { l: 56, r: 12, t: 34, b: 40 },
    xaxis: { title: { text: xTitle, font: { size: 11 } }, zeroline: false },
    yaxis: { title: { text: yTitle, font: { size: 11 } }, zeroline: true },
    showlegend: false, font: { size: 11 }, paper_bgcolor: "#fff", plot_bgcolor: "#fff",
  };
}

function plot(node, traces, layout) {
  window.Plotly.react(node, traces, layout, PLOT_CONFIG);
  node.dataset.plotted = String(traces.reduce((n, t) => n + (t.x?.length || 0), 0));
}

function renderSummary(s) {
  const best = s.best || {};
  const lvl = levelOf(best.MF ?? s.best_MF ?? null, levels);
  $("study-title").textContent = `Study ${shortId(s.id)} — ${s.mca}, k = ${scaleLabel(s.scale)}`;
  document.title = `mcatune — ${s.mca} k=${scaleLabel(s.scale)}`;
  const facts = [
    ["MCA", s.mca], ["outer scale k", scaleLabel(s.scale)], ["preset", s.preset], ["sampler", s.sampler],
    ["seed", s.seed ?? "–"], ["track", s.track],
    ["status", el("span", { class: `status st-${s.status}`, id: "study-status", dataset: { status: s.status } }, s.status)],
    ["evaluations", `${s.n_trials} / ${s.budget}`],
    [best.rides ? "worst-ride MF" : "best MF", el("span", { id: "best-mf" }, `${best.MF ?? "–"} (${lvl.name})`)],
    ["best cost F", fmt(best.cost)], ["k_S", fmt(best.k_S, 3)],
  ];
  $("summary").replaceChildren(
    el("dl", { class: "facts" }, facts.map(([k, v]) => el("div", {}, el("dt", {}, k), el("dd", {}, v)))),
    el("progress", { max: s.budget, value: s.n_trials, "aria-label": "study progress" }),
    ...(s.error ? [el("p", { class: "error" }, s.error)] : []));
}

/** A ride-set study: one column per ride of the best trial, rows MF (with its level), G1…G4 and cost. */
function renderRides(s) {
  const rides = s.best?.rides;
  const section = $("rides-section");
  section.hidden = !rides;
  if (!rides) return;
  const head = el("tr", {}, el("th", { scope: "col" }, "ride"),
    rides.map((r) => el("th", { scope: "col", dataset: { track: r.track } }, r.track)));
  const row = (key, label, cell) => el("tr", { dataset: { row: key } }, el("th", { scope: "row" }, label),
    rides.map((r) => el("td", { class: key === "MF" ? levelOf(r.MF, levels).cls : "num" }, cell(r))));
  $("rides").replaceChildren(el("table", { class: "data", id: "rides-table" }, el("thead", {}, head),
    el("tbody", {},
      row("MF", "MF", (r) => r.status === "ok" ? `${r.MF} (${levelOf(r.MF, levels).name})` : `failed: ${r.error}`),
      row("G", "G1…G4", (r) => (r.G || []).join("")),
      row("cost", "cost F", (r) => fmt(r.cost)))));
}

function renderDownloads(s) {
  const ok = s.best && s.best.number !== null && s.best.number !== undefined;
  const links = [
    ok ? el("a", { href: `${dash}/best/rsi.csv`, download: "" }, "Best ride as RSI CSV") : null,
    ok ? el("a", { href: `${dash}/best/params.yaml`, download: "" }, "Parameters as YAML") : null,
    el("a", { href: `${api}/trials?limit=1000` }, "Trials (JSON)"),
  ];
  $("downloads").replaceChildren(...links.filter(Boolean));
}

async function renderConvergence() {
  const c = await getJSON(`${dash}/convergence`);
  const node = $("convergence");
  if (!c.evaluations.length) {
    node.replaceChildren(el("p", { class: "empty-note" }, "No evaluations yet."));
    return;
  }
  const positive = c.best_cost.every((v) => v === null || v > 0);
  const traces = [
    { x: c.evaluations, y: c.cost, name: "trial cost", mode: "markers", type: "scatter",
      marker: { size: 3, color: "rgba(5,80,174,0.25)" } },
    { x: c.evaluations, y: c.best_cost, name: "best cost F", mode: "lines", type: "scatter",
      line: { color: COLORS.simulated, width: 2, shape: "hv" } },
    { x: c.evaluations, y: c.best_MF, name: "MF of the best", mode: "lines", type: "scatter", yaxis: "y2",
      line: { color: "#1a7f37", width: 2, shape: "hv" } },
  ];
  const layout = baseLayout("", "evaluations", "cost F");
  layout.yaxis.type = positive ? "log" : "linear";
  // clip the axis to the incumbent's range and the better half of the trials (failed rides cost ~1e17)
  const best = c.best_cost.filter((v) => v !== null);
  const costs = c.cost.filter((v) => v !== null).sort((a, b) => a - b);
  if (positive && best.length && costs.length) {
    const hi = Math.max(best[0], costs[Math.floor(0.5 * (costs.length - 1))]);
    const lo = Math.min(...best);
    layout.yaxis.range = [Math.log10(lo) - 0.2, Math.log10(hi) + 0.3];
  }
  layout.yaxis2 = { title: { text: "MF", font: { size: 11 } }, overlaying: "y", side: "right", range: [-0.5, 15.5],
    dtick: 1, showgrid: false };
  layout.margin.r = 48;
  layout.showlegend = true;
  layout.legend = { orientation: "h", y: 1.12, x: 0 };
  node.setAttribute("aria-label", `Convergence over ${c.evaluations.length} evaluations: best cost `
    + `${fmt(c.best_cost[c.best_cost.length - 1])}, MF ${c.best_MF[c.best_MF.length - 1] ?? "–"}`);
  plot(node, traces, layout);
}

async function renderBits(s, report) {
  const m = await meta();
  const cols = m.b11_columns.filter((c) => c !== "MF");
  const groups = Object.entries(m.b11_groups);
  const key = s.scale === null ? null : Number(s.scale).toFixed(2);
  const thesisRow = key ? m.thesis_bits?.[s.mca]?.[key] : null;
  const groupOf = Object.fromEntries(groups.flatMap(([g, cs]) => cs.map((c) => [c, g])));
  const head1 = el("tr", {}, el("th", { scope: "col", rowspan: 2 }, "ride"),
    groups.map(([g, cs]) => el("th", { scope: "colgroup", colspan: cs.length, class: "group" }, g)),
    el("th", { scope: "col", rowspan: 2, class: "group" }, "MF"));
  const head2 = el("tr", {}, cols.map((c, i) => el("th", {
    scope: "col", class: i > 0 && groupOf[c] !== groupOf[cols[i - 1]] ? "group" : null, title: c },
  c.replaceAll("_", "_\u200b"))));  // a narrow screen may break a long name after its underscores
  const row = (label, r) => el("tr", {}, el("th", { scope: "row" }, label), cols.map((c) => el("td", {
    class: `b${r[c]}`, "aria-label": `${c} ${r[c] ? "satisfied" : "violated"}` }, String(r[c]))),
  el("td", { class: "group" }, el("strong", {}, String(r.MF)), ` ${levelOf(r.MF, levels).name}`));
  const rows = [row(`tuned (study ${shortId(s.id)})`, report.table_row)];
  if (thesisRow) rows.push(row(`thesis manual tuning, k = ${key}`, thesisRow));
  const comps = ["C1", "C2", "C3", "C4", "C5"].map((g) => el("li", {},
    `${g}* = ${report.bits.combined?.[g] ?? "–"}: `,
    Object.entries(report.bits[g] || {}).map(([k, v]) => `${k}=${v}`).join(", ")));
  $("bits").replaceChildren(
    el("table", { class: "data bits", id: "bits-table" }, el("thead", {}, head1, head2), el("tbody", {}, rows)),
    el("p", {}, `G1…G4 = ${report.G.join(", ")}; MF = 8·G1 + 4·G2 + 2·G3 + G4 = ${report.MF} (eq. 5.16–5.17); `
      + `k_S = ${fmt(report.k_S, 3)}, k_a = ${fmt(report.k_a, 3)}, e*_f,sh = ${fmt(report.e_f_sh, 3)} m/s²`),
    el("details", {}, el("summary", {}, "Every component"), el("ul", {}, comps)));
}

async function renderPanels() {
  let p;
  try {
    p = await getJSON(`${dash}/panels`);
  } catch (err) {
    if (err instanceof ApiError && err.status === 404) return null;
    throw err;
  }
  const box = $("panels");
  box.replaceChildren();
  for (const panel of p.panels) {
    const node = el("div", { class: "plot", id: `panel-${panel.key}`, role: "img",
      "aria-label": `${panel.title} [${panel.unit}]: simulated, target and thresholds over ${p.t.length} samples` });
    box.append(node);
    const traces = panel.lines.map((ln) => ({
      x: p.t, y: ln.y, name: ln.name, type: "scatter", mode: "lines", hoverinfo: "x+y+name",
      line: { color: COLORS[ln.role], width: ln.role === "simulated" ? 1.8 : 1.2,
        dash: ln.role === "threshold" ? "dash" : "solid" },
    }));
    plot(node, traces, baseLayout(`${panel.title} [${panel.unit}]`, "t [s]", panel.unit));
  }
  rendered.ride = true;
  return p;
}

async function renderTrack() {
  const tr = await getJSON(`/api/dashboard/studies/${encodeURIComponent(id)}/track`);
  const box = $("track");
  box.replaceChildren();
  const line = (x, y) => [{ x, y, type: "scatter", mode: "lines", line: { color: COLORS.simulated, width: 1.6 } }];
  const specs = tr.has_path ? [
    ["a) XY path", line(tr.x, tr.y), "x [m]", "y [m]", true],
    ["b) curvature C_S", line(tr.t, tr.kappa), "t [s]", "1/m"],
    ["c) velocity v_x", line(tr.t, tr.v_x), "t [s]", "m/s"],
    ["d) velocity v_y", line(tr.t, tr.v_y), "t [s]", "m/s"],
  ] : [
    ["lateral specific force f_Vy", line(tr.t, tr.f_y), "t [s]", "m/s²"],
    ["roll rate ω_Vx", line(tr.t, tr.omega_x), "t [s]", "rad/s"],
  ];
  for (const [title, traces, xt, yt, equal] of specs) {
    const node = el("div", { class: "plot", role: "img", "aria-label": `${title} of track ${tr.name}` });
    box.append(node);
    const layout = baseLayout(title, xt, yt);
    if (equal) layout.yaxis.scaleanchor = "x";
    plot(node, traces, layout);
  }
  rendered.track = true;
}

/** A parameter name that may wrap after each "_" (the table fits a narrow window). */
function breakable(name) {
  return name.split(/(?<=_)/).flatMap((part, i) => (i ? [el("wbr"), part] : [part]));
}

async function renderParams() {
  let p;
  try {
    p = await getJSON(`${dash}/parameters`);
  } catch (err) {
    if (err instanceof ApiError && err.status === 404) {
      $("params").replaceChildren(el("p", { class: "empty-note" }, "No successful trial yet."));
      return;
    }
    throw err;
  }
  const head = el("tr", {}, ["parameter", "value", "unit", "low", "high", "position in range", "searched",
    "default", "meaning"].map((h) => el("th", { scope: "col" }, h)));
  const rows = p.rows.map((r) => {
    const inRange = typeof r.value === "number" && r.low !== null && r.high !== null && r.high > r.low;
    return el("tr", { dataset: { param: r.name } }, el("th", { scope: "row" }, el("code", {}, breakable(r.name))),
      el("td", { class: "num" }, fmt(r.value, 5)), el("td", {}, r.unit), el("td", { class: "num" }, fmt(r.low)),
      el("td", { class: "num" }, fmt(r.high)),
      el("td", {}, inRange ? el("meter", { min: r.low, max: r.high, value: r.value,
        "aria-label": `${r.name} within [${fmt(r.low)}, ${fmt(r.high)}]` }) : "–"),
      el("td", {}, r.searched ? el("span", { class: "tag" }, r.log ? "searched (log)" : "searched") : "fixed"),
      el("td", { class: "num" }, fmt(r.default)), el("td", {}, r.doc));
  });
  $("params").replaceChildren(el("p", { class: "hint" }, `Trial #${p.trial}. Searched: the study's range; `
    + "fixed: the schema's default tuning range, for orientation."),
  el("table", { class: "data params", id: "params-table" }, el("thead", {}, head), el("tbody", {}, rows)));
}

async function loadRide(s) {
  const p = await renderPanels();
  if (!p) {
    const msg = TERMINAL.includes(s.status) ? "This study has no stored best ride." : "The best ride is stored when the study finishes.";
    $("panels").replaceChildren(el("p", { class: "empty-note" }, msg));
    $("bits").replaceChildren(el("p", { class: "empty-note" }, msg));
    return;
  }
  await renderBits(s, p.report);
  await renderAssumptions($("assumptions"), [...p.assumptions, ...(p.report.assumptions || [])]);
}

async function loadAll() {
  const s = await getJSON(api);
  renderSummary(s);
  renderRides(s);
  renderDownloads(s);
  const jobs = [renderConvergence(), renderParams(), loadRide(s)];
  if (!rendered.track) jobs.push(renderTrack());
  await Promise.all(jobs);
  document.body.dataset.ready = "1";
  return s;
}

function follow(s) {
  if (TERMINAL.includes(s.status)) return;
  const source = new EventSource(`${api}/events`);
  let last = 0;
  source.addEventListener("progress", (ev) => {
    const snap = JSON.parse(ev.data);
    $("study-status").textContent = snap.status;
    $("study-status").dataset.status = snap.status;
    if (Date.now() - last > 2000) {
      last = Date.now();
      getJSON(api).then((row) => { renderSummary(row); renderRides(row); renderDownloads(row); }).catch(() => {});
      renderConvergence().catch(() => {});
    }
  });
  for (const name of TERMINAL) source.addEventListener(name, () => { source.close(); loadAll(); });
  source.addEventListener("timeout", () => { source.close(); follow(s); });
}

async function main() {
  markNav();
  if (!id) {
    showError($("summary"), new Error("id: no study id in the address (study.html?id=…)"));
    return;
  }
  try {
    levels = (await meta()).levels;
    const s = await loadAll();
    follow(s);
  } catch (err) {
    showError($("summary"), err);
  }
}

main();
