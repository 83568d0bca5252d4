import { num } from './dom';

// A rolling line plot on a 2D canvas: a few named series, auto-scaled, newest sample on the right;
// each sample knows its simulated time, so the timeline's scrubbed moment shows as a cursor and a
// run resumed from an earlier moment cuts the samples after it.
export interface Series {
  name: string;
  color: string;
  values: number[];
}

/** A vertical marker at one sample (the detector's verdict), labelled. */
export interface Marker {
  /** The sample it marks, counted from the plot's first push. */
  sample: number;
  label: string;
}

export class Plot {
  readonly series: Series[] = [];
  /** Markers still on the plot. */
  readonly markers: Marker[] = [];
  private ctx: CanvasRenderingContext2D;
  /** Samples pushed since the last clear. */
  private pushed = 0;
  /** Simulated time of each sample kept, s. */
  readonly times: number[] = [];
  /** The timeline's scrubbed moment, s (null: at the live end). */
  cursor: number | null = null;

  constructor(
    readonly canvas: HTMLCanvasElement,
    readonly title: string,
    readonly unit: string,
    readonly capacity = 300,
  ) {
    const ctx = canvas.getContext('2d');
    if (!ctx) throw new Error('no 2D canvas');
    this.ctx = ctx;
  }

  /** Replaces the series (names and colours); clears the data. */
  setSeries(defs: { name: string; color: string }[]): void {
    this.series.length = 0;
    for (const d of defs) this.series.push({ ...d, values: [] });
    this.markers.length = 0;
    this.pushed = 0;
    this.times.length = 0;
    this.cursor = null;
  }

  clear(): void {
    for (const s of this.series) s.values.length = 0;
    this.markers.length = 0;
    this.pushed = 0;
    this.times.length = 0;
    this.cursor = null;
  }

  /** Drops the samples after simulated time `t` (a run resumed from there) and the cursor. */
  truncate(t: number): void {
    let keep = this.times.length;
    while (keep > 0 && this.times[keep - 1] > t) keep--;
    const cut = this.times.length - keep;
    for (const s of this.series) s.values.length = Math.min(s.values.length, keep);
    this.times.length = keep;
    this.pushed -= cut;
    while (this.markers.length && this.markers[this.markers.length - 1].sample >= this.pushed) this.markers.pop();
    this.cursor = null;
  }

  /** Marks the newest sample (it scrolls with the data, and goes when the data does). */
  mark(label: string): void {
    this.markers.push({ sample: this.pushed - 1, label });
    this.draw();
  }

  /** Appends one sample to each series, in order (NaN leaves a gap), taken at simulated time `t`. */
  push(values: number[], t = NaN): void {
    this.series.forEach((s, k) => {
      s.values.push(values[k] ?? NaN);
      if (s.values.length > this.capacity) s.values.shift();
    });
    this.times.push(t);
    if (this.times.length > this.capacity) this.times.shift();
    this.pushed++;
    while (this.markers.length && this.markers[0].sample < this.pushed - this.capacity) this.markers.shift();
  }

  draw(): void {
    const { ctx, canvas } = this;
    const w = canvas.width;
    const h = canvas.height;
    ctx.fillStyle = '#1b1e24';
    ctx.fillRect(0, 0, w, h);
    let lo = Infinity;
    let hi = -Infinity;
    for (const s of this.series)
      for (const v of s.values)
        if (Number.isFinite(v)) {
          lo = Math.min(lo, v);
          hi = Math.max(hi, v);
        }
    ctx.font = '10px system-ui, sans-serif';
    // Markers first, under the curves: a dashed red line with its label.
    this.markers.forEach((m, k) => {
      const x = w - (this.pushed - 1 - Math.max(m.sample, 0)) * (w / this.capacity);
      ctx.strokeStyle = '#ff4d4d';
      ctx.lineWidth = 1;
      ctx.setLineDash([3, 3]);
      ctx.beginPath();
      ctx.moveTo(x, 14);
      ctx.lineTo(x, h);
      ctx.stroke();
      ctx.setLineDash([]);
      ctx.fillStyle = '#ff4d4d';
      // Alternate rows, so two markers close together keep both labels readable.
      ctx.fillText(m.label, Math.max(0, x - ctx.measureText(m.label).width - 2), h - 16 - 11 * (k % 2));
    });
    // The timeline's cursor: the last sample at or before the scrubbed moment.
    if (this.cursor !== null) {
      let i = this.times.length - 1;
      while (i > 0 && !(this.times[i] <= this.cursor)) i--;
      const x = w - (this.times.length - 1 - i) * (w / this.capacity);
      ctx.strokeStyle = '#ffd84a';
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      ctx.moveTo(x, 14);
      ctx.lineTo(x, h);
      ctx.stroke();
    }
    ctx.fillStyle = '#9aa3b2';
    ctx.fillText(this.title, 4, 11);
    if (!Number.isFinite(lo)) return;
    if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) {
      hi += 0.5 * Math.max(1e-12, Math.abs(hi));
      lo -= 0.5 * Math.max(1e-12, Math.abs(lo));
    }
    const top = 26;
    const bottom = h - 4;
    const y = (v: number) => bottom - ((v - lo) / (hi - lo)) * (bottom - top);
    // Earlier series are drawn wider, so a curve hidden under a later one still shows as an edge.
    this.series.forEach((s, k) => {
      ctx.lineWidth = 1.5 + 2 * (this.series.length - 1 - k);
      ctx.strokeStyle = s.color;
      ctx.beginPath();
      let pen = false;
      const n = s.values.length;
      s.values.forEach((v, i) => {
        if (!Number.isFinite(v)) {
          pen = false;
          return;
        }
        const x = w - (n - 1 - i) * (w / this.capacity);
        if (pen) ctx.lineTo(x, y(v));
        else ctx.moveTo(x, y(v));
        pen = true;
      });
      ctx.stroke();
    });
    ctx.fillStyle = '#9aa3b2';
    const fmt = (v: number) => num(v);
    ctx.fillText(`${fmt(hi)} ${this.unit}`, 4, 23);
    ctx.fillText(`${fmt(lo)}`, 4, h - 5);
    let lx = 4 + ctx.measureText(this.title).width + 8;
    for (const s of this.series) {
      ctx.fillStyle = s.color;
      ctx.fillText(s.name, lx, 11);
      lx += ctx.measureText(s.name).width + 8;
    }
  }
}
