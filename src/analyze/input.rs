//! Reading what a run wrote: `config.resolved.toml`, `timeseries.csv`,
//! `summary.json`, `sheet.pvd` and the snapshots.

use super::AnalyzeError;
use crate::config::{Config, Derived};
use std::path::{Path, PathBuf};

/// A CSV table of numbers with a header row.
#[derive(Clone, Debug, Default)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows (each as long as `columns`; unparsable cells are `NaN`).
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Parses CSV text whose first line is the header.
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines.next().ok_or("empty file")?;
        let columns: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (k, l) in lines.enumerate() {
            let cells: Vec<&str> = l.split(',').collect();
            if cells.len() != columns.len() {
                return Err(format!(
                    "row {} has {} cells, the header {}",
                    k + 2,
                    cells.len(),
                    columns.len()
                ));
            }
            rows.push(
                cells
                    .iter()
                    .map(|c| c.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        Ok(Table { columns, rows })
    }

    /// A column by name.
    pub fn col(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// A column by name, or an error naming the file and the column.
    pub fn need(&self, name: &str, file: &Path) -> Result<Vec<f64>, AnalyzeError> {
        self.col(name)
            .ok_or_else(|| AnalyzeError::Input(format!("{} has no column `{name}`", file.display())))
    }
}

/// A run folder, opened for analysis.
pub struct RunFolder {
    /// The folder.
    pub dir: PathBuf,
    /// The config as run.
    pub cfg: Config,
    /// Its derived quantities.
    pub derived: Derived,
    /// `timeseries.csv`, if present.
    pub timeseries: Option<Table>,
    /// `summary.json`, if present (absent while a run is going on).
    pub summary: Option<serde_json::Value>,
    /// `sheet.pvd` entries `(time, file relative to dir)`.
    pub snapshots: Vec<(f64, String)>,
}

/// The config part of a `config.resolved.toml` (without the derived table).
pub fn config_part(resolved: &str) -> &str {
    resolved.split("\n# Derived quantities").next().unwrap_or(resolved)
}

/// Whether `dir` looks like a run folder.
pub fn is_run_folder(dir: &Path) -> bool {
    dir.join("config.resolved.toml").is_file()
}

impl RunFolder {
    /// Opens `dir`: the config is required, the rest is read if present.
    pub fn open(dir: &Path) -> Result<RunFolder, AnalyzeError> {
        let input = AnalyzeError::Input;
        if !dir.is_dir() {
            return Err(input(format!("{} is not a folder", dir.display())));
        }
        let cp = dir.join("config.resolved.toml");
        let text = std::fs::read_to_string(&cp).map_err(|e| {
            input(format!(
                "{} is not a crumple run folder (cannot read config.resolved.toml: {e})",
                dir.display()
            ))
        })?;
        let mut cfg = Config::from_toml(config_part(&text)).map_err(|e| input(format!("{}: {e}", cp.display())))?;
        // sheet.mesh is the copy in the run folder.
        cfg.base_dir = Some(dir.to_path_buf());
        let derived = cfg.derive().map_err(|e| input(format!("{}: {e}", cp.display())))?;
        let tp = dir.join("timeseries.csv");
        let timeseries = if tp.is_file() {
            let t = std::fs::read_to_string(&tp).map_err(|e| input(format!("cannot read {}: {e}", tp.display())))?;
            Some(Table::parse(&t).map_err(|e| input(format!("{}: {e}", tp.display())))?)
        } else {
            None
        };
        let sp = dir.join("summary.json");
        let summary = if sp.is_file() {
            let t = std::fs::read_to_string(&sp).map_err(|e| input(format!("cannot read {}: {e}", sp.display())))?;
            Some(serde_json::from_str(&t).map_err(|e| input(format!("{}: {e}", sp.display())))?)
        } else {
            None
        };
        let pp = dir.join("sheet.pvd");
        let snapshots = if pp.is_file() {
            crate::output::vtu_read::read_pvd(&pp).map_err(input)?
        } else {
            Vec::new()
        };
        Ok(RunFolder {
            dir: dir.to_path_buf(),
            cfg,
            derived,
            timeseries,
            summary,
            snapshots,
        })
    }

    /// Linear size L of the sheet (m): the side of a square, the width of
    /// a rectangle, the diagonal of a hexagon, the diameter of a disk; for
    /// an imported mesh the x extent of its rest shape's bounding box.
    pub fn sheet_size(&self) -> f64 {
        self.derived.shape.width()
    }

    /// The lattice rows' angle (degrees) for the run lengths along rows;
    /// NaN for an imported mesh (`sheet.mesh`), which has no lattice rows.
    pub fn row_orientation(&self) -> f64 {
        if self.derived.mesh.is_some() {
            f64::NAN
        } else {
            self.cfg.sheet.orientation
        }
    }

    /// Initial shell radius R0 (m).
    pub fn initial_radius(&self) -> f64 {
        self.derived.initial_radius
    }
}

/// The step of a snapshot file named `…_<digits>.vtu` (crumple's
/// `snap_000001234.vtu`, `last_good_000001234.vtu`).
pub fn snapshot_step(file: &str) -> Option<u64> {
    let stem = Path::new(file).file_stem()?.to_str()?;
    let digits = stem.rsplit('_').next()?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Linear interpolation of `y(x)` at `x0` on a table sorted by `x`
/// ascending (`NaN` outside the range).
pub fn interpolate(x: &[f64], y: &[f64], x0: f64) -> f64 {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect();
    if pts.is_empty() || x0 < pts[0].0 || x0 > pts[pts.len() - 1].0 {
        return f64::NAN;
    }
    let i = pts.partition_point(|p| p.0 < x0);
    if i == 0 {
        return pts[0].1;
    }
    let (a, b) = (pts[i - 1], pts[i.min(pts.len() - 1)]);
    if b.0 == a.0 {
        return b.1;
    }
    a.1 + (b.1 - a.1) * (x0 - a.0) / (b.0 - a.0)
}

/// The value of `y` where `f` last rises through `level` (rows in time
/// order), linearly interpolated between the two rows around the crossing:
/// after it `f` stays at or above `level`, so early peaks (buckling) that
/// fall back below do not count. `y[0]` if `f` starts at or above `level`
/// and never falls below; `NaN` if `f` never reaches it or ends below it.
pub fn at_last_crossing(f: &[f64], y: &[f64], level: f64) -> f64 {
    let n = f.len().min(y.len());
    let above = |k: usize| f[k].is_finite() && f[k] >= level;
    if n == 0 || !above(n - 1) {
        return f64::NAN;
    }
    let mut k = n - 1;
    while k > 0 && above(k - 1) {
        k -= 1;
    }
    if k == 0 {
        return y[0];
    }
    if !f[k - 1].is_finite() {
        return y[k];
    }
    let t = (level - f[k - 1]) / (f[k] - f[k - 1]);
    y[k - 1] + t * (y[k] - y[k - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_and_helpers() {
        let t = Table::parse("a,b\n1,2\n3,x\n").unwrap();
        assert_eq!(t.col("a").unwrap(), vec![1.0, 3.0]);
        assert!(t.col("b").unwrap()[1].is_nan());
        assert!(t.col("c").is_none());
        assert!(Table::parse("a,b\n1\n").is_err());
        assert_eq!(snapshot_step("snapshots/snap_000001234.vtu"), Some(1234));
        assert_eq!(snapshot_step("last_good_000000010.vtu"), Some(10));
        assert_eq!(snapshot_step("sheet.vtu"), None);
        let x = [0.0, 1.0, 2.0];
        let y = [0.0, 10.0, 30.0];
        assert_eq!(interpolate(&x, &y, 1.5), 20.0);
        assert_eq!(interpolate(&x, &y, 0.0), 0.0);
        assert!(interpolate(&x, &y, 2.5).is_nan());
        // force 0, 2, 1, 4: an early peak of 2, then it rises for good
        let f = [0.0, 2.0, 1.0, 4.0];
        let r = [10.0, 8.0, 7.0, 6.0];
        assert_eq!(at_last_crossing(&f, &r, 1.0), 9.0);
        assert!((at_last_crossing(&f, &r, 1.5) - (7.0 - 1.0 / 6.0)).abs() < 1e-12);
        assert!((at_last_crossing(&f, &r, 3.0) - (7.0 - 2.0 / 3.0)).abs() < 1e-12);
        assert!(at_last_crossing(&f, &r, 5.0).is_nan());
        assert_eq!(at_last_crossing(&[2.0, 3.0], &r, 1.0), 10.0);
        assert!(at_last_crossing(&[2.0, 0.5], &r, 1.0).is_nan());
    }
}
