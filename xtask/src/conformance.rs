//! `cargo xtask conformance`: every URDF below a folder through `shri
//! dynamics info` (loaded or refused, its warnings) and, when a Python can
//! `import pinocchio, numpy`, through tools/conformance (make_inputs.py →
//! pinocchio_ref.py → `shri dynamics eval` → compare.py) → OUT/summary.md,
//! summary.json. Opt-in: without Pinocchio, one line says so and the load
//! table is still written. Refusals are listed, not failures; it fails when
//! a compared robot fails a check, when `shri dynamics eval` fails on a
//! robot `info` loaded, or when the reference or compare.py crash (a URDF
//! Pinocchio cannot model is skipped).
//!
//! The contract with `shri`: `dynamics info --urdf F [--mimic coupled]`
//! exits 0 when it loads F and prints `robot NAME : N joints, …` first,
//! else its stderr has a line `error: F: REASON`; every stderr line starting
//! `warning: ` is a warning. `dynamics eval --urdf F --inputs IN --out OUT`
//! exits 0 after writing OUT.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::str::FromStr;

use serde_json::{Value, json};

use crate::workspace::Workspace;
use crate::{Result, render, shri_binary};

const USAGE: &str = "usage: cargo xtask conformance [--corpus DIR | DIR] [--out DIR] [--samples N] \
                     [--seed S] [--mimic independent|coupled|both] [--rtol X] [--atol X]";

struct Options {
    corpus: PathBuf,
    out: PathBuf,
    samples: usize,
    seed: u64,
    /// independent, coupled, or both (with `<mimic>` tags both, else independent)
    mimic: String,
    rtol: f64,
    atol: f64,
}

/// The value after flag `a`, parsed and accepted by `ok`.
fn value<T: FromStr>(a: &str, v: Option<&String>, ok: fn(&T) -> bool, what: &str) -> Result<T> {
    let v = v.and_then(|v| v.parse().ok()).filter(ok);
    v.ok_or_else(|| format!("{a} needs {what}\n{USAGE}"))
}

fn options(ws: &Workspace, args: &[String]) -> Result<Options> {
    let cwd = std::env::current_dir().map_err(|e| e.to_string())?;
    let mut o = Options {
        corpus: ws.root.join("../shared/robots"),
        out: ws.target_dir.join("conformance"),
        samples: 20,
        seed: 0,
        mimic: "both".into(),
        rtol: 1e-8,
        atol: 1e-10,
    };
    let any: fn(&String) -> bool = |_| true;
    let tol: fn(&f64) -> bool = |x| x.is_finite() && *x >= 0.0;
    let mode: fn(&String) -> bool = |m| ["independent", "coupled", "both"].contains(&m.as_str());
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--corpus" => o.corpus = cwd.join(value(a, it.next(), any, "a folder")?),
            "--out" => o.out = cwd.join(value(a, it.next(), any, "a folder")?),
            "--samples" => o.samples = value(a, it.next(), |n| *n >= 1, "a whole number ≥ 1")?,
            "--seed" => o.seed = value(a, it.next(), |_| true, "a whole number")?,
            "--rtol" => o.rtol = value(a, it.next(), tol, "a number ≥ 0")?,
            "--atol" => o.atol = value(a, it.next(), tol, "a number ≥ 0")?,
            "--mimic" => o.mimic = value(a, it.next(), mode, "independent, coupled or both")?,
            dir if !dir.starts_with('-') => o.corpus = cwd.join(dir),
            other => return Err(format!("conformance: unknown option '{other}'\n{USAGE}")),
        }
    }
    o.corpus = o.corpus.canonicalize().unwrap_or_else(|_| o.corpus.clone());
    Ok(o)
}

