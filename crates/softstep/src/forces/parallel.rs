//! The spring pass in blocks ([`crate::model::SpringBlocks`]), on the calling thread or split
//! over a thread pool (feature `parallel`), with the same bits for every number of threads.
//!
//! A pass clears the forces, then runs the blocks colour by colour: a colour's blocks touch
//! disjoint particles, so each sums its springs' forces straight into the forces; they are taken
//! one at a time from a shared counter by whichever thread is free, the calling thread
//! included, so a helper that the operating system has not yet scheduled costs nothing but the
//! blocks it does not take. Then the particles, cut into fixed chunks and taken the same way,
//! add the drag (and, without applied forces, become accelerations). Which thread computes a
//! block or a chunk never changes what is added to what, or in which order.

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::DVec3;

use super::{serial_spring_forces, ForceTotals, SpringInput};
use crate::model::{Model, SpringBlock, MAX_BLOCKS};

/// Particles per chunk of the second phase.
const CHUNK_PARTICLES: usize = 4096;

/// The spring pass's scratch — the blocks' measurements — and its workers: the calling thread
/// alone, or a pool of helpers beside it (feature `parallel`).
pub struct ParallelForces {
    #[cfg(feature = "parallel")]
    pool: Option<rayon::ThreadPool>,
    workers: usize,
    /// Each block's measurements.
    sums: [ForceTotals; MAX_BLOCKS],
}

impl ParallelForces {
    /// The calling thread alone: no pool.
    pub fn single() -> Self {
        ParallelForces {
            #[cfg(feature = "parallel")]
            pool: None,
            workers: 1,
            sums: [ForceTotals::default(); MAX_BLOCKS],
        }
    }

    /// The calling thread and `workers − 1` helpers (1 ≤ workers ≤ 64).
    #[cfg(feature = "parallel")]
    pub fn new(workers: usize) -> Result<Self, String> {
        if !(1..=64).contains(&workers) {
            return Err(format!("{workers} workers: between 1 and 64 are supported"));
        }
        let pool = if workers == 1 {
            None
        } else {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(workers - 1)
                    .build()
                    .map_err(|e| format!("cannot start {workers} threads: {e}"))?,
            )
        };
        Ok(ParallelForces { pool, workers, ..ParallelForces::single() })
    }

    /// One worker, or an error: this build has no thread pool.
    #[cfg(not(feature = "parallel"))]
    pub fn new(workers: usize) -> Result<Self, String> {
        if workers == 1 {
            return Ok(ParallelForces::single());
        }
        Err(format!("{workers} workers asked for, but softstep was built without the `parallel` feature"))
    }

    /// Number of workers (the calling thread included).
    pub fn workers(&self) -> usize {
        self.workers
    }

    /// Every spring's force and the drag into `a` (whose old contents are ignored), and with
    /// `MEASURE` the springs' measurements into `totals`. With `accelerations` (when no applied
    /// force comes between) the forces are turned into accelerations in the same pass over the
    /// particles, `a = F/m + g` (0 for a pinned particle), [`super::to_accelerations`]'s
    /// arithmetic.
    pub(super) fn spring_and_drag_forces<const MEASURE: bool>(
        &mut self,
        model: &Model,
        x: &[DVec3],
        v: &[DVec3],
        a: &mut [DVec3],
        accelerations: bool,
        totals: &mut ForceTotals,
    ) {
        let sb = model.spring_blocks();
        let blocks = &sb.blocks;
        let springs = model.springs();
        let drag = model.env().drag;
        let finish = accelerations.then(|| (model.inv_mass(), model.env().gravity));
        let n = a.len();
        a.fill(DVec3::ZERO);
        let shared = Shared { a: a.as_mut_ptr(), sums: self.sums.as_mut_ptr() };
        // SAFETY (every phase): each block index and each chunk index is taken by exactly one
        // thread (the counters); the blocks of one colour touch disjoint particles of `a`
        // (`SpringBlocks::of`) and block k writes its own `sums[k]`; a colour starts after the
        // one before is done (`run` returns when all are), and the chunks after the last.
        for c in 0..sb.colours.len() - 1 {
            let these = &sb.by_colour[sb.colours[c]..sb.colours[c + 1]];
            let next = AtomicUsize::new(0);
            let phase = || {
                while let Some(&k) = these.get(next.fetch_add(1, Ordering::Relaxed)) {
                    unsafe { shared.block::<MEASURE>(k, &blocks[k], springs, x, v) };
                }
            };
            if these.len() == 1 {
                phase();
            } else {
                self.run(&phase);
            }
        }
        let next_chunk = AtomicUsize::new(0);
        let chunks = n.div_ceil(CHUNK_PARTICLES);
        let chunks_phase = || loop {
            let c = next_chunk.fetch_add(1, Ordering::Relaxed);
            if c >= chunks {
                break;
            }
            let range = c * CHUNK_PARTICLES..((c + 1) * CHUNK_PARTICLES).min(n);
            unsafe { shared.finish(range, v, drag, finish) };
        };
        if chunks <= 1 {
            chunks_phase();
        } else {
            self.run(&chunks_phase);
        }
        if MEASURE {
            for t in &self.sums[..blocks.len()] {
                totals.spring_energy += t.spring_energy;
                totals.damping_power += t.damping_power;
                if t.max_stretch > totals.max_stretch {
                    totals.max_stretch = t.max_stretch;
                    totals.max_stretch_spring = t.max_stretch_spring;
                }
            }
        }
    }

    /// Runs `work` over `0..len` cut into chunks of `chunk` (the last shorter), each chunk taken
    /// by one worker from a shared counter, and returns when all are done; on the calling thread
    /// alone when there is one worker or one chunk. For element-wise vector updates: an element
    /// is computed the same way whichever thread takes it, so every thread count gives the same
    /// bits.
    pub(crate) fn for_chunks(
        &self,
        len: usize,
        chunk: usize,
        work: &(dyn Fn(std::ops::Range<usize>) + Sync),
    ) {
        let chunk = chunk.max(1);
        if self.workers == 1 || len <= chunk {
            work(0..len);
            return;
        }
        let next = AtomicUsize::new(0);
        let chunks = len.div_ceil(chunk);
        self.run(&|| loop {
            let c = next.fetch_add(1, Ordering::Relaxed);
            if c >= chunks {
                break;
            }
            work(c * chunk..((c + 1) * chunk).min(len));
        });
    }

    /// Runs `work` on the calling thread and on every helper, and returns when all are done.
    fn run(&self, work: &(dyn Fn() + Sync)) {
        #[cfg(feature = "parallel")]
        if let Some(pool) = &self.pool {
            pool.in_place_scope(|s| {
                for _ in 1..self.workers {
                    s.spawn(|_| work());
                }
                work();
            });
            return;
        }
        work();
    }
}

