//! End-to-end tests of the `ilc` binary: `ilc perf`, `ilc procedure`, `ilc plan` and
//! `ilc campaign` with their outputs and errors (`cli`), the campaign file's errors
//! (`config_errors`), the traffic, GeoJSON and map exports (`export`), failed flights (`faults`), interrupted, resumed and replaced runs
//! (`resume`), sweeps in shards and their merge (`sweep`), and weather files (`weather`).

mod cli;
mod common;
mod config_errors;
mod export;
mod faults;
mod resume;
mod sweep;
mod weather;
// The binary's own test support (scratch directories, line numbers), written once for its
// unit tests and these; the file-mutation helpers in it serve the unit tests only.
#[allow(dead_code)]
#[path = "../../src/testing.rs"]
mod testing;