/// Every `*.urdf` below `dir` (symbolic links to files followed, to
/// folders not), sorted by path.
fn find_urdfs(dir: &Path) -> Result<Vec<PathBuf>> {
    let (mut out, mut todo) = (Vec::new(), vec![dir.to_path_buf()]);
    while let Some(d) = todo.pop() {
        for entry in std::fs::read_dir(&d).map_err(|e| format!("{}: {e}", d.display()))? {
            let entry = entry.map_err(|e| format!("{}: {e}", d.display()))?;
            let (path, kind) = (entry.path(), entry.file_type().map_err(|e| e.to_string())?);
            if kind.is_dir() {
                todo.push(path);
            } else if path.extension().is_some_and(|e| e == "urdf") && path.is_file() {
                out.push(path);
            }
        }
    }
    out.sort();
    if out.is_empty() {
        return Err(format!("conformance: no *.urdf under {}", dir.display()));
    }
    Ok(out)
}

/// `path` relative to `base`, `/`-separated.
fn relative(path: &Path, base: &Path) -> String {
    let rel = path.strip_prefix(base).unwrap_or(path).to_string_lossy();
    rel.replace(std::path::MAIN_SEPARATOR, "/")
}

/// A file name per URDF: its stem, or where two URDFs share a stem, its
/// relative path without `.urdf`, `/` → `__`.
fn file_keys(rels: &[String]) -> Vec<String> {
    let stem = |r: &str| {
        let name = r.rsplit('/').next().unwrap_or(r);
        name.strip_suffix(".urdf").unwrap_or(name).to_string()
    };
    let mut count = BTreeMap::new();
    for r in rels {
        *count.entry(stem(r)).or_insert(0) += 1;
    }
    rels.iter()
        .map(|r| match count[&stem(r)] {
            1 => stem(r),
            _ => r.strip_suffix(".urdf").unwrap_or(r).replace('/', "__"),
        })
        .collect()
}

/// Whether a URDF's text has a `<mimic>` element (outside comments; not
/// Gazebo's `<mimicJoint>`).
fn has_mimic(text: &str) -> bool {
    let mut rest = text;
    let mut plain = String::new();
    while let Some(i) = rest.find("<!--") {
        plain.push_str(&rest[..i]);
        rest = rest[i..].find("-->").map_or("", |j| &rest[i + j + 3..]);
    }
    plain.push_str(rest);
    plain.match_indices("<mimic").any(|(i, m)| {
        let next = plain[i + m.len()..].chars().next();
        next.is_some_and(|c| c.is_whitespace() || c == '/' || c == '>')
    })
}

/// `error: PATH: REASON` → `REASON`: the first `error: ` line of `stderr`
/// without the prefix and the path; else its last line.
fn error_reason(stderr: &str, path: &str) -> String {
    let line = stderr
        .lines()
        .find_map(|l| l.strip_prefix("error: "))
        .or_else(|| stderr.lines().rev().find(|l| !l.trim().is_empty()))
        .unwrap_or("no message")
        .trim();
    strip_path(line, path).to_string()
}

/// `s` without a leading `path: ` (or another file's: `/a/b.json: `).
fn strip_path<'a>(s: &'a str, path: &str) -> &'a str {
    let rest = s.strip_prefix(path).and_then(|r| r.strip_prefix(": "));
    let file =
        |(head, rest): (&str, &'a str)| (head.contains('/') && !head.contains(' ')).then_some(rest);
    rest.or_else(|| s.split_once(": ").and_then(file))
        .unwrap_or(s)
}

/// The `warning: ` lines of `stderr`.
fn warnings(stderr: &str) -> Vec<String> {
    let lines = stderr.lines().filter(|l| l.starts_with("warning: "));
    lines.map(str::to_string).collect()
}

