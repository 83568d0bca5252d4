//! Editing the model: the environment's constants (gravity, drag, the walls' restitution and
//! friction), the springs (all at once, or a new one between two particles), masses and pins.
//! Every change is the engine's [`Edit`] (the same values `softstep run --edit` applies), booked as
//! edit work, checked by the engine, and refused with its message.

use glam::DVec3;
use softstep::edit::Edit;
use softstep::Spring;
use wasm_bindgen::prelude::*;

use crate::Sim;

impl Sim {
    /// Applies an edit (the engine's message on error; nothing changes then).
    fn apply(&mut self, edit: Edit) -> Result<(), String> {
        edit.apply(&mut self.world).map_err(|e| e.to_string())?;
        self.checkpoint_now();
        Ok(())
    }
}

#[wasm_bindgen]
impl Sim {
    // ---- constants --------------------------------------------------------------------------

    /// Gravity (x, y, z), m/s².
    pub fn gravity(&self) -> Vec<f64> {
        self.world.model().env().gravity.to_array().to_vec()
    }

    /// Sets gravity, m/s².
    #[wasm_bindgen(js_name = setGravity)]
    pub fn set_gravity(&mut self, x: f64, y: f64, z: f64) -> Result<(), String> {
        self.apply(Edit::Gravity(DVec3::new(x, y, z)))
    }

    /// Viscous drag, N·s/m.
    pub fn drag(&self) -> f64 {
        self.world.model().env().drag
    }

    /// Sets the drag (≥ 0).
    #[wasm_bindgen(js_name = setDrag)]
    pub fn set_drag(&mut self, drag: f64) -> Result<(), String> {
        self.apply(Edit::Drag(drag))
    }

    /// Restitution at the walls, in [0, 1].
    pub fn restitution(&self) -> f64 {
        self.world.model().env().restitution
    }

    /// Sets the restitution (in [0, 1]).
    #[wasm_bindgen(js_name = setRestitution)]
    pub fn set_restitution(&mut self, r: f64) -> Result<(), String> {
        self.apply(Edit::Restitution(r))
    }

    /// Coulomb friction at the walls.
    pub fn friction(&self) -> f64 {
        self.world.model().env().friction
    }

    /// Sets the friction (≥ 0).
    #[wasm_bindgen(js_name = setFriction)]
    pub fn set_friction(&mut self, f: f64) -> Result<(), String> {
        self.apply(Edit::Friction(f))
    }

    /// World box size (x, y, z), m; empty when there are no walls.
    #[wasm_bindgen(js_name = worldBox)]
    pub fn world_box(&self) -> Vec<f64> {
        self.world.model().env().world_box.map_or(Vec::new(), |b| b.to_array().to_vec())
    }

    // ---- springs ----------------------------------------------------------------------------

    /// Stiffness of the first spring (the one the "all springs" control shows), N/m.
    #[wasm_bindgen(js_name = springStiffness)]
    pub fn spring_stiffness(&self) -> f64 {
        self.world.model().springs().first().map_or(self.new_spring.0, |s| s.stiffness)
    }

    /// Damping of the first spring, N·s/m.
    #[wasm_bindgen(js_name = springDamping)]
    pub fn spring_damping(&self) -> f64 {
        self.world.model().springs().first().map_or(self.new_spring.1, |s| s.damping)
    }

    /// Sets stiffness (N/m) and damping (N·s/m) of every spring, as the classic demo did; new
    /// springs get them too.
    #[wasm_bindgen(js_name = setAllSprings)]
    pub fn set_all_springs(&mut self, stiffness: f64, damping: f64) -> Result<(), String> {
        self.world.edit_model(|m| m.set_all_springs(stiffness, damping)).map_err(|e| e.to_string())?;
        self.checkpoint_now();
        self.new_spring = (stiffness, damping);
        Ok(())
    }

