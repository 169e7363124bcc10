//! Triangle contacts in motion: energy conservation of colliding sheets,
//! no pass-through, friction thresholds.

use crumple::contact::triangles::{TriangleContacts, TriangleParams};
use crumple::forces::seung::SeungSheet;
use crumple::forces::{EnergyKind, ForceTerm};
use crumple::lattice::{Shape, generate};
use crumple::sim::Simulation;
use crumple::topology::Topology;
use glam::DVec3;

/// Material of the tests: Y = 1 GPa, h = 0.1 mm, ρ = 1000 kg/m³.
const Y: f64 = 1e9;
const H: f64 = 1e-4;
const RHO: f64 = 1000.0;

struct Layers {
    topo: Topology,
    x0: Vec<DVec3>,
    x: Vec<DVec3>,
    /// Number of nodes of the lower layer (the upper follow).
    n_low: usize,
    a: f64,
}

/// A lower square patch at z = 0 and an upper one (rotated by `angle`, on
/// its own lattice) at height `z`.
fn layers(side_low: f64, side_up: f64, a: f64, angle: f64, z: f64, shift: DVec3) -> Layers {
    let low = generate(
        Shape::Rectangle {
            width: side_low,
            height: side_low,
        },
        a,
        0.0,
    );
    let up = generate(
        Shape::Rectangle {
            width: side_up,
            height: side_up,
        },
        a,
        angle,
    );
    let n_low = low.node_count();
    let mut tris = low.triangles.clone();
    tris.extend(up.triangles.iter().map(|t| t.map(|i| i + n_low as u32)));
    let mut x0 = low.reference.clone();
    x0.extend(up.reference.iter().copied());
    let mut x = low.reference.clone();
    x.extend(up.reference.iter().map(|p| *p + shift + DVec3::Z * z));
    let topo = Topology::build(x.len(), &tris).unwrap();
    Layers { topo, x0, x, n_low, a }
}

fn sim_of(l: Layers, prm: TriangleParams, dt_factor: f64, damping: f64) -> Simulation {
    let k = 3f64.sqrt() / 2.0 * Y * H;
    let kappa = Y * H * H * H / (12.0 * (1.0 - 1.0 / 9.0));
    let kh = 2.0 * kappa / 3f64.sqrt();
    let mass = RHO * H * 3f64.sqrt() / 2.0 * l.a * l.a;
    let kc = 2.0 * 3f64.sqrt() / 2.0 * l.a * l.a * prm.pressure_modulus + 2.0 * prm.edge_stiffness;
    let omega = ((6.0 * k + 64.0 * kh / (l.a * l.a) + kc) / mass).sqrt();
    let dt = dt_factor * 2.0 / omega;
    let elastic: Vec<Box<dyn ForceTerm>> = vec![Box::new(SeungSheet::new(&l.topo, &l.x0, k, kh))];
    let contact = TriangleContacts::new(&l.topo, &l.x0, prm);
    Simulation::new(
        l.topo,
        l.x0,
        l.x,
        mass,
        dt,
        damping,
        H,
        elastic,
        Some(Box::new(contact)),
        None,
    )
}

fn params(w: f64, mu: f64) -> TriangleParams {
    TriangleParams {
        thickness: H,
        pressure_modulus: Y / H,
        edge_stiffness: Y * H,
        adhesion: w,
        friction: mu,
        skin: 0.5 * H,
    }
}

/// Upper patch thrown down at speed `v0` (slightly tilted); returns
/// (relative drift of E + D, largest contact count, lowest upper-node height).
fn collide(dt_factor: f64, mu: f64, v0: Option<f64>) -> (f64, u64, f64, f64, Option<String>) {
    let a = H;
    let l = layers(20.0 * a, 14.0 * a, a, 0.3, 3.0 * H, DVec3::new(1.3e-6, 0.7e-6, 0.0));
    let n_low = l.n_low;
    let mut s = sim_of(l, params(0.0, mu), dt_factor, 0.0);
    // The largest speed a run allows: 0.1 h per step (BlowUp::TooFast
    // beyond); the fastest node below (tilt and sideways motion: ×1.15).
    let v0 = v0.unwrap_or(0.098 * H / s.dt / 1.15);
    for i in n_low..s.nodes() {
        s.v[i] = DVec3::new(0.1 * v0, 0.0, -v0 * (1.0 + 0.2 * s.x[i].x / (10.0 * a)));
    }
    s.compute_forces();
    let e0 = s.total_energy();
    let steps = (4.0 * H / v0 / s.dt) as usize;
    let (mut cmax, mut gap) = (0, f64::INFINITY);
    let tris: Vec<[u32; 3]> = s.topo.triangles.clone();
    let n = s.nodes() as f64;
    let mut stopped = None;
    for step in 0..steps {
        if let Err(e) = s.step() {
            stopped = Some(e.to_string());
            break;
        }
        s.sync();
        cmax = cmax.max(s.contact_stats().contacts);
        // Mean heights of the two layers.
        let up = (n_low..s.nodes()).map(|i| s.x[i].z).sum::<f64>() / (n - n_low as f64);
        let low = (0..n_low).map(|i| s.x[i].z).sum::<f64>() / n_low as f64;
        gap = gap.min(up - low);
        // No pass-through, by an exact intersection test independent of the contact code.
        if step % 10 == 0 {
            let pos: Vec<[f64; 3]> = s.x.iter().map(|p| p.to_array()).collect();
            let bad = crumple::mesh::tri_intersect::find_intersecting_pairs(&pos, &tris);
            assert!(
                bad.is_empty(),
                "step {step}: triangles {:?} intersect",
                &bad[..bad.len().min(4)]
            );
        }
    }
    let zmin = gap;
    let drift = (s.total_energy() + s.dissipated - e0) / e0;
    (drift, cmax, zmin, s.dissipated / e0, stopped)
}