/// The kind of a warning: without `warning: ` and the path, quoted names
/// → `'…'`, numbers → `#`, at most 70 characters.
fn warning_kind(line: &str, path: &str) -> String {
    let text = strip_path(line.strip_prefix("warning: ").unwrap_or(line), path);
    let (mut out, mut chars, mut prev) = (String::new(), text.chars().peekable(), ' ');
    while let Some(c) = chars.next() {
        if matches!(c, '\'' | '"' | '`') {
            let body: String = chars.by_ref().take_while(|&d| d != c).collect();
            out.push(c);
            out.push_str(if body.is_empty() { "" } else { "…" });
            out.push(c);
            prev = c;
        } else if (c.is_ascii_digit()
            || (c == '-' && chars.peek().is_some_and(char::is_ascii_digit)))
            && !(prev.is_alphanumeric() || prev == '_')
        {
            while chars
                .peek()
                .is_some_and(|d| d.is_ascii_alphanumeric() || matches!(d, '.' | '-' | '+' | '_'))
            {
                chars.next();
            }
            out.push('#');
            prev = '#';
        } else {
            out.push(c);
            prev = c;
        }
    }
    shorten(&out, 70)
}

/// The distinct kinds of `warnings`, most frequent first.
fn kinds(warnings: &[String], path: &str) -> Vec<(String, usize)> {
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    for w in warnings {
        *count.entry(warning_kind(w, path)).or_insert(0) += 1;
    }
    let mut v: Vec<_> = count.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    v
}

fn shorten(s: &str, max: usize) -> String {
    let s = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if s.chars().count() <= max {
        s
    } else {
        s.chars().take(max - 1).collect::<String>() + "…"
    }
}

/// `robot NAME : N joints, …` (the first line of `shri dynamics info`) →
/// (NAME, N).
fn parse_info(stdout: &str) -> (Option<String>, Option<usize>) {
    let Some(rest) = stdout.lines().next().and_then(|l| l.strip_prefix("robot ")) else {
        return (None, None);
    };
    let Some((name, tail)) = rest.split_once(" : ") else {
        return (Some(rest.trim().to_string()), None);
    };
    let nv = tail.split_whitespace().next().and_then(|n| n.parse().ok());
    (Some(name.trim().to_string()), nv)
}

/// compare.py's `--json` summary.
#[derive(Clone, Debug, PartialEq)]
struct Cmp {
    passed: usize,
    failed: usize,
    /// The largest error over all quantities as a fraction of its element's
    /// tolerance `max(atol, rtol · |reference|)` (≤ 1 passes), and its
    /// quantity. (The relative error alone is large on entries near zero,
    /// where `atol` rules.)
    worst: Option<(f64, String)>,
    failed_checks: Vec<String>,
    /// What was left out, and why (`qdd_aba` where M(q) is singular).
    left_out: Option<String>,
}

fn parse_compare(v: &Value) -> Result<Cmp> {
    let count = |k: &str| {
        v[k].as_u64()
            .map(|n| n as usize)
            .ok_or_else(|| format!("compare.py --json: no '{k}'"))
    };
    let checks = v["checks"]
        .as_array()
        .ok_or("compare.py --json: no 'checks'")?;
    let mut worst: Option<(f64, String)> = None;
    let mut failed_checks = Vec::new();
    for c in checks {
        let name = c["name"].as_str().unwrap_or("?").to_string();
        if c["ok"].as_bool() != Some(true) {
            failed_checks.push(name.clone());
        }
        if let Some(r) = c["max_err_over_tol"].as_f64()
            && worst.as_ref().is_none_or(|(w, _)| r > *w)
        {
            worst = Some((r, name));
        }
    }
    let (passed, failed) = (count("passed")?, count("failed")?);
    Ok(Cmp {
        passed,
        failed,
        worst,
        failed_checks,
        left_out: None,
    })
}

/// The Pinocchio side of a row.
#[derive(Clone, Debug, Default, PartialEq)]
enum Verdict {
    /// Not compared: shri refused the URDF.
    #[default]
    None,
    Matched(Cmp),
    Failed(String, Option<Cmp>),
    Skipped(String),
}

