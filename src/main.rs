//! The `lensmold` executable: parse arguments, run, map the outcome to an exit code.
fn main() -> std::process::ExitCode {
    lensmold::cli::main()
}
