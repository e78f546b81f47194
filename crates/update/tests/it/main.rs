//! Integration tests of ilc-update: the program against independent solutions (normal
//! equations, the other formulation, closed forms) and the envelope against finite
//! differences and direct evaluation of the performance model.

mod envelope;
mod gate;
mod learning;
mod problems;
mod random;
mod reference;