/// One URDF in one mimic mode.
#[derive(Clone, Debug, Default, PartialEq)]
struct Row {
    file: String,
    mode: &'static str,
    robot: Option<String>,
    nv: Option<usize>,
    /// `None`: loaded; else the reason of the refusal.
    refused: Option<String>,
    warnings: Vec<String>,
    kinds: Vec<(String, usize)>,
    verdict: Verdict,
}

/// `s` in a Markdown table cell (`|` and `<` escaped).
fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('<', "\\<").replace('\n', " ")
}

impl Row {
    fn load_cell(&self) -> String {
        let refused = |r: &String| format!("**refused**: {}", md_cell(&shorten(r, 110)));
        self.refused.as_ref().map_or("loaded".into(), refused)
    }

    fn warnings_cell(&self) -> String {
        let mut s = self.warnings.len().to_string();
        for (k, (kind, n)) in self.kinds.iter().enumerate() {
            s.push_str(if k == 0 { ": " } else { "; " });
            s.push_str(&format!("{n}× {}", md_cell(kind)));
        }
        s
    }

    fn pinocchio_cells(&self) -> (String, String) {
        let checks = |c: &Cmp| {
            let out = c.left_out.as_ref().map(|w| format!(" ({w})"));
            format!(
                "{}/{} checks{}",
                c.passed,
                c.passed + c.failed,
                out.unwrap_or_default()
            )
        };
        let worst = |c: &Cmp| c.worst.as_ref().map(|(r, q)| format!("{r:.1e} (`{q}`)"));
        let (cell, worst) = match &self.verdict {
            Verdict::None => ("–".into(), None),
            Verdict::Matched(c) => (checks(c), worst(c)),
            Verdict::Failed(why, Some(c)) => (format!("**{}**: {why}", checks(c)), worst(c)),
            Verdict::Failed(why, None) => (format!("**{why}**"), None),
            Verdict::Skipped(why) => (format!("skipped: {why}"), None),
        };
        (md_cell(&shorten(&cell, 150)), worst.unwrap_or("–".into()))
    }

    fn to_json(&self) -> Value {
        let (result, reason, cmp) = match &self.verdict {
            Verdict::None => (None, None, None),
            Verdict::Matched(c) => (Some("matched"), None, Some(c)),
            Verdict::Failed(r, c) => (Some("failed"), Some(r), c.as_ref()),
            Verdict::Skipped(r) => (Some("skipped"), Some(r), None),
        };
        let cmp = cmp.map(|c| {
            json!({"checks_passed": c.passed, "checks_total": c.passed + c.failed,
                "failed_checks": c.failed_checks, "left_out": c.left_out,
                "worst_err_over_tol": c.worst.as_ref().map(|w| w.0),
                "worst_quantity": c.worst.as_ref().map(|w| &w.1)})
        });
        let kinds: Vec<Value> = self
            .kinds
            .iter()
            .map(|(k, n)| json!({"kind": k, "count": n}))
            .collect();
        json!({"file": self.file, "mode": self.mode, "robot": self.robot, "nv": self.nv,
            "loaded": self.refused.is_none(), "refused_reason": self.refused,
            "warnings": {"count": self.warnings.len(), "kinds": kinds},
            "pinocchio": result, "reason": reason, "comparison": cmp})
    }
}

/// (loaded, refused, matched, failed, skipped), counted per row.
fn totals(rows: &[Row]) -> [usize; 5] {
    let mut t = [0; 5];
    for r in rows {
        let k = match r.verdict {
            Verdict::None => 1, // refused (the others are loaded)
            Verdict::Matched(_) => 2,
            Verdict::Failed(..) => 3,
            Verdict::Skipped(_) => 4,
        };
        t[0] += usize::from(k > 1);
        t[k] += 1;
    }
    t
}

fn last_line(rows: &[Row]) -> String {
    let [l, r, p, f, s] = totals(rows);
    format!("conformance: {l} loaded, {r} refused, {p} matched Pinocchio, {f} failed, {s} skipped")
}

