//! The built-in scenes. Each is an ordinary [`Scene`], the same value the files under `scenes/`
//! hold, so tests, benches, the CLI and the browser all run the same definitions.
//!
//! The classic ones (`box-bad` … `diamond`) are the column's, in its environment: gravity
//! (0, −0.2, 0) m/s², drag 0.04 N·s/m, restitution 0.8, no friction, a 15 m box, Euler at 0.01 s.

use std::ops::RangeInclusive;

use crate::integrate::Method;
use crate::model::Spring;
use crate::scene::{EnvironmentDef, ParticleDef, Scene, SceneError, SimulationDef, SpringDef, FORMAT};
use crate::surface::lattice_faces;
use crate::world::World;

/// A preset's name (with `N` for the sized ones) and what it is.
pub const PRESETS: &[(&str, &str)] = &[
    ("box-bad", "4×2×2 brick, 12 edge springs (ks 5, kd 0.1): cannot hold its shape once disturbed"),
    ("box-good", "the brick plus both diagonals of each face (24 springs): holds its shape"),
    ("gona-blow", "box-good with ks 20: explicit Euler at 0.01 s blows up after landing"),
    ("gona-blow-2", "box-good with ks 200, kd 0.01: at 0.01 s only RK4 survives"),
    ("diamond", "icosahedron (12 vertices, 30 edges + 6 diameters), ks 10, kd 3, lands on an edge"),
    ("jello-N", "N = 2–24: a 1 m jello cube of 1000 kg dropped 0.5 m, N³ particles, structural+shear+bend springs (ks 20,000 N/m² × spacing, kd 5 N·s/m² × spacing)"),
    ("cloth-N", "N = 2–64: a 2 m square cloth of 1 kg hanging from 25 cm clips at its top corners, N² particles, structural+shear+bend springs (ks 10, kd 0.01)"),
    ("rope-N", "N = 2–64: a 2 m rope of 1 kg pinned at one end, N particles (ks 100 N / spacing, kd 0.02 N·s / spacing): it hangs 5 % long at every N"),
    ("lattice-N", "N = 2–64: the C yardstick's jello lattice, the benchmark's scene (spacing 0.1 m, 1 kg particles, ks 500, kd 0.5, RK4 at 1 ms); lattice-20: 8000 particles, 115,156 springs"),
    ("pendulum", "a 1 kg bob on a stiff spring (ks 50) from a pinned pivot, no drag"),
    ("drag", "one particle, v = (1, 0, 0), drag 1, no gravity, no box: the column's dv/dt = −kd v, v = e^(−kd t)"),
];

/// The presets with a fixed size listed by `softstep scenes` and kept as files under `scenes/`.
pub const FILE_PRESETS: &[&str] = &[
    "box-bad",
    "box-good",
    "gona-blow",
    "gona-blow-2",
    "diamond",
    "jello-5",
    "cloth-16",
    "rope-20",
    "pendulum",
    "drag",
];

/// A sized family: `prefix-N` for N in `sizes`, built by `build`.
pub struct Family {
    /// The name before `-N`.
    pub prefix: &'static str,
    /// The sizes offered: each runs 10 s under its default integrator and step without an
    /// explosion (`tests/presets.rs`, `make presets-sweep`).
    pub sizes: RangeInclusive<usize>,
    build: fn(usize) -> Scene,
}

/// The sized presets. jello stops at 24: a fixed cube's stiffest mode grows with N, so its step
/// shrinks as 1/N while its springs grow as N³ — jello-24 (202,604 springs at 1 ms) already takes
/// about a minute of a busy 2-core machine per simulated second, jello-28 did not finish 10 s in
/// 17 minutes. The lattice keeps its 1 ms step at every N (its constants do not scale), so it
/// goes to 64 (4.06 million springs, the size the benchmark's scaling runs reach); its springs
/// grow as N³ (lattice-64: 1.6·10¹⁰ spring evaluations a simulated second).
pub const FAMILIES: &[Family] = &[
    Family { prefix: "jello", sizes: 2..=24, build: jello },
    Family { prefix: "cloth", sizes: 2..=64, build: cloth },
    Family { prefix: "rope", sizes: 2..=64, build: rope },
    Family { prefix: "lattice", sizes: 2..=64, build: lattice },
];