/// The buffers the workers share, as pointers ([`ParallelForces::spring_and_drag_forces`] says
/// who writes what).
#[derive(Clone, Copy)]
struct Shared {
    a: *mut DVec3,
    sums: *mut ForceTotals,
}

// SAFETY: the workers write disjoint parts (see `spring_and_drag_forces`).
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

impl Shared {
    /// Block `k`'s springs into `a` and its measurements into `sums[k]`.
    ///
    /// # Safety
    /// Only one thread runs block `k`, and no other thread touches particles `lo..=hi` of `a`
    /// meanwhile.
    unsafe fn block<const MEASURE: bool>(
        self,
        k: usize,
        block: &SpringBlock,
        springs: crate::model::Springs<'_>,
        x: &[DVec3],
        v: &[DVec3],
    ) {
        let sum = &mut *self.sums.add(k);
        *sum = ForceTotals::default();
        let input = SpringInput {
            springs: &springs.packed()[block.start..block.end],
            materials: springs.materials(),
            first_index: block.start,
            x,
            v,
        };
        // SAFETY: every spring of the block has its ends in `lo..=hi` (`SpringBlocks::of`),
        // which only this thread writes now.
        serial_spring_forces::<MEASURE>(input, self.a, sum);
    }

    /// Particles `range` of `a`: the drag, `a = −drag·v + Σ springs`, and with `finish`
    /// (inverse masses, gravity) the acceleration `a·w + g` (0 where w = 0).
    ///
    /// # Safety
    /// Every block is done, and only this thread writes `range` of `a`.
    unsafe fn finish(
        self,
        range: std::ops::Range<usize>,
        v: &[DVec3],
        drag: f64,
        finish: Option<(&[f64], DVec3)>,
    ) {
        let a = std::slice::from_raw_parts_mut(self.a.add(range.start), range.len());
        match finish {
            None => {
                for (ai, vi) in a.iter_mut().zip(&v[range]) {
                    *ai = -drag * *vi + *ai;
                }
            }
            Some((inv_mass, gravity)) => {
                for ((ai, vi), &w) in a.iter_mut().zip(&v[range.clone()]).zip(&inv_mass[range]) {
                    let f = -drag * *vi + *ai;
                    *ai = if w > 0.0 { f * w + gravity } else { DVec3::ZERO };
                }
            }
        }
    }
}
