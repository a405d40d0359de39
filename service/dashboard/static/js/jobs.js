// Jobs page: every study with live progress (SSE for running ones), cancel, resume, and the form that
// submits a study (POST /api/studies with the bearer token kept in sessionStorage).

import { getJSON, listStudies, postJSON, token } from "./api.js";
import { el, fmt, kLabel, levelOf, markNav, meta, renderAssumptions, ridesLabel, shortId, showError } from "./common.js";
import { LiveJobs } from "./live.js";

const $ = (x) => document.getElementById(x);
const form = $("study-form");
const status = $("form-status");
const TERMINAL = ["done", "failed", "cancelled"];
let levels = [];
let live = null;
const rows = new Map(); // id -> {summary, tr}

function say(message, isError = false) {
  status.replaceChildren(...(Array.isArray(message) ? message : [message]));
  status.className = isError ? "error" : "";
}

async function fillForm() {
  const [mcas, m, tracks] = await Promise.all([getJSON("/api/mcas"), meta(), getJSON("/api/tracks")]);
  const options = () => tracks.map((t) => el("option", { value: t.name, title: t.description },
    `${t.name} (${Math.round(t.duration_s)} s)`));
  $("f-track").replaceChildren(...options());
  $("f-rides").replaceChildren(...options());
  const mcaSel = $("f-mca");
  mcaSel.replaceChildren(...mcas.map((x) => el("option", { value: x.name }, `${x.name} — ${x.family}`)));
  const presets = Object.fromEntries(mcas.map((x) => [x.name, x.tuning_presets]));
  const fillPresets = () => {
    const names = presets[mcaSel.value] || ["default"];
    $("f-preset").replaceChildren(...names.map((p) => el("option", { value: p }, p)));
  };
  mcaSel.addEventListener("change", fillPresets);
  fillPresets();
  const samplerSel = $("f-sampler");
  samplerSel.replaceChildren(...m.samplers.map((s) => el("option", { value: s }, s)));
  samplerSel.value = m.default_sampler;
  const fillSettingsHint = () => {
    const names = m.sampler_settings[samplerSel.value] || [];
    $("f-options-hint").textContent = names.length
      ? `JSON object, empty: the sampler's defaults; names: ${names.join(", ")}`
      : `JSON object; ${samplerSel.value} takes no settings`;
  };
  samplerSel.addEventListener("change", fillSettingsHint);
  fillSettingsHint();
  $("f-token").value = token.get();
  $("f-token").addEventListener("input", (ev) => token.set(ev.target.value.trim()));
}

function body() {
  const out = { mca: $("f-mca").value, preset: $("f-preset").value, sampler: $("f-sampler").value };
  const budget = $("f-budget").value.trim();
  out.budget = budget === "" ? null : Number(budget);
  const scale = $("f-scale").value.trim();
  if (scale !== "") out.scale = Number(scale);
  const batch = $("f-batch").value.trim();
  if (batch !== "") out.batch_size = Number(batch);
  const seed = $("f-seed").value.trim();
  if (seed !== "") out.seed = Number(seed);
  const name = $("f-name").value.trim();
  if (name) out.name = name;
  out.track = $("f-track").value;
  const options = $("f-options").value.trim();
  if (options) out.sampler_options = options; // parsed in submit(), which reports a syntax error
  const held = $("f-params").value.trim();
  if (held) out.params = held;
  return out;
}

// The JSON object typed into a text field, or null after saying what is wrong and focusing the field.
function jsonObject(text, label, example, input) {
  let parsed = null;
  try {
    parsed = JSON.parse(text);
  } catch (err) {
    parsed = null;
  }
  if (parsed === null || typeof parsed !== "object" || Array.isArray(parsed)) {
    say(`${label}: a JSON object such as ${example}`, true);
    $(input).focus();
    return null;
  }
  return parsed;
}

async function submit(ev) {
  ev.preventDefault();
  token.set($("f-token").value.trim());
  if (!token.get()) {
    say("token: enter the API token (MCATUNE_TOKEN) first", true);
    $("f-token").focus();
    return;
  }
  const b = body();
  if (!Number.isInteger(b.budget) || b.budget < 1) {
    say("budget: a positive whole number of evaluations", true);
    $("f-budget").focus();
    return;
  }
  for (const [key, label, example, input] of [
    ["sampler_options", "sampler settings", '{"fs_fin": 20}', "f-options"],
    ["params", "held parameters", '{"S_max": 5}', "f-params"]]) {
    if (b[key] === undefined) continue;
    b[key] = jsonObject(b[key], label, example, input);
    if (b[key] === null) return;
  }
  const upload = $("f-track-file").files[0];
  const first = upload ? "upload.csv" : b.track;
  const more = [...$("f-rides").selectedOptions].map((o) => o.value).filter((t) => t !== first);
  if (more.length) {  // a ride set: the track (or the upload) is its first ride
    b.tracks = [first, ...more];
    b.aggregate = $("f-aggregate").value;
    delete b.track;
    if (upload) b.tracks_csv = { [first]: await upload.text() };
  } else if (upload) {  // the server checks it (size, header, rows) and answers naming track_csv
    b.track_csv = await upload.text();
    delete b.track;
  }
  $("f-submit").disabled = true;
  try {
    const res = await postJSON("/api/studies", b);
    const rides = b.tracks ? `, ${b.tracks.length} rides` : "";
    say(["Queued study ", el("a", { href: `study.html?id=${encodeURIComponent(res.id)}`, id: "new-study-link" },
      shortId(res.id)), ` (${b.mca}, ${b.preset}, budget ${b.budget}${rides}).`]);
    upsert(await getJSON(`/api/studies/${encodeURIComponent(res.id)}`));
    render();
    live?.watch(res.id).catch(() => {});
  } catch (err) {
    say(err.message, true);
  } finally {
    $("f-submit").disabled = false;
  }
}

