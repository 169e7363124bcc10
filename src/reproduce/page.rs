//! A result's page (Markdown and HTML), the index pages and `results.json`.

use super::{Entry, Options, RESULTS_JSON, ReproError, io};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::Path;

/// Tolerance of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub enum Tol {
    /// |ours − published| ≤ this.
    Abs(f64),
    /// |ours − published| ≤ this × |published|.
    Rel(f64),
    /// No tolerance: shown for information.
    None,
}

/// One quantity, ours beside the published value.
#[derive(Clone, Debug)]
pub struct Cmp {
    /// Quantity (with its unit or scaling).
    pub quantity: String,
    /// Our value.
    pub ours: f64,
    /// Published value, if the source gives one.
    pub published: Option<f64>,
    /// Where the published value is from (quote or equation).
    pub source: String,
    /// Tolerance of the verdict.
    pub tol: Tol,
    /// Why this tolerance (the paper's error bar, the printed precision, …).
    pub tol_why: String,
    /// `false`: the scaled-down run cannot show this; no verdict.
    pub comparable: bool,
    /// Remark.
    pub note: String,
}

/// Verdict of one row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowVerdict {
    Agree,
    Differ,
    NotComparable,
    Info,
}

impl RowVerdict {
    fn text(self) -> &'static str {
        match self {
            RowVerdict::Agree => "agrees",
            RowVerdict::Differ => "differs",
            RowVerdict::NotComparable => "not comparable",
            RowVerdict::Info => "—",
        }
    }
}

/// Rounding tolerance of a value printed with `decimals` decimals.
pub fn printed(decimals: i32) -> Tol {
    Tol::Abs(0.5 * 10f64.powi(-decimals))
}

impl Cmp {
    /// A comparison with a published value.
    pub fn new(quantity: &str, ours: f64, published: f64, tol: Tol, tol_why: &str, source: &str) -> Cmp {
        Cmp {
            quantity: quantity.into(),
            ours,
            published: Some(published),
            source: source.into(),
            tol,
            tol_why: tol_why.into(),
            comparable: true,
            note: String::new(),
        }
    }

    /// A number of ours with no published counterpart.
    pub fn info(quantity: &str, ours: f64, note: &str) -> Cmp {
        Cmp {
            quantity: quantity.into(),
            ours,
            published: None,
            source: String::new(),
            tol: Tol::None,
            tol_why: String::new(),
            comparable: true,
            note: note.into(),
        }
    }

    /// Adds a remark.
    pub fn note(mut self, n: &str) -> Cmp {
        self.note = n.into();
        self
    }

    /// Marks the row as not comparable at this size (reason in the note).
    pub fn not_comparable(mut self, why: &str) -> Cmp {
        self.comparable = false;
        self.note = why.into();
        self
    }

    /// `(ours − published)/|published|`.
    pub fn rel_diff(&self) -> Option<f64> {
        self.published.filter(|p| *p != 0.0).map(|p| (self.ours - p) / p.abs())
    }

    /// The row's verdict.
    pub fn verdict(&self) -> RowVerdict {
        let Some(p) = self.published else {
            return RowVerdict::Info;
        };
        if !self.comparable {
            return RowVerdict::NotComparable;
        }
        let d = (self.ours - p).abs();
        let ok = match self.tol {
            Tol::Abs(t) => d <= t,
            Tol::Rel(r) => d <= r * p.abs(),
            Tol::None => return RowVerdict::Info,
        };
        if !self.ours.is_finite() {
            return RowVerdict::Differ;
        }
        if ok { RowVerdict::Agree } else { RowVerdict::Differ }
    }

    fn tol_text(&self) -> String {
        let t = match self.tol {
            Tol::Abs(t) => format!("± {}", fmt_num(t)),
            Tol::Rel(r) => format!("± {}%", fmt_num(100.0 * r)),
            Tol::None => return "—".into(),
        };
        if self.tol_why.is_empty() {
            t
        } else {
            format!("{t} ({})", self.tol_why)
        }
    }
}