fn table(rows: &[Row]) -> String {
    let mut md = String::from(
        "| file | robot | mimic | shri | nv | warnings | Pinocchio | worst error / tolerance |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (pin, worst) = r.pinocchio_cells();
        md.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} | {pin} | {worst} |\n",
            md_cell(&r.file),
            md_cell(r.robot.as_deref().unwrap_or("–")),
            r.mode,
            r.load_cell(),
            r.nv.map_or("–".into(), |n| n.to_string()),
            r.warnings_cell(),
        ));
    }
    md
}

/// `secs` since the Unix epoch as `YYYY-MM-DD HH:MM UTC` (civil calendar).
fn utc(secs: u64) -> String {
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    let z = days + 719_468; // Howard Hinnant's civil_from_days
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let (hh, mm) = (rem / 3600, rem % 3600 / 60);
    format!("{y:04}-{m:02}-{d:02} {hh:02}:{mm:02} UTC")
}

/// A Python that imports pinocchio and numpy; Pinocchio's version.
struct Python {
    exe: PathBuf,
    pinocchio: String,
}

/// `$PYTHON` (default python3), else target/python-venv's; why not.
fn find_python(ws: &Workspace) -> std::result::Result<Python, String> {
    let first = std::env::var_os("PYTHON").map_or_else(|| PathBuf::from("python3"), PathBuf::from);
    let venv = ws.target_dir.join("python-venv/bin/python");
    let mut why = Vec::new();
    for exe in std::iter::once(first).chain(venv.is_file().then_some(venv)) {
        const PROBE: &str = "import pinocchio, numpy; print(pinocchio.__version__)";
        match Command::new(&exe).args(["-c", PROBE]).output() {
            Ok(out) if out.status.success() => {
                let pinocchio = String::from_utf8_lossy(&out.stdout).trim().to_string();
                return Ok(Python { exe, pinocchio });
            }
            Ok(out) => {
                let reason = error_reason(&String::from_utf8_lossy(&out.stderr), "");
                why.push(format!(
                    "{} cannot import pinocchio and numpy ({reason})",
                    exe.display()
                ));
            }
            Err(e) => why.push(format!("{}: {e}", exe.display())),
        }
    }
    Err(why.join("; ")
        + " — install them with `pip install pin numpy`, or name a Python in $PYTHON")
}

/// `cmd`'s output when it succeeds, else its exit code and [`error_reason`].
fn step(cmd: &mut Command, path: &str) -> std::result::Result<Output, (Option<i32>, String)> {
    match cmd.output() {
        Ok(o) if o.status.success() => Ok(o),
        Ok(o) => Err((
            o.status.code(),
            error_reason(&String::from_utf8_lossy(&o.stderr), path),
        )),
        Err(e) => Err((None, format!("{}: {e}", render(cmd)))),
    }
}

struct Ctx<'a> {
    o: &'a Options,
    shri: &'a Path,
    python: Option<&'a Python>,
    tools: PathBuf,
}

/// The mode of a second row for a URDF refused for its inertias: loaded
/// with `--inertia-tolerance inf`, mimic joints independent, to compare
/// with Pinocchio (which loads it unchecked) all the same.
const FORCED: &str = "independent, --inertia-tolerance inf";

/// The `shri` arguments and the file suffix of a mode.
fn mode_args(mode: &str) -> (&'static [&'static str], &'static str) {
    match mode {
        "coupled" => (&["--mimic", "coupled"], ".coupled"),
        FORCED => (&["--inertia-tolerance", "inf"], ".forced"),
        _ => (&[], ""),
    }
}

