//! Touching the world: the selection (click, shift-click), the mouse spring that pulls the
//! selection toward the cursor, and the user force the arrow keys push it with. Both forces act
//! on the selected particles and are released when the selection is emptied.

use glam::DVec3;
use softstep::MouseSpring;
use wasm_bindgen::prelude::*;

use crate::Sim;

/// Default mouse-spring stiffness, N/m (the engine's [`MouseSpring`] default).
pub const DEFAULT_MOUSE_STIFFNESS: f64 = 2.0;

impl Sim {
    /// Points the world's user and mouse forces at the present selection.
    fn refresh_external(&mut self) {
        let selection = self.selection.clone();
        let ext = &mut self.world.external;
        ext.user_particles = selection.clone();
        if let Some(m) = &mut ext.mouse {
            m.particles = selection;
            m.stiffness = self.mouse_stiffness;
        }
    }
}

#[wasm_bindgen]
impl Sim {
    /// Selects particle `i` alone (`add`: adds it to the selection, as shift-click does).
    pub fn select(&mut self, i: u32, add: bool) -> Result<(), String> {
        self.check_particle(i)?;
        if !add {
            self.selection.clear();
        }
        if !self.selection.contains(&i) {
            self.selection.push(i);
        }
        self.refresh_external();
        Ok(())
    }

    /// Empties the selection (and releases the mouse and user forces).
    #[wasm_bindgen(js_name = clearSelection)]
    pub fn clear_selection(&mut self) {
        self.selection.clear();
        self.selected_springs.clear();
        self.world.external.mouse = None;
        self.world.external.user_force = DVec3::ZERO;
        self.refresh_external();
    }

    /// Selects spring `s` alone (`add`: adds it, or takes it out when it is selected already).
    #[wasm_bindgen(js_name = selectSpring)]
    pub fn select_spring(&mut self, s: u32, add: bool) -> Result<(), String> {
        let m = self.world.model().springs().len();
        if s as usize >= m {
            return Err(format!("spring {s} does not exist (there are {m})"));
        }
        if !add {
            self.selected_springs.clear();
        }
        match self.selected_springs.iter().position(|&k| k == s) {
            Some(k) if add => drop(self.selected_springs.remove(k)),
            Some(_) => {}
            None => self.selected_springs.push(s),
        }
        Ok(())
    }

    /// The selected springs, in the order selected.
    #[wasm_bindgen(js_name = selectedSprings)]
    pub fn selected_springs(&self) -> Vec<u32> {
        self.selected_springs.clone()
    }

    /// Selects every particle in `particles` (box-select; `add`: keeps the present selection).
    #[wasm_bindgen(js_name = selectMany)]
    pub fn select_many(&mut self, particles: Vec<u32>, add: bool) -> Result<(), String> {
        for &i in &particles {
            self.check_particle(i)?;
        }
        if !add {
            self.selection.clear();
            self.selected_springs.clear();
        }
        for i in particles {
            if !self.selection.contains(&i) {
                self.selection.push(i);
            }
        }
        self.refresh_external();
        Ok(())
    }

    /// The selected particles, in the order selected.
    pub fn selection(&self) -> Vec<u32> {
        self.selection.clone()
    }

    /// Connects the first two selected particles (the Enter key) with a new spring
    /// ([`Sim::connect`]).
    #[wasm_bindgen(js_name = connectSelected)]
    pub fn connect_selected(&mut self) -> Result<u32, String> {
        match self.selection[..] {
            [a, b, ..] => self.connect(a, b),
            _ => Err("select two particles first (click one, shift-click another)".to_string()),
        }
    }

    /// Mouse-spring stiffness, N/m.
    #[wasm_bindgen(js_name = mouseStiffness)]
    pub fn mouse_stiffness(&self) -> f64 {
        self.mouse_stiffness
    }

    /// Sets the mouse-spring stiffness (≥ 0), N/m.
    #[wasm_bindgen(js_name = setMouseStiffness)]
    pub fn set_mouse_stiffness(&mut self, k: f64) -> Result<(), String> {
        if !(k.is_finite() && k >= 0.0) {
            return Err(format!("mouse stiffness must be a finite number ≥ 0, got {k}"));
        }
        self.mouse_stiffness = k;
        self.refresh_external();
        Ok(())
    }

    /// Attaches the mouse spring from the selection to `(x, y, z)`, or moves its target.
    #[wasm_bindgen(js_name = setMouseTarget)]
    pub fn set_mouse_target(&mut self, x: f64, y: f64, z: f64) {
        self.world.external.mouse = Some(MouseSpring {
            stiffness: self.mouse_stiffness,
            target: DVec3::new(x, y, z),
            particles: self.selection.clone(),
        });
    }

    /// Detaches the mouse spring.
    #[wasm_bindgen(js_name = releaseMouse)]
    pub fn release_mouse(&mut self) {
        self.world.external.mouse = None;
    }

    /// Sets the user force on each selected particle, N (the arrow keys push with it).
    #[wasm_bindgen(js_name = setUserForce)]
    pub fn set_user_force(&mut self, x: f64, y: f64, z: f64) {
        self.world.external.user_force = DVec3::new(x, y, z);
        self.refresh_external();
    }
}

#[cfg(test)]
mod tests {
    use crate::Sim;

    #[test]
    fn connect_selected_joins_the_first_two_selected() {
        let mut sim = Sim::from_preset("box-bad").unwrap();
        assert!(sim.connect_selected().unwrap_err().contains("select two particles"));
        let before = sim.spring_count();
        sim.select(0, false).unwrap();
        sim.select(7, true).unwrap();
        assert_eq!(sim.selection(), vec![0, 7]);
        sim.connect_selected().unwrap();
        assert_eq!(sim.spring_count(), before + 1);
        let s = sim.world().model().springs().last().unwrap();
        assert_eq!((s.a, s.b), (0, 7));
    }

    #[test]
    fn the_forces_follow_the_selection_and_go_with_it() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        sim.select(2, false).unwrap();
        sim.set_user_force(1.0, 0.0, 0.0);
        sim.set_mouse_target(0.0, 1.0, 0.0);
        assert_eq!(sim.world().external.user_particles, vec![2]);
        assert_eq!(sim.world().external.mouse.as_ref().unwrap().particles, vec![2]);
        sim.clear_selection();
        assert!(sim.world().external.mouse.is_none());
        assert_eq!(sim.world().external.user_force, glam::DVec3::ZERO);
        assert!(sim.set_mouse_stiffness(-1.0).is_err());
        assert!(sim.select(99, false).is_err());
    }
}
