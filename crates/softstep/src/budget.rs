//! Budgets: how much a run, an output or a scene may ask for, checked before the work starts, so
//! that nothing runs or allocates without bound by accident (`--duration 1e300`, `--dt 1e-300`,
//! a trajectory of terabytes, a connection radius that links every vertex to every other).
//!
//! Each check compares what the work *would* need, computed from its inputs in f64 (so an
//! overflowing product is `inf`, never a wrapped integer), with a budget, and says both numbers
//! when it refuses. The CLI raises the run and output budgets with `--max-steps` and
//! `--max-output`; the scene budget is fixed ([`MAX_PARTICLES`], [`MAX_SPRINGS`]).

/// Default most steps of one run (the CLI's `--max-steps`): at ~1 µs a step for a small scene
/// a few minutes of work, at jello-20's ~10 ms hours.
pub const MAX_STEPS: u64 = 100_000_000;

/// Default largest output file, bytes (the CLI's `--max-output`): 1 GB.
pub const MAX_OUTPUT_BYTES: u64 = 1_000_000_000;

/// Largest input file read (a scene or an OBJ file), bytes: 256 MiB, over a hundred times
/// jello-64 (the largest preset) as scene JSON.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// Most particles of one scene: 10⁷ (a world keeps about 200 bytes a particle: state, masses,
/// forces, snapshot and the stage buffers of the costliest method, so about 2 GB).
pub const MAX_PARTICLES: u64 = 10_000_000;

/// Most springs of one scene: 5 × 10⁷ (about 64 bytes a spring as read, in the model and in the
/// implicit methods' Jacobian blocks, so about 3 GB; jello-64, the largest preset, has 1.6 × 10⁶).
pub const MAX_SPRINGS: u64 = 50_000_000;

/// A piece of work over its budget: what it needs, the budget, in what unit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("needs {} {unit}, more than the budget of {budget} {unit}", show(*.needed))]
pub struct OverBudget {
    /// What the work would need (may be `inf`).
    pub needed: f64,
    /// The budget.
    pub budget: u64,
    /// `steps`, `bytes`, `particles`, `springs`.
    pub unit: &'static str,
}

/// A count as a person reads it: an integer while it is one, else in exponent form.
fn show(x: f64) -> String {
    if x.is_finite() && x < 1e16 {
        format!("{}", x as u64)
    } else {
        format!("{x:e}")
    }
}

/// Checks `needed` against `budget` (a NaN need is over every budget).
pub fn check(needed: f64, budget: u64, unit: &'static str) -> Result<(), OverBudget> {
    if needed <= budget as f64 {
        Ok(())
    } else {
        Err(OverBudget { needed, budget, unit })
    }
}

/// Steps of `dt` that cover `duration` (the last one shortened): at least one.
pub fn steps_needed(duration: f64, dt: f64) -> f64 {
    (duration / dt).ceil().max(1.0)
}

/// Checks a scene's size against [`MAX_PARTICLES`] and [`MAX_SPRINGS`] before anything of that
/// size is allocated (a scene being read, springs being connected).
pub fn check_scene(particles: f64, springs: f64) -> Result<(), OverBudget> {
    check(particles, MAX_PARTICLES, "particles")?;
    check(springs, MAX_SPRINGS, "springs")
}

/// Reads an input file of at most [`MAX_INPUT_BYTES`]: a larger file is refused before it is
/// read (its size from the file system), and a pipe or device is read only to one byte past the
/// limit. The error is the problem in words, for the caller to prefix with the file.
pub fn read_input(path: &std::path::Path) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let limit = format!("the {MAX_INPUT_BYTES} bytes ({} MiB) an input file may be", MAX_INPUT_BYTES >> 20);
    let file = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let size = file.metadata().map_err(|e| format!("cannot read: {e}"))?.len();
    if size > MAX_INPUT_BYTES {
        return Err(format!("is {size} bytes, more than {limit}"));
    }
    let mut bytes = Vec::with_capacity(size as usize);
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes).map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(format!("holds more than {limit}"));
    }
    Ok(bytes)
}
