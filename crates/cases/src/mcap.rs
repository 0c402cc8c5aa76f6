//! `trace.mcap` beside `trace.csv` (feature `mcap`; `shri sim --mcap`,
//! `shri repro --mcap`): the run's columns as ROS 2 topics in an MCAP file
//! with the `ros2` profile, for Foxglove, the ros2 bag tools and Rerun
//! (the topics and their layout: [`shri_ros2::mcap`]). Read back from the
//! CSV just written, whose numbers are the shortest strings that parse to
//! the same `f64`: the MCAP holds the trace's values exactly.

use std::path::{Path, PathBuf};

use crate::CaseError;

/// A `trace.csv` header cell `name [unit]` → (name, unit).
fn column(cell: &str) -> (String, String) {
    match cell.rsplit_once(" [") {
        Some((n, u)) => (n.to_owned(), u.trim_end_matches(']').to_owned()),
        None => (cell.to_owned(), String::new()),
    }
}

/// Writes `mcap` from the trace `csv`; the messages written.
///
/// # Errors
/// I/O, a malformed CSV (naming the line), the MCAP writer's.
pub fn csv_to_mcap(csv: &Path, mcap: &Path) -> Result<u64, CaseError> {
    let io = |p: &Path, e: &dyn std::fmt::Display| CaseError(format!("{}: {e}", p.display()));
    let text = std::fs::read_to_string(csv).map_err(|e| io(csv, &e))?;
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| io(csv, &"empty"))?;
    let columns: Vec<(String, String)> = header.split(',').map(column).collect();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (i, l) in lines.enumerate() {
        let row = l
            .split(',')
            .map(str::parse::<f64>)
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| io(csv, &format!("line {}: {e}", i + 2)))?;
        rows.push(row);
    }
    let f = std::fs::File::create(mcap).map_err(|e| io(mcap, &e))?;
    shri_ros2::mcap::write_trace(
        std::io::BufWriter::new(f),
        &columns,
        rows.iter().map(Vec::as_slice),
    )
    .map_err(|e| io(mcap, &e))
}

/// `dir/trace.mcap` from `dir/trace.csv`, and, `below`, the same in
/// every folder below `dir` that has one (a reproduction's cases); the
/// files written.
///
/// # Errors
/// As [`csv_to_mcap`].
pub fn write_beside(dir: &Path, below: bool) -> Result<Vec<PathBuf>, CaseError> {
    let mut out = Vec::new();
    let csv = dir.join("trace.csv");
    if csv.is_file() {
        let m = dir.join("trace.mcap");
        csv_to_mcap(&csv, &m)?;
        out.push(m);
    }
    if !below {
        return Ok(out);
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        let mut sub: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.is_dir())
            .collect();
        sub.sort();
        for d in sub {
            out.extend(write_beside(&d, true)?);
        }
    }
    Ok(out)
}
