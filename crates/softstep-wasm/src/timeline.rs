//! The timeline: the run's recent moments, one a frame, to scrub back through and resume from.
//! Each moment is the world's time and state (`t`, `y`) and what it carries between steps
//! besides ([`Bookkeeping`]: the ledger, counters and verdict), so a world put back there
//! ([`World::rewind`]) continues as it did: bit for bit under a method without memory between
//! steps; a method with memory ([`softstep::Method::keeps_memory`]) restarts, as when the moment
//! is loaded from a scene file. Resuming from an earlier moment drops the moments after it.
//!
//! One ring, `f64`s in one buffer (`1 + 6n` a moment) and the bookkeeping beside it, bounded by
//! the smaller of the last [`WINDOW_SECONDS`] of simulated time and a memory bound
//! ([`DEFAULT_BYTES`], `setTimelineBound`). It grows by doubling up to the bound, then reuses its
//! slots: no allocation per frame. It covers the run since the last checkpoint (the scene's
//! start, an edit, a change of method or step: [`crate::diagnose`]'s), where it starts afresh.

use softstep::world::{Bookkeeping, World};
use wasm_bindgen::prelude::*;

use crate::Sim;

/// Simulated seconds the timeline keeps, at most.
pub const WINDOW_SECONDS: f64 = 20.0;
/// Memory the timeline may hold by default, bytes.
pub const DEFAULT_BYTES: usize = 256 << 20;
/// Slots of the first allocation.
const FIRST_SLOTS: usize = 16;

/// The ring of recent moments.
pub struct Timeline {
    /// Each slot's `t` then `y`, `stride` values a slot.
    data: Vec<f64>,
    /// Each slot's bookkeeping.
    books: Vec<Bookkeeping>,
    stride: usize,
    /// The oldest moment's slot, and how many are kept.
    head: usize,
    len: usize,
    /// Memory bound, bytes.
    limit: usize,
    /// The moment the world was put back to (0: the oldest), while it has not stepped since.
    cursor: Option<usize>,
}

impl Default for Timeline {
    fn default() -> Self {
        Timeline {
            data: Vec::new(),
            books: Vec::new(),
            stride: 0,
            head: 0,
            len: 0,
            limit: DEFAULT_BYTES,
            cursor: None,
        }
    }
}

impl Timeline {
    fn slot_bytes(&self) -> usize {
        self.stride * size_of::<f64>() + size_of::<Bookkeeping>()
    }

    /// Slots the memory bound allows (two at least: the start and the present).
    fn max_slots(&self) -> usize {
        (self.limit / self.slot_bytes().max(1)).max(2)
    }

    fn capacity(&self) -> usize {
        self.books.len()
    }

    fn slot(&self, i: usize) -> usize {
        (self.head + i) % self.capacity()
    }

    /// Simulated time of moment `i` (0: the oldest).
    fn time(&self, i: usize) -> f64 {
        self.data[self.slot(i) * self.stride]
    }

    /// Memory held, bytes (what is allocated, used or not).
    pub fn bytes(&self) -> usize {
        self.data.capacity() * size_of::<f64>() + self.books.capacity() * size_of::<Bookkeeping>()
    }

    /// Forgets every moment and gives the memory back (a new checkpoint, a new bound).
    pub fn clear(&mut self) {
        *self = Timeline { limit: self.limit, ..Timeline::default() };
    }

    fn drop_oldest(&mut self) {
        self.head = (self.head + 1) % self.capacity();
        self.len -= 1;
        self.cursor = self.cursor.and_then(|c| c.checked_sub(1));
    }

    /// More slots, up to the bound: the ring laid out from its oldest moment, then extended.
    fn grow(&mut self, world: &World) {
        let want = (self.capacity() * 2).max(FIRST_SLOTS).min(self.max_slots());
        self.data.rotate_left(self.head * self.stride);
        self.books.rotate_left(self.head);
        self.head = 0;
        // Exactly the bound's worth, never a doubling past it.
        self.data.reserve_exact(want * self.stride - self.data.len());
        self.books.reserve_exact(want - self.books.len());
        self.data.resize(want * self.stride, 0.0);
        self.books.resize_with(want, || world.bookkeeping());
    }

    /// Keeps the world's present moment as the newest; the moments after the cursor go first (the
    /// world stepped on from there).
    pub fn record(&mut self, world: &World) {
        let y = world.state().y();
        if 1 + y.len() != self.stride {
            self.clear();
            self.stride = 1 + y.len();
        }
        self.truncate();
        let t = world.state().t;
        while self.len > 0 && t - self.time(0) > WINDOW_SECONDS {
            self.drop_oldest();
        }
        if self.len == self.capacity() {
            if self.capacity() < self.max_slots() {
                self.grow(world);
            } else {
                self.drop_oldest();
            }
        }
        let k = (self.head + self.len) % self.capacity();
        let s = &mut self.data[k * self.stride..(k + 1) * self.stride];
        s[0] = t;
        s[1..].copy_from_slice(y);
        world.bookkeeping_into(&mut self.books[k]);
        self.len += 1;
    }

    /// Drops the moments after the cursor: the world goes on from it.
    pub fn truncate(&mut self) {
        if let Some(c) = self.cursor.take() {
            self.len = c + 1;
        }
    }

    /// Puts the world back to moment `i` (0: the oldest); the later ones stay until it steps.
    pub fn seek(&mut self, world: &mut World, i: usize) -> Result<(), String> {
        if i >= self.len {
            return Err(format!("the timeline has {} moments, no moment {i}", self.len));
        }
        let k = self.slot(i);
        let s = &self.data[k * self.stride..(k + 1) * self.stride];
        world.rewind(s[0], &s[1..], &self.books[k]);
        self.cursor = Some(i);
        Ok(())
    }
}

