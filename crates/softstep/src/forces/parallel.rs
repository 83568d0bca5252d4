//! The spring pass split over a thread pool (feature `parallel`).

use glam::DVec3;

use super::{serial_spring_forces, ForceTotals, SpringInput};

/// The spring pass split over a thread pool: the springs are cut into one contiguous range per
/// worker; worker 0 adds into the caller's buffer, the others into buffers of their own, which
/// are then added in worker order. The split and the order are fixed, so a given number of
/// workers always gives the same bits (a different number sums in a different order).
#[cfg(feature = "parallel")]
pub struct ParallelForces {
    pool: rayon::ThreadPool,
    partial: Vec<Vec<DVec3>>,
}

/// Without the `parallel` feature, a stand-in that always has one worker.
#[cfg(not(feature = "parallel"))]
pub struct ParallelForces {
    _private: (),
}

#[cfg(not(feature = "parallel"))]
impl ParallelForces {
    /// Always an error: this build has no thread pool.
    pub fn new(workers: usize) -> Result<Self, String> {
        Err(format!("{workers} workers asked for, but softstep was built without the `parallel` feature"))
    }

    /// Always 1.
    pub fn workers(&self) -> usize {
        1
    }

    pub(super) fn spring_forces<const MEASURE: bool>(
        &mut self,
        input: SpringInput<'_>,
        f: &mut [DVec3],
        totals: &mut ForceTotals,
    ) {
        serial_spring_forces::<MEASURE>(input, f, totals)
    }
}

#[cfg(feature = "parallel")]
impl ParallelForces {
    /// A pool of `workers` threads (≥ 1).
    pub fn new(workers: usize) -> Result<Self, String> {
        if !(1..=64).contains(&workers) {
            return Err(format!("{workers} workers: between 1 and 64 are supported"));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(workers)
            .build()
            .map_err(|e| format!("cannot start {workers} threads: {e}"))?;
        Ok(ParallelForces { pool, partial: vec![Vec::new(); workers - 1] })
    }

    /// Number of workers.
    pub fn workers(&self) -> usize {
        self.partial.len() + 1
    }

    pub(super) fn spring_forces<const MEASURE: bool>(
        &mut self,
        input: SpringInput<'_>,
        f: &mut [DVec3],
        totals: &mut ForceTotals,
    ) {
        use rayon::prelude::*;
        let springs = input.springs;
        let share = |start: usize, end: usize| SpringInput {
            springs: &springs[start..end],
            first_index: start,
            ..input
        };
        let workers = self.workers();
        let chunk = springs.len().div_ceil(workers).max(1);
        for p in &mut self.partial {
            p.resize(f.len(), DVec3::ZERO); // allocates only when the model grew
        }
        let partial = &mut self.partial;
        let mut sums = [ForceTotals::default(); 64];
        let sums = &mut sums[..workers.min(64)];
        self.pool.install(|| {
            let (own, rest) = sums.split_first_mut().expect("one worker at least");
            rayon::join(
                || serial_spring_forces::<MEASURE>(share(0, chunk.min(springs.len())), f, own),
                || {
                    partial.par_iter_mut().zip(rest.par_iter_mut()).enumerate().for_each(|(k, (buf, t))| {
                        buf.fill(DVec3::ZERO);
                        let start = ((k + 1) * chunk).min(springs.len());
                        let end = ((k + 2) * chunk).min(springs.len());
                        serial_spring_forces::<MEASURE>(share(start, end), buf, t);
                    })
                },
            )
        });
        for buf in partial.iter() {
            for (fi, pi) in f.iter_mut().zip(buf) {
                *fi += *pi;
            }
        }
        if MEASURE {
            for t in sums.iter() {
                totals.spring_energy += t.spring_energy;
                totals.damping_power += t.damping_power;
                if t.max_stretch > totals.max_stretch {
                    totals.max_stretch = t.max_stretch;
                    totals.max_stretch_spring = t.max_stretch_spring;
                }
            }
        }
    }
}
