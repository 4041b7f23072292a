//! `lensmold build` as a library function (being moved here from `cli/build.rs`).
