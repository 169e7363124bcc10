//! The run loop and its observers: time series, snapshots, progress,
//! summary. The order per step is: integrate (see [`crate::sim`]), then
//! observers see the state at the end of the step, then stop conditions.

use crate::config::{Config, Derived};
use crate::output::{self, fmt_f64, vtk};
use crate::sim::Simulation;
use glam::DVec3;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("output folder {0} already exists and is not empty; use --overwrite to replace it")]
    Exists(PathBuf),
    #[error("cannot write {path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
    #[error("the run stopped: {0}")]
    BlowUp(#[from] crate::sim::BlowUp),
    #[error("output folder {path} is not writable: {err}")]
    NotWritable { path: PathBuf, err: std::io::Error },
    #[error("interrupted after step {0}; a checkpoint was written; continue with `crumple resume`")]
    Interrupted(u64),
    #[error("cannot resume: {0}")]
    Resume(String),
    #[error("sheet.initial_state: {0}")]
    InitialState(String),
}

static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Number of run loops that check [`STOP`] right now.
static LISTENING: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Marks a run loop as checking [`STOP`] while it lives.
struct Listening;

impl Listening {
    fn new() -> Self {
        LISTENING.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        Listening
    }
}

impl Drop for Listening {
    fn drop(&mut self) {
        LISTENING.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
    }
}

/// Ask the running loop to stop cleanly after the current step (called from
/// the SIGINT/SIGTERM handler): it writes a checkpoint, flushes its outputs
/// and returns [`RunError::Interrupted`]. When no run loop is listening (a
/// scenario, a rod or theory command, set-up between sweep members), or on
/// a second request, the process exits at once with status 130; the files
/// already written are whole (every file is written atomically).
pub fn request_stop() {
    let listening = LISTENING.load(std::sync::atomic::Ordering::SeqCst) > 0;
    if !listening || STOP.swap(true, std::sync::atomic::Ordering::SeqCst) {
        eprintln!("interrupted");
        std::process::exit(130);
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |err| RunError::Io {
        path: path.to_path_buf(),
        err,
    }
}

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    pub quiet: bool,
    pub overwrite: bool,
    /// Stop cleanly (checkpoint, exit as interrupted) after this step.
    pub stop_at_step: Option<u64>,
}

/// What `summary.json` holds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub version: &'static str,
    pub status: String,
    pub diagnosis: Option<String>,
    pub nodes: usize,
    pub steps: u64,
    pub time: f64,
    pub time_step: f64,
    pub threads: usize,
    pub wall_time_s: f64,
    pub node_steps_per_s: f64,
    pub radius_ratio: f64,
    pub volume_fraction: f64,
    pub energies: crate::sim::Energies,
    pub kinetic: f64,
    pub work: f64,
    pub dissipated: f64,
    /// Plastic work of a plastic beam sheet (J); included in `dissipated`.
    pub plastic_work: f64,
    /// (work − dissipated − ΔE_total) / the largest of |work|, |E(0)| and
    /// |potential energy|.
    pub relative_balance_error: f64,
    /// Metropolis-judged heated steps: judged, retried, retries accepted,
    /// rejected, Σ ΔH accepted (J).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metropolis: Option<crate::sim::MetropolisStats>,
    /// The energy the Metropolis test judged: "shadow" or "exact"
    /// (`thermostat.metropolis_energy`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub metropolis_energy: Option<String>,
    pub force: f64,
    pub pressure: f64,
    pub contacts: u64,
    pub rebuilds: u64,
    pub radius_of_gyration: f64,
    pub snapshots: usize,
}

/// The config as run: every default filled in, plus the derived values.
pub fn resolved_toml(cfg: &Config, d: &Derived) -> String {
    let mut c = cfg.clone();
    if let Some(m) = &d.sheet_mesh {
        // The copy in the run folder, next to this file.
        c.sheet.mesh = Some(m.run_file_name().into());
    } else {
        c.sheet.lattice_constant = Some(d.lattice_constant);
    }
    c.sheet.nodes_across = None;
    c.sheet.perturbation = Some(d.perturbation);
    if d.initial_state_path.is_some() {
        c.sheet.initial_state.clone_from(&d.initial_state_path);
    }
    c.material.poisson_ratio = Some(d.poisson_ratio);
    if d.beam_section.is_some() {
        c.model.section.clone_from(&d.beam_section);
        c.model.yield_stress = d.yield_stress;
    } else {
        c.model.spring_constant = Some(d.spring_constant);
        c.model.hinge_constant = Some(d.hinge_constant);
    }
    if c.contacts.kind != "none" {
        c.contacts.stiffness = Some(d.contact_stiffness);
        c.contacts.skin = Some(d.contact_skin);
    }
    if c.contacts.kind == "triangles" {
        c.contacts.modulus = Some(d.contact_modulus);
        c.contacts.adhesion = Some(d.contact_adhesion);
        c.contacts.friction = Some(d.contact_friction);
    }
    if c.confinement.kind != "none" {
        c.confinement.initial_radius = Some(d.initial_radius);
        c.confinement.stiffness = Some(d.wall_stiffness);
    }
    c.integrator.time_step = Some(d.time_step);
    c.integrator.damping = Some(d.damping);
    c.output.timeseries_interval = Some(d.timeseries_interval);
    c.output.snapshot_interval = Some(d.snapshot_interval);
    let mut s = format!(
        "# crumple {} — the configuration as run, with every default and derived value.\n",
        crate::VERSION
    );
    s.push_str(&toml::to_string(&c).unwrap_or_default());
    s.push_str("\n# Derived quantities (not read back).\n");
    if let Ok(toml::Value::Table(t)) = toml::Value::try_from(d) {
        let mut t = t;
        t.remove("shape");
        t.remove("warnings");
        // Nested under `derived` so that sub-tables (the bath, the fold)
        // become [derived.thermostat] and the file stays valid TOML.
        let mut outer = toml::Table::new();
        outer.insert("derived".into(), toml::Value::Table(t));
        s.push_str(&toml::to_string(&outer).unwrap_or_default());
    }
    s
}

