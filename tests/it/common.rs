//! Helpers every end-to-end test module shares.

use std::path::{Path, PathBuf};
use std::process::Command;

use shri_cases::{CaseRun, Scenario};
use shri_dynamics::Model;

/// The repository's root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(".."))
}

/// `scenarios/`.
pub fn scenarios_dir() -> PathBuf {
    root().join("scenarios")
}

/// `scenarios/<name>.toml`.
pub fn scenario(name: &str) -> PathBuf {
    scenarios_dir().join(format!("{name}.toml"))
}

/// The text of `scenarios/<name>.toml`.
pub fn text(name: &str) -> String {
    std::fs::read_to_string(scenario(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `scenarios/<name>.toml` and its robot.
pub fn load(name: &str) -> (Scenario, Model) {
    shri_cases::load(&scenario(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs a scenario (its runner by controller kind).
pub fn run(s: &Scenario, model: &Model) -> CaseRun {
    shri_cases::run(s, model).unwrap_or_else(|e| panic!("{}: {e}", s.name))
}

/// Runs a scenario's text (a bundled robot).
pub fn run_text(text: &str) -> Result<CaseRun, shri_cases::CaseError> {
    let (s, model) = shri_cases::parse(text)?;
    shri_cases::run(&s, &model)
}

/// A metric of a run, which must be there.
pub fn metric(r: &CaseRun, name: &str) -> f64 {
    r.metrics
        .get(name)
        .unwrap_or_else(|| panic!("no metric {name}"))
}

/// A fresh temporary folder for one test's outputs.
pub fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shri-it-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
    d
}

/// The command line under test.
pub fn shri() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_shri-cli"));
    // the tests read the bridge nodes' default log (e.g. "first command")
    c.env_remove("SHRI_LOG");
    c
}

/// The numbers of a metrics.json.
pub fn metrics_json(dir: &Path) -> serde_json::Value {
    let p = dir.join("metrics.json");
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Tests that measure wall-clock deadlines run alone ([`alone`]); every
/// other test holds a shared guard ([`shared`]) while it runs. One test
/// binary runs its tests on parallel threads: without this a real-time
/// bridge test would share the two cores of a CI machine with a sweep on
/// rayon and see deadlines missed that no real rig would miss.
static CPU: std::sync::RwLock<()> = std::sync::RwLock::new(());

/// The guard of a test that measures time: no other test runs meanwhile.
pub fn alone() -> std::sync::RwLockWriteGuard<'static, ()> {
    CPU.write().unwrap_or_else(|e| e.into_inner())
}

/// The guard of every other test (they run in parallel with each other).
pub fn shared() -> std::sync::RwLockReadGuard<'static, ()> {
    CPU.read().unwrap_or_else(|e| e.into_inner())
}

/// Builds `s` (with `[safety]`), runs it once counting allocations, and
/// returns their number with the filter's counters as metrics.
pub fn filtered_run_allocations(s: &Scenario, model: &Model) -> (usize, shri_plant::Metrics) {
    let sys = shri_cases::system::build(s, model).unwrap();
    let stats = sys.safety.clone().expect("the filter is in the loop");
    let mut sim = sys.simulation().unwrap();
    let (n, r) = shri_core::testing::allocations_with(|| sim.run());
    r.unwrap();
    let mut m = shri_plant::Metrics::default();
    stats.insert_into(&mut m);
    (n, m)
}
