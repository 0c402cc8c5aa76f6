//! `cargo xtask python [--release] [-- PYTEST_ARGS…]`: the Python suite.
//!
//! 1. a virtual environment in `target/python-venv` (made once, by
//!    `SHRI_PYTHON` or `python3 -m venv`), with the pinned requirements of
//!    the Python package's `requirements-test.txt` (installed again only
//!    when that file changes);
//! 2. the module built by maturin into it (`maturin develop`: a debug
//!    build, enough for the tests; `--release` for timing), in the same
//!    target folder and with the same `RUSTFLAGS` as the Rust suite, so
//!    the dependencies it shares with the workspace build are reused;
//! 3. pytest on the package's `tests/`, with `SHRI_CLI` naming the `shri`
//!    binary the bit-for-bit comparisons run (the end-to-end tests' build
//!    of it when there is one, else `cargo build` of the `shri` binary).
//!
//! The package is found as the workspace member with a `pyproject.toml`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::workspace::Workspace;
use crate::{Result, cargo, run};

/// The interpreter that makes the virtual environment.
fn base_python() -> String {
    std::env::var("SHRI_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// The member folder holding `pyproject.toml`.
fn package_dir(ws: &Workspace) -> Result<PathBuf> {
    let found: Vec<&Path> = ws
        .members
        .iter()
        .map(|m| m.dir.as_path())
        .filter(|d| d.join("pyproject.toml").is_file())
        .collect();
    match found.as_slice() {
        [one] => Ok(one.to_path_buf()),
        [] => Err("no workspace member has a pyproject.toml".into()),
        more => Err(format!("several members have a pyproject.toml: {more:?}")),
    }
}

/// The virtual environment, made and provisioned when needed.
fn venv(ws: &Workspace, package: &Path) -> Result<PathBuf> {
    let dir = ws.target_dir.join("python-venv");
    let python = dir.join("bin").join("python");
    if !python.is_file() {
        let base = base_python();
        run(Command::new(&base).args(["-m", "venv"]).arg(&dir)).map_err(|e| {
            format!(
                "{e}\nthe Python suite needs CPython ≥ 3.9 with venv and pip \
                 ({base}; another interpreter with SHRI_PYTHON=…)"
            )
        })?;
    }
    let req = package.join("requirements-test.txt");
    let wanted = std::fs::read_to_string(&req).map_err(|e| format!("{}: {e}", req.display()))?;
    let stamp = dir.join("requirements-test.installed");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(wanted.as_str()) {
        run(Command::new(&python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
                "-r",
            ])
            .arg(&req))?;
        std::fs::write(&stamp, &wanted).map_err(|e| format!("{}: {e}", stamp.display()))?;
    }
    Ok(dir)
}

/// The `shri` binary for the comparisons: the end-to-end tests' build
/// (`shri-cli`, made by the Rust suite) or the `shri` binary's.
fn shri_cli(ws: &Workspace) -> Result<PathBuf> {
    for name in ["shri-cli", "shri"] {
        let p = ws.target_dir.join("debug").join(name);
        if p.is_file() {
            return Ok(p);
        }
    }
    let owner = ws.bin_owner("shri")?;
    run(cargo().args(["build", "-p", &owner.package, "--bin", "shri"]))?;
    Ok(ws.target_dir.join("debug").join("shri"))
}

/// `cargo xtask python [--release] [-- PYTEST_ARGS…]`.
pub(crate) fn python(ws: &Workspace, args: &[String]) -> Result<()> {
    let (ours, pytest_args) = match args.iter().position(|a| a == "--") {
        Some(i) => (&args[..i], &args[i + 1..]),
        None => (args, &args[args.len()..]),
    };
    let mut release = false;
    for a in ours {
        match a.as_str() {
            "--release" => release = true,
            other => {
                return Err(format!(
                    "python: unknown argument {other} (--release, -- PYTEST_ARGS)"
                ));
            }
        }
    }
    let package = package_dir(ws)?;
    let env = venv(ws, &package)?;
    let bin = env.join("bin");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut develop = Command::new(bin.join("maturin"));
    develop
        .args(["develop", "--manifest-path"])
        .arg(package.join("Cargo.toml"))
        .env("VIRTUAL_ENV", &env)
        .env("PATH", &path)
        .env("CARGO_TARGET_DIR", &ws.target_dir);
    if release {
        develop.arg("--release");
    }
    run(&mut develop)?;
    let cli = shri_cli(ws)?;
    run(Command::new(bin.join("python"))
        .args(["-m", "pytest", "-q"])
        .arg(package.join("tests"))
        .args(pytest_args)
        .env("VIRTUAL_ENV", &env)
        .env("PATH", &path)
        .env("SHRI_CLI", &cli))
}
