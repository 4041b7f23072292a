//! Exact geometry: the lens cell closed forms, the cast lens array and the mold as B-reps.
pub mod cell;
