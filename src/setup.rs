//! Build a [`Simulation`] from a validated config.

use crate::config::{Config, Derived};
use crate::confinement::SphereShell;
use crate::contact::ContactModel;
use crate::contact::spheres::NodeSpheres;
use crate::contact::triangles::{TriangleContacts, TriangleParams};
use crate::forces::ForceTerm;
use crate::forces::beam::BeamTerm;
use crate::forces::seung::SeungSheet;
use crate::lattice;
use crate::sim::Simulation;
use crate::topology::Topology;
use glam::DVec3;

/// Fold the flat sheet once (`sheet.fold`): nodes beyond the fold line
/// x_f = x_min + at (x_max − x_min) go, by their distance s = x − x_f along
/// the sheet, first round a circular loop of radius R through (x_f, 0) and
/// (x_f, d) that bulges to x > x_f (arc length R (2π − 2β), sin β = d/2R),
/// then back along the top leg z = d towards −x. Lengths along x are kept
/// (isometric in x, y unchanged); the kinks where the loop meets the legs
/// relax in the first steps.
pub fn fold(x: &mut [DVec3], f: &crate::config::FoldOut) {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
    let xf = lo + f.at * (hi - lo);
    let (d, r) = (f.separation, f.loop_radius);
    let beta = (0.5 * d / r).asin();
    let xc = xf + (r * r - 0.25 * d * d).sqrt();
    let arc = r * (std::f64::consts::TAU - 2.0 * beta);
    for p in x.iter_mut() {
        let s = p.x - xf;
        if s <= 0.0 {
            continue;
        }
        if s < arc {
            let phi = std::f64::consts::PI + beta + s / r;
            p.x = xc + r * phi.cos();
            p.z = 0.5 * d + r * phi.sin();
        } else {
            p.x = xf - (s - arc);
            p.z = d;
        }
    }
}

/// The sheet, its initial (perturbed) positions and the simulation.
/// Perturb an imported sheet along its rest normals: node i moves by
/// `amp × u(seed, i)` (the same keyed numbers as the lattice's heights)
/// along its area-weighted vertex normal of `x0` (orientation from the
/// triangles' corner order); on a flat mesh in the xy plane with +z normals
/// this is the lattice's height perturbation.
pub fn perturb_normals(x: &mut [DVec3], x0: &[DVec3], triangles: &[[u32; 3]], amp: f64, seed: u64) {
    let normals = crate::forces::beam::node_normals(x0, triangles);
    for (i, (p, m)) in x.iter_mut().zip(normals).enumerate() {
        *p += m.unwrap_or(DVec3::Z) * (amp * lattice::keyed_uniform(seed, 1, i as u64));
    }
}

/// The sheet's rest shape and triangles: the imported mesh, or the lattice.
pub fn sheet(cfg: &Config, d: &Derived) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    match (&d.sheet_mesh, d.shape.shape()) {
        (Some(m), _) => (m.x0.clone(), m.triangles.clone()),
        (None, Some(shape)) => {
            let mesh = lattice::generate(shape, d.lattice_constant, cfg.sheet.orientation.to_radians());
            (mesh.reference, mesh.triangles)
        }
        (None, None) => panic!("a mesh sheet without its mesh (derive it from the config)"),
    }
}

/// Each node's area at rest: a third of the areas of its triangles (the
/// lumped mass of node i is ρ h times it; they sum to the sheet's area).
pub fn node_areas(x0: &[DVec3], triangles: &[[u32; 3]]) -> Vec<f64> {
    let mut out = vec![0.0; x0.len()];
    for t in triangles {
        let [i, j, k] = t.map(|v| v as usize);
        let third = (x0[j] - x0[i]).cross(x0[k] - x0[i]).length() / 6.0;
        for n in [i, j, k] {
            out[n] += third;
        }
    }
    out
}

/// The hinges' share of a node's stiffness bound (N/m), 64 K (d/6)/ℓ²:
/// hinge constant K, `degree_share` d/6 (the node's edges over the
/// lattice's six), shortest edge ℓ. On the equilateral lattice (d/6 = 1,
/// ℓ = a) it bounds the alternating out-of-plane mode; every time-step
/// bound of the Seung hinges uses it.
pub fn hinge_stiffness_bound(kh: f64, degree_share: f64, shortest: f64) -> f64 {
    64.0 * kh * degree_share / (shortest * shortest)
}

