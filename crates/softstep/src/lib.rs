//! # softstep
//!
//! A soft-body (mass–spring) physics engine and integrator laboratory: particles, damped springs,
//! gravity, drag, walls with restitution and friction, fifteen integrators you can switch between
//! any two steps, and an energy audit that says when a run exploded and why.
//!
//! "The column" throughout softstep is the 1999 magazine column whose lesson and classic scenes
//! (`box-bad` … `diamond`, explicit Euler, midpoint and RK4, the "Kaboom" when a step is too
//! large) softstep reproduces; docs/integrators.md cites it with the other references.
//!
//! ## A world from a preset, stepped
//!
//! ```
//! use std::ops::ControlFlow;
//! use softstep::{presets, Method};
//!
//! let scene = presets::preset("gona-blow").expect("a built-in scene");
//! let mut world = scene.world("preset gona-blow").expect("a valid scene");
//! world.set_method(Method::Rk4);
//! // 20 simulated seconds in steps of 0.01 s, the world's own driver.
//! world.run(20.0, 0.01, |_| ControlFlow::Continue(())).expect("RK4 holds gona-blow at 0.01 s");
//! assert!((world.state().t - 20.0).abs() < 1e-9);
//! ```
//!
//! ## A world from code
//!
//! ```
//! use glam::DVec3;
//! use softstep::{Environment, Method, Model, Settings, Spring, State, World};
//!
//! // Two 1 kg particles on a 1 m spring (ks 50 N/m, kd 0.5 N·s/m), the first one pinned.
//! let mut model = Model::new(Environment { gravity: DVec3::new(0.0, -9.81, 0.0), ..Environment::default() })?;
//! model.add_particle(1.0, true)?;
//! model.add_particle(1.0, false)?;
//! model.add_spring(Spring { a: 0, b: 1, rest_length: 1.0, stiffness: 50.0, damping: 0.5 })?;
//! let state = State::new(&[DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0)], &[DVec3::ZERO; 2]);
//! let mut world = World::new(model, state, Method::SymplecticEuler, Settings::default())?;
//! for _ in 0..100 {
//!     world.step_once()?; // one step of the world's step, 0.01 s by default
//! }
//! assert!(world.state().x()[1].y < 0.0, "the bob swings down");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Your own ODE
//!
//! The ODE layer ([`ode`]) knows nothing of particles: any `y' = f(t, y)` steps with any method,
//! through one driver ([`ode::Solver`]) that ends with a typed error when it cannot go on.
//!
//! ```
//! use softstep::ode::{Ode, Solver, StepControl};
//! use softstep::Method;
//!
//! /// The pendulum θ'' = −sin θ as a first-order system.
//! struct Pendulum;
//! impl Ode for Pendulum {
//!     fn dim(&self) -> usize { 2 }
//!     fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
//!         dy[0] = y[1];
//!         dy[1] = -y[0].sin();
//!     }
//! }
//!
//! let control = StepControl { max_step: f64::INFINITY, ..StepControl::tolerances(1e-10, 1e-10) };
//! let mut solver = Solver::new(Method::DormandPrince.integrator(), control)?;
//! let (mut t, mut y) = (0.0, [0.1, 0.0]);
//! let times: Vec<f64> = (1..=100).map(|k| 0.1 * k as f64).collect();
//! let mut energy_drift: f64 = 0.0;
//! solver.solve_at(&mut Pendulum, &mut t, &mut y, &times, |_, _, yk| {
//!     let e = 0.5 * yk[1] * yk[1] - yk[0].cos();
//!     energy_drift = energy_drift.max((e - (-(0.1f64).cos())).abs());
//! })?;
//! assert!(energy_drift < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Modules
//!
//! - [`ode`]: the ODE layer — systems, the integrator trait and its capabilities, the step
//!   settings ([`ode::StepControl`]) and the one driver ([`ode::Solver`]);
//! - [`integrate`]: the built-in methods, one file each, and the [`Method`] enum naming them;
//! - [`model`]: masses, springs, environment — what a step reads;
//! - [`state`]: positions, velocities, time — what a step changes;
//! - [`forces`]: springs, gravity, drag, user and mouse forces; the world as an ODE; the spring
//!   loop in use ([`forces::Kernel`]); [`forces::jacobian`]: the force Jacobians as matrix-free
//!   products (implicit integrators);
//! - [`collide`]: the world box, restitution, friction, time-of-contact search;
//! - [`energy`]: the energy audit and the explosion detector;
//! - [`edit`]: what a user may change while a world runs, booked as edit work, not injection;
//! - [`world`]: [`World::step`], the stage order written once, and the world's driver
//!   ([`World::run`], [`World::advance`]);
//! - [`lab`]: the integrator laboratory — test problems, convergence, stability, work–precision;
//! - [`scene`]: the JSON scene format with field-path validation; [`presets`]: the built-in scenes;
//! - [`obj`]: Wavefront OBJ → [`Scene`] (vertices → particles, face edges or nearest neighbours →
//!   springs), the importer of the CLI and the sandbox.
//!
//! ## Features and platforms
//!
//! - `parallel` (off by default): splits the spring pass over threads with rayon
//!   ([`World::set_threads`]); it costs the rayon dependency and is off for wasm.
//! - The minimum Rust version is 1.85 (the workspace's `rust-version`).
//! - The same scene, method and steps give the same bits on every platform, native and wasm:
//!   IEEE 754 operations only, no fused multiply–adds, and every power in a step-size decision
//!   from a portable implementation ([`ode::control::pow`]).

pub mod budget;
pub mod collide;
pub mod edit;
pub mod energy;
pub mod forces;
pub mod integrate;
pub mod lab;
pub mod model;
pub mod obj;
pub mod ode;
pub mod presets;
pub mod report;
pub mod scene;
pub mod state;
pub mod surface;
pub mod world;

pub use energy::{AuditSettings, EnergyAudit, EnergyTerms, Explosion, ExplosionReason};
pub use forces::{ExternalForces, MouseSpring};
pub use integrate::Method;
pub use model::{Environment, Model, ModelError, Spring, Springs, SpringsIter};
pub use scene::{Scene, SceneError};
pub use state::State;
pub use world::{Settings, World};