/// The preset called `name` (`jello-20`, `cloth-32`, …), or `None`.
pub fn preset(name: &str) -> Option<Scene> {
    Some(match name {
        "box-bad" => brick(name, 5.0, 0.1, false),
        "box-good" => brick(name, 5.0, 0.1, true),
        "gona-blow" => brick(name, 20.0, 0.1, true),
        "gona-blow-2" => brick(name, 200.0, 0.01, true),
        "diamond" => diamond(),
        "pendulum" => pendulum(),
        "drag" => drag(),
        _ => {
            let (prefix, n) = name.rsplit_once('-')?;
            let family = FAMILIES.iter().find(|f| f.prefix == prefix)?;
            let n: usize = n.parse().ok().filter(|n| family.sizes.contains(n))?;
            (family.build)(n)
        }
    })
}

/// Why a name is not a preset, listing the names that are.
pub fn unknown_preset_message(name: &str) -> String {
    let names: Vec<&str> = PRESETS.iter().map(|p| p.0).collect();
    let sizes: Vec<String> = FAMILIES
        .iter()
        .map(|f| format!("{}-N for N from {} to {}", f.prefix, f.sizes.start(), f.sizes.end()))
        .collect();
    format!(
        "`{name}` is neither a scene file nor a preset (presets: {}; {})",
        names.join(", "),
        sizes.join(", ")
    )
}

fn description(name: &str) -> Option<String> {
    let key = name.split_once('-').filter(|(_, n)| n.parse::<usize>().is_ok()).map_or(name, |(p, _)| p);
    PRESETS.iter().find(|(n, _)| *n == name || n.strip_suffix("-N") == Some(key)).map(|(_, d)| d.to_string())
}

fn scene(
    name: &str,
    particles: Vec<ParticleDef>,
    springs: Vec<SpringDef>,
    environment: EnvironmentDef,
    simulation: SimulationDef,
) -> Scene {
    Scene {
        format: FORMAT.to_string(),
        name: name.to_string(),
        description: description(name),
        particles,
        springs,
        environment,
        simulation,
        faces: Vec::new(),
    }
}

fn particle(position: [f64; 3]) -> ParticleDef {
    ParticleDef { position, velocity: [0.0; 3], mass: 1.0, pinned: false }
}

fn spring(a: usize, b: usize, stiffness: f64, damping: f64) -> SpringDef {
    SpringDef { a: a as u32, b: b as u32, stiffness, damping, rest_length: None }
}

/// The column's brick: corners at x = ±2, y = ±1, z = ±1, 1 kg each.
fn brick(name: &str, ks: f64, kd: f64, diagonals: bool) -> Scene {
    // Corner index bits: 1 → +x, 2 → +y, 4 → +z.
    let particles = (0..8)
        .map(|c| {
            let s = |bit: usize, half: f64| if c & bit != 0 { half } else { -half };
            particle([s(1, 2.0), s(2, 1.0), s(4, 1.0)])
        })
        .collect();
    let mut springs = Vec::new();
    for a in 0..8usize {
        for bit in [1, 2, 4] {
            if a & bit == 0 {
                springs.push(spring(a, a | bit, ks, kd)); // the 12 edges
            }
        }
    }
    if diagonals {
        // Each face fixes one axis bit; its two diagonals join corners differing in the other two.
        for fixed in [1usize, 2, 4] {
            let others: Vec<usize> = [1usize, 2, 4].into_iter().filter(|&b| b != fixed).collect();
            let (p, q) = (others[0], others[1]);
            for side in [0, fixed] {
                springs.push(spring(side, side | p | q, ks, kd));
                springs.push(spring(side | p, side | q, ks, kd));
            }
        }
    }
    let mut brick = scene(name, particles, springs, EnvironmentDef::default(), SimulationDef::default());
    brick.faces = lattice_faces([2, 2, 2], |c| c[0] + 2 * c[1] + 4 * c[2]);
    brick
}

