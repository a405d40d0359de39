// Live job progress: re-list unfinished studies every poll_s and follow running ones by SSE
// (GET /api/studies/{id}/events: "progress" snapshots, then "done" | "failed" | "cancelled").
// At most MAX_STREAMS streams stay open: a browser allows only ~6 HTTP/1.1 connections per host.

import { listStudies } from "./api.js";

export const MAX_STREAMS = 3;
const TERMINAL = ["done", "failed", "cancelled"];

export class LiveJobs {
  /**
   * @param {(study: object) => void} onUpdate  called with a study summary or an SSE snapshot
   * @param {(study: object) => void} onFinish  called once when a followed study ends
   * @param {{pollS: number, statuses?: string[], onRefresh?: (studies: object[]) => void}} options
   */
  constructor(onUpdate, onFinish, { pollS, statuses = ["running", "queued"], onRefresh = () => {} }) {
    this.onUpdate = onUpdate;
    this.onRefresh = onRefresh;
    this.onFinish = onFinish;
    this.pollS = pollS;
    this.statuses = statuses;
    this.streams = new Map();
    this.known = new Map();
    this.timer = null;
  }

  async refresh() {
    const lists = await Promise.all(this.statuses.map((status) => listStudies({ status })));
    const now = lists.flat();
    const ids = new Set(now.map((s) => s.id));
    for (const s of now) {
      this.known.set(s.id, s.status);
      this.onUpdate(s);
    }
    // studies that left the unfinished lists between two polls (finished without a stream)
    for (const [id, status] of this.known) {
      if (!ids.has(id) && !TERMINAL.includes(status) && !this.streams.has(id)) {
        this.known.set(id, "finished");
        this.onFinish({ id });
      }
    }
    for (const s of now) if (s.status === "running") this.follow(s.id);
    this.onRefresh(now);
    return now;
  }

  /** Treat a study the page created or resumed as unfinished until a poll or its stream says otherwise. */
  watch(id) {
    this.known.set(id, "queued");
    return this.refresh();
  }

  follow(id) {
    if (this.streams.has(id) || this.streams.size >= MAX_STREAMS) return;
    const source = new EventSource(`/api/studies/${encodeURIComponent(id)}/events`);
    this.streams.set(id, source);
    source.addEventListener("progress", (ev) => this.onUpdate(JSON.parse(ev.data)));
    for (const name of TERMINAL) {
      source.addEventListener(name, (ev) => {
        const snap = JSON.parse(ev.data);
        this.known.set(id, snap.status);
        this.onUpdate(snap);
        this.close(id);
        this.onFinish(snap);
      });
    }
    source.addEventListener("timeout", () => this.close(id));
    source.onerror = () => {
      if (source.readyState === EventSource.CLOSED) this.close(id);
    };
  }

  close(id) {
    const s = this.streams.get(id);
    if (s) s.close();
    this.streams.delete(id);
  }

  start() {
    const tick = async () => {
      try {
        await this.refresh();
      } catch (err) {
        console.warn("mcatune: job refresh failed", err);
      } finally {
        this.timer = setTimeout(tick, this.pollS * 1000);
      }
    };
    return tick();
  }

  stop() {
    clearTimeout(this.timer);
    for (const id of [...this.streams.keys()]) this.close(id);
  }
}