#[test]
fn colliding_sheets_conserve_energy_with_and_without_friction() {
    for mu in [0.0, 0.5] {
        let (d1, c1, z1, diss, e1) = collide(0.5, mu, Some(2.0));
        let (d2, _, _, _, e2) = collide(0.25, mu, Some(2.0));
        assert!(e1.is_none() && e2.is_none(), "{e1:?} {e2:?}");
        eprintln!(
            "μ = {mu}: E + D drift {d1:.3e} (dt), {d2:.3e} (dt/2); {c1} contacts; lowest {z1:.3e} m; D/E0 {diss:.3e}"
        );
        assert!(c1 > 20, "the sheets did not collide ({c1} contacts)");
        assert!(z1 > 0.5 * H, "layers came within {z1:.3e} m");
        // Leapfrog error: bounded and second order in the time step.
        assert!(d1.abs() < 5e-3, "μ = {mu}: drift {d1}");
        assert!(d2.abs() < 0.4 * d1.abs(), "μ = {mu}: drift not O(dt²): {d1} then {d2}");
        if mu > 0.0 {
            assert!(diss > 0.01, "friction dissipated only {diss} of the energy");
        } else {
            assert_eq!(diss, 0.0);
        }
    }
}

#[test]
fn a_patch_thrown_at_the_largest_allowed_speed_is_stopped() {
    // At the largest speed a run allows the rebound itself may exceed the
    // limit; then the run stops with the diagnosis. Either way, nothing
    // passes through (checked by the exact intersection test in `collide`).
    let (_, contacts, gap, _, stopped) = collide(0.5, 0.0, None);
    eprintln!("thrown at 0.098 h/step: closest mean gap {gap:.3e} m, {contacts} contacts, stopped: {stopped:?}");
    assert!(contacts > 20);
    assert!(gap > 0.0, "the layers crossed (mean gap {gap:.3e})");
    if let Some(e) = stopped {
        assert!(
            e.contains("moved") && e.contains("sheet thickness h"),
            "unexpected stop: {e}"
        );
    }
    // At half that speed the patch is stopped and bounces back.
    let (_, contacts, gap, _, stopped) = collide(0.5, 0.0, Some(0.049 * H / 1.15 / time_step(0.5)));
    eprintln!("thrown at 0.049 h/step: closest mean gap {gap:.3e} m, {contacts} contacts, stopped: {stopped:?}");
    assert!(stopped.is_none(), "{stopped:?}");
    assert!(contacts > 20 && gap > 0.2 * H, "gap {gap:.3e} m");
}

/// The time step `sim_of` uses for the layers of `collide`.
fn time_step(dt_factor: f64) -> f64 {
    let l = layers(20.0 * H, 14.0 * H, H, 0.3, 3.0 * H, DVec3::ZERO);
    sim_of(l, params(0.0, 0.0), dt_factor, 0.0).dt
}

/// Constant external force on some nodes: E = −Σ F·x.
struct Load {
    nodes: std::ops::Range<usize>,
    force: DVec3,
}

impl ForceTerm for Load {
    fn name(&self) -> &'static str {
        "load"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Wall
    }
    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        for i in self.nodes.clone() {
            f[i] += self.force;
        }
        self.energy(x)
    }
    fn energy(&self, x: &[DVec3]) -> f64 {
        -self.nodes.clone().map(|i| self.force.dot(x[i])).sum::<f64>()
    }
    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for i in self.nodes.clone() {
            out[i] -= self.force.dot(x[i]);
        }
    }
}

/// Harmonic tethers holding some nodes at their initial positions.
struct Tethers {
    nodes: std::ops::Range<usize>,
    anchor: Vec<DVec3>,
    k: f64,
}

