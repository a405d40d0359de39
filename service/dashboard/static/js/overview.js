// Overview: the Tab. 5.11 grid of best MF per MCA × scale factor as a heatmap table coloured by
// MF level (Tab. 5.10), the thesis's manual values as a comparison layer, and live jobs.

import { getJSON, listStudies } from "./api.js";
import { el, fmt, kLabel, levelOf, markNav, meta, renderAssumptions, ridesLabel, shortId, showError } from "./common.js";
import { LiveJobs } from "./live.js";

const grid = document.getElementById("grid");
const jobsBox = document.getElementById("jobs");
const sweepSelect = document.getElementById("sweep");
const trackSelect = document.getElementById("track");
const thesisToggle = document.getElementById("thesis-layer");

let levels = [];
let lastTable = null;

function legend() {
  const box = document.getElementById("legend");
  const ranges = { High: "14–15", Medium: "12–13", Low: "8–11", "Not satisfied": "< 8" };
  box.replaceChildren(...levels.map((l) => {
    const { cls } = levelOf(l.min_MF, levels);
    return el("span", { class: `swatch ${cls}` }, `${l.name} (MF ${ranges[l.name] ?? `≥ ${l.min_MF}`})`);
  }));
}

function thesisValue(thesis, mca, key) {
  const row = thesis?.MF?.[mca];
  if (!row) return null;
  const j = thesis.scales.findIndex((k) => Number(k).toFixed(2) === key);
  return j < 0 ? null : row[j];
}

function cell(table, mca, key, r, c, withThesis) {
  const info = table.cells[mca]?.[key];
  const ref = withThesis ? thesisValue(table.thesis, mca, key) : null;
  const refNode = ref === null ? null : el("span", { class: "ref", title: "thesis Tab. 5.11 (manual)" }, `thesis ${ref}`);
  if (!info) {
    const lvl = ref === null ? null : levelOf(ref, levels);
    return el("td", {}, el("span", {
      class: `cell empty ${lvl ? `${lvl.cls} thesis-only` : "lvl-empty"}`, dataset: { row: r, col: c },
      "aria-label": `${mca}, k = ${key}: no study${ref === null ? "" : `; thesis MF ${ref}`}`,
    }, el("span", { class: "mf" }, "–"), refNode));
  }
  const lvl = levelOf(info.MF, levels);
  const delta = ref === null ? null : info.MF - ref;
  const live = info.status !== "done"
    ? el("span", { class: "badge" }, `${info.status} ${Math.round((100 * info.n_trials) / info.budget)}%`) : null;
  const mfName = table.ride_set ? "worst-ride MF" : "MF";
  const undrivable = info.drivable === false;
  return el("td", {}, el("a", {
    class: `cell ${lvl.cls}${table.ride_set ? " ride-set" : ""}${undrivable ? " undrivable" : ""}`,
    href: `study.html?id=${encodeURIComponent(info.study_id)}`,
    dataset: { row: r, col: c, mca, scale: key, mf: info.MF, studyId: info.study_id },
    "aria-label": `${mca}, k = ${key}: ${mfName} ${info.MF} (${lvl.name}), study ${info.status}`
      + (undrivable ? "; the robot cannot drive the best ride" : "")
      + (ref === null ? "" : `; thesis MF ${ref}`),
    title: `study ${shortId(info.study_id)} · cost ${fmt(info.cost)} · k_S ${fmt(info.k_S, 3)} · `
      + `k_S1 ${fmt(info.k_S1, 3)} · `
      + `${info.n_trials}/${info.budget} evaluations`,
  }, el("span", { class: "mf" }, String(info.MF)),
  undrivable ? el("span", { class: "badge undrivable", title: "the robot (KR 500-1) cannot drive this "
    + "cell's best ride: out of reach or an axis past its range, speed or acceleration" }, "not drivable") : null,
  info.k_S1 == null ? null : el("span", { class: "ks1", title: "k_S1 = k_S/k (eq. 5.15)" }, `k_S1 ${fmt(info.k_S1, 3)}`),
  refNode,
  delta === null ? null : el("span", { class: `delta ${delta > 0 ? "up" : delta < 0 ? "down" : ""}` },
    delta > 0 ? `+${delta}` : String(delta)), live));
}