/// An icosahedron of edge 2 m: vertices (0, ±1, ±φ) and cyclic permutations. Its lowest two
/// vertices (±1, −φ, 0) share an edge, so it lands on that edge.
fn diamond() -> Scene {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pos = Vec::new();
    for s1 in [-1.0, 1.0] {
        for s2 in [-1.0, 1.0] {
            pos.push([0.0, s1, s2 * phi]);
            pos.push([s1, s2 * phi, 0.0]);
            pos.push([s2 * phi, 0.0, s1]);
        }
    }
    let dist = |a: [f64; 3], b: [f64; 3]| {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    };
    let mut springs = Vec::new();
    for a in 0..12 {
        for b in a + 1..12 {
            let d = dist(pos[a], pos[b]);
            // Edges (length 2) and diameters (opposite vertices) keep the solid rigid.
            if (d - 2.0).abs() < 1e-9 || (d - 2.0 * (1.0 + phi * phi).sqrt()).abs() < 1e-9 {
                springs.push(spring(a, b, 10.0, 3.0));
            }
        }
    }
    scene(
        "diamond",
        pos.into_iter().map(particle).collect(),
        springs,
        EnvironmentDef::default(),
        SimulationDef::default(),
    )
}

/// The C yardstick's lattice, exactly as `shared/bench/ref_rk4.c` builds it: positions
/// (0.1 i + 0.02 y, 0.1 j + 1, 0.1 k), springs in the same order, 1 kg particles, ks 500, kd 0.5,
/// drag 0.04, g = −9.81, RK4 at 1 ms; in a box that holds it with a metre to spare. Its size grows
/// with N (0.1 (N − 1) m, N³ kg): the benchmark's scene, not a physical body.
fn lattice(n: usize) -> Scene {
    let mut springs = Vec::with_capacity(count(|sink| lattice_springs(n, sink)));
    lattice_springs(n, &mut |s| springs.push(s));
    Scene { springs, ..lattice_without_springs(n) }
}

/// [`lattice`]'s springs, one at a time into `sink`, in its order.
fn lattice_springs(n: usize, sink: &mut dyn FnMut(SpringDef)) {
    cube_springs(n, 0.1, 500.0, 0.5, sink);
}

/// How many springs `springs` emits.
fn count(springs: impl FnOnce(&mut dyn FnMut(SpringDef))) -> usize {
    let mut count = 0;
    springs(&mut |_| count += 1);
    count
}

/// The preset `name` as a world ready to step, or `None` when it is not a preset. A preset that
/// can make its springs one at a time (`lattice-N`) hands each straight to the model, which keeps
/// it in its compact form: the scene's 40-byte copy of every spring is never made (lattice-64:
/// 162 MB, more than the whole world). Every other preset is built through its scene, so either
/// way the world is the one [`Scene::world`] builds from [`preset`], to the bit.
pub fn world(name: &str) -> Option<Result<World, SceneError>> {
    let origin = format!("preset {name}");
    let lattice = name.strip_prefix("lattice-").and_then(|n| n.parse::<usize>().ok());
    let Some(n) = lattice.filter(|n| FAMILIES.iter().any(|f| f.prefix == "lattice" && f.sizes.contains(n)))
    else {
        return preset(name).map(|scene| scene.world(&origin));
    };
    let err = |path: String, problem: String| SceneError { origin: origin.clone(), path, problem };
    Some((|| {
        let (mut model, state, method, settings) = lattice_without_springs(n).build(&origin)?;
        model.reserve(0, count(|sink| lattice_springs(n, sink)));
        let mut result = Ok(());
        lattice_springs(n, &mut |s| {
            let spring = Spring {
                a: s.a,
                b: s.b,
                rest_length: s.rest_length.expect("the lattice gives every rest length"),
                stiffness: s.stiffness,
                damping: s.damping,
            };
            if result.is_ok() {
                result = model.add_spring(spring).map(drop).map_err(|e| err(e.path, e.problem));
            }
        });
        result?;
        World::new(model, state, method, settings)
            .map_err(|e| err(format!("simulation.{}", e.field), e.problem))
    })())
}