impl ForceTerm for Tethers {
    fn name(&self) -> &'static str {
        "tethers"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Wall
    }
    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        for i in self.nodes.clone() {
            f[i] -= (x[i] - self.anchor[i]) * self.k;
        }
        self.energy(x)
    }
    fn energy(&self, x: &[DVec3]) -> f64 {
        self.nodes
            .clone()
            .map(|i| 0.5 * self.k * (x[i] - self.anchor[i]).length_squared())
            .sum()
    }
    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        for i in self.nodes.clone() {
            out[i] += 0.5 * self.k * (x[i] - self.anchor[i]).length_squared();
        }
    }
}

/// Upper patch pressed with total load `normal` onto a tethered lower
/// patch and pulled along x with `pull` (N). Returns the upper patch's
/// mean x displacement at the end of the loading, then after as long
/// again.
fn pull_test(mu: f64, normal: f64, pull: f64) -> (f64, f64) {
    let a = H;
    let l = layers(24.0 * a, 10.0 * a, a, 0.37, 0.96 * H, DVec3::new(2.1e-6, 1.3e-6, 0.0));
    let (n_low, n) = (l.n_low, l.x.len());
    let n_up = (n - n_low) as f64;
    let k = 3f64.sqrt() / 2.0 * Y * H;
    let kappa = Y * H * H * H / (12.0 * (1.0 - 1.0 / 9.0));
    let kh = 2.0 * kappa / 3f64.sqrt();
    let mass = RHO * H * 3f64.sqrt() / 2.0 * a * a;
    let prm = params(0.0, mu);
    let kc = 2.0 * 3f64.sqrt() / 2.0 * a * a * prm.pressure_modulus + 2.0 * prm.edge_stiffness;
    let omega = ((6.0 * k + 64.0 * kh / (a * a) + kc + k) / mass).sqrt();
    let dt = 0.5 * 2.0 / omega;
    let anchor = l.x.clone();
    let elastic: Vec<Box<dyn ForceTerm>> = vec![
        Box::new(SeungSheet::new(&l.topo, &l.x0, k, kh)),
        Box::new(Tethers {
            nodes: 0..n_low,
            anchor,
            k,
        }),
        Box::new(Load {
            nodes: n_low..n,
            force: DVec3::new(0.0, 0.0, -normal / n_up),
        }),
    ];
    let contact = TriangleContacts::new(&l.topo, &l.x0, prm);
    let mut s = Simulation::new(
        l.topo,
        l.x0,
        l.x,
        mass,
        dt,
        0.05 * omega,
        H,
        elastic,
        Some(Box::new(contact)),
        None,
    );
    let mean_x = |s: &Simulation| (n_low..n).map(|i| s.x[i].x).sum::<f64>() / n_up;
    // Settle under the normal load, then pull.
    for _ in 0..3000 {
        s.step().unwrap();
    }
    s.sync();
    let x_start = mean_x(&s);
    s.elastic.push(Box::new(Load {
        nodes: n_low..n,
        force: DVec3::new(pull / n_up, 0.0, 0.0),
    }));
    s.compute_forces();
    let mut out = [0.0; 2];
    for o in &mut out {
        for _ in 0..3000 {
            s.step().unwrap();
        }
        s.sync();
        *o = mean_x(&s) - x_start;
    }
    (out[0], out[1])
}

#[test]
fn friction_sticks_below_mu_n_and_slides_above_it() {
    let (mu, normal) = (0.5, 20.0);
    for (frac, sticks) in [(0.95, true), (1.05, false)] {
        let (d1, d2) = pull_test(mu, normal, frac * mu * normal);
        eprintln!("pull {frac} μN: displacement {d1:.3e} m, then {d2:.3e} m");
        if sticks {
            // Elastic pre-slip only (a fraction of the spring's reach), and no creep.
            assert!(d1.abs() < 0.05 * H, "slid under {frac} μN: {d1:.3e} m");
            assert!(
                (d2 - d1).abs() < 1e-3 * H,
                "creeps under a steady {frac} μN: {d1:.3e} → {d2:.3e} m"
            );
        } else {
            assert!(
                d2 > 0.5 * H && d2 > 1.5 * d1,
                "did not slide under {frac} μN: {d1:.3e} → {d2:.3e} m"
            );
        }
    }
    // Frictionless: any pull slides.
    let (_, d2) = pull_test(0.0, normal, 0.05 * normal);
    assert!(d2 > 0.5 * H, "frictionless contact resisted a pull: {d2:.3e} m");
}