/// One URDF in one mode: load, then (with Pinocchio) the comparison.
fn run_row(cx: &Ctx<'_>, urdf: &Path, file: &str, key: &str, mode: &'static str) -> Row {
    let path = urdf.to_string_lossy().into_owned();
    let mut info = Command::new(cx.shri);
    let (extra, sfx) = mode_args(mode);
    info.args(["dynamics", "info", "--urdf"])
        .arg(urdf)
        .args(extra);
    let mut row = Row {
        file: file.to_string(),
        mode,
        ..Row::default()
    };
    match info.output() {
        Err(e) => row.refused = Some(format!("cannot run {}: {e}", render(&info))),
        Ok(out) => {
            let err = String::from_utf8_lossy(&out.stderr);
            row.warnings = warnings(&err);
            row.kinds = kinds(&row.warnings, &path);
            (row.robot, row.nv) = parse_info(&String::from_utf8_lossy(&out.stdout));
            if !out.status.success() {
                row.refused = Some(error_reason(&err, &path));
            }
        }
    }
    let wfile = cx.o.out.join(format!("{key}{sfx}.warnings.txt"));
    let _ = std::fs::remove_file(&wfile);
    if !row.warnings.is_empty() {
        let _ = std::fs::write(&wfile, row.warnings.join("\n") + "\n");
    }
    if row.refused.is_none() {
        row.verdict = match cx.python {
            None => Verdict::Skipped("no Pinocchio".into()),
            Some(py) => compare(cx, py, urdf, mode, key),
        };
    }
    row
}

/// `[&OsStr]` of paths and strings, for `Command::args`.
macro_rules! os {
    ($($a:expr),* $(,)?) => { [$(AsRef::<std::ffi::OsStr>::as_ref(&$a)),*] };
}

