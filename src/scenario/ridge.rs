//! The single stretching ridge (thesis §4.1, fig. 4.1–4.2; Lobkovsky 1996).
//!
//! A sheet X × 4X/√3 (ridge length X along x) has its two long sides
//! x = ±X/2 (of length 4X/√3) clamped (the nodes within one lattice constant of each side)
//! and bent about the x axis into a V: the half y > 0 of each side is
//! rotated by +φ/2 and the half y < 0 by −φ/2, so the sheet is bent by φ
//! along the line y = 0 between two vertices at the clamped sides. The
//! sheet between relaxes into a ridge whose energy, for X ≫ h, scales as
//! E ≈ F κ (X/h)^{1/3} φ^{7/3} with F ≈ 1 (thesis eq. 2.19 and §4.1), with
//! B/S → 5 and an area fraction φ_A(ε) ∝ ε^{-5/4} above energy density ε.
//!
//! The reported energy is the sheet's elastic energy minus that of the
//! elements carried rigidly by the clamps (a constant of the set-up).
//! Loading: quasi-static (the bend angle in `increments` steps, FIRE after
//! each, or L-BFGS; for beam sheets FIRE is the dynamical FIRE, which also
//! turns the node orientations, and a plastic sheet, which yields along its
//! path, is always relaxed so) and/or dynamic (the clamps turn at a constant rate over `ramp`
//! bending times τ = X²/√(κ/ρh), then hold with damping until the
//! energy has settled), which gives the inertial error of a finite rate
//! and the ratio of force evaluations.

use super::{Lattice, ScenarioError, csv, fit_line, held_element_energy, input, positive};
use crate::lattice::{self, Shape};
use crate::tools::{Clamp, Tools};
use crate::topology::Topology;
use glam::DVec3;
use std::fmt::Write as _;

/// The options of `crumple scenario ridge` (the command line's flags are
/// these fields; their defaults are [`Default`]'s, checked by a test).
#[derive(Clone, Debug, serde::Serialize, clap::Args)]
pub struct RidgeOptions {
    /// Ridge lengths X/h, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "25,50,100,200",
        allow_negative_numbers = true
    )]
    pub ratios: Vec<f64>,
    /// Lattice constants along X.
    #[arg(long, default_value_t = 40)]
    pub nodes: usize,
    /// Bend angle φ (rad).
    #[arg(long, default_value_t = std::f64::consts::FRAC_PI_2, allow_negative_numbers = true)]
    pub phi: f64,
    /// quasistatic | dynamic | both
    #[arg(long, default_value = "quasistatic")]
    pub loading: String,
    /// Quasi-static increments of the bend angle.
    #[arg(long, default_value_t = 8)]
    pub increments: usize,
    /// Relaxation force tolerance in units of K/a (a beam sheet's moments
    /// must also be below it times a).
    #[arg(long, default_value_t = 1e-5, allow_negative_numbers = true)]
    pub tolerance: f64,
    /// Quasi-static loading: largest number of force evaluations per
    /// increment.
    #[arg(long, default_value_t = 2_000_000)]
    pub max_evals: usize,
    /// Quasi-static loading: the minimiser, fire, lbfgs or lbfgs-laplacian
    /// (L-BFGS preconditioned by the sheet's graph Laplacian; an elastic
    /// beam sheet over positions and rotations); a plastic beam sheet is
    /// always relaxed by the dynamical FIRE.
    #[arg(long, default_value = "fire")]
    pub minimizer: String,
    /// Dynamic loading: ramp time in bending times τ = X²/√(κ/ρh).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub ramp: f64,
    /// Dynamic loading: damping rate in units of 1/τ.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub damping: f64,
    /// Held node columns at each side: 1 holds the side's nodes only (a
    /// hinged side), 2 also holds the slope (a clamped side).
    #[arg(long, default_value_t = 2)]
    pub clamp_columns: usize,
    /// Sheet model: seung (springs and hinges) or beam (the thesis' beam
    /// elements, isotropic_plate section; quasi-static loading relaxes
    /// positions and rotations).
    #[arg(long, default_value = "seung")]
    pub model: String,
    /// Elasto-plastic beam sheet: yield stress σ_y/Y (the thesis' fig. 4.1
    /// uses 0.01; none: elastic).
    #[arg(long, allow_negative_numbers = true)]
    pub yield_stress: Option<f64>,
    /// Seung sheets: `lattice` (springs and hinges) or `continuum` (the
    /// constant-strain membrane and Kirchhoff plate bending on the same
    /// lattice, [`crate::forces::continuum_terms`]).
    #[arg(long, default_value = "lattice")]
    pub elasticity: String,
    /// No per-increment progress line on stderr.
    #[serde(skip)]
    #[arg(skip)]
    pub quiet: bool,
}

