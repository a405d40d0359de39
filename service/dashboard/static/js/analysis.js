// Study page, "Analysis" section: GET /api/studies/{id}/analysis —
// Bode magnitude/phase of HP, LP, HP + LP (eq. 5.1, Fig. 5.5), the Sinacori/Schroeder point and
// regions (5.2.3a), Zaichik levels (5.2.3b), perceived vs physical errors (appendix D).

import { ApiError, getJSON } from "./api.js";
import { el, fmt, meta, showError } from "./common.js";

const id = new URLSearchParams(location.search).get("id");
const $ = (x) => document.getElementById(x);
const PLOT_CONFIG = { responsive: true, displaylogo: false, modeBarButtonsToRemove: ["lasso2d", "select2d"] };
const PATHS = [["hp", "HP (translational)", "#0550ae"], ["lp", "LP (tilt coordination)", "#bf8700"],
  ["total", "HP + LP", "#1a7f37"]];
const REGION_COLORS = { high: "rgba(26,127,55,0.18)", medium: "rgba(191,135,0,0.18)" };

function layout(title, xTitle, yTitle, logX) {
  return {
    title: { text: title, font: { size: 13 }, x: 0.02, xanchor: "left" },
    margin: { l: 56, r: 12, t: 34, b: 92 },
    xaxis: { title: { text: xTitle, font: { size: 11 }, standoff: 6 }, type: logX ? "log" : "linear",
      zeroline: false },
    yaxis: { title: { text: yTitle, font: { size: 11 } } },
    // the legend sits at the bottom of the figure, below the x-axis title (never over it)
    showlegend: true, legend: { orientation: "h", x: 0, xanchor: "left", y: 0, yanchor: "bottom", yref: "container" },
    font: { size: 11 },
    paper_bgcolor: "#fff", plot_bgcolor: "#fff",
  };
}

function plot(node, traces, lay) {
  window.Plotly.react(node, traces, lay, PLOT_CONFIG);
  node.dataset.plotted = String(traces.reduce((n, t) => n + (t.x?.length || 0), 0));
}

function plotNode(key, label) {
  return el("div", { class: "plot", id: `analysis-${key}`, role: "img", "aria-label": label });
}

function renderBode(box, bode) {
  const mag = plotNode("bode-mag", `Bode magnitude of HP, LP and HP + LP over ${bode.omega.length} frequencies`);
  const phase = plotNode("bode-phase", "Bode phase of HP, LP and HP + LP");
  box.append(mag, phase);
  const traces = (suffix) => PATHS.map(([key, name, color]) => ({
    x: bode.omega, y: bode[`${key}_${suffix}`], name, type: "scatter", mode: "lines",
    line: { color, width: key === "total" ? 2.2 : 1.5, dash: key === "total" ? "solid" : "dot" },
  }));
  plot(mag, traces("db"), layout("Magnitude (eq. 5.1, Fig. 5.5)", "ω [rad/s]", "|·| [dB]", true));
  plot(phase, traces("phase_deg"), layout("Phase", "ω [rad/s]", "phase [deg]", true));
}

function renderSinacori(box, s) {
  const b = s.boundaries;
  const node = plotNode("sinacori", `Sinacori/Schroeder point at ${fmt(s.frequency)} rad/s: gain ${fmt(s.gain, 3)}, `
    + `phase distortion ${fmt(s.phase_distortion_deg, 3)} deg, ${s.region} fidelity`);
  box.append(node);
  // Schroeder's chart (and `mcatune analyze --plot`): gain k·|HP| across, phase distortion up
  const rect = (x0, y1, region) => ({ type: "rect", xref: "x", yref: "y", x0, x1: b.gain_max, y0: 0, y1,
    layer: "below", line: { width: 1, color: REGION_COLORS[region].replace("0.18", "0.7") },
    fillcolor: REGION_COLORS[region] });
  const lay = layout(`Sinacori/Schroeder at ${fmt(s.frequency)} rad/s (5.2.3a)`, "gain k·|HP|",
    "phase distortion [deg]", false);
  lay.shapes = [rect(b.medium_gain_min, b.medium_phase_deg, "medium"), rect(b.high_gain_min, b.high_phase_deg, "high")];
  lay.xaxis.range = [0, Math.max(1.2, 1.1 * s.gain)];
  lay.yaxis.range = [0, Math.max(100, 1.15 * s.phase_distortion_deg)];
  lay.annotations = [
    { x: (b.high_gain_min + b.gain_max) / 2, y: b.high_phase_deg / 2, text: "high", showarrow: false },
    { x: (b.medium_gain_min + b.high_gain_min) / 2, y: b.medium_phase_deg / 2, text: "medium", showarrow: false },
  ];
  const traces = [{ x: [s.gain], y: [s.phase_distortion_deg], name: `best trial: ${s.region} fidelity`,
    type: "scatter", mode: "markers", marker: { size: 11, color: "#0550ae", symbol: "diamond" } }];
  plot(node, traces, lay);
}

