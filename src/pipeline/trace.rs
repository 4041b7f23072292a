//! `lensmold trace` as a library function (being moved here from `cli/trace.rs`).