/// [`lattice`] without its springs: particles, faces, environment and settings.
fn lattice_without_springs(n: usize) -> Scene {
    let particles = cube_particles(n, 0.1, [0.0, 1.0, 0.0], 1.0);
    let springs = Vec::new();
    let reach = 1.0 + 0.1 * n as f64 * 1.02 + 1.0; // top of the lattice plus a metre
    let environment = falling(0.04, 0.5, 0.0, [2.0 * reach.ceil(); 3]);
    let simulation = SimulationDef {
        integrator: Method::Rk4,
        max_step: 1e-3,
        time_scale: 1.0,
        ..SimulationDef::default()
    };
    let mut lattice = scene(&format!("lattice-{n}"), particles, springs, environment, simulation);
    lattice.faces = cube_faces(n);
    lattice
}

/// The jello cube at every N: side [`JELLO_SIDE`], mass [`JELLO_MASS`], dropped from
/// [`JELLO_DROP`] above the floor of a 4 m box, sheared by 2 % so it wobbles. A 3D lattice's
/// Young's modulus is about ks / spacing (a spring per spacing² of cross-section, stretched by
/// strain × spacing), so ks and kd scale with the spacing: [`JELLO_KS`] and [`JELLO_KD`] per
/// metre of spacing.
fn jello(n: usize) -> Scene {
    let spacing = JELLO_SIDE / (n - 1) as f64;
    let mass = JELLO_MASS / (n * n * n) as f64;
    let floor = -0.5 * JELLO_BOX;
    let origin = [-0.5 * JELLO_SIDE, floor + JELLO_DROP, -0.5 * JELLO_SIDE];
    let particles = cube_particles(n, spacing, origin, mass);
    let mut springs = Vec::new();
    cube_springs(n, spacing, JELLO_KS * spacing, JELLO_KD * spacing, &mut |s| springs.push(s));
    let environment = falling(DRAG_RATE_JELLO * mass, 0.5, 0.0, [JELLO_BOX; 3]);
    let mut jello = sized(format!("jello-{n}"), particles, springs, environment);
    jello.faces = cube_faces(n);
    jello
}

/// The outer faces of [`cube`]'s lattice.
fn cube_faces(n: usize) -> Vec<[u32; 3]> {
    lattice_faces([n; 3], |[i, j, k]| (i * n + j) * n + k)
}

/// Jello cube side, m.
const JELLO_SIDE: f64 = 1.0;
/// Jello cube mass, kg (a cubic metre of water).
const JELLO_MASS: f64 = 1000.0;
/// Jello spring stiffness per metre of lattice spacing, N/m² (ks 2000 at 0.1 m): with the shear
/// and bend springs the lattice's Young's modulus is ≈ 8 × this, 170 kPa, which holds the cube
/// to a few per cent of squash under its weight and keeps the landing's compression wave
/// (impact speed over the wave speed √(E/ρ) ≈ 13 m/s) from inverting the bottom cells.
const JELLO_KS: f64 = 20_000.0;
/// Jello spring damping per metre of lattice spacing, N·s/m² (kd 0.5 at 0.1 m).
const JELLO_KD: f64 = 5.0;
/// Jello drag per kilogram of particle, s⁻¹ (drag 0.04 N·s/m on a 1 kg particle).
const DRAG_RATE_JELLO: f64 = 0.04;
/// Height of the jello's lowest face above the floor at the start, m.
const JELLO_DROP: f64 = 0.5;
/// Side of the jello's box, m.
const JELLO_BOX: f64 = 4.0;

/// An n×n×n lattice of `mass` particles `spacing` apart from `origin`, sheared by x += 0.02 y.
fn cube_particles(n: usize, spacing: f64, origin: [f64; 3], mass: f64) -> Vec<ParticleDef> {
    let mut particles = Vec::with_capacity(n * n * n);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let y = j as f64 * spacing + origin[1];
                let position = [i as f64 * spacing + 0.02 * y + origin[0], y, k as f64 * spacing + origin[2]];
                particles.push(ParticleDef { mass, ..particle(position) });
            }
        }
    }
    particles
}

