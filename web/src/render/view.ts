// three.js rendering: the world box and a floor that takes the bodies' shadows; each body as a
// shaded two-sided surface (the engine's faces: softstep::surface) coloured by strain, its
// springs as lines coloured by strain (red: tension, blue: compression) and its particles as
// points, each a toggle; the selected springs; and an orbit camera. Compare mode draws each run in
// its own viewport of the one canvas (a grid: 2 side by side, 3–4 as 2×2, one WebGL context,
// scissored), all seen by the one camera — orbit, pan or zoom in any moves every one — or, as an
// option, every run in one view as tinted ghosts (the overlay).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { particleStrain, positions, segments, strain, type Sim } from '../engine';

export const BACKGROUND = 0x14161a;

const springVertex = /* glsl */ `
  attribute float strain;
  varying float vStrain;
  void main() {
    vStrain = strain;
    gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
  }
`;
const springFragment = /* glsl */ `
  uniform vec3 tint;
  uniform float useTint;
  uniform float opacity;
  uniform float gain;
  varying float vStrain;
  void main() {
    float s = clamp(vStrain * gain, -1.0, 1.0);
    vec3 rest = vec3(0.80, 0.82, 0.85);
    vec3 tension = vec3(1.0, 0.25, 0.2);
    vec3 compression = vec3(0.25, 0.5, 1.0);
    vec3 c = s > 0.0 ? mix(rest, tension, s) : mix(rest, compression, -s);
    c = mix(c, tint * (0.75 + 0.25 * abs(s)), useTint);
    gl_FragColor = vec4(c, opacity);
  }
`;

/** What a body is drawn as (the View box's toggles). */
export interface Show {
  surface: boolean;
  springs: boolean;
  particles: boolean;
  /** Arrows for the user force, the mouse spring and the strongest springs. */
  forces: boolean;
}

/** One force arrow: from a point, along a direction, this long (m), in this colour. */
export interface Arrow {
  from: THREE.Vector3;
  dir: THREE.Vector3;
  length: number;
  color: number;
}

/** Most arrows drawn at once. */
export const MAX_ARROWS = 24;

/** Strain at which the colours are full red or blue (the springs' shader gain, 1 / 5). */
const STRAIN_GAIN = 5;
const SURFACE_BASE = new THREE.Color(0.78, 0.8, 0.84);
const FLOOR = 0x2a3140;
/** The direction towards the sun (any length): the surfaces' light comes from it, their shadows fall away from it. */
const SUN = new THREE.Vector3(0.35, 3, 0.6);

// The floor shadow: the surface flattened onto the floor along the sun's direction (a planar
// projected shadow: exact for a directional light on a plane, and a few hundred triangles where
// a shadow map would shade every floor pixel twice on a software rasteriser), drawn opaque in a
// darker floor colour just above it.
const shadowVertex = /* glsl */ `
  uniform vec3 sun;
  uniform float floorY;
  void main() {
    vec3 p = position;
    p -= sun * ((p.y - floorY) / sun.y);
    p.y = floorY + 2e-4 * abs(floorY) + 1e-6;
    gl_Position = projectionMatrix * viewMatrix * vec4(p, 1.0);
  }
`;
const shadowFragment = /* glsl */ `
  void main() { gl_FragColor = vec4(0.083, 0.1, 0.135, 1.0); }
`;
// The surface's light: a sky/ground hemisphere and the sun (from SUN), Lambertian as three.js's
// lights shade (irradiance × albedo / π, in linear colour), computed per vertex for both sides
// of each face, the side facing the camera chosen per pixel. Per-pixel lighting (three's Phong)
// made the surface the frame's whole cost on a software rasteriser (jello-10 filling half of a
// 1280×800 view: 6 fps with it, 14 without the surface, on the loaded 2-core test machine); the
// lattices' faces are small, so per-vertex light looks the same.
const surfaceVertex = /* glsl */ `
  uniform vec3 sunDir;
  uniform vec3 sunColor;
  uniform vec3 sky;
  uniform vec3 ground;
  uniform vec3 tint;
  uniform float useTint;
  varying vec3 vFront;
  varying vec3 vBack;
  vec3 lit(vec3 albedo, vec3 n) {
    vec3 irradiance = mix(ground, sky, 0.5 * n.y + 0.5) + sunColor * max(dot(n, sunDir), 0.0);
    return irradiance * albedo * 0.3183098861837907;
  }
  void main() {
    vec3 n = normalize(mat3(modelMatrix) * normal);
  #ifdef USE_COLOR
    vec3 albedo = mix(color, tint, useTint);
  #else
    vec3 albedo = tint;
  #endif
    vFront = lit(albedo, n);
    vBack = lit(albedo, -n);
    gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
  }
`;
const surfaceFragment = /* glsl */ `
  uniform float opacity;
  varying vec3 vFront;
  varying vec3 vBack;
  void main() {
    gl_FragColor = vec4(gl_FrontFacing ? vFront : vBack, opacity);
    #include <colorspace_fragment>
  }
`;

