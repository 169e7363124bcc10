//! The d-cone: a circular sheet of radius Rp on a rigid circular rim of
//! radius R < Rp (the edge of a cylindrical frame), pushed at its centre
//! by a depth d (ε = d/R) — Cerda & Mahadevan 2005 (seed 001) §4.
//!
//! The rim is a frictionless torus (tube radius a, so no node slips
//! through between two others); the push is a small rigid hub (the nodes
//! within one lattice constant of the push point) moved down
//! quasi-statically, with a FIRE relaxation after every increment of ε.
//! Reported per increment: the push force F, the angular extent 2s_c of
//! the largest region of the rim the sheet has lifted off (no rim contact)
//! and the number of such regions (folds), and where the fold is.
//! Theory (small ε, one fold): 2s_c = 2.43 rad (139°) and
//! F R/(B ln(Rp/R*)) = F₀(ε) of eq. 4.29, linear at small ε; the core
//! factor ln(Rp/R*) is fitted at small ε as in the paper's fig. 15.

use super::{Lattice, ScenarioError, Sink, csv, input, positive};
use crate::lattice::{self, Shape};
use crate::theory::conical_elastica as ce;
use crate::tools::{Clamp, Shape as ToolShape, Tool, Tools};
use crate::topology::Topology;
use glam::DVec3;
use std::f64::consts::PI;
use std::fmt::Write as _;

#[derive(Clone, Debug, serde::Serialize)]
pub struct DconeOptions {
    /// Sheet radius over thickness Rp/h.
    pub rp_over_h: f64,
    /// Rim radius over sheet radius R/Rp.
    pub rim: f64,
    /// Lattice constants along the sheet radius.
    pub nodes: usize,
    /// Push depths ε = d/R, increasing.
    pub eps: Vec<f64>,
    /// Push point offset from the centre, in units of R, along +x.
    pub offset: f64,
    /// Force tolerance of the relaxations in units of K/a.
    pub tolerance: f64,
    /// Angular bins for the rim contact.
    pub bins: usize,
}

