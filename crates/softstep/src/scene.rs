//! The scene format `softstep-scene/1`: one JSON definition for tests, benches, CLI and browser.
//!
//! ```json
//! {
//!   "format": "softstep-scene/1",
//!   "name": "box-good",
//!   "description": "optional text",
//!   "particles": [ {"position": [0, 0, 0], "velocity": [0, 0, 0], "mass": 1.0, "pinned": false} ],
//!   "springs":   [ {"a": 0, "b": 1, "stiffness": 5.0, "damping": 0.1, "rest_length": 2.0} ],
//!   "environment": {"gravity": [0, -0.2, 0], "drag": 0.04, "restitution": 0.8, "friction": 0.0,
//!                   "box": [15, 15, 15]},
//!   "simulation": {"integrator": "euler", "max_step": 0.01},
//!   "faces": [[0, 1, 3], [0, 3, 2]]
//! }
//! ```
//!
//! Defaults: `velocity` 0, `mass` 1, `pinned` false, `rest_length` the initial distance of the
//! spring's particles, `faces` (the drawn surface, [`crate::surface`]) none; every `environment` and `simulation` field defaults to the classic demo's
//! value ([`Environment::default`], [`Settings::default`]); `"box": null` means no walls. Unknown
//! fields are errors. Every problem is reported with the file and the field path
//! (`springs[12].b`). Numbers are written back in shortest round-trip form, so a round trip keeps
//! every value bit for bit.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::energy::AuditSettings;
use crate::integrate::Method;
use crate::model::{Environment, Model, Spring};
use crate::ode::control::DEFAULT_JACOBI_RELAXATION;
use crate::ode::{ConstraintSolver, StepControl};
use crate::state::State;
use crate::world::{Settings, World};

/// The format tag every scene file carries.
pub const FORMAT: &str = "softstep-scene/1";

/// A scene as it is in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Must be `"softstep-scene/1"`.
    pub format: String,
    /// Short name, e.g. `box-good`.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The particles.
    pub particles: Vec<ParticleDef>,
    /// The springs.
    #[serde(default)]
    pub springs: Vec<SpringDef>,
    /// Gravity, drag, walls.
    #[serde(default)]
    pub environment: EnvironmentDef,
    /// Integrator and stepping.
    #[serde(default)]
    pub simulation: SimulationDef,
    /// The drawn surface: triangles of particle indices, counter-clockwise seen from outside, for
    /// renderers only ([`crate::surface`]). Default none (then the springs' triangles, if they
    /// form a surface).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faces: Vec<[u32; 3]>,
}

/// One particle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleDef {
    /// Position, m.
    pub position: [f64; 3],
    /// Velocity, m/s. Default 0. Must be 0 for a pinned particle.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Mass, kg. Default 1.
    #[serde(default = "one")]
    pub mass: f64,
    /// Infinite mass: never moves. Default false.
    #[serde(default)]
    pub pinned: bool,
}

/// One spring (see [`Spring`] for the force law).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDef {
    /// First particle's index.
    pub a: u32,
    /// Second particle's index.
    pub b: u32,
    /// Stiffness ks, N/m.
    pub stiffness: f64,
    /// Damping kd, N·s/m.
    pub damping: f64,
    /// Rest length, m. Default: the initial distance between `a` and `b`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_length: Option<f64>,
}

/// The environment as written in a file (see [`Environment`] for units and defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDef {
    /// Gravitational acceleration, m/s². Default (0, −0.2, 0).
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Viscous drag, N·s/m. Default 0.04.
    #[serde(default = "default_drag")]
    pub drag: f64,
    /// Restitution in [0, 1]. Default 0.8.
    #[serde(default = "default_restitution")]
    pub restitution: f64,
    /// Coulomb friction at the walls, ≥ 0. Default 0.
    #[serde(default)]
    pub friction: f64,
    /// World box size (centred at the origin), m, or null for no walls. Default (15, 15, 15).
    #[serde(rename = "box", default = "default_box")]
    pub world_box: Option<[f64; 3]>,
}

