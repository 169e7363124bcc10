//! Formatting helpers for "ours vs published" comparison tables.

/// One row of a comparison table.
#[derive(Clone, Debug)]
pub struct Row {
    /// Quantity name, including its unit / nondimensionalisation.
    pub name: String,
    /// Our computed value.
    pub ours: f64,
    /// Published value (`None` when the source gives no number).
    pub published: Option<f64>,
    /// Free-text remark (source equation, caveats).
    pub note: String,
}

impl Row {
    /// Row with a published value.
    pub fn new(name: &str, ours: f64, published: f64, note: &str) -> Self {
        Self {
            name: name.to_string(),
            ours,
            published: Some(published),
            note: note.to_string(),
        }
    }

    /// Row without a published value (derived quantity only).
    pub fn ours_only(name: &str, ours: f64, note: &str) -> Self {
        Self {
            name: name.to_string(),
            ours,
            published: None,
            note: note.to_string(),
        }
    }

    /// Relative difference `(ours − published)/|published|`, if defined.
    pub fn rel_diff(&self) -> Option<f64> {
        self.published.filter(|p| *p != 0.0).map(|p| (self.ours - p) / p.abs())
    }
}

/// All comparison tables of the crate, concatenated (for a quick human check;
/// takes well under a second in release builds).
pub fn all_tables() -> String {
    [
        crate::theory::elastic_loop::table(),
        crate::theory::fold::table(),
        crate::theory::puckered_cylinder::table(),
        crate::theory::conical_elastica::table(),
        crate::theory::bilateral::table(),
    ]
    .join("\n")
}

/// Render rows as a fixed-width text table under a title.
pub fn render(title: &str, rows: &[Row]) -> String {
    let mut s = format!("== {title} ==\n");
    s.push_str(&format!(
        "{:<44} {:>14} {:>12} {:>9}  {}\n",
        "quantity", "ours", "published", "rel.diff", "note"
    ));
    for r in rows {
        let p = r
            .published
            .map(|v| format!("{v:>12.5}"))
            .unwrap_or_else(|| format!("{:>12}", "-"));
        let d = r
            .rel_diff()
            .map(|v| format!("{:>+8.2}%", 100.0 * v))
            .unwrap_or_else(|| format!("{:>9}", "-"));
        s.push_str(&format!("{:<44} {:>14.6} {} {}  {}\n", r.name, r.ours, p, d, r.note));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rel_diff_and_render() {
        let r = Row::new("x", 1.1, 1.0, "n");
        assert!((r.rel_diff().unwrap() - 0.1).abs() < 1e-12);
        assert!(Row::ours_only("y", 2.0, "").rel_diff().is_none());
        let t = render("T", &[r]);
        assert!(t.contains("+10.00%"));
    }
}