    /// Connects particles `a` and `b` with a new spring whose rest length is their present
    /// distance; returns the spring's index. A pair already joined is refused (the message names
    /// the spring), never given a second spring. Undoable.
    pub fn connect(&mut self, a: u32, b: u32) -> Result<u32, String> {
        let (ia, ib) = (self.check_particle(a)?, self.check_particle(b)?);
        if let Some(s) = self.world.model().spring_between(a, b) {
            return Err(format!(
                "particles {a} and {b} are already connected (spring {s}): no second spring added"
            ));
        }
        self.recorded(|sim| sim.add_spring(ia, ib))
    }

    /// Deletes the selected springs and the selected particles with every spring that touches
    /// them (the engine's edits, booked as edit work); the selection is emptied. Undoable.
    /// Returns how many springs went in all.
    #[wasm_bindgen(js_name = deleteSelected)]
    pub fn delete_selected(&mut self) -> Result<u32, String> {
        if self.selection.is_empty() && self.selected_springs.is_empty() {
            return Err(
                "select particles or springs to delete first (click one, shift-click more)".to_string()
            );
        }
        let springs: Vec<usize> = self.selected_springs.iter().map(|&s| s as usize).collect();
        let particles: Vec<usize> = self.selection.iter().map(|&i| i as usize).collect();
        let before = self.world.model().springs().len();
        self.recorded(|sim| {
            if !springs.is_empty() {
                sim.apply(Edit::RemoveSprings(springs))?;
            }
            if !particles.is_empty() {
                let map = sim.world.remove_particles(&particles).map_err(|e| e.to_string())?;
                let faces: Vec<[u32; 3]> = sim.faces.chunks_exact(3).map(|f| [f[0], f[1], f[2]]).collect();
                sim.faces = softstep::surface::remap(&faces, &map).into_iter().flatten().collect();
                sim.checkpoint_now();
            }
            Ok(())
        })?;
        self.selected_springs.clear();
        self.clear_selection();
        self.topology_version = self.topology_version.wrapping_add(1);
        Ok((before - self.world.model().springs().len()) as u32)
    }

    /// Sets the mass of every selected particle, kg, as one undoable edit.
    #[wasm_bindgen(js_name = setSelectionMass)]
    pub fn set_selection_mass(&mut self, mass: f64) -> Result<(), String> {
        let selection = self.selection.clone();
        self.recorded(|sim| selection.iter().try_for_each(|&i| sim.set_mass(i, mass)))
    }

    /// Pins or unpins every selected particle, as one undoable edit.
    #[wasm_bindgen(js_name = setSelectionPinned)]
    pub fn set_selection_pinned(&mut self, pinned: bool) -> Result<(), String> {
        let selection = self.selection.clone();
        self.recorded(|sim| selection.iter().try_for_each(|&i| sim.set_pinned(i, pinned)))
    }

    /// The selected particles' total mass, kg (pinned ones at the mass they were given).
    #[wasm_bindgen(js_name = selectionMass)]
    pub fn selection_mass(&self) -> f64 {
        let m = self.world.model().mass();
        self.selection.iter().map(|&i| m[i as usize]).sum()
    }
}

impl Sim {
    /// A new spring between particles `a` and `b` at their present distance.
    fn add_spring(&mut self, ia: usize, ib: usize) -> Result<u32, String> {
        let (a, b) = (ia as u32, ib as u32);
        let x = self.world.state().x();
        let rest_length = x[ia].distance(x[ib]);
        let (stiffness, damping) = self.new_spring;
        let spring = Spring { a, b, rest_length, stiffness, damping };
        let s = self.world.edit_model(|m| m.add_spring(spring)).map_err(|e| e.to_string())?;
        self.checkpoint_now();
        self.topology_version = self.topology_version.wrapping_add(1);
        Ok(s)
    }
}

#[wasm_bindgen]
impl Sim {
    // ---- particles --------------------------------------------------------------------------

