//! # softstep-wasm
//!
//! The engine bound to JavaScript with wasm-bindgen, for the browser sandbox (`web/`). One class,
//! [`Sim`], wraps a [`softstep::World`] and mirrors the engine's names in camelCase
//! (`World::set_method` → `sim.setMethod`, `World::step_once` → `sim.stepOnce`,
//! `Model::set_all_springs` → `sim.setAllSprings`, `State::hash_bits` → `sim.stateHash`).
//!
//! The page never steps the engine itself: `advance` (one frame, paced by the engine's settings:
//! clock, fixed step or steps per frame), `stepOnce` (the Step button), `runSteps` and `run` (the
//! tests and the benchmark) are the engine's own drivers.
//!
//! One module per job, each adding its own `#[wasm_bindgen] impl Sim` block:
//!
//! | module | what |
//! |---|---|
//! | [`sim`] | the `Sim` type; construction (preset, scene JSON, OBJ), reset, save; stepping; the step settings |
//! | [`edit`] | the constants (gravity, drag, walls, springs), new springs, masses and pins, deleting springs and particles |
//! | [`history`] | undo and redo of the editing tools, bounded snapshots |
//! | [`selection`] | the selection, the mouse spring and the user force |
//! | [`render`] | what the renderer reads in place: positions, spring segment and strain buffers, each particle's strain, the surface's faces, the topology version |
//! | [`watch`] | what the page shows: energies, counters, why the world stopped (explosion or failure), the state hash |
//! | [`catalog`] | the methods (with the engine's table of facts) and the presets, as lists and JSON |
//! | [`diagnose`] | the column's "halve the step" test on the present state (the engine's diagnosis) |
//! | [`timeline`] | the run's recent moments, one a frame, bounded: scrub back, resume with the same bits |
//!
//! Rendering reads memory in place: `positionsPtr()` / `positionsLen()` give the engine's own
//! position array (`f64`, `[x₀ y₀ z₀ x₁ …]`) to view as a `Float64Array` of `memory.buffer`, and
//! `updateSpringBuffers()` fills two `f32` arrays (segment end points and strain) that the page
//! views the same way. A view must be made again after anything that can allocate (adding a
//! particle or a spring, or memory growth): `topologyVersion()` changes when the sizes do.
//!
//! Errors are thrown as strings: the engine's own messages (a [`softstep::SceneError`] names the
//! file and field; a refused setting names the setting). Everything here is plain Rust as well,
//! so native tests and the determinism check call the same code.

pub mod catalog;
pub mod diagnose;
pub mod edit;
pub mod history;
pub mod render;
pub mod selection;
pub mod sim;
pub mod timeline;
pub mod watch;

pub use catalog::{methods, methods_json, preset_menu, presets_json, MENU_EXTRA};
pub use selection::DEFAULT_MOUSE_STIFFNESS;
pub use sim::{FrameReport, Sim};
