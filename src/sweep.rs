//! `crumple sweep`: one config run over the cartesian product of the values
//! of one or more parameters, each member in its own run folder, several
//! members in parallel.
//!
//! Layout of a sweep folder:
//! * `sweep.json` — the manifest: base config, parameters, members (name,
//!   folder, swept values, status, wall time), jobs and threads per run;
//!   rewritten atomically as members finish;
//! * `configs/<name>.toml` — each member's config (the base config with
//!   the swept keys set);
//! * `<name>/` — each member's run folder (as `crumple run` writes it).
//!
//! Every member config is built and validated before anything is written;
//! a bad `--param` (syntax, unknown key, impossible value) is refused with
//! the key named.

use crate::config::{Config, Derived};
use crate::run::{RunError, RunOptions};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One swept parameter: a dotted config key and its values (TOML literals).
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Dotted key, e.g. `sheet.side`.
    pub key: String,
    /// Values as given (each a TOML literal; bare words are strings).
    pub values: Vec<String>,
}

/// Why a sweep could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad input (exit status 2); nothing was written.
    #[error("{0}")]
    Input(String),
    /// Writing failed.
    #[error("cannot write {path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
}

/// Parses `key=v1,v2,…`.
pub fn parse_param(s: &str) -> Result<Param, SweepError> {
    let bad = |why: &str| {
        SweepError::Input(format!(
            "--param {s:?}: {why}; expected KEY=V1,V2,… with a dotted config key, e.g. sheet.side=4e-3,8e-3"
        ))
    };
    let (k, v) = s.split_once('=').ok_or_else(|| bad("no '='"))?;
    let key = k.trim();
    if key.is_empty() || !key.contains('.') || key.split('.').any(|p| p.is_empty() || p.contains(char::is_whitespace)) {
        return Err(bad("the key must be a dotted config key like section.name"));
    }
    let values: Vec<String> = v.split(',').map(|x| x.trim().to_string()).collect();
    if values.iter().any(|x| x.is_empty()) {
        return Err(bad("empty value"));
    }
    let mut seen = values.clone();
    seen.sort();
    seen.dedup();
    if seen.len() != values.len() {
        return Err(bad("a value is repeated"));
    }
    Ok(Param {
        key: key.to_string(),
        values,
    })
}