/// Stepping as written in a file (see [`Settings`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationDef {
    /// Integrator name. Default `euler`.
    #[serde(default = "default_method")]
    pub integrator: Method,
    /// Largest step, s. Default 0.01.
    #[serde(default = "default_max_step")]
    pub max_step: f64,
    /// Simulated seconds per wall-clock second (interactive use). Default 10.
    #[serde(default = "default_time_scale")]
    pub time_scale: f64,
    /// Whole steps of `max_step` only (interactive use). Default false.
    #[serde(default)]
    pub fixed_step: bool,
    /// Explosion detector: largest energy injection as a fraction of the energy scale. Default 0.5.
    #[serde(default = "default_energy_tolerance")]
    pub energy_tolerance: f64,
    /// Explosion detector: largest spring length over rest length. Default 10.
    #[serde(default = "default_max_stretch")]
    pub max_stretch: f64,
    /// Simulated time of the particles' state, s (`--save-final` writes it, so a continued run
    /// goes on from there). Default 0 (not written when 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub time: f64,
    /// How `xpbd` sweeps its constraints: `"gauss-seidel"`, `"jacobi"` or
    /// `"coloured-gauss-seidel"` ([`crate::ode::ConstraintSolver`]). Default `"gauss-seidel"`
    /// (not written when it is the default).
    #[serde(default, skip_serializing_if = "is_gauss_seidel")]
    pub constraint_solver: ConstraintSolver,
    /// Over-relaxation ω of the Jacobi sweep, 0 < ω < 2 ([`StepControl::jacobi_relaxation`]).
    /// Default 1.5 (not written when it is the default).
    #[serde(default = "default_jacobi_relaxation", skip_serializing_if = "is_default_jacobi_relaxation")]
    pub jacobi_relaxation: f64,
}

fn is_gauss_seidel(s: &ConstraintSolver) -> bool {
    *s == ConstraintSolver::GaussSeidel
}

fn default_jacobi_relaxation() -> f64 {
    DEFAULT_JACOBI_RELAXATION
}

fn is_default_jacobi_relaxation(w: &f64) -> bool {
    w.to_bits() == DEFAULT_JACOBI_RELAXATION.to_bits()
}

fn is_zero(t: &f64) -> bool {
    *t == 0.0
}

fn one() -> f64 {
    1.0
}
fn default_gravity() -> [f64; 3] {
    Environment::default().gravity.to_array()
}
fn default_drag() -> f64 {
    Environment::default().drag
}
fn default_restitution() -> f64 {
    Environment::default().restitution
}
fn default_box() -> Option<[f64; 3]> {
    Environment::default().world_box.map(|b| b.to_array())
}
fn default_method() -> Method {
    Method::Euler
}
fn default_max_step() -> f64 {
    Settings::default().max_step()
}
fn default_time_scale() -> f64 {
    Settings::default().time_scale
}
fn default_energy_tolerance() -> f64 {
    AuditSettings::default().energy_tolerance
}
fn default_max_stretch() -> f64 {
    AuditSettings::default().max_stretch
}

impl Default for EnvironmentDef {
    fn default() -> Self {
        EnvironmentDef::from(&Environment::default())
    }
}

impl Default for SimulationDef {
    fn default() -> Self {
        SimulationDef::new(Method::Euler, &Settings::default())
    }
}

impl EnvironmentDef {
    /// The engine's environment (unchecked: [`Environment::validate`] checks it).
    pub fn to_engine(&self) -> Environment {
        Environment {
            gravity: DVec3::from_array(self.gravity),
            drag: self.drag,
            restitution: self.restitution,
            friction: self.friction,
            world_box: self.world_box.map(DVec3::from_array),
        }
    }
}

impl From<&Environment> for EnvironmentDef {
    fn from(env: &Environment) -> Self {
        EnvironmentDef {
            gravity: env.gravity.to_array(),
            drag: env.drag,
            restitution: env.restitution,
            friction: env.friction,
            world_box: env.world_box.map(|b| b.to_array()),
        }
    }
}