/// A strip of length `len` (along x) and width `width`, folded in the
/// middle: a half circle of radius r0 and two straight legs converging
/// from `2 r0` apart to `gap` at the strip's ends.
fn folded_strip(len: f64, width: f64, a: f64, r0: f64, gap: f64) -> (Topology, Vec<DVec3>, Vec<DVec3>) {
    let m = generate(
        Shape::Rectangle {
            width: len,
            height: width,
        },
        a,
        0.0,
    );
    let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
    let xmin = m.reference.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let xmax = m.reference.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    let sc = 0.5 * (xmin + xmax);
    let (s1, s2) = (
        sc - 0.5 * std::f64::consts::PI * r0,
        sc + 0.5 * std::f64::consts::PI * r0,
    );
    let sin_phi = (r0 - 0.5 * gap) / (s1 - xmin);
    let cos_phi = (1.0 - sin_phi * sin_phi).sqrt();
    let x = m
        .reference
        .iter()
        .map(|p| {
            let s = p.x;
            if s <= s1 {
                DVec3::new(s1 - (s1 - s) * cos_phi, p.y, (s1 - s) * sin_phi)
            } else if s >= s2 {
                DVec3::new(s1 - (s - s2) * cos_phi, p.y, 2.0 * r0 - (s - s2) * sin_phi)
            } else {
                let t = (s - s1) / r0;
                DVec3::new(s1 + r0 * t.sin(), p.y, r0 * (1.0 - t.cos()))
            }
        })
        .collect();
    (topo, m.reference, x)
}

/// Relax a folded adhesive strip of length `len_over_lstar` × L* (thesis
/// §5.1); returns the end-to-end distance over the length, and the
/// adhesion energy.
fn relax_fold(len_over_lstar: f64) -> (f64, f64) {
    let a = H;
    let kappa = Y * H * H * H / (12.0 * (1.0 - 1.0 / 9.0));
    let loop_a = crumple::theory::elastic_loop::solve().a;
    // Adhesion such that L* = 2 sqrt(2 a κ / W) = 40 h.
    let lstar = 40.0 * H;
    let w = 8.0 * loop_a * kappa / (lstar * lstar);
    assert!((crumple::theory::fold::fold_critical_size(loop_a, kappa, w) / lstar - 1.0).abs() < 1e-12);
    let len = len_over_lstar * lstar;
    let (topo, x0, x) = folded_strip(len, 4.0 * a, a, 1.5 * H, 1.2 * H);
    let k = 3f64.sqrt() / 2.0 * Y * H;
    let kh = 2.0 * kappa / 3f64.sqrt();
    let mass = RHO * H * 3f64.sqrt() / 2.0 * a * a;
    let prm = params(w, 0.0);
    let kc = 2.0 * 3f64.sqrt() / 2.0 * a * a * prm.pressure_modulus + 2.0 * prm.edge_stiffness;
    let omega = ((6.0 * k + 64.0 * kh / (a * a) + kc) / mass).sqrt();
    let dt = 0.5 * 2.0 / omega;
    let elastic: Vec<Box<dyn ForceTerm>> = vec![Box::new(SeungSheet::new(&topo, &x0, k, kh))];
    let contact = TriangleContacts::new(&topo, &x0, prm);
    let n = x.len();
    let mut s = Simulation::new(
        topo,
        x0,
        x,
        mass,
        dt,
        0.01 * omega,
        H,
        elastic,
        Some(Box::new(contact)),
        None,
    );
    // Long enough for the small strip to unpeel and spring open (the loop
    // grows towards l* = L*/2 > L), and for the large fold to settle.
    let steps = 60_000;
    for _ in 0..steps {
        s.step().unwrap();
    }
    s.sync();
    // End-to-end distance: the centroids of the two end columns of nodes.
    let (r0min, r0max) =
        s.x0.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let end = |x_end: f64| {
        let ids: Vec<usize> = (0..n).filter(|&i| (s.x0[i].x - x_end).abs() < 0.6 * a).collect();
        ids.iter().map(|&i| s.x[i]).sum::<DVec3>() / ids.len() as f64
    };
    let dist = (end(r0max) - end(r0min)).length();
    (dist / len, s.energies.adhesion)
}

#[test]
fn adhesive_folds_above_the_critical_size_stay_folded_and_small_ones_open() {
    let (ext_big, adh_big) = relax_fold(1.5);
    let (ext_small, adh_small) = relax_fold(0.4);
    eprintln!(
        "L = 1.5 L*: ends {ext_big:.3} L apart, adhesion {adh_big:.3e} J; L = 0.4 L*: ends {ext_small:.3} L apart, adhesion {adh_small:.3e} J"
    );
    assert!(
        ext_big < 0.2 && adh_big < 0.0,
        "the large fold opened: ends {ext_big} L apart"
    );
    assert!(
        ext_small > 0.9 && adh_small == 0.0,
        "the small fold stayed: ends {ext_small} L apart"
    );
}
