//! The output folder of a command-line experiment (`crumple scenario …`,
//! `crumple rod …`): created if missing, refused when it already holds
//! files unless the user asked to overwrite them, every file written
//! atomically, and the list of files written for the command's footer.

use std::path::{Path, PathBuf};

/// Why an output folder could not be used or a file not written.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// The folder holds files and overwriting was not asked for (bad input).
    #[error("output folder {} is not empty (use --overwrite to replace its files)", .0.display())]
    NotEmpty(PathBuf),
    /// The folder could not be created (bad input).
    #[error("cannot create output folder {}: {source}", path.display())]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// An output folder (or none: then nothing is written) with the files
/// written so far.
pub struct Sink {
    dir: Option<PathBuf>,
    /// Paths written so far, in order.
    pub written: Vec<PathBuf>,
}

impl Sink {
    /// Use `dir` (none: write nothing). A folder that already holds files
    /// is refused unless `overwrite`; a missing one is created.
    pub fn new(dir: Option<&Path>, overwrite: bool) -> Result<Self, SinkError> {
        if let Some(d) = dir {
            if !overwrite && d.read_dir().map(|mut r| r.next().is_some()).unwrap_or(false) {
                return Err(SinkError::NotEmpty(d.to_path_buf()));
            }
            std::fs::create_dir_all(d).map_err(|source| SinkError::Create {
                path: d.to_path_buf(),
                source,
            })?;
        }
        Ok(Sink {
            dir: dir.map(Path::to_path_buf),
            written: Vec::new(),
        })
    }

    /// Write one file atomically (nothing without a folder).
    pub fn write(&mut self, name: &str, data: impl AsRef<[u8]>) -> Result<(), SinkError> {
        let Some(d) = &self.dir else { return Ok(()) };
        let path = d.join(name);
        super::write_atomic(&path, data.as_ref()).map_err(|source| SinkError::Write {
            path: path.clone(),
            source,
        })?;
        self.written.push(path);
        Ok(())
    }

    /// The footer of a command's report: the files written and where.
    pub fn footer(&self) -> String {
        match &self.dir {
            None => "(no --out given: nothing written)\n".into(),
            Some(d) => {
                let names: Vec<String> = self
                    .written
                    .iter()
                    .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
                    .collect();
                format!("wrote {} into {}\n", names.join(", "), d.display())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sink_refuses_a_folder_with_files_unless_asked_and_lists_what_it_wrote() {
        let d = std::env::temp_dir().join(format!("crumple-sink-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let mut s = Sink::new(Some(&d), false).unwrap();
        s.write("a.csv", "x\n1\n").unwrap();
        s.write("b.json", b"{}").unwrap();
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "x\n1\n");
        assert!(s.footer().contains("a.csv, b.json"), "{}", s.footer());
        assert!(matches!(Sink::new(Some(&d), false), Err(SinkError::NotEmpty(_))));
        assert!(Sink::new(Some(&d), true).is_ok());
        let mut none = Sink::new(None, false).unwrap();
        none.write("c.csv", "").unwrap();
        assert!(none.written.is_empty() && none.footer().contains("nothing written"));
        std::fs::remove_dir_all(&d).unwrap();
    }
}