/// The springs of [`cube_particles`]'s lattice into `sink`, in `ref_rk4.c`'s order: every pair in
/// a 3×3×3 neighbourhood (structural and shear), then axis neighbours two apart (bend), rest
/// lengths of the unsheared lattice.
fn cube_springs(n: usize, spacing: f64, ks: f64, kd: f64, sink: &mut dyn FnMut(SpringDef)) {
    let id = |i: usize, j: usize, k: usize| (i * n + j) * n + k;
    let mut add =
        |a: usize, b: usize, rest: f64| sink(SpringDef { rest_length: Some(rest), ..spring(a, b, ks, kd) });
    let inside = |c: i64| (0..n as i64).contains(&c);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                for di in -1i64..=1 {
                    for dj in -1i64..=1 {
                        for dk in -1i64..=1 {
                            let (ii, jj, kk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                            if !(inside(ii) && inside(jj) && inside(kk)) {
                                continue;
                            }
                            let (a, b) = (id(i, j, k), id(ii as usize, jj as usize, kk as usize));
                            if b > a {
                                add(a, b, spacing * ((di * di + dj * dj + dk * dk) as f64).sqrt());
                            }
                        }
                    }
                }
            }
        }
    }
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let a = id(i, j, k);
                if i + 2 < n {
                    add(a, id(i + 2, j, k), 2.0 * spacing);
                }
                if j + 2 < n {
                    add(a, id(i, j + 2, k), 2.0 * spacing);
                }
                if k + 2 < n {
                    add(a, id(i, j, k + 2), 2.0 * spacing);
                }
            }
        }
    }
}

/// Cloth side, m.
const CLOTH_SIDE: f64 = 2.0;
/// Cloth mass, kg.
const CLOTH_MASS: f64 = 1.0;
/// Cloth spring stiffness, N/m. In a sheet a spring per spacing of width, stretched by strain ×
/// spacing, gives a membrane stiffness of about ks whatever the spacing: ks stays. Soft enough
/// that the cloth sags a tenth of its side between its clips.
const CLOTH_KS: f64 = 10.0;
/// Cloth spring damping, N·s/m (kept whatever the spacing, for the same reason).
const CLOTH_KD: f64 = 0.01;
/// Cloth drag per kilogram of particle, s⁻¹.
const DRAG_RATE_CLOTH: f64 = 1.0;
/// Each top corner is held along this fraction of the top edge (at least the corner itself): a
/// clip of fixed width, not a point, so the strain beside it stays bounded as N grows (a
/// membrane's strain next to a point load grows as 1 / spacing).
const CLOTH_CLIP: usize = 8; // 1/8 of the side: 25 cm

/// A [`CLOTH_SIDE`] square cloth of [`CLOTH_MASS`] hanging in the xy plane from clips at its two
/// top corners, with structural, shear and bend springs.
fn cloth(n: usize) -> Scene {
    let spacing = CLOTH_SIDE / (n - 1) as f64;
    let mass = CLOTH_MASS / (n * n) as f64;
    // i along x, j down from the top edge; clipped: i · spacing ≤ side / CLOTH_CLIP from either
    // corner, in integers (clip · i ≤ n − 1).
    let id = |i: usize, j: usize| j * n + i;
    let clipped = |i: usize| CLOTH_CLIP * i.min(n - 1 - i) < n;
    let mut particles = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let position = [-0.5 * CLOTH_SIDE + i as f64 * spacing, 1.5 - j as f64 * spacing, 0.0];
            particles.push(ParticleDef { position, velocity: [0.0; 3], mass, pinned: j == 0 && clipped(i) });
        }
    }
    let mut springs = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = id(i, j);
            let mut link = |ii: usize, jj: usize| springs.push(spring(a, id(ii, jj), CLOTH_KS, CLOTH_KD));
            if i + 1 < n {
                link(i + 1, j); // structural
            }
            if j + 1 < n {
                link(i, j + 1);
            }
            if i + 1 < n && j + 1 < n {
                link(i + 1, j + 1); // shear
            }
            if i >= 1 && j + 1 < n {
                link(i - 1, j + 1);
            }
            if i + 2 < n {
                link(i + 2, j); // bend
            }
            if j + 2 < n {
                link(i, j + 2);
            }
        }
    }
    let environment = falling(DRAG_RATE_CLOTH * mass, 0.3, 0.2, [5.0; 3]);
    let mut cloth = sized(format!("cloth-{n}"), particles, springs, environment);
    cloth.faces = lattice_faces([n, n, 1], |[i, j, _]| id(i, j));
    cloth
}