/// make_inputs → pinocchio_ref → shri dynamics eval → compare.py.
fn compare(cx: &Ctx<'_>, py: &Python, urdf: &Path, mode: &str, key: &str) -> Verdict {
    let path = urdf.to_string_lossy().into_owned();
    let (extra, sfx) = mode_args(mode);
    let f = |ext: &str| cx.o.out.join(format!("{key}{sfx}.{ext}"));
    let (inp, refp) = (f("in.json"), f("ref.json"));
    let (cand, cmp_json) = (f("out.json"), f("compare.json"));
    for stale in [&refp, &cand, &cmp_json, &f("compare.txt")] {
        let _ = std::fs::remove_file(stale);
    }
    let run_py = |script: &str, args: &[&std::ffi::OsStr]| {
        let mut c = Command::new(&py.exe);
        c.arg(cx.tools.join(script)).args(args);
        step(&mut c, &path)
    };
    let mimic = if mode == "coupled" {
        "coupled"
    } else {
        "independent"
    };
    let (o, m) = (cx.o, format!("--mimic={mimic}"));
    let n = format!("--samples={}", o.samples);
    let seed = format!("--seed={}", o.seed);
    let (rtol, atol) = (format!("--rtol={}", o.rtol), format!("--atol={}", o.atol));
    match run_py("make_inputs.py", &os![urdf, inp, n, seed, m]) {
        Ok(_) => {}
        Err((Some(3), why)) => return Verdict::Skipped(format!("inputs: {why}")),
        Err((_, why)) => return Verdict::Failed(format!("make_inputs.py failed: {why}"), None),
    }
    let files = os!["--urdf", urdf, "--inputs", inp, "--out"];
    let tolerance: &[&str] = if mode == FORCED { extra } else { &[] };
    let eval = |no_aba: bool| {
        let mut ev = Command::new(cx.shri);
        ev.args(["dynamics", "eval"])
            .args(files)
            .arg(&cand)
            .args(tolerance);
        if no_aba {
            ev.arg("--no-aba");
        }
        step(&mut ev, &path)
    };
    let reference = |no_aba: bool| {
        let flag: &[&std::ffi::OsStr] = if no_aba { &os!["--no-aba"] } else { &[] };
        run_py("pinocchio_ref.py", &[&files[..], &os![refp], flag].concat())
    };
    // M(q) singular (a massless subtree): forward dynamics is undefined in
    // both programs, every other field is compared
    let mut no_aba = false;
    let mut result = reference(false);
    if let Err((Some(3), why)) = &result
        && why.contains("singular")
    {
        no_aba = true;
        result = reference(true);
    }
    match result {
        Ok(_) => {}
        Err((Some(3), why)) => {
            // shri's answer beside it, for the record
            let shri = match eval(false) {
                Ok(_) => "shri eval ok".to_string(),
                Err((_, e)) => format!("shri eval failed too: {e}"),
            };
            let why = why.strip_prefix("pinocchio refused: ").unwrap_or(&why);
            return Verdict::Skipped(format!("pinocchio refused: {why} ({shri})"));
        }
        Err((_, why)) => return Verdict::Failed(format!("pinocchio_ref.py failed: {why}"), None),
    }
    if let Err((_, why)) = eval(no_aba) {
        return Verdict::Failed(format!("shri eval failed: {why}"), None);
    }
    let skip: &[&std::ffi::OsStr] = if no_aba {
        &os!["--skip", "qdd_aba"]
    } else {
        &[]
    };
    // exit status 1 = checks failed (in the JSON); its report to compare.txt in any case
    let mut c = Command::new(&py.exe);
    c.arg(cx.tools.join("compare.py"));
    let why = match c
        .args(os![cand, refp, rtol, atol, "--json", cmp_json])
        .args(skip)
        .output()
    {
        Ok(out) => {
            let _ = std::fs::write(f("compare.txt"), &out.stdout);
            error_reason(&String::from_utf8_lossy(&out.stderr), &path)
        }
        Err(e) => format!("{}: {e}", render(&c)),
    };
    let parsed = std::fs::read_to_string(&cmp_json)
        .map_err(|e| e.to_string())
        .and_then(|t| serde_json::from_str::<Value>(&t).map_err(|e| e.to_string()))
        .and_then(|v| parse_compare(&v));
    let parsed = parsed.map(|mut c| {
        let why = "qdd_aba left out: M(q) singular in both, a massless subtree";
        c.left_out = no_aba.then(|| why.to_string());
        c
    });
    match parsed {
        Ok(c) if c.failed == 0 => Verdict::Matched(c),
        Ok(c) => Verdict::Failed(format!("failed: {}", c.failed_checks.join(", ")), Some(c)),
        Err(e) => Verdict::Failed(format!("compare.py failed: {why} ({e})"), None),
    }
}

