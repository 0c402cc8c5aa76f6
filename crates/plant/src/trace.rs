//! Recorded signals (`trace.csv`) and scalar results (`metrics.json`).

use std::collections::BTreeMap;
use std::io::Write;

/// A table of named signals with units, one row per recorded time,
/// preallocated so that recording does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    names: Vec<String>,
    units: Vec<String>,
    data: Vec<f64>,
}

impl Trace {
    /// Columns `(name, unit)`, room for `capacity_rows` rows.
    pub fn new(columns: Vec<(String, String)>, capacity_rows: usize) -> Self {
        let (names, units): (Vec<String>, Vec<String>) = columns.into_iter().unzip();
        let data = Vec::with_capacity(names.len() * capacity_rows);
        Self { names, units, data }
    }

    /// Rows it has room for without allocating.
    pub fn capacity_rows(&self) -> usize {
        self.data
            .capacity()
            .checked_div(self.names.len())
            .unwrap_or(0)
    }

    /// Number of columns.
    pub fn n_columns(&self) -> usize {
        self.names.len()
    }

    /// Number of rows recorded.
    pub fn n_rows(&self) -> usize {
        self.data.len().checked_div(self.names.len()).unwrap_or(0)
    }

    /// Column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Column units.
    pub fn units(&self) -> &[String] {
        &self.units
    }

    /// Removes every row (keeps the capacity).
    pub fn clear(&mut self) {
        self.data.clear();
    }

    /// Appends a row (`row.len()` must equal the number of columns; extra
    /// entries are ignored, missing ones are NaN).
    pub fn push_row(&mut self, row: &[f64]) {
        let n = self.names.len();
        for k in 0..n {
            self.data.push(row.get(k).copied().unwrap_or(f64::NAN));
        }
    }

    /// Row `r`.
    pub fn row(&self, r: usize) -> &[f64] {
        let n = self.names.len();
        &self.data[r * n..(r + 1) * n]
    }

    /// The index of a column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The values of column `c`, one per row.
    pub fn column(&self, c: usize) -> impl Iterator<Item = f64> + '_ {
        let n = self.names.len();
        self.data.iter().skip(c).step_by(n.max(1)).copied()
    }

    /// Writes CSV: a header `name [unit]`, then one line per row with
    /// shortest round-trip numbers.
    ///
    /// # Errors
    /// The writer's I/O errors.
    pub fn write_csv<W: Write>(&self, mut w: W) -> std::io::Result<()> {
        let header: Vec<String> = self
            .names
            .iter()
            .zip(&self.units)
            .map(|(n, u)| format!("{n} [{u}]"))
            .collect();
        writeln!(w, "{}", header.join(","))?;
        for r in 0..self.n_rows() {
            let line: Vec<String> = self.row(r).iter().map(|v| format!("{v}")).collect();
            writeln!(w, "{}", line.join(","))?;
        }
        Ok(())
    }
}

/// Flat scalar results, `name → number`, written as `metrics.json`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics(pub BTreeMap<String, f64>);

impl Metrics {
    /// Sets `name` to `value`.
    pub fn insert(&mut self, name: impl Into<String>, value: f64) {
        self.0.insert(name.into(), value);
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.get(name).copied()
    }

    /// The JSON object text.
    ///
    /// # Errors
    /// The name of the first non-finite metric (JSON has no NaN).
    pub fn to_json(&self) -> Result<String, String> {
        let mut s = String::from("{\n");
        for (k, (name, v)) in self.0.iter().enumerate() {
            if !v.is_finite() {
                return Err(name.clone());
            }
            let escaped = name.replace('\\', "\\\\").replace('"', "\\\"");
            s.push_str(&format!(
                "  \"{escaped}\": {v:?}{}\n",
                if k + 1 < self.0.len() { "," } else { "" }
            ));
        }
        s.push('}');
        s.push('\n');
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_json_round_trip() {
        let mut t = Trace::new(
            vec![("t".into(), "s".into()), ("q0".into(), "rad".into())],
            2,
        );
        t.push_row(&[0.0, 0.1]);
        t.push_row(&[0.5, -1e-300]);
        assert_eq!(t.n_rows(), 2);
        assert_eq!(t.column(1).collect::<Vec<_>>(), vec![0.1, -1e-300]);
        let mut buf = Vec::new();
        t.write_csv(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "t [s],q0 [rad]");
        let back: f64 = lines[2].split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(back, -1e-300);
        let mut m = Metrics::default();
        m.insert("max_e", 0.25);
        m.insert("n", 3.0);
        assert_eq!(
            m.to_json().unwrap(),
            "{\n  \"max_e\": 0.25,\n  \"n\": 3.0\n}\n"
        );
        m.insert("bad", f64::NAN);
        assert_eq!(m.to_json().unwrap_err(), "bad");
    }
}