function table(id, head, rows, caption) {
  return el("table", { class: "data", id }, el("caption", {}, caption),
    el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col" }, h)))), el("tbody", {}, rows));
}

function renderZaichik(zaichik) {
  const rows = zaichik.map((z) => el("tr", {}, el("th", { scope: "row" }, z.channel),
    el("td", { class: "num" }, fmt(z.break_frequency, 3)), el("td", {}, z.source),
    el("td", {}, el("strong", {}, z.level))));
  $("analysis-zaichik").replaceChildren(table("zaichik-table", ["channel", "break frequency ω_n [rad/s]", "from",
    "Zaichik level"], rows, "Zaichik levels of the HP break frequencies (5.2.3b)"));
}

function renderPerception(p) {
  const pct = (x) => (x === null || x === undefined ? "–" : `${fmt(100 * x, 3)} %`);
  const rows = Object.entries(p.channels).map(([ch, c]) => el("tr", { dataset: { channel: ch } },
    el("th", { scope: "row" }, ch), el("td", {}, `${c.organ}: ${c.model}`), el("td", { class: "num" }, fmt(c.threshold)),
    el("td", { class: "num" }, fmt(c.physical_max, 3)), el("td", { class: "num" }, fmt(c.perceived_max, 3)),
    el("td", { class: "num" }, fmt(c.physical_rms, 3)), el("td", { class: "num" }, fmt(c.perceived_rms, 3)),
    el("td", { class: "num" }, pct(c.physical_share_above)), el("td", { class: "num" }, pct(c.perceived_share_above))));
  $("analysis-perception").replaceChildren(table("perception-table", ["channel", "model", "threshold δ",
    "physical max", "perceived max", "physical rms", "perceived rms", "physical > δ", "perceived > δ"], rows,
  "Perceived vs physical errors of the best ride, in threshold units (appendix D, Tab. D.3)"));
}

function render(a) {
  const facts = [
    `Trial #${a.trial}: ${a.mca}, k = ${fmt(a.scale, 3)}, MF = ${a.MF} (${a.level}).`,
    a.linear ? ` Sinacori/Schroeder: ${a.frequency.sinacori.region} fidelity.`
      : ` No frequency analysis: ${a.reason}.`,
  ];
  $("analysis-facts").replaceChildren(el("p", { id: "analysis-summary", dataset: { linear: String(a.linear) } },
    ...facts));
  const box = $("analysis-plots");
  box.replaceChildren();
  if (a.linear) {
    renderBode(box, a.frequency.bode);
    renderSinacori(box, a.frequency.sinacori);
    renderZaichik(a.frequency.zaichik);
  } else {
    $("analysis-zaichik").replaceChildren();
  }
  renderPerception(a.perception);
  $("analysis").dataset.ready = "1";
}

async function load(retryS) {
  try {
    render(await getJSON(`/api/studies/${encodeURIComponent(id)}/analysis`));
  } catch (err) {
    if (err instanceof ApiError && err.status === 404) {
      const s = await getJSON(`/api/studies/${encodeURIComponent(id)}`).catch(() => null);
      const over = !s || ["done", "failed", "cancelled"].includes(s.status);
      $("analysis-facts").replaceChildren(el("p", { class: "empty-note" },
        over ? "This study has no successful trial to analyse." : "Waiting for the first successful trial…"));
      if (!over) setTimeout(() => load(retryS), 1000 * retryS);
      return;
    }
    showError($("analysis-facts"), err);
  }
}

if (id) meta().then((m) => load(Math.max(2, m.poll_s || 2))).catch((err) => showError($("analysis-facts"), err));