/** The surface shader's light uniforms (linear colours times intensities, as three's lights). */
function surfaceLight(): Record<string, THREE.IUniform> {
  return {
    sunDir: { value: SUN.clone().normalize() },
    sunColor: { value: new THREE.Color(0xffffff).multiplyScalar(2.2) },
    sky: { value: new THREE.Color(0xdfe8ff).multiplyScalar(1.1) },
    ground: { value: new THREE.Color(0x30343c).multiplyScalar(1.1) },
  };
}
const TENSION = new THREE.Color(1.0, 0.25, 0.2);
const COMPRESSION = new THREE.Color(0.25, 0.5, 1.0);

/** One sim's drawing: its surface, points and springs, and its selected springs. */
class Body {
  readonly points: THREE.Points;
  readonly lines: THREE.LineSegments;
  readonly surface: THREE.Mesh;
  readonly chosen: THREE.LineSegments;
  readonly shadow: THREE.Mesh;
  /** The worst spring when the detector fired on this run, drawn over everything. */
  readonly worst: THREE.LineSegments;
  /** Everything the body draws: hidden as one in the viewports of the other runs. */
  readonly group = new THREE.Group();
  private surfaceColor = new Float32Array(0);
  /** Whether the body has faces to draw. */
  hasSurface = false;
  private pointPos = new Float32Array(0);
  private pointColor = new Float32Array(0);
  private linePos = new Float32Array(0);
  private lineStrain = new Float32Array(0);
  private version = -1;
  private pinned: Uint8Array = new Uint8Array(0);

