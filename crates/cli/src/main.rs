//! The `shri` binary: [`shri::main`].

fn main() -> std::process::ExitCode {
    shri::main()
}