    /// Mass of particle `i`, kg.
    pub fn mass(&self, i: u32) -> Result<f64, String> {
        Ok(self.world.model().mass()[self.check_particle(i)?])
    }

    /// Sets the mass of particle `i`, kg.
    #[wasm_bindgen(js_name = setMass)]
    pub fn set_mass(&mut self, i: u32, mass: f64) -> Result<(), String> {
        let particle = self.check_particle(i)?;
        self.apply(Edit::Mass { particle, mass })
    }

    /// Whether particle `i` is pinned.
    #[wasm_bindgen(js_name = isPinned)]
    pub fn is_pinned(&self, i: u32) -> Result<bool, String> {
        Ok(self.world.model().is_pinned(self.check_particle(i)?))
    }

    /// Pins (`true`) or unpins particle `i`; a pinned particle stops.
    #[wasm_bindgen(js_name = setPinned)]
    pub fn set_pinned(&mut self, i: u32, pinned: bool) -> Result<(), String> {
        let i = self.check_particle(i)?;
        self.apply(if pinned { Edit::Pin(i) } else { Edit::Unpin(i) })?;
        self.topology_version = self.topology_version.wrapping_add(1);
        Ok(())
    }

    /// 1 for each pinned particle, 0 for a free one.
    #[wasm_bindgen(js_name = pinnedMask)]
    pub fn pinned_mask(&self) -> Vec<u8> {
        let m = self.world.model();
        (0..m.len()).map(|i| u8::from(m.is_pinned(i))).collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::Sim;

    #[test]
    fn connect_adds_a_spring_at_the_present_distance() {
        let mut sim = Sim::from_preset("box-bad").unwrap();
        let before = sim.spring_count();
        let version = sim.topology_version();
        sim.connect(0, 7).unwrap();
        assert_eq!(sim.spring_count(), before + 1);
        assert_ne!(sim.topology_version(), version);
        let s = sim.world().model().springs().last().unwrap();
        assert!((s.rest_length - (16.0f64 + 4.0 + 4.0).sqrt()).abs() < 1e-12);
        assert!(sim.connect(0, 99).unwrap_err().contains("particle 99 does not exist"));
        let again = sim.connect(7, 0).unwrap_err();
        assert!(again.contains("already connected"), "{again}");
        assert_eq!(sim.spring_count(), before + 1, "no duplicate");
    }

    #[test]
    fn deleting_selected_springs_and_particles_books_edit_work() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        sim.run_steps(30, 0.01);
        let (n, m) = (sim.particle_count(), sim.spring_count());
        sim.select_spring(0, false).unwrap();
        assert_eq!(sim.delete_selected().unwrap(), 1);
        assert_eq!(sim.spring_count(), m - 1);
        sim.select(0, false).unwrap();
        sim.select(5, true).unwrap();
        let gone = sim.delete_selected().unwrap();
        assert_eq!(sim.particle_count(), n - 2);
        assert_eq!(sim.spring_count(), m - 1 - gone);
        assert!(sim.selection().is_empty());
        assert!(sim.faces.iter().all(|&i| i < n - 2), "the faces were renumbered");
        assert!(sim.delete_selected().unwrap_err().contains("select"));
        assert!(sim.edit_work().is_finite());
        assert!(sim.run_steps(100, 0.01) == 100);
    }

    #[test]
    fn a_refused_constant_is_the_engines_message() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        assert!(sim.set_restitution(1.5).is_err());
        assert_eq!(sim.restitution(), 0.8);
        assert!(sim.set_mass(0, -1.0).is_err());
    }

    #[test]
    fn pinning_stops_the_particle() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        sim.run_steps(20, 0.01);
        sim.set_pinned(3, true).unwrap();
        assert!(sim.is_pinned(3).unwrap());
        assert_eq!(sim.pinned_mask()[3], 1);
        assert_eq!(sim.world().state().v()[3], glam::DVec3::ZERO);
    }
}