  constructor(
    scene: THREE.Scene,
    readonly tint: THREE.Color | null,
  ) {
    const pointMat = new THREE.PointsMaterial({
      size: 7,
      sizeAttenuation: false,
      vertexColors: true,
      transparent: tint !== null,
      opacity: tint ? 0.8 : 1,
    });
    this.points = new THREE.Points(new THREE.BufferGeometry(), pointMat);
    this.points.frustumCulled = false;
    const lineMat = new THREE.ShaderMaterial({
      vertexShader: springVertex,
      fragmentShader: springFragment,
      uniforms: {
        tint: { value: tint ?? new THREE.Color(1, 1, 1) },
        useTint: { value: tint ? 0.85 : 0 },
        opacity: { value: tint ? 0.7 : 1 },
        gain: { value: 5 },
      },
      transparent: tint !== null,
      depthWrite: tint === null,
    });
    this.lines = new THREE.LineSegments(new THREE.BufferGeometry(), lineMat);
    this.lines.frustumCulled = false;
    const surfaceMat = new THREE.ShaderMaterial({
      vertexShader: surfaceVertex,
      fragmentShader: surfaceFragment,
      vertexColors: tint === null,
      uniforms: {
        ...surfaceLight(),
        tint: { value: tint ?? new THREE.Color(1, 1, 1) },
        useTint: { value: tint ? 1 : 0 },
        opacity: { value: tint ? 0.55 : 1 },
      },
      side: THREE.DoubleSide,
      transparent: tint !== null,
      depthWrite: tint === null,
      // Lines and points drawn on the surface stay visible on it.
      polygonOffset: true,
      polygonOffsetFactor: 1,
      polygonOffsetUnits: 1,
    });
    this.surface = new THREE.Mesh(new THREE.BufferGeometry(), surfaceMat);
    this.surface.frustumCulled = false;
    this.shadow = new THREE.Mesh(
      new THREE.BufferGeometry(),
      new THREE.ShaderMaterial({
        vertexShader: shadowVertex,
        fragmentShader: shadowFragment,
        uniforms: { sun: { value: SUN.clone().normalize() }, floorY: { value: 0 } },
        side: THREE.DoubleSide,
      }),
    );
    this.shadow.frustumCulled = false;
    this.shadow.visible = false;
    this.chosen = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: 0xffd84a, depthTest: false }));
    this.chosen.frustumCulled = false;
    this.chosen.renderOrder = 2;
    this.worst = new THREE.LineSegments(
      new THREE.BufferGeometry().setAttribute('position', new THREE.BufferAttribute(new Float32Array(6), 3)),
      new THREE.LineBasicMaterial({ color: 0xff3df2, depthTest: false }),
    );
    this.worst.visible = false;
    this.worst.frustumCulled = false;
    this.worst.renderOrder = 3;
    this.group.add(this.shadow, this.surface, this.lines, this.points, this.chosen, this.worst);
    scene.add(this.group);
  }

  setWorst(a: THREE.Vector3 | null, b: THREE.Vector3 | null): void {
    this.worst.visible = !!a && !!b;
    if (!a || !b) return;
    const attr = this.worst.geometry.attributes.position as THREE.BufferAttribute;
    attr.setXYZ(0, a.x, a.y, a.z);
    attr.setXYZ(1, b.x, b.y, b.z);
    attr.needsUpdate = true;
  }

  /** The floor the body's shadow falls on (none: no shadow). */
  setFloor(y: number | null): void {
    this.floorY = y;
    if (y !== null) (this.shadow.material as THREE.ShaderMaterial).uniforms.floorY.value = y;
  }
  private floorY: number | null = null;

  dispose(scene: THREE.Scene): void {
    scene.remove(this.group);
    for (const o of [this.points, this.lines, this.surface, this.chosen, this.shadow, this.worst]) {
      o.geometry.dispose();
      (o.material as THREE.Material).dispose();
    }
  }

  update(sim: Sim, selection: number[], show: Show): void {
    const n = sim.particleCount();
    const m = sim.springCount();
    if (sim.topologyVersion() !== this.version || this.pointPos.length !== 3 * n || this.linePos.length !== 6 * m) {
      this.version = sim.topologyVersion();
      this.pointPos = new Float32Array(3 * n);
      this.pointColor = new Float32Array(3 * n);
      this.linePos = new Float32Array(6 * m);
      this.lineStrain = new Float32Array(2 * m);
      this.pinned = sim.pinnedMask();
      // Big lattices: small points, so the springs stay visible.
      (this.points.material as THREE.PointsMaterial).size = n > 2000 ? 2 : n > 300 ? 3.5 : 7;
      const pg = this.points.geometry;
      pg.setAttribute('position', new THREE.BufferAttribute(this.pointPos, 3).setUsage(THREE.DynamicDrawUsage));
      pg.setAttribute('color', new THREE.BufferAttribute(this.pointColor, 3).setUsage(THREE.DynamicDrawUsage));
      const lg = this.lines.geometry;
      lg.setAttribute('position', new THREE.BufferAttribute(this.linePos, 3).setUsage(THREE.DynamicDrawUsage));
      lg.setAttribute('strain', new THREE.BufferAttribute(this.lineStrain, 1).setUsage(THREE.DynamicDrawUsage));
      // The surface shares the points' positions; its index is the engine's faces.
      const faces = sim.surfaceFaces();
      this.hasSurface = faces.length > 0;
      this.surfaceColor = new Float32Array(3 * n);
      const sg = new THREE.BufferGeometry();
      sg.setAttribute('position', pg.getAttribute('position'));
      sg.setAttribute('color', new THREE.BufferAttribute(this.surfaceColor, 3).setUsage(THREE.DynamicDrawUsage));
      sg.setIndex(new THREE.BufferAttribute(n > 65535 ? new Uint32Array(faces) : new Uint16Array(faces), 1));
      this.surface.geometry.dispose();
      this.surface.geometry = sg;
      // A closed surface (a jello's, a brick's) shows only its outer side: drawn one-sided, half
      // the pixels; an open one (a cloth) is seen from both.
      const material = this.surface.material as THREE.ShaderMaterial;
      material.side = outerSide(faces, positions(sim));
      material.needsUpdate = true;
      this.shadow.geometry = sg;
    }
    this.surface.visible = show.surface && this.hasSurface;
    this.shadow.visible = this.surface.visible && this.floorY !== null && this.tint === null;
    this.lines.visible = show.springs || !this.hasSurface;
    this.points.visible = show.particles || !this.hasSurface;
    // Zero-copy read of the engine's f64 positions; TypedArray.set converts to f32 for WebGL.
    this.pointPos.set(positions(sim));
    // The spring buffers feed the lines, the surface's strain colours and the selected springs.
    const chosen = sim.selectedSprings();
    if (this.lines.visible || this.surface.visible || chosen.length > 0) sim.updateSpringBuffers();
    if (this.lines.visible) {
      this.linePos.set(segments(sim));
      this.lineStrain.set(strain(sim));
      this.lines.geometry.attributes.position.needsUpdate = true;
      this.lines.geometry.attributes.strain.needsUpdate = true;
    }
    const base = this.tint ?? new THREE.Color(0.95, 0.95, 0.95);
    for (let i = 0; i < n; i++) {
      let c = base;
      if (this.pinned[i]) c = PINNED;
      this.pointColor[3 * i] = c.r;
      this.pointColor[3 * i + 1] = c.g;
      this.pointColor[3 * i + 2] = c.b;
    }
    selection.forEach((i, k) => {
      if (i < n) {
        const c = k === 0 ? SELECTED : SELECTED_2;
        this.pointColor.set([c.r, c.g, c.b], 3 * i);
      }
    });
    this.points.geometry.attributes.position.needsUpdate = true;
    this.points.geometry.attributes.color.needsUpdate = true;
    if (this.surface.visible) {
      const ps = particleStrain(sim);
      const c = new THREE.Color();
      for (let i = 0; i < n; i++) {
        const s = Math.max(-1, Math.min(1, ps[i] * STRAIN_GAIN));
        c.copy(SURFACE_BASE).lerp(s > 0 ? TENSION : COMPRESSION, Math.abs(s));
        this.surfaceColor[3 * i] = c.r;
        this.surfaceColor[3 * i + 1] = c.g;
        this.surfaceColor[3 * i + 2] = c.b;
      }
      const g = this.surface.geometry;
      g.attributes.color.needsUpdate = true;
      g.computeVertexNormals();
    }
    this.updateChosen(sim, chosen);
  }

  /** The selected springs, drawn over everything. */
  private updateChosen(sim: Sim, chosen: Uint32Array): void {
    this.chosen.visible = chosen.length > 0;
    if (!chosen.length) return;
    const seg = segments(sim);
    const pos = new Float32Array(6 * chosen.length);
    chosen.forEach((s, k) => pos.set(seg.subarray(6 * s, 6 * s + 6), 6 * k));
    this.chosen.geometry.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  }
}

