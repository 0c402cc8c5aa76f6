//! The `shri` command line, built inside shri-tests for the end-to-end
//! tests to spawn (the same [`shri::main`] as the `shri` binary).

fn main() -> std::process::ExitCode {
    shri::main()
}