async function cancel(id) {
  try {
    const res = await postJSON(`/api/studies/${encodeURIComponent(id)}/cancel`);
    upsert({ ...rows.get(id).summary, status: res.status });
    render();
  } catch (err) {
    say(`cancel ${shortId(id)}: ${err.message}`, true);
  }
}

async function resume(id) {
  try {
    const res = await postJSON(`/api/studies/${encodeURIComponent(id)}/resume`);
    upsert({ ...rows.get(id).summary, status: res.status, error: null });
    render();
    live?.watch(id).catch(() => {});
  } catch (err) {
    say(`resume ${shortId(id)}: ${err.message}`, true);
  }
}

function actionCell(s, label) {
  if (s.status === "cancelled" || s.status === "failed") {
    return el("button", { type: "button", class: "secondary", "aria-label": `resume ${label}`,
      title: "queue it again: a worker continues from the last checkpoint", onclick: () => resume(s.id) },
    "Resume");
  }
  if (TERMINAL.includes(s.status)) return "";
  return el("button", { type: "button", class: "secondary", "aria-label": `cancel ${label}`,
    onclick: () => cancel(s.id) }, "Cancel");
}

function upsert(s) {
  const known = rows.get(s.id);
  const prev = known?.summary || {};
  const merged = { ...prev, ...s };
  if (s.best_MF !== undefined) merged.best = { ...(prev.best || {}), MF: s.best_MF, cost: s.best_cost, k_S: s.best_k_S };
  const tr = known?.tr || el("tr", { dataset: { studyId: s.id } });
  const best = merged.best || {};
  const lvl = levelOf(best.MF ?? null, levels);
  const pct = merged.budget ? Math.round((100 * merged.n_trials) / merged.budget) : 0;
  const label = `${merged.mca} k=${kLabel(merged)}`;
  // the action cell is rebuilt only when the status changes: progress snapshots arrive twice a
  // second, and a button replaced between mouse-down and mouse-up never receives the click
  const action = known && known.summary.status === merged.status ? known.action
    : el("td", {}, actionCell(merged, label));
  tr.replaceChildren(
    el("td", {}, el("a", { href: `study.html?id=${encodeURIComponent(s.id)}` }, shortId(s.id))),
    el("td", {}, merged.mca), el("td", { class: "num" }, kLabel(merged)),
    el("td", { title: merged.track ?? "" }, ridesLabel(merged.kind)), el("td", {}, merged.preset),
    el("td", {}, merged.sampler),
    el("td", {}, el("span", { class: `status st-${merged.status}`, dataset: { status: merged.status } }, merged.status)),
    el("td", {}, el("progress", { max: merged.budget, value: merged.n_trials, "aria-label": `${label} progress` })),
    el("td", { class: "num" }, `${merged.n_trials}/${merged.budget} (${pct}%)`),
    el("td", { class: "num" }, el("span", { class: `swatch ${lvl.cls}` }, best.MF ?? "–")),
    el("td", { class: "num" }, fmt(best.cost)),
    action,
  );
  rows.set(s.id, { summary: merged, tr, action });
}

function render() {
  const filter = $("filter").value;
  const list = [...rows.values()].map((r) => r.summary)
    .filter((s) => !filter || s.status === filter)
    .sort((a, b) => String(b.created_at).localeCompare(String(a.created_at)));
  if (!list.length) {
    $("jobs").replaceChildren(el("p", { class: "empty-note" }, "No studies."));
    return;
  }
  const head = el("tr", {}, ["study", "MCA", "k", "rides", "preset", "sampler", "status", "progress", "evaluations",
    "best MF", "best cost", ""].map((h) => el("th", { scope: "col" }, h)));
  $("jobs").replaceChildren(el("table", { class: "data", id: "jobs-table" }, el("thead", {}, head),
    el("tbody", {}, list.map((s) => rows.get(s.id).tr))));
}

async function reloadAll() {
  for (const s of await listStudies()) upsert(s);
  render();
}

async function main() {
  markNav();
  try {
    levels = (await meta()).levels;
    await Promise.all([fillForm(), reloadAll()]);
  } catch (err) {
    showError($("jobs"), err);
    return;
  }
  form.addEventListener("submit", submit);
  $("filter").addEventListener("change", render);
  live = new LiveJobs((s) => { upsert(s); render(); }, () => { reloadAll().catch(() => {}); },
    { pollS: (await meta()).poll_s });
  live.start();
  renderAssumptions($("assumptions")).catch(() => {});
}

main();