impl Sim {
    /// After a frame or a step: the present moment on the timeline.
    pub(crate) fn record_moment(&mut self) {
        self.timeline.record(&self.world);
    }
}

#[wasm_bindgen]
impl Sim {
    /// Moments on the timeline.
    #[wasm_bindgen(js_name = timelineLength)]
    pub fn timeline_length(&self) -> u32 {
        self.timeline.len as u32
    }

    /// Simulated time of moment `i` (0: the oldest), s.
    #[wasm_bindgen(js_name = timelineTime)]
    pub fn timeline_time(&self, i: u32) -> Result<f64, String> {
        if (i as usize) < self.timeline.len {
            Ok(self.timeline.time(i as usize))
        } else {
            Err(format!("the timeline has {} moments, no moment {i}", self.timeline.len))
        }
    }

    /// The moment the world was put back to (0: the oldest), or -1 at the live end.
    #[wasm_bindgen(js_name = timelineCursor)]
    pub fn timeline_cursor(&self) -> i32 {
        self.timeline.cursor.map_or(-1, |c| c as i32)
    }

    /// Puts the world back to moment `i`: its state, ledger, counters and verdict. The moments
    /// after it are dropped when the world steps again (it resumes from there).
    #[wasm_bindgen(js_name = timelineSeek)]
    pub fn timeline_seek(&mut self, i: u32) -> Result<(), String> {
        self.timeline.seek(&mut self.world, i as usize)
    }

    /// Resumes from the moment the world was put back to: the later moments are dropped now
    /// (stepping does it too; a stopped world that will not step needs it said).
    #[wasm_bindgen(js_name = timelineResume)]
    pub fn timeline_resume(&mut self) {
        self.timeline.truncate();
    }

    /// Memory the timeline holds, bytes.
    #[wasm_bindgen(js_name = timelineBytes)]
    pub fn timeline_bytes(&self) -> f64 {
        self.timeline.bytes() as f64
    }

    /// The timeline's memory bound, bytes.
    #[wasm_bindgen(js_name = timelineBound)]
    pub fn timeline_bound(&self) -> f64 {
        self.timeline.limit as f64
    }

    /// Sets the timeline's memory bound, bytes (at least one moment's worth is kept anyway: the
    /// start and the present); the timeline starts afresh from the present moment.
    #[wasm_bindgen(js_name = setTimelineBound)]
    pub fn set_timeline_bound(&mut self, bytes: f64) -> Result<(), String> {
        if !(bytes.is_finite() && bytes > 0.0) {
            return Err(format!("timeline bound: must be a positive number of bytes, got {bytes}"));
        }
        self.timeline.limit = bytes.min(usize::MAX as f64) as usize;
        self.timeline.clear();
        self.record_moment();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::Sim;

    #[test]
    fn resuming_from_an_earlier_moment_replays_the_same_bits() {
        let mut sim = Sim::from_preset("jello-3").unwrap();
        sim.set_method("rk4").unwrap();
        sim.set_steps_per_frame(2).unwrap();
        for _ in 0..30 {
            sim.advance(1.0 / 60.0, 1000);
        }
        let hash = sim.state_hash();
        let n = sim.timeline_length();
        assert_eq!(n, 31, "the start and each frame");
        sim.timeline_seek(10).unwrap();
        assert_eq!(sim.time(), sim.timeline_time(10).unwrap());
        for _ in 0..20 {
            sim.advance(1.0 / 60.0, 1000);
        }
        assert_eq!(sim.state_hash(), hash, "the same bits at the same moment");
        assert_eq!(sim.timeline_length(), n, "the future was dropped and recorded again");
    }

    #[test]
    fn the_timeline_keeps_within_its_memory_bound_and_its_window() {
        let mut sim = Sim::from_preset("jello-3").unwrap();
        let moment = (1 + 6 * 27) * 8;
        sim.set_timeline_bound((40 * moment) as f64).unwrap();
        for _ in 0..200 {
            sim.advance(1.0 / 60.0, 1000);
        }
        assert!(
            sim.timeline_bytes() <= sim.timeline_bound(),
            "{} > {}",
            sim.timeline_bytes(),
            sim.timeline_bound()
        );
        assert!(sim.timeline_length() >= 16 && sim.timeline_length() < 40, "{}", sim.timeline_length());
        let oldest = sim.timeline_time(0).unwrap();
        assert!(sim.time() - oldest < 5.0, "the oldest moments went first");
        // The window: never more than 20 s of simulated time.
        let mut sim = Sim::from_preset("box-good").unwrap();
        sim.set_time_scale(10.0).unwrap();
        for _ in 0..600 {
            sim.advance(1.0 / 60.0, 10000);
        }
        let span = sim.time() - sim.timeline_time(0).unwrap();
        assert!(sim.time() > 90.0 && span <= super::WINDOW_SECONDS, "span {span}");
    }

    #[test]
    fn a_rewound_kaboom_is_undone_and_comes_back_at_its_own_time() {
        let mut sim = Sim::from_preset("gona-blow").unwrap();
        sim.set_method("euler").unwrap();
        let mut frames = 0;
        while !sim.exploded() && frames < 2000 {
            sim.advance(1.0 / 60.0, 1000);
            frames += 1;
        }
        assert!(sim.exploded());
        let at = sim.time();
        sim.timeline_seek(5).unwrap();
        assert!(!sim.exploded(), "before the explosion, no verdict yet");
        while !sim.exploded() && sim.time() < at + 1.0 {
            sim.advance(1.0 / 60.0, 1000);
        }
        assert_eq!(sim.time(), at, "the same explosion at the same time");
    }
}
