//! Continuum constants of the Seung lattice (SPEC: Y h = 2k/√3, ν = 1/3,
//! κ = √3 K/2), measured on finite sheets away from their boundaries.

use crumple::forces::ForceTerm;
use crumple::forces::hinges::Hinges;
use crumple::forces::springs::Springs;
use crumple::lattice::{Shape, generate};
use crumple::minimize::{Fire, fire};
use crumple::topology::Topology;
use glam::DVec3;

/// Bending energy per area of a sheet wrapped on a cylinder of radius
/// `r_over_a` lattice constants, with lattice rows at `orient` to the axis
/// normal. Averaged over nodes at least 3a from the boundary.
fn cylinder_energy_ratio(r_over_a: f64, orient: f64) -> f64 {
    let a = 1.0;
    let kh = 0.37;
    let m = generate(
        Shape::Rectangle {
            width: 30.0,
            height: 30.0,
        },
        a,
        orient,
    );
    let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
    let r = r_over_a * a;
    // Axis along y: x -> arc length around the cylinder.
    let x: Vec<DVec3> = m
        .reference
        .iter()
        .map(|p| DVec3::new(r * (p.x / r).sin(), p.y, r * (1.0 - (p.x / r).cos())))
        .collect();
    let h = Hinges::new(&topo, kh);
    let mut e = vec![0.0; x.len()];
    h.node_energies(&x, &mut e);
    let (mut sum, mut cnt) = (0.0, 0.0);
    for (p, ei) in m.reference.iter().zip(&e) {
        if p.x.abs() < 12.0 && p.y.abs() < 12.0 {
            sum += ei;
            cnt += 1.0;
        }
    }
    let density = sum / cnt / (3f64.sqrt() / 2.0 * a * a);
    let kappa = 3f64.sqrt() / 2.0 * kh;
    density / (kappa / (2.0 * r * r))
}

#[test]
fn cylinder_bending_energy_matches_kappa_over_2r2_in_both_orientations() {
    for orient in [0.0, std::f64::consts::FRAC_PI_2, 0.3] {
        for r in [10.0, 20.0] {
            let ratio = cylinder_energy_ratio(r, orient);
            eprintln!("cylinder R = {r} a, lattice at {orient:.3} rad: E/(κ/2R²) = {ratio:.5}");
            assert!(
                (ratio - 1.0).abs() < 0.02,
                "R = {r}a, orientation {orient}: ratio {ratio}"
            );
        }
    }
}

/// Uniaxial stretch by ε along x with the lateral direction free: returns
/// (Y h measured / (2k/√3), ν measured).
fn uniaxial(orient: f64) -> (f64, f64) {
    let a = 1.0;
    let k = 2.0;
    let (w, hgt) = (40.0, 30.0);
    let m = generate(Shape::Rectangle { width: w, height: hgt }, a, orient);
    let topo = Topology::build(m.node_count(), &m.triangles).unwrap();
    let mut springs = Springs::new(&topo, &m.reference, k);
    let eps = 1e-3;
    let xmin = m.reference.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let xmax = m.reference.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
    // Start from a stretch with no lateral contraction (ν = 0): the
    // contraction must come out of the relaxation.
    let mut x: Vec<DVec3> = m
        .reference
        .iter()
        .map(|p| DVec3::new(p.x * (1.0 + eps), p.y, 0.0))
        .collect();
    let mask: Vec<DVec3> = m
        .reference
        .iter()
        .map(|p| {
            if p.x < xmin + 1.5 * a || p.x > xmax - 1.5 * a {
                DVec3::new(0.0, 1.0, 0.0)
            } else {
                DVec3::new(1.0, 1.0, 0.0)
            }
        })
        .collect();
    let res = fire(
        &mut x,
        &mask,
        Fire {
            dt: 0.05,
            dt_max: 0.4,
            f_tol: 1e-12,
            max_iter: 200_000,
        },
        |x, f| {
            f.iter_mut().for_each(|v| *v = DVec3::ZERO);
            springs.add_forces(x, f)
        },
    );
    assert!(res.converged, "FIRE did not converge: {res:?}");
    // Central region: lateral strain by least squares, energy per node.
    let mut e = vec![0.0; x.len()];
    springs.node_energies(&x, &mut e);
    let (mut sy, mut syy, mut sdy, mut n, mut esum) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut sx = 0.0;
    let mut sxx = 0.0;
    let mut sdx = 0.0;
    for ((p, q), ei) in m.reference.iter().zip(&x).zip(&e) {
        if p.x.abs() < w / 4.0 && p.y.abs() < hgt / 4.0 {
            sy += p.y;
            syy += p.y * p.y;
            sdy += p.y * (q.y - p.y);
            sx += p.x;
            sxx += p.x * p.x;
            sdx += p.x * (q.x - p.x);
            esum += ei;
            n += 1.0;
        }
    }
    let _ = (sy, sx);
    let eps_yy = sdy / syy;
    let eps_xx = sdx / sxx;
    let density = esum / n / (3f64.sqrt() / 2.0 * a * a);
    let yh = 2.0 * density / (eps_xx * eps_xx);
    (yh / (2.0 * k / 3f64.sqrt()), -eps_yy / eps_xx)
}

#[test]
fn uniaxial_stretch_gives_yh_and_poisson_one_third_in_both_orientations() {
    for orient in [0.0, std::f64::consts::FRAC_PI_2, 0.4] {
        let (y_ratio, nu) = uniaxial(orient);
        eprintln!("lattice at {orient:.3} rad: Yh / (2k/√3) = {y_ratio:.5}, ν = {nu:.5}");
        assert!((y_ratio - 1.0).abs() < 0.02, "orientation {orient}: Yh ratio {y_ratio}");
        assert!((nu - 1.0 / 3.0).abs() < 0.02 / 3.0, "orientation {orient}: ν = {nu}");
    }
}