impl SimulationDef {
    /// The file form of a method and settings.
    pub fn new(integrator: Method, s: &Settings) -> Self {
        SimulationDef {
            integrator,
            max_step: s.max_step(),
            time_scale: s.time_scale,
            fixed_step: s.fixed_step,
            energy_tolerance: s.audit.energy_tolerance,
            max_stretch: s.audit.max_stretch,
            time: 0.0,
            constraint_solver: s.step.constraint_solver,
            jacobi_relaxation: s.step.jacobi_relaxation,
        }
    }

    /// The engine's settings.
    pub fn settings(&self) -> Settings {
        Settings {
            step: StepControl {
                max_step: self.max_step,
                constraint_solver: self.constraint_solver,
                jacobi_relaxation: self.jacobi_relaxation,
                ..StepControl::default()
            },
            time_scale: self.time_scale,
            fixed_step: self.fixed_step,
            steps_per_frame: None,
            audit: AuditSettings { energy_tolerance: self.energy_tolerance, max_stretch: self.max_stretch },
        }
    }
}

/// A problem with a scene: which file, which field, what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}: {}{problem}", if path.is_empty() { String::new() } else { format!("{path}: ") })]
pub struct SceneError {
    /// The file (or `preset NAME`) the scene came from.
    pub origin: String,
    /// Field path, e.g. `springs[12].b`; empty for problems with the whole file.
    pub path: String,
    /// What is wrong.
    pub problem: String,
}