impl Default for RidgeOptions {
    fn default() -> Self {
        RidgeOptions {
            ratios: vec![25.0, 50.0, 100.0, 200.0],
            nodes: 40,
            phi: std::f64::consts::FRAC_PI_2,
            loading: "quasistatic".into(),
            increments: 8,
            tolerance: 1e-5,
            max_evals: 2_000_000,
            minimizer: "fire".into(),
            ramp: 1.0,
            damping: 20.0,
            clamp_columns: 2,
            model: "seung".into(),
            yield_stress: None,
            elasticity: "lattice".into(),
            quiet: false,
        }
    }
}

/// The result for one ridge length.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RidgeResult {
    pub x_over_h: f64,
    pub nodes: usize,
    pub loading: String,
    /// Ridge energy (J), clamped elements excluded.
    pub energy: f64,
    /// E / κ.
    pub energy_over_kappa: f64,
    pub stretching: f64,
    pub bending: f64,
    /// E / (κ (X/h)^{1/3} φ^{7/3}).
    pub scaled_energy: f64,
    pub bending_over_stretching: f64,
    /// Force evaluations used.
    pub force_evaluations: usize,
    /// Largest residual force at the end, in units of K/a.
    pub residual: f64,
    /// Slope of log φ_A vs log ε over the ridge's own densities: from the
    /// density at the middle of the ridge line up to that on the ridge
    /// line four lattice constants from a held side (see
    /// [`Ridge::focusing`]).
    pub focusing_slope: f64,
    /// The ε window of `focusing_slope` (J/m²) and the area fractions
    /// above its ends.
    pub focusing_window: [f64; 4],
    /// The same slope over area fractions 1–30 % of the whole free sheet
    /// (mostly the flanks at these sizes; the fit used before session 12).
    pub focusing_slope_sheet: f64,
    /// Sag of the ridge line at mid-ridge, in units of X.
    pub sag: f64,
    /// Sheet model ("seung" or "beam").
    pub model: String,
    /// Plastic work done on the sheet (J; 0 for elastic sheets).
    pub plastic_work: f64,
    /// (E + plastic work) / (κ (X/h)^{1/3} φ^{7/3}): the deformation work
    /// of an elasto-plastic ridge on the same scale.
    pub scaled_work: f64,
}

/// One ridge: the sheet, its clamps and the simulation.
pub struct Ridge {
    pub sim: crate::sim::Simulation,
    pub lat: Lattice,
    pub held: Vec<bool>,
    pub x_len: f64,
    pub ramp_time: f64,
    pub bending_time: f64,
    /// The continuum elements instead of springs and hinges.
    pub continuum: bool,
}

/// Build the ridge of length X/h = `ratio` (X = 1 m, Y = 1 GPa, ρ = 1000 kg/m³).
pub fn build(ratio: f64, o: &RidgeOptions, ramp_time: Option<f64>) -> Ridge {
    let x_len = 1.0;
    let h = x_len / ratio;
    let a = x_len / o.nodes as f64;
    let lat = Lattice::new(1e9, h, 1000.0, a);
    let mesh = lattice::generate(
        Shape::Rectangle {
            width: x_len,
            height: 4.0 * x_len / 3f64.sqrt(),
        },
        a,
        0.0,
    );
    let topo = Topology::build(mesh.node_count(), &mesh.triangles).expect("lattice mesh");
    let x0 = mesh.reference.clone();
    let (lo, hi) = x0
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.x), h.max(p.x)));
    // Rows alternate between starting at the side and half a lattice
    // constant in: `clamp_columns` nodes of each row are held.
    let w = (o.clamp_columns as f64 - 0.49) * a;
    let held: Vec<bool> = x0.iter().map(|p| p.x <= lo + w || p.x >= hi - w).collect();
    let kappa_rho = (lat.bending_modulus / (lat.density * h)).sqrt();
    let tau = x_len * x_len / kappa_rho;
    let t_ramp = ramp_time.unwrap_or(1.0);
    let k_clamp = 10.0 * lat.spring_constant;
    let mk = |name: &str, upper: bool| {
        let nodes: Vec<u32> = (0..x0.len() as u32)
            .filter(|&i| held[i as usize] && ((x0[i as usize].y >= 0.0) == upper))
            .collect();
        Clamp {
            name: name.into(),
            anchors: nodes.iter().map(|&i| x0[i as usize]).collect(),
            nodes,
            center: DVec3::ZERO,
            axis: if upper { DVec3::X } else { DVec3::NEG_X },
            omega: 0.5 * o.phi / t_ramp,
            velocity: DVec3::ZERO,
            stop_time: t_ramp,
            stiffness: k_clamp,
        }
    };
    let tools = Tools::new(vec![], vec![mk("upper", true), mk("lower", false)], h, x0.len());
    let mut x = x0.clone();
    crate::lattice::perturb_heights(&mut x, 1e-3 * a, 1);
    let sim = if o.model == "beam" {
        // Beam elements (isotropic_plate section, ν = 1/3), elastic or
        // elastic–perfectly plastic; the clamps add their stiffness to the
        // beams' stability bound.
        let sec = crate::forces::beam::section_by_name("isotropic_plate", a, h).expect("known section");
        let p = crate::forces::beam::params(
            a,
            h,
            lat.youngs_modulus,
            1.0 / 3.0,
            sec,
            o.yield_stress.map(|s| s * lat.youngs_modulus),
            lat.node_mass,
        );
        let beam = crate::forces::beam::BeamTerm::new(&x0, &topo.triangles, &topo.edges, p);
        let wb = 2.0 / beam.stable_time_step();
        let dt = 0.5 * 2.0 / (wb * wb + k_clamp / lat.node_mass).sqrt();
        let mut sim = crate::sim::Simulation::new(
            topo,
            x0,
            x,
            lat.node_mass,
            dt,
            0.0,
            h,
            Vec::new(),
            None,
            Some(Box::new(tools) as Box<dyn crate::confinement::Confinement>),
        );
        sim.set_beam(beam);
        sim
    } else if o.elasticity == "continuum" {
        let c = super::ContinuumSheet::new(&topo, &x0, &lat);
        let dt = c.stable_time_step(&lat, k_clamp);
        super::simulation(topo, x0, x, &lat, tools, None, dt, 0.0, Some(c.terms))
    } else {
        let dt = 0.5 * lat.stable_time_step(k_clamp);
        super::simulation(topo, x0, x, &lat, tools, None, dt, 0.0, None)
    };
    Ridge {
        sim,
        lat,
        held,
        x_len,
        ramp_time: t_ramp,
        bending_time: tau,
        continuum: o.model == "seung" && o.elasticity == "continuum",
    }
}