/// The time-step bound on ω² (1/s²) of a sheet whose nodes carry their own
/// masses: max over nodes of S_i / m_i, where node i's stiffness is
/// S_i = s_i + 64 K_i (d_i/6) / ℓ_i² + `extra`:
/// - s_i: its in-plane share (`stretch[i]`: k d_i for the lattice's
///   springs, the membrane's row sum for the continuum elements);
/// - K_i: the largest hinge constant of the hinges it belongs to
///   (`hinge[i]`), d_i its number of edges, ℓ_i the shortest edge of its
///   triangles;
/// - `extra`: the contacts' and walls' stiffness per node.
///
/// On the equilateral lattice an interior node gives the uniform bound
/// (6k + 64K/a²)/m, the lattice's largest in-plane eigenvalue 6k and its
/// hinge bound. A node of a third of the mean area on the boundary, with
/// fewer edges, sets the step only in so far as it is lighter than its
/// edges are few: the lightest node over the stiffest (the bound with one
/// mass for all) is up to √(6/2) times shorter (a lattice corner of one
/// triangle: d = 2, m/6). Checked against the largest eigenvalue of the
/// mass-weighted Hessian, by power iteration, in `tests/mesh_sheet.rs`.
pub fn node_frequency_bound(
    topo: &Topology,
    x0: &[DVec3],
    masses: &[f64],
    stretch: &[f64],
    hinge: &[f64],
    extra: f64,
) -> f64 {
    let n = topo.nodes;
    let mut shortest = vec![f64::INFINITY; n];
    for t in &topo.triangles {
        let p = t.map(|v| x0[v as usize]);
        let l = (p[1] - p[0])
            .length()
            .min((p[2] - p[1]).length())
            .min((p[0] - p[2]).length());
        for &v in t {
            shortest[v as usize] = shortest[v as usize].min(l);
        }
    }
    (0..n)
        .filter(|&i| shortest[i].is_finite())
        .map(|i| {
            let d = topo.degree(i) as f64;
            let s = stretch[i] + hinge_stiffness_bound(hinge[i], d / 6.0, shortest[i]) + extra;
            s / masses[i]
        })
        .fold(0.0, f64::max)
}

/// The time-step bound on ω² (1/s²) of [`node_frequency_bound`], or, where
/// smaller, the sum of the parts' own bounds (each given as its node
/// shares and its element bound) (Weyl: the largest eigenvalue
/// of a sum is at most the sum of the largest eigenvalues): the in-plane
/// part as the smaller of its row sums max S_i/m_i and `stretch_elem`, the
/// bending part as the smaller of its hinge bound and `hinge_elem` (the
/// element bounds of [`crate::forces::membrane::Membrane::element_frequency_bound`]
/// and [`crate::forces::rest_hinges::hinge_elements_frequency_bound`], None
/// where there is none), and `extra`, the contacts and walls, over the
/// lightest node. Either way every part is bounded, so the result is
/// above the largest eigenvalue of the mass-weighted rest stiffness.
pub fn parts_frequency_bound(
    topo: &Topology,
    x0: &[DVec3],
    masses: &[f64],
    (stretch, stretch_elem): (&[f64], Option<f64>),
    (hinge, hinge_elem): (&[f64], Option<f64>),
    extra: f64,
) -> f64 {
    let n = topo.nodes;
    let whole = node_frequency_bound(topo, x0, masses, stretch, hinge, extra);
    let zeros = vec![0.0; n];
    let rows = node_frequency_bound(topo, x0, masses, stretch, &zeros, 0.0);
    let hinges = node_frequency_bound(topo, x0, masses, &zeros, hinge, 0.0);
    let lightest = masses.iter().copied().fold(f64::INFINITY, f64::min);
    let min_some = |a: f64, b: Option<f64>| b.map_or(a, |b| a.min(b));
    whole.min(min_some(rows, stretch_elem) + min_some(hinges, hinge_elem) + extra / lightest)
}

