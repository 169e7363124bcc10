//! The output folder of an analysis, written whole or not at all: files go
//! into a hidden sibling folder that replaces the target only when every
//! file is written. An existing target is replaced only if it is empty or
//! an earlier analysis (it holds `analysis.json`), never a folder of the
//! user's own files.

use super::AnalyzeError;
use crate::plot::chart::{self, Chart};
use std::path::{Path, PathBuf};

/// The name of the JSON summary every analysis folder holds.
pub const SUMMARY: &str = "analysis.json";

/// A staged output folder.
pub struct Staging {
    tmp: PathBuf,
    target: PathBuf,
    /// Files written so far: (name, description).
    pub files: Vec<(String, String)>,
    done: bool,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> AnalyzeError + '_ {
    move |err| AnalyzeError::Io {
        path: path.to_path_buf(),
        err,
    }
}

impl Staging {
    /// Prepares to write `target` (refused if it is a file or a folder of
    /// something other than an earlier analysis).
    pub fn new(target: &Path) -> Result<Staging, AnalyzeError> {
        if target.exists() {
            if !target.is_dir() {
                return Err(AnalyzeError::Input(format!(
                    "output {} exists and is not a folder",
                    target.display()
                )));
            }
            let empty = std::fs::read_dir(target).map_err(io(target))?.next().is_none();
            if !empty && !target.join(SUMMARY).is_file() {
                return Err(AnalyzeError::Input(format!(
                    "output folder {} is not empty and holds no {SUMMARY}: refusing to replace it (choose another with --out)",
                    target.display()
                )));
            }
        }
        let name = target
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("analysis")
            .to_string();
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent).map_err(io(parent))?;
        let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp).map_err(io(&tmp))?;
        Ok(Staging {
            tmp,
            target: target.to_path_buf(),
            files: Vec::new(),
            done: false,
        })
    }

    /// The final folder.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes one file.
    pub fn write(&mut self, name: &str, bytes: &[u8], description: &str) -> Result<(), AnalyzeError> {
        let p = self.tmp.join(name);
        crate::output::write_atomic(&p, bytes).map_err(io(&p))?;
        self.files.push((name.to_string(), description.to_string()));
        Ok(())
    }

    /// Writes `stem.png` (the chart rendered at `size`) and `stem.csv` (the
    /// plotted numbers, [`Chart::to_csv`]).
    pub fn chart(
        &mut self,
        stem: &str,
        c: &Chart,
        size: (usize, usize),
        description: &str,
    ) -> Result<(), AnalyzeError> {
        let canvas = chart::render(c, size.0, size.1);
        self.write(&format!("{stem}.png"), &canvas.to_png(), description)?;
        self.write(
            &format!("{stem}.csv"),
            c.to_csv().as_bytes(),
            &format!("the numbers plotted in {stem}.png (series,x,y,x_end)"),
        )
    }

    /// Moves the staged folder into place.
    pub fn commit(mut self) -> Result<PathBuf, AnalyzeError> {
        let target = self.target.clone();
        let old = target.with_file_name(format!(
            ".{}.old-{}",
            target.file_name().and_then(|n| n.to_str()).unwrap_or("analysis"),
            std::process::id()
        ));
        if target.exists() {
            std::fs::rename(&target, &old).map_err(io(&target))?;
        }
        std::fs::rename(&self.tmp, &target).map_err(io(&target))?;
        let _ = std::fs::remove_dir_all(&old);
        self.done = true;
        Ok(target)
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}