impl Ridge {
    /// (energy, stretching, bending) of the free sheet: the elastic energy
    /// minus that of the clamped elements.
    pub fn energies(&self) -> (f64, f64, f64) {
        let s = &self.sim;
        let (hs, hb) = match &s.beam {
            Some(b) => held_beam_split(s, b, &self.held),
            None if self.continuum => held_split_continuum(s, &self.held, &self.lat),
            None => held_split(s, &self.held, &self.lat),
        };
        let (st, be) = (s.energies.stretching - hs, s.energies.bending - hb);
        (st + be, st, be)
    }

    /// Sag of the ridge line at mid-ridge (the node on y = 0 nearest to
    /// x = 0) above the line between the vertices (towards the inside of the
    /// V, which rounds the crease), in units of X.
    pub fn sag(&self) -> f64 {
        let i = self.ridge_line_node(0.0).expect("the lattice has a row on y = 0");
        self.sim.x[i].z / self.x_len
    }

    /// The free node on the ridge line (the row y = 0 of the flat sheet)
    /// nearest to `x`.
    fn ridge_line_node(&self, x: f64) -> Option<usize> {
        let x0 = &self.sim.x0;
        (0..x0.len())
            .filter(|&i| x0[i].y.abs() < 1e-9 * self.x_len && !self.held[i])
            .min_by(|&p, &q| (x0[p].x - x).abs().total_cmp(&(x0[q].x - x).abs()))
    }

    /// Energy focusing (thesis fig. 4.2): φ_A(ε), the area fraction of the
    /// free sheet whose energy density exceeds ε, and its log–log slope.
    ///
    /// The ridge prediction φ_A ∝ ε^(−5/4) is about the ridge: the
    /// boundary layer whose width shrinks towards the vertices, so that
    /// higher densities occupy smaller areas near them. The slope is
    /// therefore fitted over the ridge's own densities, from ε_mid, the
    /// density at the middle of the ridge line (its weakest point, half a
    /// ridge length from each vertex; lower densities belong to the flanks),
    /// up to the mean density of the two ridge-line nodes four lattice
    /// constants from the held sides (nearer the sides the lattice does
    /// not resolve the vertex and the two held columns impose their sharp
    /// V). The slope over area fractions 1–30 % of the whole sheet, the
    /// fit used before, is returned beside it.
    pub fn focusing(&self) -> Focusing {
        let s = &self.sim;
        let a = self.lat.lattice_constant;
        let node_dens = self.energy_densities();
        let mut dens: Vec<f64> = (0..node_dens.len())
            .filter(|&i| !self.held[i] && node_dens[i] > 0.0)
            .map(|i| node_dens[i])
            .collect();
        dens.sort_by(|a, b| b.total_cmp(a));
        let n = dens.len() as f64;
        let curve: Vec<(f64, f64)> = dens.iter().enumerate().map(|(k, d)| (*d, (k + 1) as f64 / n)).collect();
        let fit = |keep: &dyn Fn(&(f64, f64)) -> bool| {
            let tail: Vec<&(f64, f64)> = curve.iter().filter(|p| keep(p)).collect();
            let lx: Vec<f64> = tail.iter().map(|(d, _)| d.ln()).collect();
            let ly: Vec<f64> = tail.iter().map(|(_, f)| f.ln()).collect();
            if lx.len() >= 3 { fit_line(&lx, &ly).0 } else { f64::NAN }
        };
        let sheet_slope = fit(&|(_, f)| *f >= 0.01 && *f <= 0.3);
        // The ridge line (y = 0): the node nearest x, its density.
        let on_line = |x: f64| self.ridge_line_node(x).map_or(f64::NAN, |i| node_dens[i]);
        let (lo, hi) =
            s.x0.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.x), h.max(p.x)));
        let e_mid = on_line(0.5 * (lo + hi));
        let e_vertex = 0.5 * (on_line(lo + 4.0 * a) + on_line(hi - 4.0 * a));
        let above = |eps: f64| curve.iter().take_while(|(d, _)| *d >= eps).last().map_or(0.0, |p| p.1);
        let slope = if e_vertex > e_mid {
            fit(&|(d, _)| *d >= e_mid && *d <= e_vertex)
        } else {
            f64::NAN
        };
        Focusing {
            slope,
            window: [e_mid, e_vertex, above(e_mid), above(e_vertex)],
            sheet_slope,
            curve,
        }
    }
}

