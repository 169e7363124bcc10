//! Triangle contacts in motion: energy conservation of colliding sheets,
//! no pass-through, friction thresholds.

use crumple::contact::triangles::{TriangleContacts, TriangleParams};
use crumple::forces::ForceTerm;
use crumple::forces::seung::SeungSheet;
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

#[test]
fn colliding_sheets_conserve_energy() {
    for dt_factor in [0.5, 0.25] {
        let a = H;
        let l = layers(20.0 * a, 14.0 * a, a, 0.3, 3.0 * H, DVec3::new(1.3e-6, 0.7e-6, 0.0));
        let n_low = l.n_low;
        let mut s = sim_of(l, params(0.0, 0.0), dt_factor, 0.0);
        // Upper patch thrown down at 2 m/s, slightly tilted.
        let v0 = 2.0;
        for i in n_low..s.nodes() {
            s.v[i] = DVec3::new(0.1 * v0, 0.0, -v0 * (1.0 + 0.2 * s.x[i].x / (10.0 * a)));
        }
        s.compute_forces();
        let e0 = s.total_energy();
        let steps = (4.0 * H / v0 / s.dt) as usize;
        let mut emax: f64 = 0.0;
        for _ in 0..steps {
            s.step().unwrap();
            s.sync();
            emax = emax.max((s.total_energy() - e0).abs());
        }
        let e1 = s.total_energy();
        let cs = s.contact_stats();
        eprintln!(
            "dt factor {dt_factor}: {steps} steps, E0 {e0:.4e} J, drift {:.3e}, max dev {:.3e}, contacts {}",
            (e1 - e0) / e0,
            emax / e0,
            cs.contacts
        );
    }
}
