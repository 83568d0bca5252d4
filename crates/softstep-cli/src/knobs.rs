//! The solvers' own knobs that `run` and `bench` both take, and how a refused step setting is
//! named as the flag that set it.

use softstep::ode::{ControlError, StepControl};

use crate::error::CliError;

/// Substeps and iterations of the position-based and projective solvers.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SolverKnobs {
    /// Substeps per step of the position-based solvers (xpbd, pbd, soft-step), 1 to 10000. Default 10.
    #[arg(long)]
    pub substeps: Option<u32>,
    /// Constraint sweeps per substep of the position-based solvers (xpbd, pbd, soft-step), 1 to 10000. Default 1.
    #[arg(long)]
    pub iterations: Option<u32>,
    /// Local–global iterations per step of projective-dynamics, 1 to 10000. Default 10.
    #[arg(long, value_name = "N")]
    pub projective_iterations: Option<u32>,
}

impl SolverKnobs {
    /// Sets the knobs given on the command line, leaving the others as they are.
    pub fn apply(&self, control: &mut StepControl) {
        control.substeps = self.substeps.unwrap_or(control.substeps);
        control.constraint_iterations = self.iterations.unwrap_or(control.constraint_iterations);
        control.projective_iterations = self.projective_iterations.unwrap_or(control.projective_iterations);
    }
}

/// A step setting the engine refused, named by the flag that set it (exit 2).
pub fn flag_error(e: ControlError) -> CliError {
    let flag = match e.field {
        "constraint_iterations" => "iterations".to_string(),
        field => field.replace('_', "-"),
    };
    CliError::Input(format!("--{flag}: {}", e.problem))
}