/// [`Ridge::focusing`]: the slopes and the curve.
pub struct Focusing {
    /// Slope over the ridge's densities [ε_mid, ε_vertex].
    pub slope: f64,
    /// [ε_mid, ε_vertex (J/m²), φ_A(ε_mid), φ_A(ε_vertex)].
    pub window: [f64; 4],
    /// Slope over area fractions 1–30 % of the free sheet.
    pub sheet_slope: f64,
    /// (energy density, area fraction above it), densities descending.
    pub curve: Vec<(f64, f64)>,
}

impl Ridge {
    /// Elastic energy per node over the node's lattice area (J/m²), zero on
    /// the held nodes.
    pub fn energy_densities(&self) -> Vec<f64> {
        let node_area = 3f64.sqrt() / 2.0 * self.lat.lattice_constant.powi(2);
        let e = self.sim.node_elastic_energies();
        (0..e.len())
            .map(|i| if self.held[i] { 0.0 } else { e[i] / node_area })
            .collect()
    }

    /// The relaxed ridge as a .vtu document: the node positions with the
    /// energy density the focusing curve is built from (`energy_density`,
    /// J/m², zero on held nodes), `held` (1 on the clamped nodes) and
    /// `reference_position` (the flat sheet: the ridge line is y = 0, its
    /// vertices on the held sides x = ±X/2).
    pub fn snapshot(&self) -> String {
        let s = &self.sim;
        let dens = self.energy_densities();
        let held: Vec<f64> = self.held.iter().map(|&h| if h { 1.0 } else { 0.0 }).collect();
        crate::output::vtk::vtu(
            &s.x,
            &s.topo.triangles,
            &[
                crate::output::vtk::Field::Scalar("energy_density", &dens),
                crate::output::vtk::Field::Scalar("held", &held),
                crate::output::vtk::Field::Vector("reference_position", &s.x0),
            ],
        )
    }
}

/// (stretching, bending) energy of the clamped elements of a continuum
/// sheet: the continuum terms of the held triangles (those with all three
/// nodes held) as a sheet of their own.
fn held_split_continuum(s: &crate::sim::Simulation, held: &[bool], lat: &Lattice) -> (f64, f64) {
    let Some(sub) = super::held_topology(&s.topo, held) else {
        return (0.0, 0.0);
    };
    super::ContinuumSheet::terms_only(&sub, &s.x0, lat)
        .iter()
        .fold((0.0, 0.0), |(st, be), t| match t.kind() {
            crate::forces::EnergyKind::Stretching => (st + t.energy(&s.x), be),
            _ => (st, be + t.energy(&s.x)),
        })
}

/// (stretching, bending) energy of the clamped elements.
fn held_split(s: &crate::sim::Simulation, held: &[bool], lat: &Lattice) -> (f64, f64) {
    let only_springs = Lattice {
        hinge_constant: 0.0,
        ..*lat
    };
    let st = held_element_energy(&s.topo, &s.x0, &s.x, held, &only_springs);
    let all = held_element_energy(&s.topo, &s.x0, &s.x, held, lat);
    (st, all - st)
}

/// (stretching, bending) energy of the beams with both nodes held (at the
/// current positions, rotations and plastic rest state).
fn held_beam_split(s: &crate::sim::Simulation, b: &crate::forces::beam::BeamTerm, held: &[bool]) -> (f64, f64) {
    b.sheet.energy_of(crate::forces::beam::as_arrays(&s.x), &b.q, |[i, j]| {
        held[i as usize] && held[j as usize]
    })
}

