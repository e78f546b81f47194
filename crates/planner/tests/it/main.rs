//! Integration tests of ilc-planner.

mod plan;
mod procedure;
