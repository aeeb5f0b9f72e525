//! `--collect`: the run folders → `results.csv` in the sweep's `out`.
//!
//! One row per run, sorted by run index: `run`, the axes' values, the metrics, `status`,
//! `exit_code`, and last `wall_seconds`, the one column that differs between two
//! executions of the same sweep. Everything else is a function of the run folders' files
//! alone (the summaries read back bit for bit, numbers as the shortest text that reads back
//! to the same f64), so the table has the same bytes however the runs were executed: one at
//! a time, `--jobs N`, or as a SLURM array.

use super::task::{self, recorded_exit_code};
use super::Plan;
use std::path::PathBuf;

pub const RESULTS: &str = "results.csv";

/// How the runs stand, as the table records them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub completed: usize,
    /// Failed, invalid or crashed.
    pub failed: usize,
    /// No exit code yet: not run, running, or interrupted.
    pub pending: usize,
}

/// A run's status from its exit code: the words of results.csv's `status` column.
pub fn status_of(code: Option<i32>) -> &'static str {
    match code {
        None => "pending",
        Some(0) => "completed",
        Some(1) => "failed",
        Some(2) => "invalid",
        Some(_) => "crashed",
    }
}

/// Writes results.csv (through a temporary file) and returns its path and the counts.
pub fn collect(plan: &Plan) -> Result<(PathBuf, Counts), String> {
    std::fs::create_dir_all(&plan.out)
        .map_err(|e| format!("cannot create {}: {e}", plan.out.display()))?;
    let mut header = vec!["run".to_string()];
    header.extend(plan.axes.iter().map(|a| a.key.clone()));
    header.extend(plan.metrics.iter().map(|(name, _)| name.clone()));
    header.extend(["status", "exit_code", "wall_seconds"].map(String::from));
    let mut csv = row(&header);
    let mut counts = Counts::default();
    for run in &plan.runs {
        let dir = plan.run_dir(run.index);
        let code = recorded_exit_code(&dir);
        match code {
            None => counts.pending += 1,
            Some(0) => counts.completed += 1,
            Some(_) => counts.failed += 1,
        }
        // A pending run's summary may be half a run's (or a previous attempt's): not read.
        let summary: Option<serde_json::Value> = code
            .and_then(|_| std::fs::read(dir.join(task::SUMMARY)).ok())
            .and_then(|bytes| serde_json::from_slice(&bytes).ok());
        let mut cells = vec![run.index.to_string()];
        cells.extend(run.values.iter().map(value_cell));
        for (_, m) in &plan.metrics {
            cells.push(summary.as_ref().and_then(|s| m.eval(s)).unwrap_or_default());
        }
        cells.push(status_of(code).to_string());
        cells.push(code.map(|c| c.to_string()).unwrap_or_default());
        let wall = code
            .and_then(|_| std::fs::read_to_string(dir.join(task::WALL_SECONDS)).ok())
            .map(|s| s.trim().to_string())
            .unwrap_or_default();
        cells.push(wall);
        csv += &row(&cells);
    }
    task::write_atomic(&plan.out, RESULTS, &csv)?;
    Ok((plan.out.join(RESULTS), counts))
}

/// An axis value as a cell: strings bare, everything else as TOML writes it.
fn value_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

/// One CSV line (RFC 4180 quoting where needed).
fn row(cells: &[String]) -> String {
    let quoted: Vec<String> = cells
        .iter()
        .map(|c| {
            if c.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        })
        .collect();
    quoted.join(",") + "\n"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_quoted_only_when_needed() {
        let cells = ["1".to_string(), "[64, 64]".into(), "a\"b".into()];
        assert_eq!(row(&cells), "1,\"[64, 64]\",\"a\"\"b\"\n");
        assert_eq!(value_cell(&toml::Value::Float(1.0e4)), "10000.0");
        assert_eq!(value_cell(&toml::Value::String("dem".into())), "dem");
    }
}