/// Run one ridge quasi-statically.
pub fn run_quasi_static(ratio: f64, o: &RidgeOptions) -> Result<(Ridge, RidgeResult), ScenarioError> {
    let mut r = build(ratio, o, None);
    let f_unit = r.lat.hinge_constant / r.lat.lattice_constant;
    let times: Vec<f64> = (1..=o.increments)
        .map(|i| r.ramp_time * i as f64 / o.increments as f64)
        .collect();
    let clock = std::time::Instant::now();
    let mut done = 0;
    let mut so_far = 0;
    let method = (o.minimizer.as_str(), 0.25 * r.lat.lattice_constant);
    let states = super::quasi_static(&mut r.sim, &times, o.tolerance * f_unit, o.max_evals, method, |_, q| {
        done += 1;
        so_far += q.iterations + 1;
        if !o.quiet {
            eprintln!(
                "ridge X/h = {ratio}: increment {done}/{}, φ = {:.4} rad, {so_far} force evaluations, residual {:.2e} K/a{}, {:.1} s",
                o.increments,
                o.phi * done as f64 / o.increments as f64,
                q.max_force / f_unit,
                if q.converged { "" } else { " (not converged)" },
                clock.elapsed().as_secs_f64()
            );
        }
    })?;
    let last = states.last().unwrap();
    if !last.converged {
        return Err(ScenarioError::Failed(format!(
            "ridge X/h = {ratio}: the relaxation did not converge in {} force evaluations (residual {:.3e} K/a, tolerance {:e}; {})",
            last.iterations,
            last.max_force / f_unit,
            o.tolerance,
            super::why_unconverged(last.iterations, o.max_evals)
        )));
    }
    let evals = states.iter().map(|s| s.iterations + 1).sum();
    let res = result(&r, ratio, o, "quasistatic", evals, last.max_force / f_unit);
    Ok((r, res))
}

/// Run one ridge dynamically: ramp over `o.ramp` τ, hold with damping
/// `o.damping`/τ until the energy (stored plus plastic work) changes by
/// less than 1e-5 per τ/10 and the kinetic energy is below 1e-7 of it.
pub fn run_dynamic(ratio: f64, o: &RidgeOptions) -> Result<(Ridge, RidgeResult), ScenarioError> {
    let probe = build(ratio, o, None);
    let tau = probe.bending_time;
    let mut r = build(ratio, o, Some(o.ramp * tau));
    r.sim.damping = o.damping / tau;
    let steps_ramp = (r.ramp_time / r.sim.dt).ceil() as u64;
    let check = ((0.1 * tau / r.sim.dt).ceil() as u64).max(10);
    let max_steps = steps_ramp + 200 * check;
    let mut last = f64::NAN;
    let mut steps = 0u64;
    loop {
        r.sim
            .step()
            .map_err(|e| ScenarioError::Failed(format!("ridge X/h = {ratio}: {e}")))?;
        steps += 1;
        if steps > steps_ramp && steps.is_multiple_of(check) {
            r.sim.sync();
            // Stored energy plus plastic work: an elasto-plastic ridge
            // stores little and settles when both stop changing.
            let e = r.energies().0 + r.sim.plastic_work();
            let ke = r.sim.kinetic_energy();
            if (e - last).abs() < 1e-5 * e && ke < 1e-7 * e {
                break;
            }
            last = e;
            if steps > max_steps {
                return Err(ScenarioError::Failed(format!(
                    "ridge X/h = {ratio}: the dynamic run did not settle in {steps} steps"
                )));
            }
        }
    }
    r.sim.sync();
    r.sim.compute_forces();
    let f_unit = r.lat.hinge_constant / r.lat.lattice_constant;
    let fmax = r.sim.f.iter().map(|f| f.abs().max_element()).fold(0.0, f64::max);
    let res = result(&r, ratio, o, "dynamic", steps as usize, fmax / f_unit);
    Ok((r, res))
}

fn result(r: &Ridge, ratio: f64, o: &RidgeOptions, loading: &str, evals: usize, residual: f64) -> RidgeResult {
    let (e, st, be) = r.energies();
    let kappa = r.lat.bending_modulus;
    let f = r.focusing();
    RidgeResult {
        x_over_h: ratio,
        nodes: o.nodes,
        loading: loading.into(),
        energy: e,
        energy_over_kappa: e / kappa,
        stretching: st,
        bending: be,
        scaled_energy: e / (kappa * ratio.powf(1.0 / 3.0) * o.phi.powf(7.0 / 3.0)),
        bending_over_stretching: be / st,
        force_evaluations: evals,
        residual,
        focusing_slope: f.slope,
        focusing_window: f.window,
        focusing_slope_sheet: f.sheet_slope,
        sag: r.sag(),
        model: o.model.clone(),
        plastic_work: r.sim.plastic_work(),
        scaled_work: (e + r.sim.plastic_work()) / (kappa * ratio.powf(1.0 / 3.0) * o.phi.powf(7.0 / 3.0)),
    }
}