const HEADER: &str = "step,time,radius_ratio,volume_fraction,stretching,bending,contact,wall,kinetic,total,work,dissipated,balance_error,pressure,force,adhesion,contacts,wall_contacts,candidates,rebuilds,radius_of_gyration,kinetic_temperature,bath_temperature,plastic_work";

struct Observer {
    dir: PathBuf,
    /// The whole time series; rewritten atomically at every flush, so the
    /// file on disk is always complete.
    csv: String,
    pvd: Vec<(f64, String)>,
    area: f64,
    thickness: f64,
    r0: f64,
    e0: f64,
    snapshots: bool,
    config_digest: u64,
    sheet_digest: u64,
    /// `output.flush_seconds`: a row older than this on disk is flushed.
    flush_every: Duration,
    last_flush: Instant,
}

/// The identity of the sheet of `sim` stored in checkpoints (see
/// [`crate::checkpoint::sheet_digest`]).
fn sheet_digest(sim: &Simulation, d: &Derived) -> u64 {
    crate::checkpoint::sheet_digest(&sim.x0, &sim.topo.triangles, d.sheet_mesh.is_some())
}

/// `output.flush_seconds` (validated finite and ≥ 0).
fn flush_every(cfg: &Config) -> Duration {
    let s = cfg.output.flush_seconds.unwrap_or(crate::config::DEFAULT_FLUSH_SECONDS);
    Duration::try_from_secs_f64(s).unwrap_or(Duration::MAX)
}

impl Observer {
    fn volume_fraction(&self, r: f64) -> f64 {
        self.area * self.thickness / (4.0 / 3.0 * std::f64::consts::PI * r * r * r)
    }