/// The overall verdict of a page.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    pub agree: usize,
    pub differ: usize,
    pub not_comparable: usize,
    /// The scaled-down version cannot show the effect (why).
    pub cannot_show: Option<String>,
    /// The runner failed (why).
    pub failed: Option<String>,
}

impl Verdict {
    /// One line.
    pub fn summary(&self) -> String {
        if let Some(e) = &self.failed {
            return format!("FAILED: {e}");
        }
        let mut s = format!(
            "{} agree, {} differ, {} not comparable",
            self.agree, self.differ, self.not_comparable
        );
        if self.cannot_show.is_some() {
            s.push_str("; the scaled-down run cannot show the effect");
        }
        s
    }

    /// A one-word status.
    pub fn word(&self) -> &'static str {
        if self.failed.is_some() {
            "failed"
        } else if self.differ > 0 {
            if self.agree > 0 { "partly differs" } else { "differs" }
        } else if self.agree > 0 {
            "agrees"
        } else {
            "not comparable"
        }
    }
}

/// What a runner returns.
#[derive(Clone, Debug, Default)]
pub struct Page {
    /// Title.
    pub title: String,
    /// What was done (one paragraph).
    pub summary: String,
    /// How it was scaled down from the paper.
    pub scaling: String,
    /// The comparisons.
    pub rows: Vec<Cmp>,
    /// Figures: (file, caption).
    pub figures: Vec<(String, String)>,
    /// Config files written: (file, description).
    pub configs: Vec<(String, String)>,
    /// Caveats, why a number differs.
    pub notes: Vec<String>,
    /// The scaled-down version cannot show the effect (why).
    pub cannot_show: Option<String>,
    /// The runner failed.
    pub error: Option<String>,
    /// Filled in by the driver.
    pub seconds: f64,
    pub scale: f64,
    pub files: Vec<(String, String)>,
}

impl Page {
    /// A page for a failed runner.
    pub fn failed(e: &str) -> Page {
        Page {
            title: "failed".into(),
            error: Some(e.into()),
            ..Default::default()
        }
    }

    /// The page's verdict.
    pub fn verdict(&self) -> Verdict {
        let count = |v| self.rows.iter().filter(|r| r.verdict() == v).count();
        Verdict {
            agree: count(RowVerdict::Agree),
            differ: count(RowVerdict::Differ),
            not_comparable: count(RowVerdict::NotComparable),
            cannot_show: self.cannot_show.clone(),
            failed: self.error.clone(),
        }
    }

    /// The page as JSON (for `results.json`).
    pub fn to_json(&self, e: &Entry) -> Value {
        let v = self.verdict();
        json!({
            "id": e.id,
            "source": e.source,
            "title": self.title,
            "verdict": v.word(),
            "verdict_summary": v.summary(),
            "scale": self.scale,
            "seconds": self.seconds,
            "scaling": self.scaling,
            "cannot_show": self.cannot_show,
            "error": self.error,
            "rows": self.rows.iter().map(|r| json!({
                "quantity": r.quantity,
                "ours": finite(r.ours),
                "published": r.published,
                "rel_diff": r.rel_diff().and_then(finite),
                "tolerance": match r.tol { Tol::Abs(t) => json!({"abs": t}), Tol::Rel(t) => json!({"rel": t}), Tol::None => Value::Null },
                "tolerance_why": r.tol_why,
                "verdict": r.verdict().text(),
                "source": r.source,
                "note": r.note,
            })).collect::<Vec<_>>(),
            "figures": self.figures.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
            "configs": self.configs.iter().map(|f| f.0.clone()).collect::<Vec<_>>(),
            "notes": self.notes,
        })
    }
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// A number for the tables: 5 significant digits, exponent outside 1e-3..1e5.
pub fn fmt_num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{x:.4e}");
    }
    let dec = (4 - a.log10().floor() as i32).max(0) as usize;
    format!("{x:.dec$}")
}

fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:+.2}%", 100.0 * v)).unwrap_or_else(|| "—".into())
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes `index.md` and `index.html` of one result into `dir`.
pub fn write_page(dir: &Path, e: &Entry, p: &Page) -> Result<(), ReproError> {
    let v = p.verdict();
    let mut md = String::new();
    let _ = writeln!(md, "# `{}`: {}\n", e.id, p.title);
    let _ = writeln!(md, "*Source:* {}. *Compares:* {}\n", e.source, e.compares);
    let _ = writeln!(
        md,
        "**Verdict: {}** ({}). Scale factor {}, {:.1} s wall time.\n",
        v.word(),
        v.summary(),
        p.scale,
        p.seconds
    );
    if let Some(err) = &p.error {
        let _ = writeln!(md, "**The computation failed:** {err}\n");
    }
    if let Some(c) = &p.cannot_show {
        let _ = writeln!(md, "**The scaled-down version cannot show this effect:** {c}\n");
    }
    if !p.summary.is_empty() {
        let _ = writeln!(md, "{}\n", p.summary);
    }
    if !p.scaling.is_empty() {
        let _ = writeln!(md, "## Size\n\n{}\n", p.scaling);
    }
    if !p.rows.is_empty() {
        md.push_str("## Numbers\n\n| quantity | ours | published | rel. diff | tolerance | verdict | published value from | note |\n|---|---|---|---|---|---|---|---|\n");
        for r in &p.rows {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} | {} |",
                md_escape(&r.quantity),
                fmt_num(r.ours),
                r.published.map(fmt_num).unwrap_or_else(|| "—".into()),
                pct(r.rel_diff()),
                md_escape(&r.tol_text()),
                r.verdict().text(),
                md_escape(&r.source),
                md_escape(&r.note)
            );
        }
        md.push('\n');
    }
    if !p.notes.is_empty() {
        md.push_str("## Notes\n\n");
        for n in &p.notes {
            let _ = writeln!(md, "- {n}");
        }
        md.push('\n');
    }
    if !p.figures.is_empty() {
        md.push_str("## Figures\n\n");
        for (f, c) in &p.figures {
            let _ = writeln!(md, "![{}]({f})\n\n*{}* (`{f}`)\n", md_escape(c), c);
        }
    }
    if !p.configs.is_empty() {
        md.push_str("## Exact configuration\n\n");
        for (f, c) in &p.configs {
            let _ = writeln!(md, "- [`{f}`]({f}): {c}");
        }
        md.push('\n');
    }
    if !p.files.is_empty() {
        md.push_str("## Files\n\n");
        for (f, c) in &p.files {
            let _ = writeln!(md, "- `{f}`: {c}");
        }
    }
    let mdp = dir.join("index.md");
    crate::output::write_atomic(&mdp, md.as_bytes()).map_err(io(&mdp))?;

    let mut h = html_head(&format!("{}: {}", e.id, p.title));
    let _ = writeln!(
        h,
        "<h1><code>{}</code>: {}</h1>\n<p><em>Source:</em> {}. <em>Compares:</em> {}</p>",
        e.id,
        html_escape(&p.title),
        html_escape(e.source),
        html_escape(e.compares)
    );
    let _ = writeln!(
        h,
        "<p><strong>Verdict: {}</strong> ({}). Scale factor {}, {:.1} s wall time.</p>",
        v.word(),
        html_escape(&v.summary()),
        p.scale,
        p.seconds
    );
    if let Some(err) = &p.error {
        let _ = writeln!(
            h,
            "<p><strong>The computation failed:</strong> {}</p>",
            html_escape(err)
        );
    }
    if let Some(c) = &p.cannot_show {
        let _ = writeln!(
            h,
            "<p><strong>The scaled-down version cannot show this effect:</strong> {}</p>",
            html_escape(c)
        );
    }
    if !p.summary.is_empty() {
        let _ = writeln!(h, "<p>{}</p>", html_escape(&p.summary));
    }
    if !p.scaling.is_empty() {
        let _ = writeln!(h, "<h2>Size</h2><p>{}</p>", html_escape(&p.scaling));
    }
    if !p.rows.is_empty() {
        h.push_str("<h2>Numbers</h2><table><tr><th>quantity</th><th>ours</th><th>published</th><th>rel. diff</th><th>tolerance</th><th>verdict</th><th>published value from</th><th>note</th></tr>\n");
        for r in &p.rows {
            let _ = writeln!(
                h,
                "<tr class=\"{}\"><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                r.verdict().text().replace(' ', "-").replace('—', "info"),
                html_escape(&r.quantity),
                fmt_num(r.ours),
                r.published.map(fmt_num).unwrap_or_else(|| "—".into()),
                pct(r.rel_diff()),
                html_escape(&r.tol_text()),
                r.verdict().text(),
                html_escape(&r.source),
                html_escape(&r.note)
            );
        }
        h.push_str("</table>\n");
    }
    if !p.notes.is_empty() {
        h.push_str("<h2>Notes</h2><ul>\n");
        for n in &p.notes {
            let _ = writeln!(h, "<li>{}</li>", html_escape(n));
        }
        h.push_str("</ul>\n");
    }
    if !p.figures.is_empty() {
        h.push_str("<h2>Figures</h2>\n");
        for (f, c) in &p.figures {
            let _ = writeln!(
                h,
                "<figure><img src=\"{f}\" alt=\"{}\"><figcaption>{} (<code>{f}</code>)</figcaption></figure>",
                html_escape(c),
                html_escape(c)
            );
        }
    }
    if !p.configs.is_empty() {
        h.push_str("<h2>Exact configuration</h2><ul>\n");
        for (f, c) in &p.configs {
            let _ = writeln!(h, "<li><a href=\"{f}\"><code>{f}</code></a>: {}</li>", html_escape(c));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<p><a href=\"../index.html\">all results</a></p></body></html>\n");
    let hp = dir.join("index.html");
    crate::output::write_atomic(&hp, h.as_bytes()).map_err(io(&hp))
}

