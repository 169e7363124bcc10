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

/// The sheet, its initial (perturbed) positions and the simulation.
pub fn build(cfg: &Config, d: &Derived) -> Simulation {
    let mesh = lattice::generate(d.shape.shape(), d.lattice_constant, cfg.sheet.orientation.to_radians());
    let topo = Topology::build(mesh.node_count(), &mesh.triangles).expect("validated mesh");
    let x0 = mesh.reference.clone();
    let mut x = x0.clone();
    lattice::perturb_heights(&mut x, d.perturbation, cfg.sheet.seed);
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
        BeamTerm::new(&x0, &topo.edges, p)
    });
    let elastic: Vec<Box<dyn ForceTerm>> = if beam.is_some() {
        Vec::new()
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
    sim.thermostat = d.thermostat;
    if let Some(b) = beam {
        sim.set_beam(b);
    }
    sim
}