/// Rope length, m.
const ROPE_LENGTH: f64 = 2.0;
/// Rope mass, kg.
const ROPE_MASS: f64 = 1.0;
/// Rope axial stiffness EA, N: a chain of springs in series has stiffness ks / (N − 1), so
/// ks = EA / spacing keeps the rope's stretch under a load whatever N (ks 1000 at 0.1 m). It
/// hangs 5 % longer than its rest length (M g L / 2 EA).
const ROPE_EA: f64 = 100.0;
/// Rope axial damping, N·s (kd = this / spacing: kd 0.2 at 0.1 m).
const ROPE_DAMPING: f64 = 0.02;
/// Rope drag per kilogram of particle, s⁻¹.
const DRAG_RATE_ROPE: f64 = 0.2;

/// A horizontal rope of [`ROPE_LENGTH`] and [`ROPE_MASS`], pinned at its first particle.
fn rope(n: usize) -> Scene {
    let spacing = ROPE_LENGTH / (n - 1) as f64;
    let mass = ROPE_MASS / n as f64;
    let particles: Vec<ParticleDef> = (0..n)
        .map(|i| ParticleDef {
            position: [i as f64 * spacing - 1.0, 2.0, 0.0],
            velocity: [0.0; 3],
            mass,
            pinned: i == 0,
        })
        .collect();
    let springs: Vec<SpringDef> =
        (1..n).map(|i| spring(i - 1, i, ROPE_EA / spacing, ROPE_DAMPING / spacing)).collect();
    let environment = falling(DRAG_RATE_ROPE * mass, 0.5, 0.0, [2.0 * (ROPE_LENGTH + 2.0); 3]);
    sized(format!("rope-{n}"), particles, springs, environment)
}

/// Earth's gravity (−9.81 m/s² along y), `drag` and a box of `size` with its walls' restitution
/// and friction.
fn falling(drag: f64, restitution: f64, friction: f64, size: [f64; 3]) -> EnvironmentDef {
    EnvironmentDef { gravity: [0.0, -9.81, 0.0], drag, restitution, friction, world_box: Some(size) }
}

/// A physical sized preset, stepped by RK4 at its own [`default_step`], in real time.
fn sized(
    name: String,
    particles: Vec<ParticleDef>,
    springs: Vec<SpringDef>,
    environment: EnvironmentDef,
) -> Scene {
    let rate = fastest_rate(&particles, &springs, environment.drag);
    let simulation = SimulationDef {
        integrator: Method::Rk4,
        max_step: default_step(RK4_HALF_DISC, rate),
        time_scale: 1.0,
        ..SimulationDef::default()
    };
    scene(&name, particles, springs, environment, simulation)
}

/// RK4's stability region holds the half disc |h·λ| ≤ 2.6 of the left half-plane: its boundary
/// comes nearest the origin at |h·λ| ≈ 2.616 on the ray arg λ ≈ 122° (2.785 on the negative real
/// axis, 2√2 on the imaginary one). `tests/presets.rs` checks it on damped oscillators.
pub const RK4_HALF_DISC: f64 = 2.6;

/// The fraction of a method's stability limit a default step may use: the bound of
/// [`fastest_rate`] holds for the linearised springs; the margin covers the rest (stretched
/// springs far from linear, contacts).
pub const STEP_SAFETY: f64 = 0.5;

/// The largest default step, s: the column's step. A bound for accuracy (a fall, a swing, a bounce
/// are slow modes a coarse lattice would take in a few steps), not for stability.
pub const MAX_DEFAULT_STEP: f64 = 0.01;

