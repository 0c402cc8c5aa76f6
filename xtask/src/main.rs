//! `cargo xtask`: the project's automation, as plain functions over
//! processes (no dependency on the project's crates).
//!
//! ```text
//! cargo xtask ci       fmt check, clippy -D warnings, all tests, docs -D warnings,
//!                      every crate built and tested on its own
//! cargo xtask test     all tests of the workspace (unit, integration, doc)
//! cargo xtask bench    criterion benches of shri-dynamics + `shri dynamics bench` summaries
//! cargo xtask repro    the main job: runs the reproduction and writes out/repro/
//! cargo xtask conformance [ROBOTS_DIR]
//!                      opt-in: compare `shri dynamics eval` with Pinocchio
//!                      (needs Python and `pip install pin numpy`)
//! ```

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

type Result<T> = std::result::Result<T, String>;

/// Workspace members, each built and tested on its own by `ci`.
const CRATES: &[&str] = &["shri-core", "shri-dynamics", "shri-plant", "shri"];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("$ {}", render(cmd));
    let status = cmd
        .current_dir(root())
        .status()
        .map_err(|e| format!("{}: {e}", render(cmd)))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`{}` failed ({status})", render(cmd)))
    }
}

fn output(cmd: &mut Command) -> Result<String> {
    eprintln!("$ {}", render(cmd));
    let out = cmd
        .current_dir(root())
        .output()
        .map_err(|e| format!("{}: {e}", render(cmd)))?;
    if !out.status.success() {
        return Err(format!(
            "`{}` failed: {}",
            render(cmd),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

fn render(cmd: &Command) -> String {
    let mut s = cmd.get_program().to_string_lossy().into_owned();
    for a in cmd.get_args() {
        s.push(' ');
        s.push_str(&a.to_string_lossy());
    }
    s
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn test() -> Result<()> {
    run(cargo().args(["test", "--workspace", "--all-targets"]))?;
    run(cargo().args(["test", "--workspace", "--doc"]))
}

fn ci() -> Result<()> {
    run(cargo().args(["fmt", "--all", "--", "--check"]))?;
    run(cargo().args([
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ]))?;
    test()?;
    run(cargo()
        .args(["doc", "--workspace", "--no-deps"])
        .env("RUSTDOCFLAGS", "-D warnings"))?;
    for krate in CRATES {
        // each crate alone: its own feature set, its own dependencies
        run(cargo().args(["test", "-p", krate]))?;
    }
    // optional features of single crates
    run(cargo().args(["test", "-p", "shri-plant", "--all-features"]))?;
    run(cargo().args([
        "clippy",
        "-p",
        "shri-plant",
        "--all-targets",
        "--all-features",
        "--",
        "-D",
        "warnings",
    ]))?;
    run(cargo().args([
        "bench",
        "-p",
        "shri-dynamics",
        "-p",
        "shri-plant",
        "--no-run",
    ]))?;
    Ok(())
}

fn shri_release() -> Result<PathBuf> {
    run(cargo().args(["build", "--release", "-p", "shri"]))?;
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    let target = if target.is_absolute() {
        target
    } else {
        root().join(target)
    };
    Ok(target.join("release/shri"))
}

fn bench() -> Result<()> {
    run(cargo().args(["bench", "-p", "shri-dynamics", "-p", "shri-plant"]))?;
    let shri = shri_release()?;
    let mut urdfs = vec![root().join("crates/dynamics/robots/arm7.urdf")];
    let shared = root().join("../shared/robots");
    for f in ["iiwa14.urdf", "g1_29dof.urdf"] {
        if shared.join(f).exists() {
            urdfs.push(shared.join(f));
        }
    }
    for u in urdfs {
        let out = output(
            Command::new(&shri)
                .args(["dynamics", "bench", "--json", "--urdf"])
                .arg(&u),
        )?;
        print!("{out}");
    }
    Ok(())
}

fn repro() -> Result<()> {
    let shri = shri_release()?;
    let out_dir = root().join("out/repro");
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let robots = [
        "rrp",
        "two_link_ch3",
        "two_link_ch4",
        "two_link_ch5",
        "two_link_ch6",
        "arm7",
        "tree",
    ];
    let mut report = String::from(
        "# shri reproduction report\n\nStage 1 (dynamics foundation): every robot of the thesis's case studies, \
         evaluated by `shri dynamics eval` on seeded samples (`<robot>.out.json`, schema version 1), checked by \
         `shri dynamics check` and timed by `shri dynamics bench`. The case studies of chapters 2–6 are added to \
         this report as their issues land.\n\n## Timing (mean ns per call)\n\n\
         | robot | DoF | fk | jacobian | rnea | crba | coriolis | gravity | aba |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut checks = String::from(
        "\n## Self-consistency (20 seeded states each)\n\n\
         | robot | min λ(M) ratio | RNEA∘ABA residual | Ṁ − 2C skew residual | power balance residual |\n|---|---|---|---|---|\n",
    );
    for r in robots {
        let urdf = root().join(format!("crates/dynamics/robots/{r}.urdf"));
        let inp = out_dir.join(format!("{r}.in.json"));
        let outp = out_dir.join(format!("{r}.out.json"));
        run(Command::new(&shri)
            .args([
                "dynamics",
                "sample",
                "--samples",
                "20",
                "--seed",
                "1",
                "--urdf",
            ])
            .arg(&urdf)
            .arg("--out")
            .arg(&inp))?;
        run(Command::new(&shri)
            .args(["dynamics", "eval", "--urdf"])
            .arg(&urdf)
            .arg("--inputs")
            .arg(&inp)
            .arg("--out")
            .arg(&outp))?;
        let b = output(
            Command::new(&shri)
                .args(["dynamics", "bench", "--json", "--calls", "20000", "--urdf"])
                .arg(&urdf),
        )?;
        let c = output(
            Command::new(&shri)
                .args(["dynamics", "check", "--json", "--urdf"])
                .arg(&urdf),
        )?;
        // tiny extraction from the flat JSON objects the CLI prints
        let field = |doc: &str, k: &str| -> String {
            doc.split(&format!("\"{k}\":"))
                .nth(1)
                .and_then(|t| t.split([',', '}']).next())
                .unwrap_or("?")
                .to_string()
        };
        let get = |k: &str| field(&b, k);
        let sci = |k: &str| {
            field(&c, k)
                .parse::<f64>()
                .map(|v| format!("{v:.2e}"))
                .unwrap_or_else(|_| "?".into())
        };
        checks.push_str(&format!(
            "| {r} | {} | {} | {} | {} |\n",
            sci("min_mass_eigen_ratio"),
            sci("max_rnea_aba_rel"),
            sci("max_skew_rel"),
            sci("max_power_rel")
        ));
        report.push_str(&format!(
            "| {r} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            get("nv"),
            get("fk"),
            get("jacobian"),
            get("rnea"),
            get("crba"),
            get("coriolis"),
            get("gravity"),
            get("aba")
        ));
    }
    report.push_str("\nTimes are mean ns per call on this machine (`shri dynamics bench`, 20 000 calls, seed 42).\n");
    report.push_str(&checks);
    report.push_str(
        "\nResiduals are relative (see `shri dynamics check --help`); the skew and power residuals use central \
         differences with h = 1e-6, so about 1e-9 is their floor.\n",
    );
    report.push_str("\n## Baseline simulations\n\n");
    for case in ["ct-pd-two-link", "ct-pd-rrp-motors"] {
        let dir = out_dir.join(case);
        run(Command::new(&shri)
            .args(["repro", "--case", case, "--out"])
            .arg(&dir)
            .arg("--scenarios")
            .arg(root().join("scenarios")))?;
        report.push_str(&format!(
            "* `{case}` (scenarios/{case}.toml): `{case}/trace.csv`, `{case}/metrics.json`, \
             ![positions]({case}/positions.png) ![inputs]({case}/inputs.png)\n"
        ));
    }
    let path = out_dir.join("REPORT.md");
    std::fs::write(&path, report).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn conformance(dir: Option<String>) -> Result<()> {
    let shri = shri_release()?;
    let dir = dir.unwrap_or_else(|| "../shared/robots".into());
    run(Command::new("bash")
        .arg("tools/conformance/run.sh")
        .arg(dir)
        .env("SHRI", shri))
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_default();
    let r = match task.as_str() {
        "ci" => ci(),
        "test" => test(),
        "bench" => bench(),
        "repro" => repro(),
        "conformance" => conformance(args.next()),
        _ => Err("usage: cargo xtask <ci|test|bench|repro|conformance [ROBOTS_DIR]>".into()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
