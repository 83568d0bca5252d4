// Touching the world: the mouse with one of three tools — pull (click selects a particle or a
// drawn spring, shift-click adds, dragging a particle pulls it with the mouse spring in the view
// plane; empty space is the camera's), spring (drag from one particle to another joins them) and
// box select (drag a rectangle) — the keys (arrows and Home/End push the selection with the user
// force, Enter connects, Delete deletes, Ctrl-Z / Ctrl-Shift-Z undo and redo; Space, S, R, 1–9,
// C, F and H/? are the shortcuts the help overlay lists) and the selection's buttons (mass, pin,
// unpin, connect, delete, undo, redo). Every action goes to every run, so compare mode stays in
// step.
import * as THREE from 'three';
import { explosion, methods, positions } from '../engine';
import { MAX_ARROWS, particleBounds, type Arrow } from '../render/view';
import { DEFAULT_USER_FORCE } from '../engine/params';
import type { App } from './app';
import { $, message, num } from './dom';

/** How many of the strongest springs get arrows. */
const STRONGEST = 5;

const PUSH_KEYS = ['ArrowLeft', 'ArrowRight', 'ArrowUp', 'ArrowDown', 'Home', 'End'];

export type Tool = 'pull' | 'spring' | 'box';

export class Input {
  private keys = new Set<string>();
  tool: Tool = 'pull';
  /** The spring tool's drag: from this particle to the cursor. */
  private link: { from: number; pointer: number; to: THREE.Vector3 | null } | null = null;
  /** The box tool's drag, from this corner (canvas px). */
  private band: { x: number; y: number; pointer: number } | null = null;
  private drag: { through: THREE.Vector3; pointer: number; particle: number; target: THREE.Vector3 | null } | null = null;
  private down: { x: number; y: number; picked: boolean } | null = null;

  constructor(private readonly app: App) {
    this.bindPointer();
    this.bindKeys();
    this.bindButtons();
  }

  /** The user force the keys push with now, N. */
  private pushing = new THREE.Vector3();

  /** Arrow keys push along x (left/right) and z (up: away, down: toward), Home/End along y. */
  applyKeys(): void {
    const f = this.app.params.userForce ?? DEFAULT_USER_FORCE;
    const k = this.keys;
    const fx = (k.has('ArrowRight') ? f : 0) - (k.has('ArrowLeft') ? f : 0);
    const fz = (k.has('ArrowDown') ? f : 0) - (k.has('ArrowUp') ? f : 0);
    const fy = (k.has('Home') ? f : 0) - (k.has('End') ? f : 0);
    this.pushing.set(fx, fy, fz);
    for (const r of this.app.runs) r.sim.setUserForce(fx, fy, fz);
  }