impl Default for DconeOptions {
    fn default() -> Self {
        DconeOptions {
            rp_over_h: 200.0,
            rim: 0.5,
            nodes: 40,
            eps: vec![0.02, 0.04, 0.06, 0.08, 0.1],
            offset: 0.0,
            tolerance: 1e-4,
            bins: 72,
        }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct DconeState {
    pub eps: f64,
    /// Push force F (N).
    pub force: f64,
    /// F R / B.
    pub force_scaled: f64,
    /// Width 2s_c of the largest lifted region of the rim (rad).
    pub free_width: f64,
    /// Number of lifted regions (folds).
    pub folds: usize,
    /// Azimuth of the centre of the largest lifted region (rad, from +x).
    pub fold_azimuth: f64,
    pub stretching: f64,
    pub bending: f64,
    pub iterations: usize,
    pub converged: bool,
}

pub fn check(o: &DconeOptions) -> Result<(), ScenarioError> {
    if !(o.rp_over_h.is_finite() && o.rp_over_h >= 10.0) {
        return input(format!("--rp-over-h {}: must be at least 10", o.rp_over_h));
    }
    if !(o.rim > 0.1 && o.rim < 0.9) {
        return input(format!("--rim {}: R/Rp must be in (0.1, 0.9)", o.rim));
    }
    if o.nodes < 8 || o.nodes > 1000 {
        return input(format!("--nodes {}: must be between 8 and 1000", o.nodes));
    }
    if o.eps.is_empty() || o.eps.iter().any(|e| !(*e > 0.0 && *e < 1.5)) || o.eps.windows(2).any(|w| w[1] <= w[0]) {
        return input(format!("--eps {:?}: give increasing push depths in (0, 1.5)", o.eps));
    }
    if !(o.offset >= 0.0 && o.offset < 0.8) {
        return input(format!("--offset {}: must be in [0, 0.8)", o.offset));
    }
    positive("tolerance", o.tolerance)?;
    if !(12..=720).contains(&o.bins) {
        return input(format!("--bins {}: must be between 12 and 720", o.bins));
    }
    Ok(())
}

/// Lifted regions of the rim: per angular bin, whether some node is in
/// contact with the rim; returns (largest free width, its centre azimuth,
/// number of free runs).
pub fn free_regions(contact: &[bool]) -> (f64, f64, usize) {
    let n = contact.len();
    let width = 2.0 * PI / n as f64;
    let Some(start) = contact.iter().position(|&c| c) else {
        return (2.0 * PI, 0.0, 1);
    };
    // Walk once round from a contact bin, collecting runs of free bins.
    let (mut runs, mut best, mut centre) = (0, 0usize, 0.0);
    let mut k = 0;
    while k < n {
        let i = (start + k) % n;
        if contact[i] {
            k += 1;
            continue;
        }
        let first = start + k;
        let mut len = 0;
        while k < n && !contact[(start + k) % n] {
            len += 1;
            k += 1;
        }
        runs += 1;
        if len > best {
            best = len;
            centre = (first as f64 + 0.5 * len as f64) * width;
        }
    }
    (best as f64 * width, centre.rem_euclid(2.0 * PI), runs)
}

/// Run the push.
pub fn run(o: &DconeOptions) -> Result<(Vec<DconeState>, Lattice, usize), ScenarioError> {
    check(o)?;
    let rp = 1.0;
    let h = rp / o.rp_over_h;
    let a = rp / o.nodes as f64;
    let r = o.rim * rp;
    let lat = Lattice::new(1e9, h, 1000.0, a);
    let mesh = lattice::generate(Shape::Disk { diameter: 2.0 * rp }, a, 0.0);
    let topo = Topology::build(mesh.node_count(), &mesh.triangles).expect("lattice mesh");
    let x0 = mesh.reference.clone();
    let tube = a;
    let k = lat.spring_constant;
    let rim = Tool {
        name: "rim".into(),
        shape: ToolShape::Ring {
            axis: DVec3::Z,
            radius: r,
            tube,
        },
        origin: DVec3::new(0.0, 0.0, -(tube + 0.5 * h)),
        velocity: DVec3::ZERO,
        stop_time: f64::INFINITY,
        stiffness: k,
        drive: None,
    };
    let push = DVec3::new(o.offset * r, 0.0, 0.0);
    let hub: Vec<u32> = (0..x0.len() as u32)
        .filter(|&i| (x0[i as usize] - push).length() <= 1.01 * a)
        .collect();
    // Protocol time t: the hub is at depth d = ε R at t = ε.
    let clamp = Clamp {
        name: "hub".into(),
        anchors: hub.iter().map(|&i| x0[i as usize]).collect(),
        nodes: hub,
        center: DVec3::ZERO,
        axis: DVec3::Z,
        omega: 0.0,
        velocity: DVec3::new(0.0, 0.0, -r),
        stop_time: f64::INFINITY,
        stiffness: 10.0 * k,
    };
    let tools = Tools::new(vec![rim], vec![clamp], h, x0.len());
    // Start from the axisymmetric cone of the first push depth (slope ε
    // down to the hub inside the rim, up outside): the stretching that
    // makes it buckle into a d-cone relaxes fast.
    let eps0 = o.eps[0];
    let mut x: Vec<DVec3> = x0
        .iter()
        .map(|p| DVec3::new(p.x, p.y, eps0 * ((*p - push).truncate().length() - r)))
        .collect();
    lattice::perturb_heights(&mut x, 1e-2 * a, 7);
    let dt = 0.5 * lat.stable_time_step(10.0 * k);
    let mut sim = super::simulation(topo, x0, x, &lat, tools, None, dt, 0.0);
    let f_unit = lat.hinge_constant / a;
    let kappa = lat.bending_modulus;
    let mut out = Vec::new();
    let mut prev_eps = eps0;
    for &eps in &o.eps {
        // Predictor: the small-ε d-cone is self-similar in ε, so the last
        // shape with its heights scaled is close to the next equilibrium.
        let scale = eps / prev_eps;
        sim.x.iter_mut().for_each(|p| p.z *= scale);
        prev_eps = eps;
        super::tools_mut(&mut sim).set_time(eps);
        sim.time = eps;
        let q = super::relax(&mut sim, o.tolerance * f_unit, 2_000_000);
        if !q.converged {
            return Err(ScenarioError::Failed(format!(
                "d-cone at ε = {eps}: the relaxation did not converge (residual {:.2e} K/a)",
                q.max_force / f_unit
            )));
        }
        let t = super::tools(&sim);
        let force = t.loads()[1].force.z;
        let reach = t.offset + tube;
        let centre = t.tools[0].position(t.time);
        let mut contact = vec![false; o.bins];
        for p in &sim.x {
            let d = *p - centre;
            if t.tools[0].shape.distance(d).0 < reach {
                let phi = d.y.atan2(d.x).rem_euclid(2.0 * PI);
                contact[((phi / (2.0 * PI) * o.bins as f64) as usize).min(o.bins - 1)] = true;
            }
        }
        let (w, c, n) = free_regions(&contact);
        let en = sim.energies;
        eprintln!(
            "d-cone ε = {eps}: F R/κ = {:.4}, 2s_c = {:.1}°, {n} free region(s), {} FIRE iterations",
            force * r / kappa,
            w.to_degrees(),
            q.iterations
        );
        out.push(DconeState {
            eps,
            force,
            force_scaled: force * r / kappa,
            free_width: w,
            folds: n,
            fold_azimuth: c,
            stretching: en.stretching,
            bending: en.bending,
            iterations: q.iterations,
            converged: q.converged,
        });
    }
    let nodes = sim.nodes();
    Ok((out, lat, nodes))
}

/// Theory: one-fold small-deflection 2s_c (rad) and F₀ on the large-deflection branch.
pub fn theory_free_width() -> f64 {
    let x = ce::roots(1, 5.0)[0];
    2.0 * ce::cone_small(1, x).s_c
}

/// `crumple scenario dcone`.
pub fn command(o: &DconeOptions, out: Option<&std::path::Path>, overwrite: bool) -> Result<String, ScenarioError> {
    check(o)?;
    let mut sink = Sink::new(out, overwrite)?;
    let (states, _lat, nodes) = run(o)?;
    let w_th = theory_free_width();
    let branch = ce::cone_branch(0.01, 1.2, 119);
    let f0 = |eps: f64| -> f64 {
        let i = branch
            .iter()
            .position(|c| c.eps >= eps)
            .unwrap_or(branch.len() - 1)
            .max(1);
        let (p, q) = (&branch[i - 1], &branch[i]);
        let s = ((eps - p.eps) / (q.eps - p.eps)).clamp(0.0, 1.0);
        p.f0 + s * (q.f0 - p.f0)
    };
    // Core factor ln(Rp/R*) from the smallest push: F R/B = ln(Rp/R*) F₀(ε).
    let ln_core = states[0].force_scaled / f0(states[0].eps);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "d-cone (seed 001 §4): Rp/h = {}, R/Rp = {}, {} nodes, push offset {} R",
        o.rp_over_h, o.rim, nodes, o.offset
    );
    let _ = writeln!(
        t,
        "{:>6} {:>11} {:>9} {:>11} {:>8} {:>6} {:>9} {:>8}",
        "ε", "F R/κ", "2s_c°", "theory°", "folds", "at°", "F/F₀fit", "FIRE it"
    );
    let mut rows = Vec::new();
    for s in &states {
        let fit = s.force_scaled / (ln_core * f0(s.eps));
        let _ = writeln!(
            t,
            "{:>6.3} {:>11.4} {:>9.1} {:>11.1} {:>8} {:>6.0} {:>9.3} {:>8}",
            s.eps,
            s.force_scaled,
            s.free_width.to_degrees(),
            w_th.to_degrees(),
            s.folds,
            s.fold_azimuth.to_degrees(),
            fit,
            s.iterations
        );
        rows.push(vec![
            s.eps,
            s.force,
            s.force_scaled,
            s.free_width,
            s.folds as f64,
            s.fold_azimuth,
            s.stretching,
            s.bending,
            f0(s.eps),
            s.iterations as f64,
        ]);
    }
    let _ = writeln!(
        t,
        "fitted core factor ln(Rp/R*) = {ln_core:.3} (from ε = {}); theory 2s_c = {:.1}° (one fold, small ε)",
        states[0].eps,
        w_th.to_degrees()
    );
    sink.write(
        "dcone.csv",
        csv(
            &[
                "eps",
                "force_N",
                "force_R_over_kappa",
                "free_width_rad",
                "folds",
                "fold_azimuth_rad",
                "stretching_J",
                "bending_J",
                "theory_f0",
                "fire_iterations",
            ],
            &rows,
        )
        .as_bytes(),
    )?;
    sink.write(
        "dcone.json",
        serde_json::to_string_pretty(&serde_json::json!({
            "options": o, "nodes": nodes, "states": states, "theory_free_width_rad": w_th,
            "fitted_ln_rp_over_rcore": ln_core }))
        .unwrap()
        .as_bytes(),
    )?;
    t.push_str(&sink.footer());
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_regions_are_found_round_the_circle() {
        let mut c = vec![true; 36];
        for i in [34, 35, 0, 1, 2] {
            c[i] = false;
        }
        c[10] = false;
        let (w, centre, n) = free_regions(&c);
        assert_eq!(n, 2);
        assert!((w - 5.0 * 10f64.to_radians()).abs() < 1e-12);
        // The run 34..=2 is centred on bin boundary 0.5 bins past 0: 5°.
        assert!((centre.to_degrees() - 5.0).abs() < 1e-9, "{}", centre.to_degrees());
        assert_eq!(free_regions(&[false; 8]).2, 1);
        assert_eq!(free_regions(&[true; 8]), (0.0, 0.0, 0));
    }
}
