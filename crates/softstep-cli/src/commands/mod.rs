//! One file per command.

pub mod bench;
pub mod diagnose;
pub mod import;
pub mod run;
pub mod scenes;
pub mod serve;