    fn row(&mut self, s: &Simulation) -> Result<(), RunError> {
        let e = s.energies;
        let ke = s.kinetic_energy();
        let total = s.total_energy();
        let obs = s.confinement_obs().unwrap_or_default();
        let cs = s.contact_stats();
        let (rr, phi) = if obs.radius > 0.0 {
            (obs.radius / self.r0, self.volume_fraction(obs.radius))
        } else {
            (f64::NAN, f64::NAN)
        };
        let cols = [
            fmt_f64(s.time),
            fmt_f64(rr),
            fmt_f64(phi),
            fmt_f64(e.stretching),
            fmt_f64(e.bending),
            fmt_f64(e.contact),
            fmt_f64(e.wall),
            fmt_f64(ke),
            fmt_f64(total),
            fmt_f64(s.work),
            fmt_f64(s.dissipated),
            fmt_f64(s.work - s.dissipated - (total - self.e0)),
            fmt_f64(obs.pressure),
            fmt_f64(obs.force),
            fmt_f64(e.adhesion),
        ];
        use std::fmt::Write as _;
        writeln!(
            self.csv,
            "{},{},{},{},{},{},{},{},{},{}",
            s.step,
            cols.join(","),
            cs.contacts,
            obs.wall_contacts,
            cs.candidates,
            cs.rebuilds,
            fmt_f64(s.radius_of_gyration()),
            fmt_f64(s.kinetic_temperature()),
            fmt_f64(s.thermostat.map(|t| t.kt(s.step)).unwrap_or(0.0)),
            fmt_f64(s.plastic_work())
        )
        .expect("writing to a String");
        // Wall-clock timed: when the file is rewritten, never what it holds.
        if self.last_flush.elapsed() >= self.flush_every {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), RunError> {
        let p = self.dir.join("timeseries.csv");
        output::write_atomic(&p, self.csv.as_bytes()).map_err(io(&p))?;
        self.last_flush = Instant::now();
        Ok(())
    }

    fn checkpoint(&mut self, s: &Simulation) -> Result<(), RunError> {
        self.flush()?;
        let (contact_x_build, contact_rebuilds) = s.contact.as_ref().map(|c| c.save_state()).unwrap_or_default();
        let ck = crate::checkpoint::Checkpoint {
            config_digest: self.config_digest,
            sheet_digest: self.sheet_digest,
            step: s.step,
            time: s.time,
            work: s.work,
            dissipated: s.dissipated,
            e0: self.e0,
            x: s.x.clone(),
            v: s.v.clone(),
            contact_x_build,
            contact_rebuilds,
            contact_extra: s.contact.as_ref().map(|c| c.save_extra()).unwrap_or_default(),
            confinement: s.confinement.as_ref().map(|c| c.save_state()).unwrap_or_default(),
            beam_q: s
                .beam
                .as_ref()
                .map(|b| b.q.iter().flatten().copied().collect())
                .unwrap_or_default(),
            beam_w: s.beam.as_ref().map(|b| b.w.clone()).unwrap_or_default(),
            beam_plastic: s.beam.as_ref().map(|b| b.plastic_flat()).unwrap_or_default(),
            plastic_work: s.plastic_work(),
            metropolis: crate::sim::MetropolisStats {
                consecutive: 0,
                ..s.metropolis_stats
            },
            pvd: self.pvd.clone(),
            timeseries: self.csv.clone(),
        };
        let p = self.dir.join("checkpoint.bin");
        ck.write(&p).map_err(io(&p))
    }

    fn snapshot(&mut self, s: &Simulation) -> Result<(), RunError> {
        let name = format!("snapshots/snap_{:09}.vtu", s.step);
        self.snapshot_as(s, name)
    }

    fn snapshot_as(&mut self, s: &Simulation, name: String) -> Result<(), RunError> {
        self.flush()?;
        if !self.snapshots {
            return Ok(());
        }
        // Energy densities, curvatures, strain (serial: same bits for any thread count).
        let nf = match &s.beam {
            Some(b) => {
                let (st, be) = b.node_energies(&s.x);
                crate::analyze::fields::NodeFields::from_node_energies(&s.x, &s.x0, &s.topo.triangles, st, be)
            }
            None => crate::analyze::fields::NodeFields::compute(&s.x, &s.x0, &s.topo.triangles, &s.elastic),
        };
        let plastic = s
            .beam
            .as_ref()
            .map(|b| (b.sheet.node_plastic_strain(), b.sheet.node_plastic_work()));
        let disp: Vec<DVec3> = s.x.iter().zip(&s.x0).map(|(a, b)| *a - *b).collect();
        let mut fields = vec![
            vtk::Field::Vector("displacement", &disp),
            vtk::Field::Vector("velocity", &s.v),
            vtk::Field::Vector("reference", &s.x0),
        ];
        fields.extend(nf.vtk_fields());
        if let Some((strain, work)) = &plastic {
            fields.push(vtk::Field::Scalar("plastic_strain", strain));
            fields.push(vtk::Field::Scalar("plastic_work", work));
        }
        // Beam model: the node orientations q = [w, x, y, z] (body z = sheet
        // normal) and angular velocities, and the per-beam plastic rest
        // state (FieldData, beams in the kernel's order), which the beam
        // energy needs besides the positions (`crumple analyze`).
        let q_flat: Vec<f64> = s
            .beam
            .as_ref()
            .map(|b| b.q.iter().flatten().copied().collect())
            .unwrap_or_default();
        let plastic_state: Vec<f64> = s
            .beam
            .as_ref()
            .map(|b| b.sheet.plastic_state().iter().flatten().copied().collect())
            .unwrap_or_default();
        if let Some(b) = &s.beam {
            fields.push(vtk::Field::Components("orientation", 4, &q_flat));
            fields.push(vtk::Field::Vector("angular_velocity", &b.w));
        }
        let field_data: Vec<(&str, usize, &[f64])> = if plastic_state.is_empty() {
            Vec::new()
        } else {
            vec![("beam_plastic_state", 6, &plastic_state)]
        };
        let doc = vtk::vtu_with_field_data(&s.x, &s.topo.triangles, &fields, &field_data);
        let path = self.dir.join(&name);
        output::write_atomic(&path, doc.as_bytes()).map_err(io(&path))?;
        self.pvd.push((s.time, name));
        let pvd_path = self.dir.join("sheet.pvd");
        output::write_atomic(&pvd_path, vtk::pvd(&self.pvd).as_bytes()).map_err(io(&pvd_path))
    }
}

/// Prepare an empty run folder. Refuses a non-empty existing one unless
/// `overwrite`, in which case the old crumple outputs are removed.
pub fn prepare_dir(dir: &Path, overwrite: bool) -> Result<(), RunError> {
    let not_writable = |err| RunError::NotWritable {
        path: dir.to_path_buf(),
        err,
    };
    if dir.exists() {
        let nonempty = std::fs::read_dir(dir).map_err(not_writable)?.next().is_some();
        if nonempty && !overwrite {
            return Err(RunError::Exists(dir.to_path_buf()));
        }
        if nonempty {
            // Check writability before removing anything.
            let probe = dir.join(".crumple-write-test");
            std::fs::write(&probe, b"").map_err(not_writable)?;
            let _ = std::fs::remove_file(&probe);
            for f in [
                "timeseries.csv",
                "summary.json",
                "config.resolved.toml",
                "sheet.pvd",
                "checkpoint.bin",
            ] {
                let _ = std::fs::remove_file(dir.join(f));
            }
            let _ = std::fs::remove_dir_all(dir.join("snapshots"));
        }
    }
    std::fs::create_dir_all(dir.join("snapshots")).map_err(not_writable)?;
    let probe = dir.join(".crumple-write-test");
    std::fs::write(&probe, b"").map_err(not_writable)?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Bytes the planned outputs will take: snapshots (about 320 B per node
/// each, base64 included), a checkpoint (72 B per node) and the time series.
pub fn planned_output_bytes(cfg: &Config, d: &Derived) -> u64 {
    let snaps = if cfg.output.snapshots {
        d.steps / d.snapshot_interval + 2
    } else {
        0
    };
    let rows = d.steps / d.timeseries_interval + 2;
    snaps * 320 * d.nodes as u64 + 2 * 72 * d.nodes as u64 + rows * 400
}

/// A warning when the free disk space at `dir` is below the planned output size.
pub fn disk_warning(cfg: &Config, d: &Derived, dir: &Path) -> Option<String> {
    let need = planned_output_bytes(cfg, d);
    let free = available_bytes(dir)?;
    (free < need).then(|| {
        format!(
            "the planned outputs need about {:.1} MiB but only {:.1} MiB are free at {}",
            need as f64 / 1048576.0,
            free as f64 / 1048576.0,
            dir.display()
        )
    })
}

/// Free bytes on the file system holding `dir` (or its nearest existing
/// ancestor), if the platform tells.
pub fn available_bytes(dir: &Path) -> Option<u64> {
    let mut p = dir.to_path_buf();
    while !p.exists() {
        p = p.parent()?.to_path_buf();
        if p.as_os_str().is_empty() {
            p = PathBuf::from(".");
        }
    }
    let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).ok()?;
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: c is a valid C string, st a valid out-pointer.
    let r = unsafe { libc::statvfs(c.as_ptr(), &mut st) };
    (r == 0).then(|| st.f_bavail as u64 * st.f_frsize as u64)
}

/// Digest of the resolved config text, stored in checkpoints.
fn digest(text: &str) -> u64 {
    crate::checkpoint::fnv1a(text.as_bytes())
}

/// Run a validated config into `dir`.
pub fn run(cfg: &Config, d: &Derived, dir: &Path, opts: &RunOptions) -> Result<Summary, RunError> {
    if let Some(ck) = &d.initial_state {
        // Checked before anything is written.
        let probe = crate::setup::build(cfg, d);
        check_initial_state(&probe, d, ck)?;
    }
    prepare_dir(dir, opts.overwrite)?;
    if let Some(m) = &d.sheet_mesh {
        // The run folder is self-contained: the mesh as read, byte for byte.
        let p = dir.join(m.run_file_name());
        output::write_atomic(&p, &m.bytes).map_err(io(&p))?;
    }
    let resolved = resolved_toml(cfg, d);
    let p = dir.join("config.resolved.toml");
    output::write_atomic(&p, resolved.as_bytes()).map_err(io(&p))?;
    let mut sim = crate::setup::build(cfg, d);
    if let Some(ck) = &d.initial_state {
        apply_initial_state(&mut sim, d, ck)?;
    }
    let mut obs = Observer {
        dir: dir.to_path_buf(),
        csv: format!("{HEADER}\n"),
        pvd: Vec::new(),
        area: d.sheet_area,
        thickness: cfg.material.thickness,
        r0: d.initial_radius,
        e0: sim.total_energy(),
        snapshots: cfg.output.snapshots,
        config_digest: digest(&resolved),
        sheet_digest: sheet_digest(&sim, d),
        flush_every: flush_every(cfg),
        last_flush: Instant::now(),
    };
    obs.row(&sim)?;
    obs.snapshot(&sim)?;
    obs.checkpoint(&sim)?;
    drive(cfg, d, sim, obs, opts)
}

/// `sheet.initial_state` against the sheet built from the config: the
/// same node count, and no bond stretched to twice its rest length (a state
/// of another sheet with the same count).
fn check_initial_state(sim: &Simulation, d: &Derived, ck: &crate::checkpoint::Checkpoint) -> Result<(), RunError> {
    let path = d.initial_state_path.as_deref().unwrap_or("");
    let n = sim.nodes();
    if ck.x.len() != n || ck.v.len() != n {
        return Err(RunError::InitialState(format!(
            "{path} has {} nodes, the sheet of this config {n}",
            ck.x.len()
        )));
    }
    if ck.sheet_digest != sheet_digest(sim, d) {
        return Err(RunError::InitialState(format!(
            "{path} is the state of another sheet (its triangles{} differ from this config's {})",
            if d.sheet_mesh.is_some() {
                " or rest positions"
            } else {
                ""
            },
            if d.sheet_mesh.is_some() {
                "sheet.mesh"
            } else {
                "lattice"
            }
        )));
    }
    for e in &sim.topo.edges {
        let (i, j) = (e[0] as usize, e[1] as usize);
        let l = (ck.x[i] - ck.x[j]).length();
        let l0 = (sim.x0[i] - sim.x0[j]).length();
        if l.is_nan() || l >= 2.0 * l0 {
            return Err(RunError::InitialState(format!(
                "{path} does not fit this config's lattice: bond {i}–{j} is {:.2} times its rest length",
                l / l0
            )));
        }
    }
    if let Some(b) = sim.beam.as_ref()
        && (ck.beam_q.len() != 4 * b.q.len() || ck.beam_w.len() != b.q.len())
    {
        return Err(RunError::InitialState(format!(
            "the beam state in {path} does not match the beam sheet of the config"
        )));
    }
    Ok(())
}

/// Start `sim` (just built, step 0) from the saved state: positions,
/// velocities, beam orientations and plastic state, the shell's centre and
/// radius. The shell then follows this config's protocol: it holds (speed
/// 0) when the state's radius is at the final radius and
/// `confinement.hold_steps` is given, else it shrinks at `shrink_speed`.
/// Contact lists are built afresh at the state's positions (friction
/// anchors start anew).
fn apply_initial_state(sim: &mut Simulation, d: &Derived, ck: &crate::checkpoint::Checkpoint) -> Result<(), RunError> {
    check_initial_state(sim, d, ck)?;
    sim.x.clone_from(&ck.x);
    sim.v.clone_from(&ck.v);
    if let Some(b) = sim.beam.as_mut() {
        if !b.set_plastic_flat(&ck.beam_plastic) {
            return Err(RunError::InitialState(
                "the state's plastic state does not match the beam sheet of the config".into(),
            ));
        }
        for (q, c) in b.q.iter_mut().zip(ck.beam_q.chunks_exact(4)) {
            q.copy_from_slice(c);
        }
        b.w.clone_from(&ck.beam_w);
    }
    if let Some(c) = sim.contact.as_mut() {
        c.restore_state(&ck.x, 0);
    }
    if let Some(c) = sim.confinement.as_mut() {
        if ck.confinement.is_empty() {
            let center = ck.x.iter().copied().sum::<DVec3>() / ck.x.len() as f64;
            c.reset_sphere(center, d.start_radius);
        } else {
            c.restore_state(&ck.confinement).map_err(RunError::InitialState)?;
        }
        let hold = d.hold_steps > 0 && d.final_radius > 0.0 && d.start_radius <= d.final_radius;
        c.set_speed(if hold { 0.0 } else { d.shrink_speed });
    }
    sim.compute_forces();
    Ok(())
}

/// The config part of a `config.resolved.toml` (without the derived table).
fn config_part(resolved: &str) -> &str {
    resolved.split("\n# Derived quantities").next().unwrap_or(resolved)
}

/// Continue the run in `dir` from its checkpoint. The continuation is bit
/// for bit the same as an uninterrupted run, whatever the thread counts.
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<Summary, RunError> {
    let p = dir.join("config.resolved.toml");
    let resolved = std::fs::read_to_string(&p)
        .map_err(|e| RunError::Resume(format!("{} is not a crumple run folder: {e}", dir.display())))?;
    let mut cfg =
        Config::from_toml(config_part(&resolved)).map_err(|e| RunError::Resume(format!("{}: {e}", p.display())))?;
    // sheet.mesh is the copy in the run folder.
    cfg.base_dir = Some(dir.to_path_buf());
    let d = cfg
        .derive()
        .map_err(|e| RunError::Resume(format!("{}: {e}", p.display())))?;
    let ck = crate::checkpoint::Checkpoint::read(&dir.join("checkpoint.bin"))
        .map_err(|e| RunError::Resume(e.to_string()))?;
    if ck.config_digest != digest(&resolved) {
        return Err(RunError::Resume(format!(
            "{} was changed after the checkpoint was written; a resumed run must use the same config",
            p.display()
        )));
    }
    // Temporary files left by a kill during an atomic write.
    for sub in [dir.to_path_buf(), dir.join("snapshots")] {
        if let Ok(entries) = std::fs::read_dir(&sub) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                if name.starts_with('.') && name.ends_with(".tmp") {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }
    let mut sim = crate::setup::build(&cfg, &d);
    if ck.x.len() != sim.nodes() || ck.v.len() != sim.nodes() {
        return Err(RunError::Resume(format!(
            "checkpoint has {} nodes, the config {}",
            ck.x.len(),
            sim.nodes()
        )));
    }
    if ck.sheet_digest != sheet_digest(&sim, &d) {
        return Err(RunError::Resume(format!(
            "the sheet built from {} is not the checkpoint's{}",
            p.display(),
            match &d.sheet_mesh {
                Some(m) => format!(" ({} was changed after the checkpoint was written)", m.source.display()),
                None => String::new(),
            }
        )));
    }
    sim.x.clone_from(&ck.x);
    sim.v.clone_from(&ck.v);
    sim.step = ck.step;
    sim.time = ck.time;
    if let Some(c) = sim.confinement.as_mut() {
        c.restore_state(&ck.confinement).map_err(RunError::Resume)?;
    }
    if let Some(c) = sim.contact.as_mut() {
        c.restore_state(&ck.contact_x_build, ck.contact_rebuilds);
        c.restore_extra(&ck.contact_extra).map_err(RunError::Resume)?;
    }
    if let Some(b) = sim.beam.as_mut() {
        let n = b.q.len();
        if ck.beam_q.len() != 4 * n || ck.beam_w.len() != n || !b.set_plastic_flat(&ck.beam_plastic) {
            return Err(RunError::Resume(
                "the checkpoint's beam state does not match the beam sheet of the config".into(),
            ));
        }
        for (q, c) in b.q.iter_mut().zip(ck.beam_q.chunks_exact(4)) {
            q.copy_from_slice(c);
        }
        b.w.clone_from(&ck.beam_w);
        b.plastic_work = ck.plastic_work;
        b.sheet.plastic_work = ck.plastic_work;
    }
    sim.compute_forces();
    sim.work = ck.work;
    sim.dissipated = ck.dissipated;
    sim.metropolis_stats = ck.metropolis;
    let o = sim.confinement_obs().unwrap_or_default();
    if sim.step >= d.steps
        || (d.hold_steps == 0 && d.final_radius > 0.0 && o.radius <= d.final_radius)
        || cfg.confinement.stop_force.is_some_and(|f| o.force >= f)
    {
        return Err(RunError::Resume(format!(
            "the run in {} is already complete (step {})",
            dir.display(),
            sim.step
        )));
    }
    let mut obs = Observer {
        dir: dir.to_path_buf(),
        csv: ck.timeseries.clone(),
        pvd: ck.pvd.clone(),
        area: d.sheet_area,
        thickness: cfg.material.thickness,
        r0: d.initial_radius,
        e0: ck.e0,
        snapshots: cfg.output.snapshots,
        config_digest: ck.config_digest,
        sheet_digest: ck.sheet_digest,
        flush_every: flush_every(&cfg),
        last_flush: Instant::now(),
    };
    obs.flush()?;
    if !opts.quiet {
        eprintln!("resuming {} at step {} of {}", dir.display(), sim.step, d.steps);
    }
    drive(&cfg, &d, sim, obs, opts)
}

fn drive(
    cfg: &Config,
    d: &Derived,
    mut sim: Simulation,
    mut obs: Observer,
    opts: &RunOptions,
) -> Result<Summary, RunError> {
    let _listening = Listening::new();
    let dir = obs.dir.clone();
    let stops = &cfg.confinement;
    let r_stop = d.final_radius;
    let ck_every = cfg.output.checkpoint_interval.unwrap_or(d.snapshot_interval).max(1);
    let step0 = sim.step;
    let progress = Progress::new(d.steps, step0, opts.quiet);
    let start = Instant::now();
    let status;
    // The last state that passed the health checks, written as a snapshot
    // if the run blows up.
    let mut last_good = (sim.step, sim.time, sim.x.clone(), sim.v.clone());
    loop {
        let checked = sim.step().and_then(|_| {
            if sim.step.is_multiple_of(d.timeseries_interval) {
                sim.sync();
                sim.check_health(cfg.material.thickness.max(d.lattice_constant), obs.e0)?;
                last_good.0 = sim.step;
                last_good.1 = sim.time;
                last_good.2.clone_from(&sim.x);
                last_good.3.clone_from(&sim.v);
            }
            Ok(())
        });
        if let Err(e) = checked {
            sim.sync();
            obs.row(&sim)?;
            obs.flush()?;
            // Snapshot of the last good state.
            let (step, time) = (sim.step, sim.time);
            sim.x.clone_from(&last_good.2);
            sim.v.clone_from(&last_good.3);
            sim.step = last_good.0;
            sim.time = last_good.1;
            sim.compute_forces();
            if cfg.output.snapshots {
                obs.snapshot_as(&sim, format!("snapshots/last_good_{:09}.vtu", last_good.0))?;
            }
            sim.step = step;
            sim.time = time;
            progress.finish();
            let summary = make_summary(&sim, &obs, d, start, step0, "blown_up".into(), Some(e.to_string()));
            write_summary(&dir, &summary)?;
            return Err(RunError::BlowUp(e));
        }
        let o = sim.confinement_obs().unwrap_or_default();
        // confinement.hold_steps: at the final radius the shell stops and
        // stays (its speed, 0 from here, is part of the checkpoint); the
        // run ends at d.steps, which counts the hold.
        if d.hold_steps > 0
            && r_stop > 0.0
            && o.radius <= r_stop
            && let Some(c) = sim.confinement.as_mut()
        {
            c.set_speed(0.0);
        }
        let done = sim.step >= d.steps
            || (d.hold_steps == 0 && r_stop > 0.0 && o.radius <= r_stop)
            || stops.stop_force.is_some_and(|f| o.force >= f);
        let stop = STOP.load(std::sync::atomic::Ordering::SeqCst) || opts.stop_at_step == Some(sim.step);
        if done
            || stop
            || sim.step.is_multiple_of(d.timeseries_interval)
            || sim.step.is_multiple_of(d.snapshot_interval)
            || sim.step.is_multiple_of(ck_every)
        {
            sim.sync();
        }
        if sim.step.is_multiple_of(d.timeseries_interval) || done {
            obs.row(&sim)?;
        }
        if sim.step.is_multiple_of(d.snapshot_interval) || done {
            obs.snapshot(&sim)?;
        }
        if sim.step.is_multiple_of(ck_every) || done {
            obs.checkpoint(&sim)?;
        }
        progress.update(&sim, &obs);
        if done {
            if stops.stop_force.is_some_and(|f| o.force >= f) {
                status = "completed: confining force reached".to_string();
            } else if d.hold_steps == 0 && r_stop > 0.0 && o.radius <= r_stop {
                status = "completed: final radius reached".into();
            } else {
                status = "completed: step limit reached".into();
            }
            break;
        }
        if stop {
            obs.checkpoint(&sim)?;
            progress.finish();
            let summary = make_summary(&sim, &obs, d, start, step0, "interrupted".into(), None);
            write_summary(&dir, &summary)?;
            return Err(RunError::Interrupted(sim.step));
        }
    }
    obs.flush()?;
    progress.finish();
    let summary = make_summary(&sim, &obs, d, start, step0, status, None);
    write_summary(&dir, &summary)?;
    Ok(summary)
}

fn make_summary(
    sim: &Simulation,
    obs: &Observer,
    d: &Derived,
    start: Instant,
    step0: u64,
    status: String,
    diagnosis: Option<String>,
) -> Summary {
    let wall = start.elapsed().as_secs_f64();
    let o = sim.confinement_obs().unwrap_or_default();
    let total = sim.total_energy();
    let cs = sim.contact_stats();
    Summary {
        version: crate::VERSION,
        status,
        diagnosis,
        nodes: sim.nodes(),
        steps: sim.step,
        time: sim.time,
        time_step: d.time_step,
        threads: rayon::current_num_threads(),
        wall_time_s: wall,
        node_steps_per_s: (sim.step - step0) as f64 * sim.nodes() as f64 / wall.max(1e-9),
        radius_ratio: o.radius / obs.r0,
        volume_fraction: if o.radius > 0.0 {
            obs.volume_fraction(o.radius)
        } else {
            f64::NAN
        },
        energies: sim.energies,
        kinetic: sim.kinetic_energy(),
        work: sim.work,
        dissipated: sim.dissipated,
        plastic_work: sim.plastic_work(),
        relative_balance_error: (sim.work - sim.dissipated - (total - obs.e0)) / sim.balance_scale(obs.e0),
        metropolis: sim.metropolis.then_some(sim.metropolis_stats),
        metropolis_energy: sim
            .metropolis
            .then(|| if sim.metropolis_exact { "exact" } else { "shadow" }.to_string()),
        force: o.force,
        pressure: o.pressure,
        contacts: cs.contacts,
        rebuilds: cs.rebuilds,
        radius_of_gyration: sim.radius_of_gyration(),
        snapshots: obs.pvd.len(),
    }
}

fn write_summary(dir: &Path, s: &Summary) -> Result<(), RunError> {
    let p = dir.join("summary.json");
    let text = serde_json::to_string_pretty(s).unwrap_or_default();
    output::write_atomic(&p, text.as_bytes()).map_err(io(&p))
}

/// A progress bar of `total` steps, `done` of them made before (a resumed
/// run), on stderr, only when stderr is an interactive terminal (none in
/// pipes, logs or tests).
pub(crate) fn terminal_bar(total: u64, done: u64) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        // A resumed run starts where it stopped, and its ETA counts only
        // the steps made since.
        let b = indicatif::ProgressBar::new(total).with_position(done);
        b.reset_eta();
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}% ETA {eta:>4} {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    })
}

