// Live rides page: the recorded rides of `mcatune ride`, newest first; re-listed while one runs.

import { getJSON } from "./api.js";
import { el, fmt, markNav, renderAssumptions, shortId, showError } from "./common.js";

const target = document.getElementById("rides");

function row(r) {
  const c = r.counts || {};
  return el("tr", { dataset: { rideId: r.id, status: r.status } },
    el("td", {}, el("a", { href: `ride.html?id=${encodeURIComponent(r.id)}`, text: shortId(r.id) })),
    el("td", { text: String(r.created_at).replace("T", " ").slice(0, 19) }),
    el("td", { class: `status ${r.status}`, text: r.status }),
    el("td", { text: r.mca }), el("td", { text: r.source }), el("td", { text: r.input }),
    el("td", { class: "num", text: fmt(r.cycle_ms) }), el("td", { class: "num", text: fmt(r.cycles) }),
    el("td", { class: "num", text: fmt(c.late_answers) }), el("td", { class: "num", text: fmt(r.compute_p999_ms, 3) }));
}

async function refresh() {
  try {
    const list = await getJSON("/api/dashboard/rides");
    if (!list.length) {
      target.replaceChildren(el("p", { text: "No rides recorded yet: run `mcatune ride` against `mcatune robot-sim`." }));
    } else {
      const head = ["ride", "started", "status", "MCA", "parameters", "input", "cycle [ms]", "cycles", "late",
        "compute p99.9 [ms]"];
      target.replaceChildren(el("table", { class: "data", id: "ride-list" },
        el("thead", {}, el("tr", {}, head.map((h) => el("th", { scope: "col", text: h })))),
        el("tbody", {}, list.map(row))));
    }
    target.dataset.ready = "1";
    if (list.some((r) => r.status === "running")) setTimeout(refresh, 2000);
  } catch (err) {
    showError(target, err);
  }
}

markNav();
refresh();
renderAssumptions(document.getElementById("assumptions"));