/// An upper bound on |λ| over the eigenvalues of a scene's linearised dynamics, s⁻¹.
///
/// About a state whose springs are at or beyond rest length, `M ẍ = −K x − D ẋ` with
/// `K = Σ ks (eₐ − e_b)(eₐ − e_b)ᵀ ⊗ n nᵀ` (plus the transverse term ks (1 − L₀/L)(I − n nᵀ),
/// between 0 and ks) and `D` the same with kd, plus drag · I. An eigenvalue λ of the first-order
/// system solves λ² + d λ + κ = 0 with κ = x*Kx / x*Mx and d = x*Dx / x*Mx for its mode x, so
/// Re λ ≤ 0 and |λ| ≤ max(√κ, d). Since xᵀKx ≤ Σ ks |xₐ − x_b|² ≤ Σ 2 ks (|xₐ|² + |x_b|²)
/// (pinned particles' x = 0), κ ≤ maxᵢ 2 Σ ks / mᵢ over the springs at free particle i — the
/// Gershgorin bound ω² ≤ 2 Σk / m — and d ≤ maxᵢ (2 Σ kd + drag) / mᵢ.
pub fn fastest_rate(particles: &[ParticleDef], springs: &[SpringDef], drag: f64) -> f64 {
    let mut ks = vec![0.0; particles.len()];
    let mut kd = vec![0.0; particles.len()];
    for s in springs {
        for end in [s.a as usize, s.b as usize] {
            ks[end] += s.stiffness;
            kd[end] += s.damping;
        }
    }
    particles
        .iter()
        .zip(ks.iter().zip(&kd))
        .filter(|(p, _)| !p.pinned)
        .map(|(p, (&ks, &kd))| (2.0 * ks / p.mass).sqrt().max((2.0 * kd + drag) / p.mass))
        .fold(0.0, f64::max)
}

/// A method's default step on a scene whose fastest rate is `rate` (s⁻¹, [`fastest_rate`]), for a
/// method stable for |h·λ| ≤ `limit` in the left half-plane: [`STEP_SAFETY`] · limit / rate,
/// rounded down to a 1-2-5 number (…, 1, 2, 5, 10 ms) and at most [`MAX_DEFAULT_STEP`].
pub fn default_step(limit: f64, rate: f64) -> f64 {
    let bound = (STEP_SAFETY * limit / rate).min(MAX_DEFAULT_STEP);
    // m · 10^e as one correctly rounded division, so the step is the decimal literal (2e-3 is
    // 0.002) on every platform.
    let mut decade: f64 = 1.0; // 10^−e
    while decade.is_finite() {
        for m in [5.0, 2.0, 1.0] {
            let h = m / decade;
            if h <= bound {
                return h;
            }
        }
        decade *= 10.0;
    }
    bound
}

fn pendulum() -> Scene {
    let particles =
        vec![ParticleDef { pinned: true, ..particle([0.0, 2.0, 0.0]) }, particle([1.0, 2.0, 0.0])];
    let springs = vec![spring(0, 1, 50.0, 0.0)];
    let environment = EnvironmentDef {
        gravity: [0.0, -9.81, 0.0],
        drag: 0.0,
        restitution: 0.8,
        friction: 0.0,
        world_box: Some([6.0; 3]),
    };
    let simulation = SimulationDef {
        integrator: Method::Rk4,
        max_step: 1e-3,
        time_scale: 1.0,
        ..SimulationDef::default()
    };
    scene("pendulum", particles, springs, environment, simulation)
}

fn drag() -> Scene {
    let particles = vec![ParticleDef { velocity: [1.0, 0.0, 0.0], ..particle([0.0; 3]) }];
    let environment =
        EnvironmentDef { gravity: [0.0; 3], drag: 1.0, restitution: 0.8, friction: 0.0, world_box: None };
    let simulation = SimulationDef {
        integrator: Method::Euler,
        max_step: 0.01,
        time_scale: 1.0,
        ..SimulationDef::default()
    };
    scene("drag", particles, vec![], environment, simulation)
}

/// [`world`] builds a lattice straight into its model without the scene's copy of its springs:
/// the same model, state and settings as the scene's world, so the same bits step by step.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lattice_built_straight_into_its_world_is_the_scene_s_world() {
        for name in ["lattice-4", "lattice-12"] {
            let mut direct = world(name).unwrap().unwrap();
            let mut scene = preset(name).unwrap().world(name).unwrap();
            assert!(direct.model() == scene.model(), "{name}: models differ");
            assert_eq!(direct.settings(), scene.settings(), "{name}");
            for _ in 0..20 {
                direct.step_once().unwrap();
                scene.step_once().unwrap();
            }
            assert_eq!(direct.state().hash_bits(), scene.state().hash_bits(), "{name}: other bits");
        }
        assert!(world("lattice-65").is_none() && world("nothing").is_none());
        assert!(world("box-good").unwrap().is_ok(), "other presets go through their scene");
    }
}