function renderFree(table) {
  const box = document.getElementById("k-free");
  const free = table.k_free || [];
  if (!free.length) {
    box.replaceChildren(el("p", { class: "empty-note" }, `None on ${table.track}.`));
    return;
  }
  const head = el("tr", {}, ["MCA", "preset", "k", "MF", "k_S", "evaluations", "status", "study"]
    .map((h) => el("th", { scope: "col" }, h)));
  const body = free.map((c) => {
    const lvl = levelOf(c.MF, levels);
    return el("tr", { dataset: { studyId: c.study_id } }, el("td", {}, c.mca), el("td", {}, c.preset),
      el("td", {}, c.k === "free" ? "free (tuned)" : c.scales.join(", ")),
      el("td", { class: "num" }, el("span", { class: `swatch ${lvl.cls}` }, String(c.MF))),
      el("td", { class: "num" }, fmt(c.k_S, 3)), el("td", { class: "num" }, `${c.n_trials}/${c.budget}`),
      el("td", {}, c.status),
      el("td", {}, el("a", { href: `study.html?id=${encodeURIComponent(c.study_id)}` }, shortId(c.study_id))));
  });
  box.replaceChildren(el("table", { class: "data", id: "k-free-table" }, el("thead", {}, head),
    el("tbody", {}, body)));
}

function renderGrid(table) {
  lastTable = table;
  renderFree(table);
  const withThesis = thesisToggle.checked;
  const thesisKeys = (table.thesis?.scales || []).map((k) => Number(k).toFixed(2));
  const keys = [...new Set([...table.scales, ...(withThesis ? thesisKeys : [])])].sort((a, b) => a - b);
  const mcas = [...table.mcas];
  if (withThesis) for (const m of Object.keys(table.thesis?.MF || {})) if (!mcas.includes(m)) mcas.push(m);
  if (!mcas.length) {
    grid.replaceChildren(el("p", { class: "empty-note" },
      "No finished studies with a fixed scale factor yet. Submit one on the ",
      el("a", { href: "jobs.html" }, "jobs page"), " or run mcatune sweep."));
    grid.dataset.ready = "1";
    return;
  }
  const head = el("tr", {}, el("th", { scope: "col" }, "MCA"), keys.map((k) => el("th", { scope: "col" }, `k = ${k}`)));
  const body = mcas.map((m, r) => el("tr", {}, el("th", { scope: "row" }, m),
    keys.map((k, c) => cell(table, m, k, r, c, withThesis))));
  const on = table.ride_set ? ` on the ride set ${table.track} (worst-ride MF)` : ` on ${table.track}`;
  const caption = el("caption", {}, (withThesis
    ? "Best MF (number), thesis Tab. 5.11 manual MF below it and the difference"
    : "Best MF of the tuned studies") + on);
  grid.replaceChildren(el("table", { class: "heatmap", id: "heatmap" }, caption, el("thead", {}, head),
    el("tbody", {}, body)));
  grid.dataset.ready = "1";
  performance.mark("mcatune:heatmap-rendered");
}

function moveFocus(ev) {
  const moves = { ArrowRight: [0, 1], ArrowLeft: [0, -1], ArrowDown: [1, 0], ArrowUp: [-1, 0] };
  const d = moves[ev.key];
  const from = ev.target.closest?.("a.cell");
  if (!d || !from) return;
  const links = [...grid.querySelectorAll("a.cell")];
  let r = Number(from.dataset.row);
  let c = Number(from.dataset.col);
  for (let step = 0; step < 64; step++) {
    r += d[0];
    c += d[1];
    const next = links.find((a) => Number(a.dataset.row) === r && Number(a.dataset.col) === c);
    if (next) {
      ev.preventDefault();
      next.focus();
      return;
    }
    if (r < 0 || c < 0 || r > 64 || c > 64) return;
  }
}