fn html_head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{}</title><style>\
body{{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}}\
table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:0.2em 0.5em;text-align:left}}\
tr.agrees td{{background:#e6f4e6}}tr.differs td{{background:#fbe3e3}}tr.not-comparable td{{background:#eee}}\
img{{max-width:100%;border:1px solid #ccc}}</style></head><body>\n",
        html_escape(title)
    )
}

/// A line of the index.
#[derive(Clone, Debug)]
pub struct IndexRow {
    pub id: String,
    pub source: String,
    pub compares: String,
    pub status: String,
    pub verdict: Option<super::Verdict>,
    pub seconds: Option<f64>,
    pub json: Value,
}

/// Writes `index.md`, `index.html` and `results.json` of the report folder.
pub fn write_index(root: &Path, rows: &[IndexRow], opts: &Options) -> Result<(), ReproError> {
    let scale = match opts.scale {
        super::Scale::Factor(x) => format!("{x}"),
        super::Scale::Paper => "paper".into(),
    };
    let mut md = format!(
        "# crumple reproduce\n\ncrumple {}; `--scale {scale}`. One folder per result, each with `index.md` / `index.html`, its figures, CSVs and the exact configs. Shared simulation runs are in `runs/`.\n\n",
        crate::VERSION
    );
    md.push_str("| ID | source | compares | status | verdict | details | time (s) |\n|---|---|---|---|---|---|---|\n");
    let mut h = html_head("crumple reproduce");
    let _ = writeln!(
        h,
        "<h1>crumple reproduce</h1><p>crumple {}; <code>--scale {scale}</code>.</p><table><tr><th>ID</th><th>source</th><th>compares</th><th>status</th><th>verdict</th><th>details</th><th>time (s)</th></tr>",
        crate::VERSION
    );
    let mut groups: [Vec<&str>; 4] = Default::default();
    for r in rows {
        let (word, summary) = match &r.verdict {
            Some(v) => (v.word().to_string(), v.summary()),
            None => ("—".into(), String::new()),
        };
        match word.as_str() {
            "agrees" => groups[0].push(&r.id),
            "differs" | "partly differs" | "failed" => groups[1].push(&r.id),
            "not comparable" => groups[2].push(&r.id),
            _ if r.status.starts_with("not available") => groups[3].push(&r.id),
            _ => {}
        }
        let secs = r.seconds.map(|s| format!("{s:.1}")).unwrap_or_default();
        let link = if r.verdict.is_some() {
            format!("[{0}]({0}/index.md)", r.id)
        } else {
            r.id.clone()
        };
        let _ = writeln!(
            md,
            "| {link} | {} | {} | {} | {word} | {} | {secs} |",
            md_escape(&r.source),
            md_escape(&r.compares),
            md_escape(&r.status),
            md_escape(&summary)
        );
        let hlink = if r.verdict.is_some() {
            format!("<a href=\"{0}/index.html\">{0}</a>", r.id)
        } else {
            r.id.clone()
        };
        let _ = writeln!(
            h,
            "<tr><td>{hlink}</td><td>{}</td><td>{}</td><td>{}</td><td>{word}</td><td>{}</td><td>{secs}</td></tr>",
            html_escape(&r.source),
            html_escape(&r.compares),
            html_escape(&r.status),
            html_escape(&summary)
        );
    }
    let list = |g: &Vec<&str>| if g.is_empty() { "none".to_string() } else { g.join(", ") };
    let summary = format!(
        "Agree within the stated tolerances: {}. Differ (at least one number outside its tolerance, or failed): {}. Cannot be compared at this size: {}. Not available: {}.",
        list(&groups[0]),
        list(&groups[1]),
        list(&groups[2]),
        list(&groups[3])
    );
    let _ = writeln!(md, "\n{summary}");
    let _ = writeln!(h, "</table><p>{}</p></body></html>", html_escape(&summary));
    let j = json!({
        "crumple_version": crate::VERSION,
        "scale": scale,
        "summary": summary,
        "results": rows.iter().map(|r| json!({
            "id": r.id,
            "source": r.source,
            "status": r.status,
            "seconds": r.seconds,
            "page": r.json,
        })).collect::<Vec<_>>(),
    });
    for (name, bytes) in [
        ("index.md", md.into_bytes()),
        ("index.html", h.into_bytes()),
        (
            RESULTS_JSON,
            serde_json::to_string_pretty(&j).unwrap_or_default().into_bytes(),
        ),
    ] {
        let p = root.join(name);
        crate::output::write_atomic(&p, &bytes).map_err(io(&p))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_verdicts() {
        let c = |ours: f64, tol: Tol| Cmp::new("q", ours, 2.0, tol, "", "");
        assert_eq!(c(2.004, printed(2)).verdict(), RowVerdict::Agree);
        assert_eq!(c(2.006, printed(2)).verdict(), RowVerdict::Differ);
        assert_eq!(c(2.19, Tol::Rel(0.1)).verdict(), RowVerdict::Agree);
        assert_eq!(c(2.21, Tol::Rel(0.1)).verdict(), RowVerdict::Differ);
        assert_eq!(c(f64::NAN, Tol::Rel(0.1)).verdict(), RowVerdict::Differ);
        assert_eq!(
            c(9.0, Tol::Rel(0.1)).not_comparable("small").verdict(),
            RowVerdict::NotComparable
        );
        assert_eq!(Cmp::info("q", 1.0, "").verdict(), RowVerdict::Info);
        assert!((c(2.2, Tol::None).rel_diff().unwrap() - 0.1).abs() < 1e-12);
        let p = Page {
            rows: vec![c(2.0, printed(1)), c(3.0, printed(1)), Cmp::info("i", 1.0, "")],
            ..Default::default()
        };
        let v = p.verdict();
        assert_eq!((v.agree, v.differ, v.not_comparable), (1, 1, 0));
        assert_eq!(v.word(), "partly differs");
    }

    #[test]
    fn numbers_and_escapes() {
        assert_eq!(fmt_num(18.333107), "18.333");
        assert_eq!(fmt_num(0.16267), "0.16267");
        assert_eq!(fmt_num(-2.9), "-2.9000");
        assert_eq!(fmt_num(1.5e-6), "1.5000e-6");
        assert_eq!(html_escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(md_escape("a|b"), "a\\|b");
    }
}