/** The side of `faces` (triangles of indices into positions `x`) to draw: for a closed surface
 *  (every edge shared by exactly two faces) the outer one — FrontSide when its faces wind
 *  counter-clockwise seen from outside (a positive enclosed volume), else BackSide; DoubleSide for
 *  an open surface. */
export function outerSide(faces: ArrayLike<number>, x: ArrayLike<number>): THREE.Side {
  const m = Math.floor(faces.length / 3);
  if (m === 0) return THREE.DoubleSide;
  const edges = new Map<number, number>();
  const n = x.length / 3;
  for (let f = 0; f < m; f++) {
    for (let k = 0; k < 3; k++) {
      const a = faces[3 * f + k];
      const b = faces[3 * f + ((k + 1) % 3)];
      const key = Math.min(a, b) * n + Math.max(a, b);
      edges.set(key, (edges.get(key) ?? 0) + 1);
    }
  }
  for (const c of edges.values()) if (c !== 2) return THREE.DoubleSide;
  let volume = 0;
  const p = (i: number) => new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
  for (let f = 0; f < m; f++) {
    const [a, b, c] = [p(faces[3 * f]), p(faces[3 * f + 1]), p(faces[3 * f + 2])];
    volume += a.dot(b.cross(c));
  }
  if (!Number.isFinite(volume) || volume === 0) return THREE.DoubleSide;
  return volume > 0 ? THREE.FrontSide : THREE.BackSide;
}

const PINNED = new THREE.Color(0.6, 0.6, 0.6);
const SELECTED = new THREE.Color(1.0, 0.85, 0.1);
const SELECTED_2 = new THREE.Color(0.2, 1.0, 0.4);

/** A viewport of the canvas, CSS pixels from its top-left corner. */
export interface Cell {
  x: number;
  y: number;
  w: number;
  h: number;
}

/** The grid of `n` viewports over a `w` × `h` canvas: one, two side by side, three or four as 2×2
 *  (the fourth cell of three left empty), whole pixels. */
export function gridCells(n: number, w: number, h: number): Cell[] {
  const cols = n > 1 ? 2 : 1;
  const rows = n > 2 ? 2 : 1;
  const cw = Math.floor(w / cols);
  const ch = Math.floor(h / rows);
  return Array.from({ length: Math.max(1, n) }, (_, k) => ({ x: (k % cols) * cw, y: Math.floor(k / cols) * ch, w: cw, h: ch }));
}

/** Particles spanning less than this fraction of the box's diagonal are framed on their own. */
export const SMALL_IN_BOX = 0.05;

/** Bounding box and centroid of positions [x0 y0 z0 x1 …]. */
export function particleBounds(x: ArrayLike<number>): { min: THREE.Vector3; max: THREE.Vector3; centroid: THREE.Vector3; count: number } {
  const n = Math.floor(x.length / 3);
  const min = new THREE.Vector3(Infinity, Infinity, Infinity);
  const max = new THREE.Vector3(-Infinity, -Infinity, -Infinity);
  for (let i = 0; i < n; i++) {
    const a = x[3 * i];
    const b = x[3 * i + 1];
    const c = x[3 * i + 2];
    min.set(Math.min(min.x, a), Math.min(min.y, b), Math.min(min.z, c));
    max.set(Math.max(max.x, a), Math.max(max.y, b), Math.max(max.z, c));
  }
  return { min, max, centroid: centroid(x), count: n };
}

/** What a scene's camera frames: the body's bounds and, in a box, the floor beneath them (where
 *  the body lands), unless the body is small against that drop (`alone`). */
export function frameBounds(
  bounds: { min: THREE.Vector3; max: THREE.Vector3; count: number },
  boxSize: THREE.Vector3 | null,
  alone: boolean,
): { min: THREE.Vector3; max: THREE.Vector3 } {
  if (bounds.count === 0) {
    const half = (boxSize ?? new THREE.Vector3(6, 6, 6)).clone().multiplyScalar(0.5);
    return { min: half.clone().negate(), max: half };
  }
  const min = bounds.min.clone();
  const max = bounds.max.clone();
  if (boxSize && !alone) min.y = Math.min(min.y, -boxSize.y / 2);
  return { min, max };
}