/// Validate the options.
pub fn check(o: &RidgeOptions) -> Result<(), ScenarioError> {
    if o.ratios.is_empty() {
        return input("--ratios: give at least one X/h");
    }
    for &x in &o.ratios {
        if !(x.is_finite() && x >= 5.0) {
            return input(format!("--ratios {x}: X/h must be at least 5"));
        }
    }
    if o.nodes < 8 || o.nodes > 2000 {
        return input(format!("--nodes {}: must be between 8 and 2000", o.nodes));
    }
    if !(o.phi > 0.0 && o.phi < std::f64::consts::PI) {
        return input(format!("--phi {}: the bend angle must be in (0, π)", o.phi));
    }
    if !["quasistatic", "dynamic", "both"].contains(&o.loading.as_str()) {
        return input(format!(
            "--loading {}: allowed are quasistatic, dynamic, both",
            o.loading
        ));
    }
    if !(1..=4).contains(&o.clamp_columns) {
        return input(format!("--clamp-columns {}: allowed are 1 to 4", o.clamp_columns));
    }
    if o.max_evals == 0 {
        return input("--max-evals 0: must be at least 1");
    }
    super::check_minimizer(&o.minimizer)?;
    if o.increments == 0 {
        return input("--increments 0: must be at least 1");
    }
    positive("tolerance", o.tolerance)?;
    positive("ramp", o.ramp)?;
    positive("damping", o.damping)?;
    match o.model.as_str() {
        "seung" => {
            if o.yield_stress.is_some() {
                return input("--yield-stress: plasticity needs --model beam (the Seung sheet is elastic)");
            }
        }
        "beam" => {}
        m => return input(format!("--model {m}: allowed are seung, beam")),
    }
    match o.elasticity.as_str() {
        "lattice" => {}
        "continuum" if o.model == "seung" => {}
        "continuum" => {
            return input("--elasticity continuum: for --model seung only (beam sheets have their own elements)");
        }
        e => return input(format!("--elasticity {e}: allowed are lattice, continuum")),
    }
    if let Some(s) = o.yield_stress
        && !(s.is_finite() && s > 0.0 && s < 1.0)
    {
        return input(format!("--yield-stress {s}: σ_y/Y must be in (0, 1)"));
    }
    Ok(())
}

/// `crumple scenario ridge`: the runs, the table, the fit, the files.
/// The file in a ridge run's output folder that holds its finished
/// ridges while it runs: [`RidgeState`] as TOML (which keeps NaN, and
/// every f64 to the bit).
pub const STATE_FILE: &str = "ridge_state.toml";

/// What a ridge run keeps after each finished ridge length.
#[derive(serde::Serialize, serde::Deserialize)]
struct RidgeState {
    /// The run's options (JSON).
    options: String,
    ridges: Vec<DoneRidge>,
}

/// One finished ridge length: its results (quasi-static and/or dynamic)
/// and, quasi-statically, its focusing curve and snapshot.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct DoneRidge {
    ratio: f64,
    results: Vec<RidgeResult>,
    curve: Option<Vec<(f64, f64)>>,
    snapshot: Option<String>,
}

/// Options that do not change the ridges a state holds: a ridge that does
/// not converge ends the run, so a state holds converged ridges only.
const FREE_OPTIONS: [&str; 1] = ["max_evals"];

/// The finished ridges of the state file `path`, or why it cannot
/// continue this run (`options`: this run's, JSON).
fn read_state(path: &std::path::Path, o: &RidgeOptions, options: &str) -> Result<Vec<DoneRidge>, ScenarioError> {
    let cannot =
        |e: String| ScenarioError::Input(format!("the state {} cannot continue this run: {e}", path.display()));
    let text = std::fs::read_to_string(path).map_err(|e| cannot(e.to_string()))?;
    let st: RidgeState =
        toml::from_str(&text).map_err(|e| cannot(format!("not a ridge state file of crumple ({e})")))?;
    if !super::same_options(&st.options, options, &[], &FREE_OPTIONS) {
        return Err(cannot(format!(
            "it was written by a run with other options ({}); this run's are {options} (only --max-evals may differ)",
            st.options
        )));
    }
    if st.ridges.len() > o.ratios.len() || st.ridges.iter().zip(&o.ratios).any(|(r, &x)| r.ratio != x) {
        return Err(cannot("its ridge lengths are not this run's".into()));
    }
    Ok(st.ridges)
}