/// Progress bar on a terminal, plain log lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    log: bool,
    last: std::cell::Cell<Instant>,
    total: u64,
}

impl Progress {
    fn new(total: u64, done: u64, quiet: bool) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = if quiet { None } else { terminal_bar(total, done) };
        Progress {
            bar,
            log: !quiet && !tty,
            last: std::cell::Cell::new(Instant::now()),
            total,
        }
    }

    fn message(sim: &Simulation, obs: &Observer) -> String {
        let e = sim.energies.stretching + sim.energies.bending;
        match sim.confinement_obs().filter(|o| o.radius > 0.0) {
            Some(o) => format!(
                "step {} R/R0 {:.3} Φ {:.3} E {e:.3e} J",
                sim.step,
                o.radius / obs.r0,
                obs.volume_fraction(o.radius)
            ),
            // A free sheet (no shell): its radius of gyration instead.
            None => format!("step {} Rg {:.3e} m E {e:.3e} J", sim.step, sim.radius_of_gyration()),
        }
    }

    fn update(&self, sim: &Simulation, obs: &Observer) {
        if !sim.step.is_multiple_of(256) {
            return;
        }
        if let Some(b) = &self.bar {
            b.set_position(sim.step);
            b.set_message(Self::message(sim, obs));
        } else if self.log && self.last.get().elapsed().as_secs_f64() > 10.0 {
            self.last.set(Instant::now());
            eprintln!(
                "[crumple] {:5.1}% {}",
                100.0 * sim.step as f64 / self.total.max(1) as f64,
                Self::message(sim, obs)
            );
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Human-readable report of a validated config (`crumple check`).
pub fn check_report(cfg: &Config, d: &Derived) -> String {
    let h = cfg.material.thickness;
    let mut s = String::new();
    let mut line = |k: &str, v: String| s.push_str(&format!("{k:<34} {v}\n"));
    line("sheet", format!("{:?}", d.shape));
    if let Some(m) = &d.mesh {
        line("mesh", format!("{} ({}, {})", m.file, m.format, m.source));
        line(
            "mesh edges min / mean / max",
            format!(
                "{:.4e} / {:.4e} / {:.4e} m ({:.3} / {:.3} / {:.3} h)",
                m.min_edge,
                m.mean_edge,
                m.max_edge,
                m.min_edge / h,
                m.mean_edge / h,
                m.max_edge / h
            ),
        );
        line(
            "mesh rest shape",
            format!(
                "largest rest dihedral angle {:.4} rad, {} boundary loop(s), {} component(s), node degree ≤ {}",
                m.max_rest_angle, m.boundary_loops, m.components, m.max_degree
            ),
        );
    }
    line(
        if d.mesh.is_some() {
            "lattice constant a (mean edge)"
        } else {
            "lattice constant a"
        },
        format!("{:.6e} m ({:.3} h)", d.lattice_constant, d.lattice_constant / h),
    );
    line(
        "nodes / edges / triangles / hinges",
        format!("{} / {} / {} / {}", d.nodes, d.edges, d.triangles, d.hinges),
    );
    line("sheet area", format!("{:.6e} m²", d.sheet_area));
    line("spring constant k", format!("{:.6e} N/m", d.spring_constant));
    line("hinge constant K", format!("{:.6e} J", d.hinge_constant));
    line("bending modulus κ = √3K/2", format!("{:.6e} J", d.bending_modulus));
    line(
        "stretching modulus Yh = 2k/√3",
        format!("{:.6e} N/m", d.stretching_modulus),
    );
    line("model thickness 2√2√(K/k)", format!("{:.6e} m", d.model_thickness));
    if d.lumped_masses {
        line(
            "node mass",
            format!(
                "{:.6e} kg mean, lumped (sheet.masses): lightest {:.6e} kg",
                d.node_mass, d.min_node_mass
            ),
        );
    } else {
        line("node mass", format!("{:.6e} kg", d.node_mass));
    }
    if let Some(sec) = &d.beam_section {
        line(
            "model",
            format!(
                "beam, section {sec}, ν = {:.4}, {} (κ above is the beam lattice's)",
                d.poisson_ratio,
                d.yield_stress
                    .map(|y| format!("yield stress {y:.4e} Pa"))
                    .unwrap_or_else(|| "elastic".into())
            ),
        );
        line("rotational inertia I", format!("{:.6e} kg m²", d.rotational_inertia));
    }
    if cfg.contacts.kind == "triangles" {
        line(
            "contact modulus / edge barrier / skin",
            format!(
                "{:.4e} Pa / {:.4e} N/m / {:.4e} m",
                d.contact_modulus, d.contact_stiffness, d.contact_skin
            ),
        );
        line(
            "adhesion W / friction μ",
            format!("{:.4e} J/m² / {}", d.contact_adhesion, d.contact_friction),
        );
    } else {
        line(
            "contact stiffness / diameter / skin",
            format!(
                "{:.4e} N/m / {:.4e} m / {:.4e} m",
                d.contact_stiffness, d.contact_diameter, d.contact_skin
            ),
        );
    }
    line("wall stiffness", format!("{:.6e} N/m", d.wall_stiffness));
    line("stability limit 2/ω_max", format!("{:.6e} s", d.stable_time_step));
    if d.thermal_time_step.is_finite() {
        line(
            "thermal rule (8σ speed: 0.1 h/step)",
            format!(
                "{:.6e} s (at the hottest bath; Δt/rule = {:.2})",
                d.thermal_time_step,
                d.time_step / d.thermal_time_step
            ),
        );
    }
    line("time step", format!("{:.6e} s", d.time_step));
    line(
        "damping γ",
        format!("{:.6e} 1/s (γΔt = {:.2e})", d.damping, d.damping * d.time_step),
    );
    if d.beam_damping_ratio > 0.0 {
        line(
            "beam per-DOF damping",
            format!(
                "ζ = {}, C = 2ζ√(M K_diag): rates up to {:.6e} 1/s on an interior node (γΔt = {:.2e}), added to γ",
                d.beam_damping_ratio,
                d.beam_damping_max_rate,
                d.beam_damping_max_rate * d.time_step
            ),
        );
    }
    line(
        "shell R0 → R_final",
        format!("{:.6e} m → {:.6e} m", d.initial_radius, d.final_radius),
    );
    line(
        "shrink speed",
        format!(
            "{:.4e} m/s ({:.3e} h per step, Mach {:.2e})",
            d.shrink_speed, d.shrink_per_step_over_h, d.mach
        ),
    );
    line(
        "steps to the end",
        format!(
            "{}{}",
            d.steps,
            if cfg.confinement.stop_force.is_some() {
                " (at most; the force stop may come first)"
            } else {
                ""
            }
        ),
    );
    line(
        "time series / snapshot interval",
        format!("{} / {} steps", d.timeseries_interval, d.snapshot_interval),
    );
    line(
        "estimated memory",
        format!("{:.1} MiB", d.estimated_memory_bytes as f64 / (1 << 20) as f64),
    );
    let need = planned_output_bytes(cfg, d);
    line(
        "planned output size",
        format!("{:.1} MiB", need as f64 / (1 << 20) as f64),
    );
    if let Some(kt) = d.thermostat {
        line(
            "bath temperature k_BT",
            format!(
                "{:.4e} J → {:.4e} J ({:.3} κ → {:.3} κ)",
                kt.kt_start,
                kt.kt_end,
                kt.kt_start / d.bending_modulus,
                kt.kt_end / d.bending_modulus
            ),
        );
        line(
            "heated steps",
            if d.metropolis {
                format!(
                    "Metropolis-judged (thermostat.metropolis), {} energy",
                    if d.metropolis_exact { "exact" } else { "shadow" }
                )
            } else {
                "plain Langevin, not judged".to_string()
            },
        );
    }
    if let Some(w) = disk_warning(cfg, d, Path::new(".")) {
        s.push_str(&format!("warning: {w}\n"));
    }
    for w in &d.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}