/** Centroid of positions [x0 y0 z0 x1 …] (the origin for none). */
export function centroid(x: ArrayLike<number>): THREE.Vector3 {
  const n = Math.floor(x.length / 3);
  let cx = 0;
  let cy = 0;
  let cz = 0;
  for (let i = 0; i < n; i++) {
    cx += x[3 * i];
    cy += x[3 * i + 1];
    cz += x[3 * i + 2];
  }
  return n ? new THREE.Vector3(cx / n, cy / n, cz / n) : new THREE.Vector3();
}

export class View {
  readonly renderer: THREE.WebGLRenderer;
  readonly camera: THREE.PerspectiveCamera;
  readonly controls: OrbitControls;
  readonly scene = new THREE.Scene();
  private bodies: Body[] = [];
  private world = new THREE.Group();
  /** What the camera was last framed on (the box, or the box and the particles' bounds). */
  private boxKey = '';
  /** The particles' centroid the camera follows, when framed on them. */
  private following: THREE.Vector3 | null = null;
  private mouseLine: THREE.Line;
  /** What bodies are drawn as (the View box's toggles); a body without faces is drawn as its
   *  springs and particles whatever these say. */
  show: Show = { surface: true, springs: false, particles: true, forces: false };
  private arrows: THREE.ArrowHelper[] = [];
  /** Height of the floor the shadows fall on (none without walls). */
  private floorY: number | null = null;
  /** Viewports: one per body side by side (compare mode), else one for all. */
  private grid = false;
  /** The viewport the pointer last acted in (picking and `project` map through it). */
  private active = 0;
  /** CSS pixels kept free below the grid's viewports (the plots' strip in compare mode). */
  private below = 0;