pub fn build(cfg: &Config, d: &Derived) -> Simulation {
    let (x0, triangles) = sheet(cfg, d);
    let topo = Topology::build(x0.len(), &triangles).expect("validated mesh");
    let mut x = x0.clone();
    if let Some(f) = &d.fold {
        fold(&mut x, f);
    }
    if d.sheet_mesh.is_some() {
        perturb_normals(&mut x, &x0, &topo.triangles, d.perturbation, cfg.sheet.seed);
    } else {
        lattice::perturb_heights(&mut x, d.perturbation, cfg.sheet.seed);
    }
    let beam = d.beam_section.as_ref().map(|name| {
        let a = d.lattice_constant;
        let h = cfg.material.thickness;
        let sec = crate::forces::beam::section_by_name(name, a, h).expect("validated section");
        let p = crate::forces::beam::params(
            a,
            h,
            cfg.material.youngs_modulus,
            d.poisson_ratio,
            sec,
            d.yield_stress,
            d.node_mass,
        );
        // Rest state and node frames from the reference shape x0 (flat or
        // curved); a folded start turns the frames to the folded positions.
        let mut b = BeamTerm::new(&x0, &topo.triangles, &topo.edges, p);
        if d.fold.is_some() {
            b.orient_to(&x0, &x, &topo.triangles);
        }
        b.set_damping_ratio(d.beam_damping_ratio);
        b
    });
    let elastic: Vec<Box<dyn ForceTerm>> = if beam.is_some() {
        Vec::new()
    } else if d.sheet_mesh.is_some() && d.continuum_membrane {
        // The imported shape is the rest shape; membrane and plate bending
        // on its triangles.
        crate::forces::continuum_terms(
            &topo,
            &x0,
            d.stretching_modulus,
            d.poisson_ratio,
            d.bending_modulus,
            d.hinge_constant,
        )
    } else if d.sheet_mesh.is_some() {
        // The imported shape is the rest shape.
        crate::forces::rest_shape_terms(&topo, &x0, d.spring_constant, d.hinge_constant)
    } else {
        vec![Box::new(SeungSheet::new(
            &topo,
            &x0,
            d.spring_constant,
            d.hinge_constant,
        ))]
    };
    let contact: Option<Box<dyn ContactModel>> = match cfg.contacts.kind.as_str() {
        "spheres" => Some(Box::new(NodeSpheres::new(
            &topo,
            d.contact_diameter,
            d.contact_stiffness,
            d.contact_skin,
        ))),
        "triangles" => Some(Box::new(TriangleContacts::new(
            &topo,
            &x0,
            TriangleParams {
                thickness: cfg.material.thickness,
                pressure_modulus: d.contact_modulus / cfg.material.thickness,
                edge_stiffness: d.contact_stiffness,
                adhesion: d.contact_adhesion,
                friction: d.contact_friction,
                skin: d.contact_skin,
            },
        ))),
        _ => None,
    };
    let center = x.iter().copied().sum::<DVec3>() / x.len() as f64;
    let confinement: Option<Box<dyn crate::confinement::Confinement>> = match cfg.confinement.kind.as_str() {
        "sphere" => Some(Box::new(SphereShell::new(
            center,
            d.initial_radius,
            d.shrink_speed,
            d.wall_stiffness,
            x.len(),
        ))),
        _ => None,
    };
    let lumped = d.lumped_masses.then(|| {
        let rho_h = cfg.material.density * cfg.material.thickness;
        node_areas(&x0, &topo.triangles)
            .into_iter()
            .map(|a| rho_h * a)
            .collect::<Vec<f64>>()
    });
    let mut sim = Simulation::new(
        topo,
        x0,
        x,
        d.node_mass,
        d.time_step,
        d.damping,
        cfg.material.thickness,
        elastic,
        contact,
        confinement,
    );
    if let Some(m) = lumped {
        sim.set_node_masses(&m);
    }
    sim.thermostat = d.thermostat;
    sim.metropolis = d.metropolis;
    sim.metropolis_exact = d.metropolis_exact;
    if let Some(b) = beam {
        sim.set_beam(b);
    }
    sim
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Config, DEFAULT_CONFIG};

    #[test]
    fn fold_lays_the_far_part_over_at_the_separation_and_keeps_bond_lengths_plausible() {
        let text = DEFAULT_CONFIG.replacen("seed = 1 ", "fold = { at = 0.5 }\nseed = 1 ", 1);
        let cfg = Config::from_toml(&text).unwrap();
        let d = cfg.derive().unwrap();
        let f = d.fold.unwrap();
        let h = cfg.material.thickness;
        assert_eq!((f.at, f.separation, f.loop_radius), (0.5, h, 2.0 * h));
        let mesh = lattice::generate(d.shape.shape().unwrap(), d.lattice_constant, 0.0);
        let mut x = mesh.reference.clone();
        fold(&mut x, &f);
        let (lo, hi) = mesh
            .reference
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.x), b.max(p.x)));
        let xf = lo + 0.5 * (hi - lo);
        let (mut bottom, mut top) = (0, 0);
        for (p, q) in x.iter().zip(&mesh.reference) {
            if q.x <= xf {
                assert_eq!(p, q);
                bottom += 1;
            } else if (p.z - h).abs() < 1e-15 && p.x < xf {
                top += 1;
            }
        }
        assert!(bottom > 0 && top > 0 && top < bottom, "{bottom} {top}");
        // No bond is stretched, and none shortened below the loop's chords.
        let topo = Topology::build(mesh.node_count(), &mesh.triangles).unwrap();
        for e in &topo.edges {
            let (i, j) = (e[0] as usize, e[1] as usize);
            let l = (x[i] - x[j]).length() / (mesh.reference[i] - mesh.reference[j]).length();
            assert!(l <= 1.0 + 1e-9 && l > 0.3, "edge {i}-{j}: {l}");
        }
        // Bad values are refused, naming the key.
        for (bad, key) in [
            ("fold = { at = 1.0 }", "sheet.fold.at"),
            ("fold = { at = 0.5, separation = -1.0 }", "sheet.fold.separation"),
            ("fold = { at = 0.5, loop_radius = 1e-6 }", "sheet.fold.loop_radius"),
        ] {
            let cfg =
                Config::from_toml(&DEFAULT_CONFIG.replacen("seed = 1 ", &format!("{bad}\nseed = 1 "), 1)).unwrap();
            let e = cfg.derive().unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        }
        assert!(
            Config::from_toml(&DEFAULT_CONFIG.replacen("seed = 1 ", "fold = { at = 0.5, gap = 1 }\nseed = 1 ", 1))
                .is_err()
        );
    }

    #[test]
    fn lumped_masses_sum_to_the_sheets_mass_and_are_refused_for_beams() {
        // A lattice with lumped masses: boundary nodes lighter, the sum the
        // sheet's ρ h A, the mean the uniform mass, the lightest node
        // reported, and the time step bounded node by node: shorter than
        // the uniform one, longer than the uniform bound over the lightest
        // node (√(m_min/m) of it).
        let text = DEFAULT_CONFIG.replacen("seed = 1 ", "masses = \"lumped\"\nseed = 1 ", 1);
        let cfg = Config::from_toml(&text).unwrap();
        let d = cfg.derive().unwrap();
        let uniform = Config::from_toml(DEFAULT_CONFIG).unwrap().derive().unwrap();
        assert!(d.lumped_masses && !uniform.lumped_masses);
        let sim = build(&cfg, &d);
        let lightest = (0..sim.nodes()).map(|i| sim.node_mass(i)).fold(f64::INFINITY, f64::min);
        assert!(
            (d.min_node_mass / lightest - 1.0).abs() < 1e-12,
            "{} {lightest}",
            d.min_node_mass
        );
        // Measured 0.576 (the one-mass bound: 0.41, √(1/6)).
        let ratio = d.time_step / uniform.time_step;
        assert!(ratio < 0.9 && ratio > 1.2 * (lightest / d.node_mass).sqrt(), "{ratio}");
        let total: f64 = (0..sim.nodes()).map(|i| sim.node_mass(i)).sum();
        assert!((total / (d.node_mass * sim.nodes() as f64) - 1.0).abs() < 1e-12);
        let (lo, hi) = (0..sim.nodes())
            .map(|i| sim.node_mass(i) / d.node_mass)
            .fold((f64::INFINITY, 0.0f64), |(l, u), m| (l.min(m), u.max(m)));
        // Interior nodes: six triangles, √3/2 a² (a little above the mean,
        // which the lighter boundary pulls down); corners one or two.
        assert!(lo < 0.4 && hi > 1.0 && hi < 1.1, "{lo} {hi}");
        let cfg = Config::from_toml(&DEFAULT_CONFIG.replacen("seed = 1 ", "masses = \"heavy\"\nseed = 1 ", 1)).unwrap();
        assert!(cfg.derive().unwrap_err().to_string().contains("sheet.masses"));
        let beam = text.replacen("kind = \"seung\"", "kind = \"beam\"", 1);
        assert_ne!(beam, text);
        let e = Config::from_toml(&beam).unwrap().derive().unwrap_err().to_string();
        assert!(e.contains("sheet.masses") && e.contains("beam"), "{e}");
    }
}