/// A TOML literal, or a string for a bare word.
fn toml_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Sets a dotted key in a TOML table, creating missing tables.
fn set_key(root: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = root;
    for p in &parts[..parts.len() - 1] {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` in {key} is not a table in the config"))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// One member of a sweep.
#[derive(Clone, Debug)]
pub struct Member {
    /// Folder name, `NNN_key=value_…`.
    pub name: String,
    /// Swept values `(key, value as given)`.
    pub values: Vec<(String, String)>,
    /// The member's config text.
    pub toml: String,
    /// The parsed config.
    pub cfg: Config,
    /// Its derived quantities.
    pub derived: Derived,
}

fn short_keys(params: &[Param]) -> Vec<String> {
    params
        .iter()
        .map(|p| {
            let last = p.key.rsplit('.').next().unwrap_or(&p.key);
            let unique = params.iter().filter(|q| q.key.rsplit('.').next() == Some(last)).count() == 1;
            if unique { last.to_string() } else { p.key.clone() }
        })
        .collect()
}

fn sanitize(v: &str) -> String {
    v.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "+-.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Expands the cartesian product of `params` over the base config text and
/// validates every member (the first parameter varies slowest).
pub fn expand(base: &str, params: &[Param]) -> Result<Vec<Member>, SweepError> {
    expand_in(base, params, None)
}

/// [`expand`] with relative paths of the config (`sheet.mesh`) taken from
/// `base_dir` (the base config's folder).
pub fn expand_in(base: &str, params: &[Param], base_dir: Option<&Path>) -> Result<Vec<Member>, SweepError> {
    if params.is_empty() {
        return Err(SweepError::Input("give at least one --param KEY=V1,V2,…".into()));
    }
    for (i, p) in params.iter().enumerate() {
        if params[..i].iter().any(|q| q.key == p.key) {
            return Err(SweepError::Input(format!("--param {}: the key is given twice", p.key)));
        }
    }
    let root: toml::Table =
        toml::from_str(base).map_err(|e| SweepError::Input(format!("cannot parse the base config: {e}")))?;
    let short = short_keys(params);
    let total: usize = params.iter().map(|p| p.values.len()).product();
    let mut members = Vec::with_capacity(total);
    for idx in 0..total {
        let mut rem = idx;
        let mut pick = vec![0; params.len()];
        for (k, p) in params.iter().enumerate().rev() {
            pick[k] = rem % p.values.len();
            rem /= p.values.len();
        }
        let mut t = root.clone();
        let mut values = Vec::new();
        let mut name = format!("{idx:03}");
        for (k, p) in params.iter().enumerate() {
            let v = &p.values[pick[k]];
            set_key(&mut t, &p.key, toml_value(v)).map_err(|e| SweepError::Input(format!("--param {}: {e}", p.key)))?;
            values.push((p.key.clone(), v.clone()));
            name.push_str(&format!("_{}={}", short[k], sanitize(v)));
        }
        // A relative sheet.mesh is the base config's: made absolute, so that
        // the member configs written into the sweep folder stand alone.
        if let (Some(dir), Some(toml::Value::Table(sheet))) = (base_dir, t.get_mut("sheet"))
            && let Some(toml::Value::String(m)) = sheet.get_mut("mesh")
            && Path::new(m.as_str()).is_relative()
        {
            let p = dir.join(m.as_str());
            *m = std::fs::canonicalize(&p).unwrap_or(p).display().to_string();
        }
        let text = toml::to_string(&t).map_err(|e| SweepError::Input(format!("cannot write a member config: {e}")))?;
        let mut cfg = Config::from_toml(&text).map_err(|e| {
            let keys: Vec<&str> = params.iter().map(|p| p.key.as_str()).collect();
            SweepError::Input(format!(
                "member {name} ({}): {e} (is `{}` a config key? see `crumple default-config`)",
                values
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                keys.join("`, `")
            ))
        })?;
        cfg.base_dir = base_dir.map(Path::to_path_buf);
        let derived = cfg.derive().map_err(|e| {
            SweepError::Input(format!(
                "member {name} ({}): {e}",
                values
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        members.push(Member {
            name,
            values,
            toml: text,
            cfg,
            derived,
        });
    }
    Ok(members)
}

/// Options of [`run_sweep`].
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Members run at once.
    pub jobs: usize,
    /// Threads in all (each run gets `threads / jobs`, at least 1).
    pub threads: usize,
    /// Replace an existing non-empty output folder.
    pub overwrite: bool,
    /// No per-member lines.
    pub quiet: bool,
}

/// How the sweep ended.
#[derive(Debug)]
pub struct SweepReport {
    /// Members with their final status.
    pub statuses: Vec<(String, String)>,
    /// Any member blew up.
    pub blown_up: bool,
    /// The sweep was interrupted (SIGINT/SIGTERM).
    pub interrupted: bool,
    /// The manifest written.
    pub manifest: Value,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |err| SweepError::Io {
        path: path.to_path_buf(),
        err,
    }
}

fn write_manifest(dir: &Path, m: &Value) -> Result<(), SweepError> {
    let p = dir.join("sweep.json");
    crate::output::write_atomic(&p, serde_json::to_string_pretty(m).unwrap_or_default().as_bytes()).map_err(io(&p))
}

/// Runs every member into `out/<name>/`, `opts.jobs` at a time.
pub fn run_sweep(
    base_label: &str,
    params: &[Param],
    members: &[Member],
    out: &Path,
    opts: &SweepOptions,
) -> Result<SweepReport, SweepError> {
    if out.exists() {
        let nonempty = std::fs::read_dir(out).map_err(io(out))?.next().is_some();
        if nonempty && !opts.overwrite {
            return Err(SweepError::Input(format!(
                "output folder {} already exists and is not empty; use --overwrite to replace it or choose another with --out",
                out.display()
            )));
        }
        if nonempty {
            if !out.join("sweep.json").is_file() {
                return Err(SweepError::Input(format!(
                    "--overwrite: {} is not a sweep folder (no sweep.json); refusing to empty it",
                    out.display()
                )));
            }
            std::fs::remove_dir_all(out).map_err(io(out))?;
        }
    }
    let cdir = out.join("configs");
    std::fs::create_dir_all(&cdir)
        .map_err(|err| SweepError::Input(format!("cannot create {}: {err}", cdir.display())))?;
    let jobs = opts.jobs.clamp(1, members.len().max(1));
    let per_run = (opts.threads / jobs).max(1);
    let mut manifest = json!({
        "version": crate::VERSION,
        "config": base_label,
        "params": params.iter().map(|p| json!({"key": p.key, "values": p.values})).collect::<Vec<_>>(),
        "jobs": jobs,
        "threads_per_run": per_run,
        "members": members.iter().map(|m| json!({
            "name": m.name,
            "dir": m.name,
            "config": format!("configs/{}.toml", m.name),
            "values": m.values.iter().map(|(k, v)| (k.clone(), Value::String(v.clone()))).collect::<serde_json::Map<_, _>>(),
            "nodes": m.derived.nodes,
            "status": "pending",
        })).collect::<Vec<_>>(),
    });
    for m in members {
        let p = cdir.join(format!("{}.toml", m.name));
        crate::output::write_atomic(&p, m.toml.as_bytes()).map_err(io(&p))?;
    }
    write_manifest(out, &manifest)?;
    let next = AtomicUsize::new(0);
    let shared = Mutex::new((manifest.clone(), Vec::<(usize, String)>::new(), None::<SweepError>));
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let pool = match rayon::ThreadPoolBuilder::new().num_threads(per_run).build() {
                    Ok(p) => p,
                    Err(e) => {
                        let mut g = shared.lock().unwrap_or_else(|p| p.into_inner());
                        g.2 = Some(SweepError::Input(format!("cannot start {per_run} threads: {e}")));
                        return;
                    }
                };
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= members.len() {
                        break;
                    }
                    let m = &members[i];
                    let dir = out.join(&m.name);
                    if !opts.quiet {
                        eprintln!("[sweep] {} starting ({} nodes)", m.name, m.derived.nodes);
                    }
                    let t0 = std::time::Instant::now();
                    let ro = RunOptions {
                        quiet: true,
                        overwrite: false,
                        stop_at_step: None,
                    };
                    let res = pool.install(|| crate::run::run(&m.cfg, &m.derived, &dir, &ro));
                    let status = match &res {
                        Ok(s) => s.status.clone(),
                        Err(RunError::BlowUp(e)) => format!("blown_up: {e}"),
                        Err(RunError::Interrupted(step)) => format!("interrupted at step {step}"),
                        Err(e) => format!("error: {e}"),
                    };
                    if !opts.quiet {
                        eprintln!("[sweep] {} {status} ({:.1} s)", m.name, t0.elapsed().as_secs_f64());
                    }
                    let mut g = shared.lock().unwrap_or_else(|p| p.into_inner());
                    let entry = &mut g.0["members"][i];
                    entry["status"] = json!(status);
                    entry["wall_time_s"] = json!(t0.elapsed().as_secs_f64());
                    if let Err(e) = write_manifest(out, &g.0)
                        && g.2.is_none()
                    {
                        g.2 = Some(e);
                    }
                    g.1.push((i, status));
                    if matches!(res, Err(RunError::Interrupted(_))) {
                        // Do not start more members.
                        next.store(members.len(), Ordering::SeqCst);
                    }
                }
            });
        }
    });
    let (m, mut done, err) = shared.into_inner().unwrap_or_else(|p| p.into_inner());
    manifest = m;
    if let Some(e) = err {
        return Err(e);
    }
    done.sort_by_key(|(i, _)| *i);
    let statuses: Vec<(String, String)> = done.into_iter().map(|(i, s)| (members[i].name.clone(), s)).collect();
    Ok(SweepReport {
        blown_up: statuses.iter().any(|(_, s)| s.starts_with("blown_up")),
        interrupted: statuses.iter().any(|(_, s)| s.starts_with("interrupted")) || statuses.len() < members.len(),
        statuses,
        manifest,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::DEFAULT_CONFIG;

    #[test]
    fn params_parse_and_refuse_bad_syntax() {
        let p = parse_param("sheet.side=4e-3, 8e-3").unwrap();
        assert_eq!(p.key, "sheet.side");
        assert_eq!(p.values, vec!["4e-3", "8e-3"]);
        for bad in [
            "sheet.side",
            "side=1,2",
            "=1",
            "sheet.side=",
            "sheet.side=1,,2",
            "sheet.side=1,1",
            "a..b=1",
        ] {
            assert!(parse_param(bad).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn expansion_is_the_cartesian_product_with_validated_members() {
        let ps = [
            parse_param("sheet.side=4e-3,5.5e-3").unwrap(),
            parse_param("sheet.seed=1,2,3").unwrap(),
        ];
        let m = expand(DEFAULT_CONFIG, &ps).unwrap();
        assert_eq!(m.len(), 6);
        assert_eq!(m[0].name, "000_side=4e-3_seed=1");
        assert_eq!(m[5].name, "005_side=5.5e-3_seed=3");
        assert_eq!(m[4].cfg.sheet.side, Some(5.5e-3));
        assert_eq!(m[4].cfg.sheet.seed, 2);
        // An integer for a float key is fine; a string for a shape works.
        let e = expand(DEFAULT_CONFIG, &[parse_param("sheet.nodes_across=56,2").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("sheet.nodes_across"), "{e}");
        let m = expand(DEFAULT_CONFIG, &[parse_param("integrator.safety=1,0.25").unwrap()]).unwrap();
        assert_eq!(m[0].cfg.integrator.safety, 1.0);
        // Unknown keys are refused and named.
        let e = expand(DEFAULT_CONFIG, &[parse_param("sheet.sid=1e-3").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("sid"), "{e}");
        let e = expand(DEFAULT_CONFIG, &[parse_param("shet.side=1e-3").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("shet"), "{e}");
        // A key below a scalar.
        let e = expand(DEFAULT_CONFIG, &[parse_param("title.x=1").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("title"), "{e}");
        // A new section is created (the thermostat).
        let m = expand(
            DEFAULT_CONFIG,
            &[parse_param("thermostat.temperature=0.1,\"0.5 kappa\"").unwrap()],
        );
        assert!(m.is_ok(), "{:?}", m.err());
    }
}