/// `cargo xtask conformance`: see the module's documentation.
pub(crate) fn conformance(ws: &Workspace, args: &[String]) -> Result<()> {
    let o = options(ws, args)?;
    let urdfs = find_urdfs(&o.corpus)?;
    let shri =
        std::env::var_os("SHRI").map_or_else(|| shri_binary(ws, "repro"), |p| Ok(p.into()))?;
    if !shri.is_file() {
        return Err(format!("conformance: no shri binary at {}", shri.display()));
    }
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let python = find_python(ws);
    if let Err(why) = &python {
        println!("conformance: the comparison with Pinocchio is skipped: {why}");
    }
    let cx = Ctx {
        o: &o,
        shri: &shri,
        python: python.as_ref().ok(),
        tools: ws.root.join("tools/conformance"),
    };
    let rels: Vec<String> = urdfs.iter().map(|u| relative(u, &o.corpus)).collect();
    let keys = file_keys(&rels);
    let mut rows = Vec::new();
    for (k, urdf) in urdfs.iter().enumerate() {
        let mimic = std::fs::read_to_string(urdf).is_ok_and(|t| has_mimic(&t));
        let modes: &[&'static str] = match o.mimic.as_str() {
            "both" if mimic => &["independent", "coupled"],
            "coupled" => &["coupled"],
            _ => &["independent"],
        };
        let mut todo = modes.to_vec();
        let mut next = 0;
        while let Some(&mode) = todo.get(next) {
            next += 1;
            let row = run_row(&cx, urdf, &rels[k], &keys[k], mode);
            let inertia = |r: &String| r.contains("inertia tensor is not positive");
            if mode == "independent" && row.refused.as_ref().is_some_and(inertia) {
                todo.push(FORCED);
            }
            let (i, n, rel, (pin, _)) = (k + 1, urdfs.len(), &rels[k], row.pinocchio_cells());
            eprintln!(
                "conformance: [{i}/{n}] {rel} ({mode}): {}; {pin}",
                row.load_cell()
            );
            rows.push(row);
        }
    }
    let (samples, seed, mimic, rtol, atol) = (o.samples, o.seed, &o.mimic, o.rtol, o.atol);
    let (corpus, out, n) = (o.corpus.display(), o.out.display(), urdfs.len());
    let command = format!(
        "cargo xtask conformance --corpus {corpus} --out {out} --samples {samples} --seed {seed} \
         --mimic {mimic} --rtol {rtol:e} --atol {atol:e}"
    );
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH);
    let date = utc(secs.map_or(0, |d| d.as_secs()));
    let pinocchio = match &python {
        Ok(p) => format!("Pinocchio {} (`{}`)", p.pinocchio, p.exe.display()),
        Err(why) => format!("no Pinocchio, the comparison is skipped: {why}"),
    };
    let default_loads = rows
        .iter()
        .filter(|r| r.mode == "independent" && r.refused.is_none())
        .count();
    let md = format!(
        "# shri dynamics conformance\n\n`{command}` on {date}: {n} URDFs under `{corpus}` (searched \
         recursively), `shri` = `{}`; {pinocchio}. {samples} samples per robot, seed {seed}; an element \
         passes when |shri − Pinocchio| ≤ max(atol {atol:e}, rtol {rtol:e} · |Pinocchio|). One row per URDF \
         and mimic mode (`--mimic both`: robots with `<mimic>` tags in both modes, schema-v2.md). \
         *shri*: `shri dynamics info` loads the URDF or refuses it (its reason); *warnings*: its \
         `warning: ` lines, by kind (all of them in `<file>.warnings.txt`); *Pinocchio*: compare.py's \
         checks passed (structure + 16 quantities), the worst error over all elements as a fraction of \
         its tolerance (≤ 1 passes) and its \
         quantity. A URDF refused for its inertias gets a second row loaded with \
         `--inertia-tolerance inf` (mode `{FORCED}`), compared all the same. Files of each row in \
         `{out}`.\n\n**{default_loads} of {n} URDFs load with the default options.**\n\n{}\n{}\n",
        shri.display(),
        table(&rows),
        last_line(&rows),
    );
    let [l, r, p, f, s] = totals(&rows);
    let doc = json!({
        "command": command, "date": date, "corpus": o.corpus, "out": o.out, "shri": shri,
        "samples": o.samples, "seed": o.seed, "mimic": mimic, "rtol": o.rtol, "atol": o.atol,
        "pinocchio": python.as_ref().ok().map(|p| p.pinocchio.clone()),
        "python": python.as_ref().ok().map(|p| p.exe.clone()),
        "skipped_because": python.as_ref().err(),
        "totals": {"loaded": l, "refused": r, "matched": p, "failed": f, "skipped": s},
        "default_loads": default_loads, "urdfs": n,
        "rows": rows.iter().map(Row::to_json).collect::<Vec<_>>(),
    });
    let write = |name: &str, text: String| {
        let p = o.out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    write("summary.md", md)?;
    let json = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
    write("summary.json", json + "\n")?;
    println!("{}\n{}", table(&rows), last_line(&rows));
    let summary = o.out.join("summary.md");
    match f {
        0 => Ok(()),
        _ => Err(format!(
            "conformance: {f} row(s) failed, see {}",
            summary.display()
        )),
    }
}

#[cfg(test)]
mod tests;