pub fn command(
    o: &RidgeOptions,
    out: Option<&std::path::Path>,
    overwrite: bool,
    resume: bool,
) -> Result<String, ScenarioError> {
    check(o)?;
    let (mut sink, state) = super::state_sink(out, STATE_FILE, resume, overwrite, "ridge run")?;
    let options = serde_json::to_string(o).expect("options serialise");
    let mut kept = match &state {
        Some(p) if resume => read_state(p, o, &options)?,
        _ => Vec::new(),
    };
    let mut results = Vec::new();
    let mut curves = Vec::new();
    let mut snapshots = Vec::new();
    for r in &kept {
        results.extend(r.results.iter().cloned());
        curves.extend(r.curve.clone().map(|c| (r.ratio, c)));
        snapshots.extend(r.snapshot.clone().map(|c| (r.ratio, c)));
    }
    // A ridge that does not converge ends the run; the ridges before it
    // are written and reported all the same (exit status 3).
    let mut failure = None;
    let resumed: Vec<f64> = kept.iter().map(|r| r.ratio).collect();
    let mut done = kept.len();
    for &ratio in &o.ratios[done..] {
        let (n_results, n_curves) = (results.len(), curves.len());
        let ridge = (|| {
            if o.loading != "dynamic" {
                let (r, res) = run_quasi_static(ratio, o)?;
                curves.push((ratio, r.focusing().curve));
                snapshots.push((ratio, r.snapshot()));
                results.push(res);
            }
            if o.loading != "quasistatic" {
                let (_, res) = run_dynamic(ratio, o)?;
                results.push(res);
            }
            Ok(())
        })();
        match ridge {
            Ok(()) => {
                done += 1;
                if let Some(p) = &state {
                    kept.push(DoneRidge {
                        ratio,
                        results: results[n_results..].to_vec(),
                        curve: curves.get(n_curves).map(|c| c.1.clone()),
                        snapshot: snapshots.get(n_curves).map(|c| c.1.clone()),
                    });
                    let st = RidgeState {
                        options: options.clone(),
                        ridges: std::mem::take(&mut kept),
                    };
                    let text = toml::to_string(&st).expect("ridge state serialises");
                    kept = st.ridges;
                    crate::output::write_atomic(p, text.as_bytes()).map_err(|source| ScenarioError::Io {
                        path: p.clone(),
                        source,
                    })?;
                }
            }
            Err(ScenarioError::Failed(why)) if done > 0 => {
                failure = Some(why);
                break;
            }
            Err(e) => return Err(e),
        }
    }
    let mut t = String::new();
    let _ = writeln!(
        t,
        "single ridge, φ = {:.4} rad, {} lattice constants along X, {} sheet{} (thesis §4.1, fig. 4.1)",
        o.phi,
        o.nodes,
        o.model,
        match o.yield_stress {
            Some(s) => format!(", elasto-plastic σ_y/Y = {s}"),
            None => String::new(),
        }
    );
    if !resumed.is_empty() {
        let list: Vec<String> = resumed.iter().map(|x| x.to_string()).collect();
        let _ = writeln!(
            t,
            "resumed: X/h = {} taken from {STATE_FILE}, the rest run now",
            list.join(", ")
        );
    }
    let _ = writeln!(
        t,
        "{:>7} {:>11} {:>12} {:>10} {:>7} {:>9} {:>9} {:>9} {:>9}",
        "X/h", "loading", "E/κ", "E/κ(X/h)^⅓φ^⁷ᐟ³", "B/S", "φ_A ridge", "φ_A sheet", "sag/X", "force ev."
    );
    for r in &results {
        let _ = writeln!(
            t,
            "{:>7.1} {:>11} {:>12.4} {:>16.4} {:>7.3} {:>9.3} {:>9.3} {:>9.4} {:>9}",
            r.x_over_h,
            r.loading,
            r.energy_over_kappa,
            r.scaled_energy,
            r.bending_over_stretching,
            r.focusing_slope,
            r.focusing_slope_sheet,
            r.sag,
            r.force_evaluations
        );
    }
    if o.yield_stress.is_some() {
        for r in &results {
            let _ = writeln!(
                t,
                "X/h = {}: plastic work {:.4} κ, (E + W_pl)/κ(X/h)^⅓φ^⁷ᐟ³ = {:.4}",
                r.x_over_h,
                r.plastic_work / (r.energy / r.energy_over_kappa),
                r.scaled_work
            );
        }
    }
    let _ = writeln!(
        t,
        "φ_A ridge: the slope of log φ_A vs log ε over the ridge's densities (middle of the ridge line to 4 lattice constants from a held side; theory −5/4); φ_A sheet: over area fractions 1–30 % of the free sheet"
    );
    // The energy exponent from the quasi-static runs, else the dynamic ones.
    let mut qs: Vec<&RidgeResult> = results.iter().filter(|r| r.loading == "quasistatic").collect();
    if qs.len() < 2 {
        qs = results.iter().filter(|r| r.loading == "dynamic").collect();
    }
    let mut summary = serde_json::json!({ "options": o, "results": results, "stopped": failure });
    if qs.len() >= 2 {
        let lx: Vec<f64> = qs.iter().map(|r| r.x_over_h.ln()).collect();
        // E/κ: κ ∝ h³ differs between the ratios (X is fixed).
        let ly: Vec<f64> = qs.iter().map(|r| r.energy_over_kappa.ln()).collect();
        let (slope, _) = fit_line(&lx, &ly);
        let _ = writeln!(
            t,
            "energy exponent d ln E / d ln(X/h) = {slope:.3} (theory 1/3 = 0.333)"
        );
        summary["energy_exponent"] = serde_json::json!(slope);
    }
    for ratio in &o.ratios {
        let a = results
            .iter()
            .find(|r| r.x_over_h == *ratio && r.loading == "quasistatic");
        let b = results.iter().find(|r| r.x_over_h == *ratio && r.loading == "dynamic");
        if let (Some(a), Some(b)) = (a, b) {
            let _ = writeln!(
                t,
                "X/h = {ratio}: dynamic/quasi-static energy = {:.4}, force evaluations {} vs {} (ratio {:.1})",
                b.energy / a.energy,
                b.force_evaluations,
                a.force_evaluations,
                b.force_evaluations as f64 / a.force_evaluations as f64
            );
        }
    }
    let rows: Vec<Vec<f64>> = results
        .iter()
        .map(|r| {
            vec![
                r.x_over_h,
                if r.loading == "quasistatic" { 0.0 } else { 1.0 },
                r.energy,
                r.stretching,
                r.bending,
                r.scaled_energy,
                r.bending_over_stretching,
                r.focusing_slope,
                r.focusing_window[0],
                r.focusing_window[1],
                r.focusing_slope_sheet,
                r.sag,
                r.force_evaluations as f64,
                r.residual,
                r.plastic_work,
                r.scaled_work,
            ]
        })
        .collect();
    sink.write(
        "ridge.csv",
        csv(
            &[
                "x_over_h",
                "dynamic",
                "energy_J",
                "stretching_J",
                "bending_J",
                "scaled_energy",
                "b_over_s",
                "focusing_slope",
                "focusing_eps_mid_J_per_m2",
                "focusing_eps_vertex_J_per_m2",
                "focusing_slope_sheet",
                "sag_over_x",
                "force_evaluations",
                "residual_k_over_a",
                "plastic_work_J",
                "scaled_work",
            ],
            &rows,
        )
        .as_bytes(),
    )?;
    for (ratio, c) in &curves {
        let rows: Vec<Vec<f64>> = c.iter().map(|(d, f)| vec![*d, *f]).collect();
        sink.write(
            &format!("focusing_xh{ratio}.csv"),
            csv(&["energy_density_J_per_m2", "area_fraction"], &rows).as_bytes(),
        )?;
    }
    for (ratio, doc) in &snapshots {
        sink.write(&format!("ridge_xh{ratio}.vtu"), doc.as_bytes())?;
    }
    sink.write("ridge.json", serde_json::to_string_pretty(&summary).unwrap().as_bytes())?;
    t.push_str(&sink.footer());
    super::finish_with_state(t, failure, state.as_deref(), done, o.ratios.len(), "ridges")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ridge_state_file_keeps_every_number_to_the_bit_and_refuses_another_run() {
        let o = RidgeOptions {
            ratios: vec![10.0, 20.0],
            nodes: 8,
            ..RidgeOptions::default()
        };
        let (r, res) = run_quasi_static(10.0, &o).unwrap();
        let mut odd = res.clone();
        // What a dynamic row or an awkward value would carry.
        odd.focusing_slope = f64::NAN;
        odd.sag = 0.1 + 0.2;
        odd.energy_over_kappa = f64::MIN_POSITIVE;
        let options = serde_json::to_string(&o).unwrap();
        let st = RidgeState {
            options: options.clone(),
            ridges: vec![DoneRidge {
                ratio: 10.0,
                results: vec![res, odd],
                curve: Some(r.focusing().curve),
                snapshot: Some(r.snapshot()),
            }],
        };
        let dir = std::env::temp_dir().join(format!("crumple_ridge_state_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(STATE_FILE);
        std::fs::write(&p, toml::to_string(&st).unwrap()).unwrap();
        let back = read_state(&p, &o, &options).unwrap();
        assert_eq!(back.len(), 1);
        let (a, b) = (&st.ridges[0], &back[0]);
        // Debug prints every f64 in its shortest exact form (and NaN).
        assert_eq!(format!("{:?}", a.results), format!("{:?}", b.results));
        assert_eq!(a.curve, b.curve);
        assert_eq!(a.snapshot, b.snapshot);
        // --max-evals may differ; other options and ridge lengths may not.
        let more = RidgeOptions {
            max_evals: o.max_evals * 2,
            ..o.clone()
        };
        assert!(read_state(&p, &more, &serde_json::to_string(&more).unwrap()).is_ok());
        let other = RidgeOptions { nodes: 10, ..o.clone() };
        let e = read_state(&p, &other, &serde_json::to_string(&other).unwrap()).unwrap_err();
        assert!(e.to_string().contains("other options"), "{e}");
        let fewer = RidgeOptions {
            ratios: vec![20.0],
            ..o.clone()
        };
        let e = read_state(&p, &fewer, &serde_json::to_string(&fewer).unwrap()).unwrap_err();
        assert!(
            e.to_string().contains("ridge lengths") || e.to_string().contains("other options"),
            "{e}"
        );
        std::fs::write(&p, "not a state").unwrap();
        let e = read_state(&p, &o, &options).unwrap_err();
        assert!(e.to_string().contains("not a ridge state file"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