  /** Draws the mouse spring from the dragged particle to the cursor's point (or hides it). */
  showMouseSpring(): void {
    const view = this.app.view;
    if (this.link?.to) {
      const x = positions(this.app.sim);
      const i = this.link.from;
      view.setMouseSpring(new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]), this.link.to);
    } else if (this.drag?.target) {
      const x = positions(this.app.sim);
      const i = this.drag.particle;
      view.setMouseSpring(new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]), this.drag.target);
    } else {
      view.setMouseSpring(null, null);
    }
  }

  /** The force arrows ("Forces" in the View box): the user force on each selected particle
   *  (green), the mouse spring's pull (yellow, as long as the spring), and the STRONGEST springs'
   *  pulls on their ends (red in tension, blue in compression, scaled to the strongest); and, after
   *  the detector fired, the worst spring marked in magenta (the stretched one it names, else the
   *  most strained). The sizes are written under the view. */
  showForces(): void {
    const app = this.app;
    const view = app.view;
    const sim = app.sim;
    const x = positions(sim);
    const at = (i: number) => new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    // Each run's worst spring on its own body (compare mode: in its own viewport), only when the
    // detector fired on that run.
    this.app.runs.forEach((r, k) => {
      const e = r.sim.exploded() ? explosion(r.sim) : null;
      const worst = e ? (e.reason.spring ?? r.sim.worstSpring()) : -1;
      const ends = worst >= 0 ? r.sim.springEnds() : null;
      const p = positions(r.sim);
      const end = (i: number) => new THREE.Vector3(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      if (ends && 2 * worst + 1 < ends.length) view.setWorst(end(ends[2 * worst]), end(ends[2 * worst + 1]), k);
      else view.setWorst(null, null, k);
    });
    const ends = view.show.forces ? sim.springEnds() : null;
    const text = $('forces-text');
    if (!view.show.forces || !ends) {
      view.setArrows([]);
      text.hidden = true;
      return;
    }
    const size = Math.max(1e-6, particleBounds(x).max.sub(particleBounds(x).min).length());
    const unit = 0.2 * size;
    const arrows: Arrow[] = [];
    const words: string[] = [];
    const sel = Array.from(sim.selection());
    if (this.pushing.lengthSq() > 0 && sel.length) {
      for (const i of sel.slice(0, 4)) arrows.push({ from: at(i), dir: this.pushing.clone(), length: unit, color: 0x6bff8b });
      words.push(`user force ${num(this.pushing.length())} N`);
    }
    if (this.drag?.target && sel.length) {
      const i = this.drag.particle;
      const d = this.drag.target.clone().sub(at(i));
      arrows.push({ from: at(i), dir: d, length: Math.min(d.length(), 2 * unit), color: 0xffd84a });
      words.push(`mouse spring ${num(sim.mouseStiffness() * d.length())} N`);
    }
    const top = sim.strongestSprings(STRONGEST);
    const biggest = top.length ? Math.abs(top[1]) : 0;
    for (let k = 0; k + 1 < top.length && arrows.length + 2 <= MAX_ARROWS; k += 2) {
      const s = top[k];
      const f = top[k + 1];
      const a = at(ends[2 * s]);
      const b = at(ends[2 * s + 1]);
      const length = unit * (Math.abs(f) / biggest);
      const color = f > 0 ? 0xff5a4a : 0x4a8cff;
      // Tension pulls each end toward the other; compression pushes them apart.
      const ab = b.clone().sub(a).multiplyScalar(f > 0 ? 1 : -1);
      arrows.push({ from: a, dir: ab, length, color }, { from: b, dir: ab.clone().negate(), length, color });
    }
    if (top.length) words.push(`strongest spring ${top[0]}: ${num(Math.abs(top[1]))} N (${top[1] > 0 ? 'tension' : 'compression'})`);
    view.setArrows(arrows);
    text.textContent = words.join(' · ');
    text.hidden = words.length === 0;
  }

  /** Connects the first two selected particles with a new spring (Enter, the Connect button). */
  connect(): void {
    this.edit((sim) => sim.connectSelected());
  }

  /** Deletes the selected springs and particles (Delete, Backspace, the Delete button). */
  deleteSelected(): void {
    this.edit((sim) => sim.deleteSelected());
  }

  /** Undoes (or redoes) the last edit on every run. */
  undo(redo = false): void {
    this.edit((sim) => (redo ? sim.redo() : sim.undo()));
  }

  /** Chooses the mouse's tool (the Tool buttons, P, K, B). */
  setTool(tool: Tool): void {
    this.tool = tool;
    const radio = document.querySelector<HTMLInputElement>(`input[name=tool][value=${tool}]`);
    if (radio) radio.checked = true;
  }

  /** An edit on every run; the engine's refusal (a duplicate spring, nothing selected) is shown. */
  private edit(change: (sim: App['sim']) => unknown): void {
    try {
      for (const r of this.app.runs) change(r.sim);
      this.app.panels.sync();
    } catch (e) {
      this.app.showError(message(e));
    }
  }

  private pin(pinned: boolean): void {
    this.edit((sim) => sim.setSelectionPinned(pinned));
  }

  private bindButtons(): void {
    for (const k of ['surface', 'springs', 'particles', 'forces'] as const) {
      const box = $<HTMLInputElement>(`show-${k}`);
      box.addEventListener('change', () => (this.app.view.show[k] = box.checked));
    }
    $('drawer').addEventListener('click', () => document.body.classList.toggle('drawer-open'));
    $('delete').addEventListener('click', () => this.deleteSelected());
    $('undo').addEventListener('click', () => this.undo());
    $('redo').addEventListener('click', () => this.undo(true));
    for (const radio of document.querySelectorAll<HTMLInputElement>('input[name=tool]')) {
      radio.addEventListener('change', () => radio.checked && this.setTool(radio.value as Tool));
    }
    $('frame').addEventListener('click', () => this.app.frame());
    $('follow').addEventListener('change', () => this.app.setFollow($<HTMLInputElement>('follow').checked));
    $('setMass').addEventListener('click', () => {
      const m = Number($<HTMLInputElement>('mass').value);
      this.edit((sim) => sim.setSelectionMass(m));
    });
    $('pin').addEventListener('click', () => this.pin(true));
    $('unpin').addEventListener('click', () => this.pin(false));
    $('connect').addEventListener('click', () => this.connect());
  }

  private bindPointer(): void {
    const app = this.app;
    const canvas = app.view.canvas;
    const local = (e: PointerEvent) => {
      const r = canvas.getBoundingClientRect();
      return { x: e.clientX - r.left, y: e.clientY - r.top };
    };
    canvas.addEventListener(
      'pointerdown',
      (e) => {
        if (e.button !== 0) return;
        const p = local(e);
        if (this.tool === 'box') {
          e.stopImmediatePropagation();
          app.view.controls.enabled = false;
          this.band = { x: p.x, y: p.y, pointer: e.pointerId };
          canvas.setPointerCapture(e.pointerId);
          return;
        }
        const i = app.view.pick(app.sim, p.x, p.y);
        const spring = i === null ? app.view.pickSpring(app.sim, p.x, p.y) : null;
        this.down = { x: p.x, y: p.y, picked: i !== null || spring !== null };
        if (spring !== null) {
          // A drawn spring under the cursor: select it (shift: add or take out).
          e.stopImmediatePropagation();
          for (const r of app.runs) r.sim.selectSpring(spring, e.shiftKey);
          return;
        }
        if (i === null) return;
        if (this.tool === 'spring') {
          e.stopImmediatePropagation();
          app.view.controls.enabled = false;
          this.link = { from: i, pointer: e.pointerId, to: null };
          canvas.setPointerCapture(e.pointerId);
          return;
        }
        // A particle under the cursor: select it and drag it; the camera stays put.
        e.stopImmediatePropagation();
        app.view.controls.enabled = false;
        for (const r of app.runs) r.sim.select(i, e.shiftKey);
        const x = positions(app.sim);
        this.drag = { through: new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]), pointer: e.pointerId, particle: i, target: null };
        canvas.setPointerCapture(e.pointerId);
      },
      { capture: true },
    );
    canvas.addEventListener('pointermove', (e) => {
      const p = local(e);
      if (this.band && e.pointerId === this.band.pointer) {
        const el = $('box-select');
        Object.assign(el.style, {
          left: `${Math.min(p.x, this.band.x)}px`,
          top: `${Math.min(p.y, this.band.y)}px`,
          width: `${Math.abs(p.x - this.band.x)}px`,
          height: `${Math.abs(p.y - this.band.y)}px`,
        });
        el.hidden = false;
        return;
      }
      if (this.link && e.pointerId === this.link.pointer) {
        const x = positions(app.sim);
        const i = this.link.from;
        this.link.to = app.view.viewPlanePoint(p.x, p.y, new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]));
        return;
      }
      if (!this.drag || e.pointerId !== this.drag.pointer) return;
      const hit = app.view.viewPlanePoint(p.x, p.y, this.drag.through);
      if (hit) {
        this.drag.target = hit;
        for (const r of app.runs) r.sim.setMouseTarget(hit.x, hit.y, hit.z);
      }
    });
    const up = (e: PointerEvent) => {
      const p = local(e);
      if (this.band && e.pointerId === this.band.pointer) {
        const inside = app.view.pickBox(app.sim, this.band.x, this.band.y, p.x, p.y);
        for (const r of app.runs) r.sim.selectMany(Uint32Array.from(inside), e.shiftKey);
        this.band = null;
        $('box-select').hidden = true;
        app.view.controls.enabled = true;
        return;
      }
      if (this.link && e.pointerId === this.link.pointer) {
        const to = app.view.pick(app.sim, p.x, p.y);
        const from = this.link.from;
        this.link = null;
        app.view.controls.enabled = true;
        if (to !== null && to !== from) this.edit((sim) => sim.connect(from, to));
        return;
      }
      if (this.drag && e.pointerId === this.drag.pointer) {
        for (const r of app.runs) r.sim.releaseMouse();
        this.drag = null;
        app.view.controls.enabled = true;
      } else if (this.down && !this.down.picked) {
        if (Math.hypot(p.x - this.down.x, p.y - this.down.y) < 3 && !e.shiftKey) {
          for (const r of app.runs) r.sim.clearSelection();
        }
      }
      this.down = null;
    };
    canvas.addEventListener('pointerup', up);
    canvas.addEventListener('pointercancel', up);
  }

  /** The page's shortcuts (the help overlay lists them); true when `key` was one. */
  private shortcut(key: string, target: HTMLElement | null): boolean {
    const app = this.app;
    const click = (id: string) => document.getElementById(id)?.click();
    switch (key) {
      case ' ':
        // Space on a focused button presses that button.
        if (target?.tagName === 'BUTTON') return false;
        click('run');
        return true;
      case 's':
      case 'S':
        click('step');
        return true;
      case 'r':
      case 'R':
        app.reset();
        return true;
      case 'c':
      case 'C':
        click('compare');
        return true;
      case 'f':
        app.frame();
        return true;
      case ',':
        app.timeline.stepBy(-1);
        return true;
      case '.':
        app.timeline.stepBy(1);
        return true;
      case 'Delete':
      case 'Backspace':
        this.deleteSelected();
        return true;
      case 'p':
      case 'P':
        this.setTool('pull');
        return true;
      case 'k':
      case 'K':
        this.setTool('spring');
        return true;
      case 'b':
      case 'B':
        this.setTool('box');
        return true;
      case 'F':
        app.setFollow(!app.view.followMode);
        return true;
      case 'h':
      case 'H':
      case '?':
        toggleHelp();
        return true;
      case 'Escape':
        toggleHelp(false);
        return true;
    }
    if (/^[1-9]$/.test(key)) {
      const m = methods()[Number(key) - 1];
      if (m && app.runs.length === 1) {
        app.setParam({ method: m });
        app.plots.energy.clear();
      }
      return true;
    }
    return false;
  }

  private bindKeys(): void {
    document.getElementById('help-open')?.addEventListener('click', () => toggleHelp());
    document.getElementById('help-close')?.addEventListener('click', () => toggleHelp(false));
    window.addEventListener('keydown', (e) => {
      const t = e.target as HTMLElement;
      // A text field (or a select, which letters search) keeps every key.
      if (t && (typeField(t) || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA' || t.isContentEditable)) return;
      // The other controls keep the keys they act on, and the shortcuts work beside them (a
      // ticked checkbox keeps the focus: C, S, R and the rest must still act): Enter and Space
      // press a focused button or tick a focused box, the arrows move a focused slider.
      const own = t?.tagName === 'BUTTON' || t?.matches?.('input[type=checkbox], input[type=radio]');
      if (own && (e.key === 'Enter' || e.key === ' ')) return;
      if (t?.matches?.('input[type=range]') && PUSH_KEYS.includes(e.key)) return;
      if ((e.ctrlKey || e.metaKey) && (e.key === 'z' || e.key === 'Z' || e.key === 'y')) {
        e.preventDefault();
        this.undo(e.key === 'y' || e.shiftKey);
        return;
      }
      if (PUSH_KEYS.includes(e.key)) {
        this.keys.add(e.key);
        e.preventDefault();
      } else if (e.key === 'Enter') {
        e.preventDefault();
        this.connect();
      } else if (!e.ctrlKey && !e.metaKey && !e.altKey && this.shortcut(e.key, t)) {
        e.preventDefault();
      }
    });
    window.addEventListener('keyup', (e) => this.keys.delete(e.key));
    window.addEventListener('blur', () => this.keys.clear());
  }
}

/** True for an input that takes typed text (a number field included); false for checkboxes,
 *  radios, sliders, buttons and file pickers. */
function typeField(t: HTMLElement): boolean {
  if (t.tagName !== 'INPUT') return false;
  const type = (t as HTMLInputElement).type;
  return !['checkbox', 'radio', 'range', 'button', 'submit', 'reset', 'file', 'color'].includes(type);
}

/** Shows the help overlay (or hides it, or flips it when `show` is not given). */
function toggleHelp(show?: boolean): void {
  const help = document.getElementById('help');
  if (help) help.hidden = show === undefined ? !help.hidden : !show;
}