function fillTracks(table) {
  const names = [...new Set([table.track, ...table.tracks])];
  trackSelect.replaceChildren(...names.map((t) => el("option", { value: t }, t)));
  trackSelect.value = table.track;
}

async function loadTable() {
  const query = new URLSearchParams();
  if (sweepSelect.value) query.set("sweep_id", sweepSelect.value);
  if (trackSelect.value) query.set("track", trackSelect.value);
  const table = await getJSON(`/api/table${query.size ? `?${query}` : ""}`);
  fillTracks(table);
  renderGrid(table);
}

const jobRows = new Map();
function renderJob(s) {
  const pct = Math.round(100 * (s.progress ?? s.n_trials / s.budget));
  const bestMF = s.best_MF ?? s.best?.MF ?? null;
  let row = jobRows.get(s.id);
  const known = row?.dataset;
  const mca = s.mca ?? known?.mca ?? "";
  const scale = s.scale !== undefined ? kLabel(s) : known?.scale ?? "";
  const rides = s.kind ? ridesLabel(s.kind) : known?.rides ?? "";
  const content = [
    el("a", { href: `study.html?id=${encodeURIComponent(s.id)}` }, `${mca} k=${scale}`),
    el("span", { class: "rides", title: s.track ?? "" }, rides),
    el("span", { class: `status st-${s.status}`, dataset: { status: s.status } }, s.status),
    el("progress", { max: s.budget, value: s.n_trials, "aria-label": `${mca} k=${scale} progress` }),
    el("span", { class: "num" }, `${s.n_trials}/${s.budget} (${pct}%)`),
    el("span", {}, `best MF ${bestMF ?? "–"}`),
  ];
  if (!row) {
    row = el("li", { class: "job", dataset: { studyId: s.id, mca, scale, rides } });
    jobRows.set(s.id, row);
  }
  row.replaceChildren(...content);
  return row;
}

function renderJobs() {
  const active = [...jobRows.values()].filter((r) => {
    const st = r.querySelector(".status")?.dataset.status;
    return st === "running" || st === "queued";
  });
  jobsBox.replaceChildren(active.length ? el("ul", { class: "jobs" }, active)
    : el("p", { class: "empty-note" }, "No running or queued jobs."));
}

async function fillSweeps() {
  const studies = await listStudies();
  const sweeps = [...new Set(studies.map((s) => s.sweep_id).filter(Boolean))];
  for (const id of sweeps) sweepSelect.append(el("option", { value: id }, `sweep ${shortId(id)}`));
}

async function main() {
  markNav();
  try {
    const m = await meta();
    levels = m.levels;
    legend();
    await loadTable();
  } catch (err) {
    showError(grid, err);
    return;
  }
  grid.addEventListener("keydown", moveFocus);
  thesisToggle.addEventListener("change", () => lastTable && renderGrid(lastTable));
  sweepSelect.addEventListener("change", () => {
    trackSelect.value = ""; // the sweep's own track
    loadTable().catch((err) => showError(grid, err));
  });
  trackSelect.addEventListener("change", () => loadTable().catch((err) => showError(grid, err)));
  const m = await meta();
  const live = new LiveJobs((s) => { renderJob(s); renderJobs(); }, (s) => {
    if (!s.status) jobRows.delete(s.id); // finished between two polls, without a stream
    loadTable().catch((err) => showError(grid, err));
    renderJobs();
  }, { pollS: m.poll_s, onRefresh: renderJobs });
  live.start();
  fillSweeps().catch(() => {});
  renderAssumptions(document.getElementById("assumptions")).catch(() => {});
}

main();