  constructor(readonly canvas: HTMLCanvasElement) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: !softwareRenderer(), preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.scene.background = new THREE.Color(BACKGROUND);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 1000);
    this.camera.position.set(8, 6, 14);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = false;
    this.scene.add(this.world);
    this.mouseLine = new THREE.Line(
      new THREE.BufferGeometry().setAttribute('position', new THREE.BufferAttribute(new Float32Array(6), 3)),
      new THREE.LineBasicMaterial({ color: 0xffd84a }),
    );
    this.mouseLine.visible = false;
    this.mouseLine.frustumCulled = false;
    this.scene.add(this.mouseLine);
    for (let k = 0; k < MAX_ARROWS; k++) {
      const a = new THREE.ArrowHelper(new THREE.Vector3(0, 1, 0), new THREE.Vector3(), 1, 0xffffff);
      a.visible = false;
      a.renderOrder = 3;
      for (const m of [a.line.material, a.cone.material] as THREE.Material[]) m.depthTest = false;
      this.arrows.push(a);
      this.scene.add(a);
    }
    this.resize();
    window.addEventListener('resize', () => this.resize());
  }

  resize(): void {
    const w = this.canvas.clientWidth || 800;
    const h = this.canvas.clientHeight || 600;
    this.renderer.setSize(w, h, false);
    // Every viewport of the grid has the same shape: one camera serves them all.
    const c = this.cells()[0];
    this.camera.aspect = c.w / c.h;
    this.camera.updateProjectionMatrix();
  }

  /** Sets the bodies drawn: one in normal mode; in compare mode one per run, either each in its
   *  own viewport (`grid`, drawn as the single run is) or all in one view as tinted ghosts. */
  setBodies(tints: (string | null)[], grid = false): void {
    for (const b of this.bodies) b.dispose(this.scene);
    this.grid = grid && tints.length > 1;
    this.bodies = tints.map((t) => new Body(this.scene, t && !this.grid ? new THREE.Color(t) : null));
    for (const b of this.bodies) b.setFloor(this.floorY);
    this.active = 0;
    this.resize();
  }

  /** The viewports (CSS pixels in the canvas): one per body in the grid (above the strip kept
   *  below it), else the whole canvas. */
  cells(): Cell[] {
    const w = this.canvas.clientWidth || 800;
    const h = this.canvas.clientHeight || 600;
    if (!this.grid) return gridCells(1, w, h);
    return gridCells(this.bodies.length, w, Math.max(h / 2, h - this.below));
  }

  /** Keeps `px` CSS pixels below the grid's viewports free (for the plots), at most half the
   *  canvas. */
  setBelow(px: number): void {
    if (px === this.below) return;
    this.below = px;
    this.resize();
  }

  /** The viewport under a canvas point (CSS pixels); it becomes the one `project` maps into. */
  cellAt(px: number, py: number): number {
    const cells = this.cells();
    const k = cells.findIndex((c) => px >= c.x && px < c.x + c.w && py >= c.y && py < c.y + c.h);
    this.active = k >= 0 ? k : 0;
    return this.active;
  }

  /** Normalised device coordinates of a canvas point in its viewport. */
  private ndc(px: number, py: number): THREE.Vector2 {
    const c = this.cells()[this.cellAt(px, py)];
    return new THREE.Vector2(((px - c.x) / c.w) * 2 - 1, 1 - ((py - c.y) / c.h) * 2);
  }

  /** Canvas position (CSS pixels) of a projected point, in the active viewport. */
  private screen(v: THREE.Vector3): { x: number; y: number; behind: boolean } {
    const c = this.cells()[this.active] ?? this.cells()[0];
    return { x: c.x + ((v.x + 1) / 2) * c.w, y: c.y + ((1 - v.y) / 2) * c.h, behind: v.z > 1 };
  }

  /** Draws the world box (wireframe) and its floor, and frames the camera on a new scene (or
   *  again, with `force`: the F key). The frame is the body's bounding box and the floor beneath
   *  it (where it will land), seen from above and in front; a body small against that drop (an
   *  imported mesh keeps its own coordinates: a 0.1 m bunny in the 15 m box) is framed on its own
   *  and followed as it moves (orbit, pan and zoom still work around it). A scene of the same box
   *  and framing as the last one (a reset, a method change) keeps the camera where the user left
   *  it. */
  frameScene(boxLike: ArrayLike<number>, x: ArrayLike<number>, force = false): void {
    const box = Array.from(boxLike);
    const bounds = particleBounds(x);
    const boxSize = box.length === 3 ? new THREE.Vector3(box[0], box[1], box[2]) : null;
    const extent = bounds.max.clone().sub(bounds.min);
    // Small: the particles would span under about 1/20 of the box's diagonal (≈ 40 px).
    const onParticles = boxSize !== null && bounds.count > 0 && extent.length() < SMALL_IN_BOX * boxSize.length();
    const framed = frameBounds(bounds, boxSize, onParticles);
    const key = `${box.join(',')}|${[...framed.min.toArray(), ...framed.max.toArray()].map((v) => v.toPrecision(4)).join(',')}`;
    if (key !== this.boxKey || force) {
      this.boxKey = key;
      this.drawWorld(box, bounds.centroid);
      this.aim(framed.min, framed.max, boxSize);
    }
    if (!force) this.following = onParticles ? bounds.centroid : null;
    else if (this.following) this.following = bounds.centroid;
  }

  /** Points the camera at the middle of [min, max] from a distance that shows all of it. */
  private aim(min: THREE.Vector3, max: THREE.Vector3, boxSize: THREE.Vector3 | null): void {
    const target = min.clone().add(max).multiplyScalar(0.5);
    // The box's diagonal, and never a point: a tenth of a millimetre of the world box at least.
    const r = Math.max(max.clone().sub(min).length(), 1e-5 * (boxSize?.length() ?? 1), 1e-6);
    this.controls.target.copy(target);
    // A 45° field of view sees a sphere of diameter r whole from ~1.3 r on the shorter side.
    const aspect = Math.min(1, this.camera.aspect || 1);
    this.camera.position.copy(target).add(new THREE.Vector3(0.45, 0.35, 0.85).normalize().multiplyScalar((r * 1.5) / aspect));
    this.camera.near = r / 500;
    // Far enough for the whole box from anywhere near the particles.
    this.camera.far = Math.max(r * 50, 4 * (boxSize?.length() ?? 0));
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  /** Follow mode (the Follow box, shift-F): the camera goes with the body's bounding box and backs
   *  off as it spreads ([`View.keepInView`]), so a body that flies away stays in sight. */
  followMode = false;

  /** While the camera is framed on the particles, moves it (and its target) with their centroid. */
  follow(x: ArrayLike<number>): void {
    if (this.followMode) return this.keepInView(x);
    if (!this.following) return;
    const c = centroid(x);
    if (!c.equals(this.following) && Number.isFinite(c.x + c.y + c.z)) {
      const d = c.clone().sub(this.following);
      this.camera.position.add(d);
      this.controls.target.add(d);
      this.controls.update();
      this.following = c;
    }
  }

  /** Keeps every finite particle in sight (after "keep going", a body flying apart; follow mode):
   *  the camera looks at their bounding box's centre and backs off, never in, as the box grows. */
  keepInView(x: ArrayLike<number>): void {
    const n = Math.floor(x.length / 3);
    const min = new THREE.Vector3(Infinity, Infinity, Infinity);
    const max = new THREE.Vector3(-Infinity, -Infinity, -Infinity);
    const p = new THREE.Vector3();
    for (let i = 0; i < n; i++) {
      p.set(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
      if (!Number.isFinite(p.x + p.y + p.z)) continue;
      min.min(p);
      max.max(p);
    }
    if (!Number.isFinite(min.x) || !Number.isFinite(max.x)) return;
    const center = min.clone().add(max).multiplyScalar(0.5);
    const r = max.clone().sub(min).length();
    const offset = this.camera.position.clone().sub(this.controls.target);
    const distance = Math.max(offset.length(), r * 1.35);
    if (!Number.isFinite(distance) || distance <= 0) return;
    this.controls.target.copy(center);
    this.camera.position.copy(center).add(offset.setLength(distance));
    this.camera.far = Math.max(this.camera.far, distance * 4);
    this.camera.updateProjectionMatrix();
    this.controls.update();
  }

  /** True while the camera follows the particles (a small body framed on its own). */
  isFollowing(): boolean {
    return this.followMode || this.following !== null;
  }

  private drawWorld(box: number[], center: THREE.Vector3): void {
    this.world.clear();
    if (box.length === 3) {
      const edges = new THREE.LineSegments(
        new THREE.EdgesGeometry(new THREE.BoxGeometry(box[0], box[1], box[2])),
        new THREE.LineBasicMaterial({ color: 0x5a6270 }),
      );
      this.world.add(edges);
      const floorY = -box[1] / 2;
      const floor = new THREE.Mesh(
        new THREE.PlaneGeometry(box[0], box[2]),
        // One flat colour, the cheapest fragment a software rasteriser can shade over half
        // the view (three's basic material costs more there).
        new THREE.ShaderMaterial({
          vertexShader: 'void main() { gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0); }',
          fragmentShader: `uniform vec3 color; void main() { gl_FragColor = vec4(color, 1.0); }`,
          uniforms: { color: { value: new THREE.Color(FLOOR).convertLinearToSRGB() } },
          side: THREE.DoubleSide,
        }),
      );
      floor.rotation.x = -Math.PI / 2;
      floor.position.y = floorY - 1e-3;
      this.world.add(floor);
      this.floorY = floorY;
      const grid = new THREE.GridHelper(Math.max(box[0], box[2]), 10, 0x3c4556, 0x3c4556);
      grid.position.y = floorY;
      this.world.add(grid);
    } else {
      const grid = new THREE.GridHelper(10, 10, 0x3c4556, 0x3c4556);
      grid.position.y = center.y - 3;
      this.world.add(grid);
      this.floorY = null;
    }
    for (const b of this.bodies) b.setFloor(this.floorY);
  }

  /** Draws these force arrows (at most MAX_ARROWS) and hides the rest. */
  setArrows(list: Arrow[]): void {
    this.arrows.forEach((a, k) => {
      const want = list[k];
      a.visible = !!want && want.length > 0 && Number.isFinite(want.length);
      if (!a.visible || !want) return;
      a.position.copy(want.from);
      a.setDirection(want.dir.clone().normalize());
      a.setLength(want.length, 0.25 * want.length, 0.12 * want.length);
      a.setColor(want.color);
    });
  }

  /** How many force arrows are drawn. */
  arrowsShown(): number {
    return this.arrows.filter((a) => a.visible).length;
  }

  /** Marks the spring between two points on body `k` (the worst spring when the detector fired
   *  on that run: drawn in its own viewport only), or none. */
  setWorst(a: THREE.Vector3 | null, b: THREE.Vector3 | null, k = 0): void {
    this.bodies[k]?.setWorst(a, b);
  }

  /** Shows the mouse spring from the dragged particle to the cursor's point, or hides it. */
  setMouseSpring(from: THREE.Vector3 | null, to: THREE.Vector3 | null): void {
    if (!from || !to) {
      this.mouseLine.visible = false;
      return;
    }
    const attr = this.mouseLine.geometry.attributes.position as THREE.BufferAttribute;
    attr.setXYZ(0, from.x, from.y, from.z);
    attr.setXYZ(1, to.x, to.y, to.z);
    attr.needsUpdate = true;
    this.mouseLine.visible = true;
  }

  draw(sims: Sim[], selection: number[]): void {
    sims.forEach((s, k) => this.bodies[k]?.update(s, k === 0 ? selection : [], this.show));
    if (!this.grid) {
      this.renderer.render(this.scene, this.camera);
      return;
    }
    // One renderer, one context: each run in its scissored viewport, the others' bodies hidden.
    const cells = this.cells();
    const height = this.canvas.clientHeight || 600;
    this.renderer.setClearColor(BACKGROUND);
    this.renderer.clear();
    this.renderer.setScissorTest(true);
    const arrows = this.arrows.map((a) => a.visible);
    cells.forEach((c, k) => {
      this.bodies.forEach((b, j) => (b.group.visible = j === k));
      // The force arrows are the main run's: drawn in its viewport only.
      this.arrows.forEach((a, j) => (a.visible = arrows[j] && k === 0));
      // WebGL's viewport counts from the bottom.
      this.renderer.setViewport(c.x, height - c.y - c.h, c.w, c.h);
      this.renderer.setScissor(c.x, height - c.y - c.h, c.w, c.h);
      this.renderer.render(this.scene, this.camera);
    });
    this.renderer.setScissorTest(false);
    this.renderer.setViewport(0, 0, this.canvas.clientWidth || 800, height);
    for (const b of this.bodies) b.group.visible = true;
    this.arrows.forEach((a, j) => (a.visible = arrows[j]));
  }

  /** Screen position (CSS pixels in the canvas) of a world point, in the viewport the pointer last
   *  acted in (the main run's, until it does). */
  project(x: number, y: number, z: number): { x: number; y: number; behind: boolean } {
    return this.screen(new THREE.Vector3(x, y, z).project(this.camera));
  }

  /** The particle of `sim` nearest to the cursor (CSS pixels in the canvas), within `radius` px. */
  pick(sim: Sim, px: number, py: number, radius = 24): number | null {
    const p = positions(sim);
    const n = p.length / 3;
    const v = new THREE.Vector3();
    this.cellAt(px, py);
    // With the surface drawn, particles hidden behind it are not picked: only those no farther
    // from the camera than the surface under the cursor (and a little depth into it).
    const limit = this.surfaceDistance(px, py);
    const eye = this.camera.position;
    let best = -1;
    let bestD = radius * radius;
    let bestDepth = Infinity;
    for (let i = 0; i < n; i++) {
      v.set(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      if (limit !== null && v.distanceTo(eye) > limit) continue;
      const s = this.screen(v.project(this.camera));
      if (s.behind) continue;
      const dx = s.x - px;
      const dy = s.y - py;
      const d = dx * dx + dy * dy;
      if (d < bestD - 1e-9 || (Math.abs(d - bestD) < 1e-9 && v.z < bestDepth)) {
        best = i;
        bestD = d;
        bestDepth = v.z;
      }
    }
    return best >= 0 ? best : null;
  }

  /** Distance from the camera to the main body's drawn surface under the cursor, plus a tenth
   *  of the body's size (the particles just behind the front faces), or null when no surface is
   *  drawn there. */
  private surfaceDistance(px: number, py: number): number | null {
    const body = this.bodies[0];
    if (!body || !body.surface.visible) return null;
    const g = body.surface.geometry;
    g.computeBoundingSphere();
    const ray = new THREE.Raycaster();
    ray.setFromCamera(this.ndc(px, py), this.camera);
    const hit = ray.intersectObject(body.surface, false)[0];
    return hit ? hit.distance + 0.1 * (g.boundingSphere?.radius ?? 0) : null;
  }

  /** The spring of `sim` nearest to the cursor (CSS pixels) within `radius` px, while springs are
   *  drawn (after sim.updateSpringBuffers()). */
  pickSpring(sim: Sim, px: number, py: number, radius = 6): number | null {
    if (!this.bodies[0]?.lines.visible) return null;
    const seg = segments(sim);
    const m = seg.length / 6;
    const a = new THREE.Vector3();
    const b = new THREE.Vector3();
    this.cellAt(px, py);
    const screen = (v: THREE.Vector3) => this.screen(v);
    let best = -1;
    let bestD = radius;
    for (let s = 0; s < m; s++) {
      const p = screen(a.set(seg[6 * s], seg[6 * s + 1], seg[6 * s + 2]).project(this.camera));
      const q = screen(b.set(seg[6 * s + 3], seg[6 * s + 4], seg[6 * s + 5]).project(this.camera));
      if (p.behind || q.behind) continue;
      const dx = q.x - p.x;
      const dy = q.y - p.y;
      const len2 = dx * dx + dy * dy;
      const t = len2 > 0 ? Math.max(0, Math.min(1, ((px - p.x) * dx + (py - p.y) * dy) / len2)) : 0;
      const d = Math.hypot(p.x + t * dx - px, p.y + t * dy - py);
      if (d < bestD) {
        best = s;
        bestD = d;
      }
    }
    return best >= 0 ? best : null;
  }

  /** The particles of `sim` inside the screen rectangle (CSS pixels) between two corners. */
  pickBox(sim: Sim, x0: number, y0: number, x1: number, y1: number): number[] {
    const p = positions(sim);
    const [l, r, t, b] = [Math.min(x0, x1), Math.max(x0, x1), Math.min(y0, y1), Math.max(y0, y1)];
    const out: number[] = [];
    this.cellAt(x0, y0);
    for (let i = 0; i < p.length / 3; i++) {
      const s = this.project(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
      if (!s.behind && s.x >= l && s.x <= r && s.y >= t && s.y <= b) out.push(i);
    }
    return out;
  }

  /** The point under the cursor on the plane through `through` facing the camera (the view plane). */
  viewPlanePoint(px: number, py: number, through: THREE.Vector3): THREE.Vector3 | null {
    const ray = new THREE.Raycaster();
    ray.setFromCamera(this.ndc(px, py), this.camera);
    const normal = new THREE.Vector3();
    this.camera.getWorldDirection(normal);
    const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(normal, through);
    const hit = new THREE.Vector3();
    return ray.ray.intersectPlane(plane, hit) ? hit : null;
  }
}

/** True when WebGL runs on a CPU rasteriser (SwiftShader, llvmpipe): multisampling is then
 *  dropped, as it costs the simulation the CPU time it needs. */
export function softwareRenderer(): boolean {
  try {
    const gl = document.createElement('canvas').getContext('webgl2') ?? document.createElement('canvas').getContext('webgl');
    if (!gl) return false;
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|software/i.test(name);
  } catch {
    return false;
  }
}
