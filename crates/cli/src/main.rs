//! The `shri` binary: [`shri::main`], on the bridge's zenoh runtime
//! ([`shri_bridge_zenoh::rt::ZENOH_RUNTIME`]) unless `ZENOH_RUNTIME` is
//! set.

fn main() -> std::process::ExitCode {
    if std::env::var_os("ZENOH_RUNTIME").is_none() {
        // SAFETY: the first statement of `main`: no other thread exists
        // yet that could read or write the environment (zenoh reads it
        // when its first session opens, later).
        #[allow(unsafe_code)]
        unsafe {
            std::env::set_var("ZENOH_RUNTIME", shri_bridge_zenoh::rt::ZENOH_RUNTIME);
        }
    }
    shri::main()
}
