// Shared helpers of the dashboard pages: MF levels (Tab. 5.10), formatting, DOM building.

import { getJSON } from "./api.js";

let metaPromise = null;
/** GET /api/dashboard/meta once per page. */
export function meta() {
  metaPromise ??= getJSON("/api/dashboard/meta");
  return metaPromise;
}

const LEVEL_CLASS = { High: "lvl-high", Medium: "lvl-medium", Low: "lvl-low", "Not satisfied": "lvl-none" };

/** Level name and CSS class of an MF value (levels from /meta: [{name, min_MF}] highest first). */
export function levelOf(mf, levels) {
  if (mf === null || mf === undefined) return { name: "no result", cls: "lvl-empty" };
  const lvl = levels.find((l) => mf >= l.min_MF) || levels[levels.length - 1];
  return { name: lvl.name, cls: LEVEL_CLASS[lvl.name] || "lvl-none" };
}

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(node.dataset, v);
    else node.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}

export function fmt(x, digits = 4) {
  if (x === null || x === undefined || Number.isNaN(x)) return "–";
  if (typeof x !== "number") return String(x);
  if (Number.isInteger(x)) return String(x);
  return Number(x.toPrecision(digits)).toString();
}

export const shortId = (id) => (id ? id.slice(0, 8) : "");
export const scaleLabel = (k) => (k === null || k === undefined ? "free" : Number(k).toFixed(2));

/** A study's outer scale as the API's `kind` says it (studies.kind): "0.40", "free" or "0.4,0.6". */
export function kLabel(s) {
  if (s.kind?.k === "several") return s.kind.scales.map((k) => String(k)).join(",");
  return scaleLabel(s.scale);
}

/** A study's rides (studies.kind): "built-in", "CSV ride", "ride set of 3 (CSV)". */
export function ridesLabel(kind) {
  if (!kind) return "";
  if (kind.rides === "ride-set") return `ride set of ${kind.n_rides}${kind.csv_rides ? " (CSV)" : ""}`;
  return kind.rides === "csv" ? "CSV ride" : "built-in";
}

export function showError(target, err) {
  target.replaceChildren(el("p", { class: "error", role: "alert", text: String(err.message || err) }));
}

/** Mark the current page in the navigation (aria-current). */
export function markNav() {
  const here = location.pathname.replace(/\/$/, "/index.html");
  for (const a of document.querySelectorAll("nav.site a")) {
    const href = new URL(a.href).pathname.replace(/\/$/, "/index.html");
    if (href === here) a.setAttribute("aria-current", "page");
  }
}

/** Dashboard assumptions as a list (shown in the page footer). */
export async function renderAssumptions(target, extra = []) {
  const m = await meta();
  const items = [...m.assumptions, ...extra];
  target.replaceChildren(el("summary", { text: `Assumptions in force (${items.length})` }),
    el("ul", {}, items.map((a) => el("li", { text: a }))));
}
