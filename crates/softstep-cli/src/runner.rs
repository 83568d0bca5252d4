//! Stepping a world for a duration: the loop shared by `run`, `diagnose` and `bench`.

use std::time::Instant;

use softstep::{Explosion, World};

/// How a run ended.
pub struct Outcome {
    /// The explosion that stopped it, if any.
    pub explosion: Option<Explosion>,
    /// Wall-clock seconds spent stepping.
    pub wall_seconds: f64,
}

/// Steps `world` with steps of `dt` (the last one shortened to land on `duration`) until its time
/// reaches `duration` or it explodes. `on_step` runs after every successful step.
pub fn simulate(world: &mut World, dt: f64, duration: f64, mut on_step: impl FnMut(&World)) -> Outcome {
    let start = Instant::now();
    let end = world.state().t + duration;
    let mut explosion = None;
    while world.state().t < end - 1e-12 * dt.max(end.abs()) {
        let h = dt.min(end - world.state().t);
        if let Err(e) = world.step(h) {
            explosion = Some(e);
            break;
        }
        on_step(world);
    }
    if explosion.is_none() {
        explosion = world.audit_final().err();
    }
    Outcome { explosion, wall_seconds: start.elapsed().as_secs_f64() }
}