impl SceneError {
    fn new(origin: &str, path: impl Into<String>, problem: impl Into<String>) -> Self {
        SceneError { origin: origin.to_string(), path: path.into(), problem: problem.into() }
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let origin = path.display().to_string();
        if path.is_dir() {
            return Err(SceneError::new(&origin, "", "is a directory, not a scene file"));
        }
        let bytes = crate::budget::read_input(path).map_err(|p| SceneError::new(&origin, "", p))?;
        if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
            return Err(SceneError::new(
                &origin,
                "",
                "starts with a UTF-16 byte-order mark: a scene file is UTF-8 (save it as UTF-8)",
            ));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            SceneError::new(
                &origin,
                "",
                format!("is not UTF-8 text (byte {} is invalid)", e.utf8_error().valid_up_to()),
            )
        })?;
        Scene::from_json(&text, &origin)
    }

    /// Parses and validates scene JSON; `origin` names it in errors. A UTF-8 byte-order mark
    /// at the start is accepted (some editors write one).
    pub fn from_json(text: &str, origin: &str) -> Result<Scene, SceneError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        if text.trim().is_empty() {
            return Err(SceneError::new(origin, "", "is empty: expected a softstep-scene/1 JSON object"));
        }
        if !text.trim_start().starts_with('{') {
            return Err(SceneError::new(origin, "", "is not a JSON object: a scene starts with `{`"));
        }
        let mut de = serde_json::Deserializer::from_str(text);
        let scene: Scene = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let where_ = format!("line {} column {}", inner.line(), inner.column());
            let path = if path == "." || path == "?" { String::new() } else { path };
            SceneError::new(origin, path, format!("{} ({where_})", strip_position(&inner.to_string())))
        })?;
        de.end()
            .map_err(|e| SceneError::new(origin, "", format!("trailing characters after the scene: {e}")))?;
        scene.validate(origin)?;
        Ok(scene)
    }

    /// Checks every value; the error names the field. The model's own checks (masses, springs)
    /// and the settings' are the engine's, with the engine's messages.
    pub fn validate(&self, origin: &str) -> Result<(), SceneError> {
        self.build(origin).map(drop)
    }

    /// The checks of what only a file has (format, positions, the box, pinned velocities).
    fn check_fields(&self, origin: &str) -> Result<(), SceneError> {
        let err = |path: String, problem: String| Err(SceneError::new(origin, path, problem));
        if self.format != FORMAT {
            return err("format".into(), format!("expected \"{FORMAT}\", got \"{}\"", self.format));
        }
        if self.particles.is_empty() {
            return err("particles".into(), "a scene needs at least one particle".into());
        }
        crate::budget::check_scene(self.particles.len() as f64, self.springs.len() as f64)
            .map_err(|e| SceneError::new(origin, e.unit, format!("{} in the scene: {e}", e.needed)))?;
        let env = &self.environment;
        // The engine's own checks of the constants and settings, its messages under the file's
        // field names.
        self.environment
            .to_engine()
            .validate()
            .map_err(|e| SceneError::new(origin, format!("environment.{}", e.path), e.problem))?;
        self.simulation
            .settings()
            .validate()
            .map_err(|e| SceneError::new(origin, format!("simulation.{}", e.field), e.problem))?;
        if !self.simulation.time.is_finite() {
            return err("simulation.time".into(), format!("must be finite, got {}", self.simulation.time));
        }
        for (f, face) in self.faces.iter().enumerate() {
            for (k, &i) in face.iter().enumerate() {
                if i as usize >= self.particles.len() {
                    let n = self.particles.len();
                    return err(
                        format!("faces[{f}][{k}]"),
                        format!("particle {i} does not exist (there are {n})"),
                    );
                }
            }
            if face[0] == face[1] || face[1] == face[2] || face[0] == face[2] {
                return err(
                    format!("faces[{f}]"),
                    format!("a face needs three different particles, got {face:?}"),
                );
            }
        }
        for (i, p) in self.particles.iter().enumerate() {
            finite_vec(origin, format_args!("particles[{i}].position"), p.position)?;
            finite_vec(origin, format_args!("particles[{i}].velocity"), p.velocity)?;
            if p.pinned && p.velocity != [0.0; 3] {
                return err(
                    format!("particles[{i}].velocity"),
                    "a pinned particle cannot move: its velocity must be [0, 0, 0]".into(),
                );
            }
            if let Some(b) = env.world_box {
                let outside = (0..3).find(|&k| p.position[k].abs() > 0.5 * b[k]);
                if let Some(k) = outside {
                    return err(
                        format!("particles[{i}].position[{k}]"),
                        format!("{} is outside the world box (half-size {})", p.position[k], 0.5 * b[k]),
                    );
                }
            }
        }
        Ok(())
    }

    /// The engine's model, state, method and settings, every value checked on the way.
    pub fn build(&self, origin: &str) -> Result<(Model, State, Method, Settings), SceneError> {
        self.check_fields(origin)?;
        let to_err = |e: crate::ModelError| SceneError::new(origin, e.path, e.problem);
        let mut model = Model::new(self.environment.to_engine())
            .map_err(|e| SceneError::new(origin, format!("environment.{}", e.path), e.problem))?;
        model.reserve(self.particles.len(), self.springs.len());
        for p in &self.particles {
            model.add_particle(p.mass, p.pinned).map_err(to_err)?;
        }
        let x: Vec<DVec3> = self.particles.iter().map(|p| DVec3::from_array(p.position)).collect();
        let v: Vec<DVec3> = self.particles.iter().map(|p| DVec3::from_array(p.velocity)).collect();
        for (i, sp) in self.springs.iter().enumerate() {
            // The default rest length is the ends' distance; ends out of range are the model's
            // error to report (add_spring), so no distance is needed for them.
            let ends = x.get(sp.a as usize).zip(x.get(sp.b as usize));
            let rest_length = sp.rest_length.unwrap_or_else(|| ends.map_or(0.0, |(a, b)| a.distance(*b)));
            if sp.rest_length.is_none() && !rest_length.is_finite() {
                // A value the user never wrote: name the positions it comes from.
                return Err(SceneError::new(
                    origin,
                    format!("springs[{i}]"),
                    format!(
                        "no rest_length given, and the default, the distance between particles[{}].position and particles[{}].position, overflows ({rest_length}): give rest_length, or bring the particles closer",
                        sp.a, sp.b
                    ),
                ));
            }
            model
                .add_spring(Spring {
                    a: sp.a,
                    b: sp.b,
                    rest_length,
                    stiffness: sp.stiffness,
                    damping: sp.damping,
                })
                .map_err(to_err)?;
        }
        let mut state = State::new(&x, &v);
        state.t = self.simulation.time;
        Ok((model, state, self.simulation.integrator, self.simulation.settings()))
    }

    /// A world ready to step.
    pub fn world(&self, origin: &str) -> Result<World, SceneError> {
        let (model, state, method, settings) = self.build(origin)?;
        World::new(model, state, method, settings)
            .map_err(|e| SceneError::new(origin, format!("simulation.{}", e.field), e.problem))
    }

    /// The scene of a world's present state (every rest length written out).
    pub fn from_world(name: &str, description: Option<String>, world: &World) -> Scene {
        Scene::from_world_at(name, description, world, world.state())
    }

    /// The world's model and settings at another state of it (a checkpoint kept earlier).
    pub fn from_world_at(name: &str, description: Option<String>, world: &World, state: &State) -> Scene {
        assert_eq!(state.len(), world.model().len(), "the state must be of this world's particles");
        let model = world.model();
        let particles = (0..model.len())
            .map(|i| ParticleDef {
                position: state.x()[i].to_array(),
                velocity: state.v()[i].to_array(),
                mass: model.mass()[i],
                pinned: model.is_pinned(i),
            })
            .collect();
        let springs = model
            .springs()
            .iter()
            .map(|s| SpringDef {
                a: s.a,
                b: s.b,
                stiffness: s.stiffness,
                damping: s.damping,
                rest_length: Some(s.rest_length),
            })
            .collect();
        Scene {
            format: FORMAT.to_string(),
            name: name.to_string(),
            description,
            particles,
            springs,
            environment: EnvironmentDef::from(model.env()),
            simulation: SimulationDef {
                time: state.t,
                ..SimulationDef::new(world.method(), &world.settings())
            },
            faces: Vec::new(),
        }
    }

    /// The scene as JSON: one particle or spring per line, numbers in shortest round-trip form.
    pub fn to_json(&self) -> String {
        let mut out = String::from("{\n");
        let _ = writeln!(out, "  \"format\": {},", compact(&self.format));
        let _ = writeln!(out, "  \"name\": {},", compact(&self.name));
        if let Some(d) = &self.description {
            let _ = writeln!(out, "  \"description\": {},", compact(d));
        }
        let list = |items: Vec<String>| {
            if items.is_empty() {
                "[]".to_string()
            } else {
                format!("[\n    {}\n  ]", items.join(",\n    "))
            }
        };
        let _ = writeln!(out, "  \"particles\": {},", list(self.particles.iter().map(compact).collect()));
        let _ = writeln!(out, "  \"springs\": {},", list(self.springs.iter().map(compact).collect()));
        let _ = writeln!(out, "  \"environment\": {},", compact(&self.environment));
        if self.faces.is_empty() {
            let _ = writeln!(out, "  \"simulation\": {}", compact(&self.simulation));
        } else {
            let _ = writeln!(out, "  \"simulation\": {},", compact(&self.simulation));
            let _ = writeln!(out, "  \"faces\": {}", compact(&self.faces));
        }
        out.push_str("}\n");
        out
    }
}

/// Compact JSON of one value (scene values are validated finite, so this cannot fail).
fn compact<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).expect("finite scene values serialise")
}

/// serde_json appends " at line L column C"; we report the position once, our way.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

fn finite_vec(origin: &str, path: impl std::fmt::Display, v: [f64; 3]) -> Result<(), SceneError> {
    match v.iter().position(|c| !c.is_finite()) {
        Some(k) => {
            Err(SceneError::new(origin, format!("{path}[{k}]"), format!("must be finite, got {}", v[k])))
        }
        None => Ok(()),
    }
}
