//! One file per command.

pub mod bench;
pub mod convergence;
pub mod diagnose;
pub mod figures;
pub mod import;
pub mod run;
pub mod scenes;
pub mod serve;
pub mod stability;
pub mod sweep;
