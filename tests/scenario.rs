//! Scaled-down 3D confinement scenarios (issue 7): each checks its
//! qualitative outcome and the small-deflection numbers against theory.

mod common;
use common::{bin, tmp};
use crumple::scenario::ridge::{self, RidgeOptions};
use crumple::scenario::shells::{self, ShellOptions};

#[test]
fn can_between_plates_has_the_membrane_stiffness_and_fast_loading_overshoots_the_equilibrium_peak() {
    // Quasi-static: 40 plate steps, each relaxed by L-BFGS.
    let qs = ShellOptions {
        size: 10.0,
        strain: 0.1,
        samples: 40,
        loading: "quasistatic".into(),
        tolerance: 1e-4,
        ..ShellOptions::can()
    };
    let mut snaps = 0;
    let q = shells::run(&qs, |_, _, _| snaps += 1).unwrap();
    assert_eq!(snaps, 4);
    // A wall map and pattern at each snapshot.
    assert_eq!(q.wall_maps.len(), 4);
    assert!(
        q.wall_maps
            .iter()
            .all(|(_, png, w)| &png[1..4] == b"PNG" && w.bands.len() == 10)
    );
    assert_eq!(q.unconverged, 0);
    assert!(q.samples.iter().all(|s| s.residual < 1e-4 && s.evals > 0));
    // Membrane theory: F = 2πRhY ε_wall (3 %).
    let k = q.stiffness / q.membrane_stiffness;
    assert!((k - 1.0).abs() < 0.03, "quasi-static stiffness / membrane = {k}");
    // Equilibrium: both plates carry the same load at every step (no drag).
    for s in &q.samples {
        assert!((s.top - s.base).abs() < 1e-3 * q.peak_force, "{} vs {}", s.top, s.base);
    }
    // Classical critical load 2π/√(3(1−ν²)) Y h² = 3.848 Y h². This thick
    // can with lids peaks below it (measured 2.88 = 0.75 F_c, at a wall
    // strain 0.81 of the classical 1/(√(3(1−ν²)) R/h); 0.80 F_c at R/h =
    // 25 and 50, README): band 0.6–1.0 F_c and wall strain within 25 %.
    assert!((q.reference_peak - 3.848).abs() < 1e-3);
    let p = q.peak_force / q.reference_peak;
    assert!(
        p > 0.6 && p < 1.0,
        "quasi-static peak {:.3} Y h² = {p:.3} F_c",
        q.peak_force
    );
    let at_peak = q.samples.iter().find(|s| s.strain == q.peak_strain).unwrap();
    let ec = 1.0 / ((3.0f64 * 8.0 / 9.0).sqrt() * 10.0);
    assert!(
        (at_peak.wall_strain / ec - 1.0).abs() < 0.25,
        "{} vs {ec}",
        at_peak.wall_strain
    );
    assert!(q.samples.last().unwrap().force < 0.97 * q.peak_force);

    // Dynamic: the plate at 2·10⁻³ sound speeds.
    let dynamic = ShellOptions {
        size: 10.0,
        strain: 0.1,
        samples: 100,
        ..ShellOptions::can()
    };
    let r = shells::run(&dynamic, |_, _, _| {}).unwrap();
    let k = r.stiffness / r.membrane_stiffness;
    assert!((k - 1.0).abs() < 0.03, "dynamic stiffness / membrane = {k}");
    // Books: plate work = energy change + dissipation.
    assert!(r.balance_error < 1e-3, "{}", r.balance_error);
    // The plates differ by the viscous drag γ M v / 2 on the moving shell.
    let mid = &r.samples[r.samples.len() / 4];
    assert!(
        (mid.top - mid.base).abs() < 0.1 * r.peak_force,
        "{} vs {}",
        mid.base,
        mid.top
    );
    // The finite rate carries the can past its equilibrium peak (measured
    // 3.86 vs 2.88 Y h²; 3.25 at a 4× slower plate, README).
    assert!(
        r.peak_force > 1.15 * q.peak_force,
        "dynamic peak {} vs quasi-static {}",
        r.peak_force,
        q.peak_force
    );
}

/// Quasi-static equilibrium: the two ends (plates or held rings) carry the
/// same load at every step, to 10⁻³ of the peak.
fn assert_equal_end_loads(r: &shells::ShellResult, name: &str) {
    for s in &r.samples {
        assert!(
            (s.top - s.base).abs() < 1e-3 * r.peak_force,
            "{name}: {} vs {}",
            s.top,
            s.base
        );
    }
}

#[test]
fn a_can_with_held_ends_has_the_membrane_stiffness_and_clamped_ends_carry_more_than_lids() {
    // The same wall lattice (R/h = 10, H = 2R, a = h), three end conditions,
    // quasi-statically to ε = 0.1 in 40 steps.
    let run = |ends: &str| {
        let o = ShellOptions {
            size: 10.0,
            strain: 0.1,
            samples: 40,
            loading: "quasistatic".into(),
            tolerance: 1e-4,
            ends: ends.into(),
            ..ShellOptions::can()
        };
        shells::run(&o, |_, _, _| {}).unwrap()
    };
    let (clamped, hinged, lids, glued) = (run("clamped"), run("hinged"), run("lids"), run("glued"));
    // The open wall has fewer nodes than the lidded can (no caps).
    assert!(clamped.nodes < lids.nodes && clamped.nodes == hinged.nodes && glued.nodes == lids.nodes);
    for (name, r) in [("clamped", &clamped), ("hinged", &hinged), ("glued", &glued)] {
        assert_eq!(r.unconverged, 0, "{name}");
        // Membrane theory F = 2πRhY ε_wall (3 %), as for the lidded can.
        let k = r.stiffness / r.membrane_stiffness;
        assert!((k - 1.0).abs() < 0.03, "{name}: stiffness / membrane = {k}");
        // The two held ends carry the same load at every step.
        assert_equal_end_loads(r, name);
    }
    // Measured 4.06 Y h² (1.06 F_c) at ε = 0.0925, then a drop to 3.05;
    // this thick, short can (Z = 38) may exceed the classical load of long
    // cylinders: band 0.9–1.25 F_c, and the drop.
    let p = clamped.peak_force / clamped.reference_peak;
    assert!(
        p > 0.9 && p < 1.25,
        "clamped peak {:.3} Y h² = {p:.3} F_c",
        clamped.peak_force
    );
    assert!(clamped.samples.last().unwrap().force < 0.9 * clamped.peak_force);
    // The lidded can with its lids held (glued to the plates): 3.95 Y h²
    // (1.03 F_c), where the same can on frictionless plates peaks at 2.88.
    let g = glued.peak_force / glued.reference_peak;
    assert!(
        g > 0.9 && g < 1.25,
        "glued peak {:.3} Y h² = {g:.3} F_c",
        glued.peak_force
    );
    assert!(lids.peak_force < 0.85 * glued.peak_force);
    // Freeing the slope lowers the load (hinged: 3.53 Y h² at ε = 0.1, still
    // rising); the lidded can peaks lowest (2.88 at 0.0625).
    assert!(
        lids.peak_force < hinged.peak_force && hinged.peak_force < 0.95 * clamped.peak_force,
        "lids {:.3}, hinged {:.3}, clamped {:.3} Y h²",
        lids.peak_force,
        hinged.peak_force,
        clamped.peak_force
    );
}

#[test]
fn a_tall_can_collapses_into_a_two_tier_diamond_pattern() {
    // Thesis appendix A: after its peak the can "abruptly collapsed" into
    // "diamond shaped defects". R/h = 25, H = 2R, a = 2h, quasi-static.
    // Measured: peak 3.06 Y h² at ε = 0.0255, at the end n = 4 (3.2h) in
    // two tiers with phases 80° and −100°.
    let o = ShellOptions {
        size: 25.0,
        aspect: 2.0,
        a_over_h: 2.0,
        strain: 0.06,
        samples: 40,
        loading: "quasistatic".into(),
        tolerance: 1e-4,
        ..ShellOptions::can()
    };
    let r = shells::run(&o, |_, _, _| {}).unwrap();
    assert_eq!(r.unconverged, 0);
    let p = r.peak_force / r.reference_peak;
    assert!(p > 0.6 && p < 1.0, "peak {} Y h²", r.peak_force);
    // Abrupt: the next step carries at most 80 % of the peak.
    let i = r.samples.iter().position(|s| s.strain == r.peak_strain).unwrap();
    assert!(r.samples[i + 1].force < 0.8 * r.peak_force, "{:?}", &r.samples[i + 1]);
    let (_, _, w) = r.wall_maps.last().unwrap();
    assert!((3..=8).contains(&w.n), "n = {}", w.n);
    assert!(w.amplitude > 2.0 && w.amplitude > w.axisymmetric, "{w:?}");
    // Two tiers, turned by half a wave: mode-n phases π apart.
    let dphi = (w.bands[8][3] - w.bands[1][3]).rem_euclid(2.0 * std::f64::consts::PI);
    assert!((dphi - std::f64::consts::PI).abs() < 0.3, "{w:?}");
    assert!(w.bands[1][2] > 1.0 && w.bands[8][2] > 1.0, "{w:?}");
}

/// `--model beam`: the clamped can (R/h = 10, H = 2R, a = h) as a beam
/// sheet of the isotropic_plate section carries the classical load; with
/// the thesis' own section (eq. 3.3 literally) its membrane stiffness is
/// larger by the section's in-plane modulus and its peak by about the root
/// of the product of its in-plane and bending moduli, as the classical
/// load 4π√(Y_2D κ) says. A dynamic beam box keeps its energy books.
#[test]
fn beam_shells_carry_the_classical_load_and_the_thesis_section_scales_it_by_its_moduli() {
    use crumple::beam::Section;
    let run = |section: &str| {
        let o = ShellOptions {
            size: 10.0,
            strain: 0.1,
            samples: 20,
            loading: "quasistatic".into(),
            ends: "clamped".into(),
            model: "beam".into(),
            section: section.into(),
            ..ShellOptions::can()
        };
        let r = shells::run(&o, |_, _, _| {}).unwrap();
        assert_eq!(r.unconverged, 0, "{section}");
        assert_equal_end_loads(&r, section);
        r
    };
    let (iso, thesis) = (run("isotropic_plate"), run("thesis"));
    // Measured 0.938 of 2πRhY (the Seung wall 0.984): beams of a = h are
    // shear-soft (φ = 2(1+ν)(h/a)² = 2.7); at a = h/2 (R/h = 20) 1.010.
    let k = iso.stiffness / iso.membrane_stiffness;
    assert!((k - 1.0).abs() < 0.08, "isotropic_plate: stiffness / membrane = {k}");
    // Measured 3.780 Y h² = 0.982 F_c at ε = 0.09.
    let p = iso.peak_force / iso.reference_peak;
    assert!(p > 0.9 && p < 1.1, "isotropic_plate: peak {} = {p} F_c", iso.peak_force);
    let (h, young, nu) = (1.0, 1.0, 1.0 / 3.0);
    let moduli = |s: Section| {
        (
            s.lattice_inplane_moduli(h, young, nu).0,
            s.lattice_bending_modulus(h, young, nu),
        )
    };
    let (y_iso, k_iso) = moduli(Section::isotropic_plate(h, h));
    let (y_th, k_th) = moduli(Section::thesis(h, h));
    // Measured: stiffness ratio 1.359 (moduli 1.347), peak ratio 1.430
    // (√ of the moduli 1.37).
    let stiff = thesis.stiffness / iso.stiffness;
    assert!(
        (stiff / (y_th / y_iso) - 1.0).abs() < 0.03,
        "stiffness ratio {stiff} vs {}",
        y_th / y_iso
    );
    let peak = thesis.peak_force / iso.peak_force;
    let expected = (y_th * k_th / (y_iso * k_iso)).sqrt();
    assert!(expected > 1.3, "{expected}");
    assert!((peak / expected - 1.0).abs() < 0.08, "peak ratio {peak} vs {expected}");
    // Dynamic beam box (measured: books 7.4e-5, stiffness 1.019, peak 3.23).
    let o = ShellOptions {
        size: 12.0,
        strain: 0.1,
        model: "beam".into(),
        ..ShellOptions::cube()
    };
    let r = shells::run(&o, |_, _, _| {}).unwrap();
    assert!(r.balance_error < 1e-3, "books {}", r.balance_error);
    let k = r.stiffness / r.membrane_stiffness;
    assert!((k - 1.0).abs() < 0.1, "beam box stiffness / 4LhY = {k}");
    assert!(r.peak_force > 1.5 && r.peak_force < 5.0, "{}", r.peak_force);
}

/// A beam shell's state keeps its orientations (and, dynamically, angular
/// velocities): a run stopped part way (a panic at its second snapshot)
/// continues from its state file to the uninterrupted run's samples, bit
/// for bit, quasi-statically and dynamically.
#[test]
fn a_beam_shell_stopped_part_way_resumes_to_the_same_bits() {
    let d = tmp("scenario", "beam_resume");
    std::fs::create_dir_all(&d).unwrap();
    for (loading, samples) in [("quasistatic", 8), ("dynamic", 40)] {
        let state = d.join(format!("{loading}.bin"));
        let o = ShellOptions {
            size: 10.0,
            strain: 0.04,
            samples,
            loading: loading.into(),
            model: "beam".into(),
            state_file: Some(state.clone()),
            ..ShellOptions::can()
        };
        let plain = ShellOptions {
            state_file: None,
            ..o.clone()
        };
        let full = shells::run(&plain, |_, _, _| {}).unwrap();
        let mut seen = 0;
        let stopped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            shells::run(&o, |_, _, _| {
                seen += 1;
                if seen == 2 {
                    panic!("stopped at the second snapshot (on purpose)");
                }
            })
        }));
        assert!(stopped.is_err() && state.exists(), "{loading}");
        let bytes = std::fs::read(&state).unwrap();
        // The run continues from the state: with its work book (the f64
        // after the magic, the options and five counts) changed, the
        // resumed samples' work differs from the uninterrupted run's.
        let len = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
        let at = 16 + len + 40;
        let mut altered = bytes.clone();
        let work = f64::from_le_bytes(altered[at..at + 8].try_into().unwrap()) + 1.0;
        altered[at..at + 8].copy_from_slice(&work.to_le_bytes());
        std::fs::write(&state, &altered).unwrap();
        let other = shells::run(&o, |_, _, _| {}).unwrap();
        let last = |r: &shells::ShellResult| r.samples.last().unwrap().work;
        assert!(
            (last(&other) - last(&full) - 1.0).abs() < 1e-9 * last(&full).abs().max(1.0),
            "{loading}: the state was not read"
        );
        std::fs::write(&state, &bytes).unwrap();
        let resumed = shells::run(&o, |_, _, _| {}).unwrap();
        assert_eq!(
            format!("{:?}", resumed.samples),
            format!("{:?}", full.samples),
            "{loading}"
        );
        assert!(resumed.samples.len() >= samples, "{loading}");
        // A Seung run does not take a beam run's state (other options).
        let seung = ShellOptions {
            model: "seung".into(),
            ..o.clone()
        };
        assert!(
            shells::run(&seung, |_, _, _| {}).is_err(),
            "{loading}: a beam state read by a Seung run"
        );
    }
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn box_between_plates_peaks_later_than_the_can() {
    let o = ShellOptions {
        size: 12.0,
        strain: 0.3,
        samples: 100,
        ..ShellOptions::cube()
    };
    let r = shells::run(&o, |_, _, _| {}).unwrap();
    let k = r.stiffness / r.membrane_stiffness;
    assert!((k - 1.0).abs() < 0.1, "box stiffness / 4LhY = {k}");
    // Thesis appendix A: a box buckles out of plane well below its ultimate
    // strength (a can stays linear up to its peak): the secant stiffness at
    // the box's peak is well below its initial stiffness.
    let secant = r.peak_force / r.peak_strain;
    let first: Vec<_> = r
        .samples
        .iter()
        .filter(|s| s.force > 0.05 * r.peak_force && s.force < 0.35 * r.peak_force)
        .collect();
    let initial = (first.last().unwrap().force - first[0].force) / (first.last().unwrap().strain - first[0].strain);
    assert!(secant < 0.8 * initial, "secant {secant} vs initial {initial}");
    assert!(r.peak_force > 0.5 && r.peak_force < 4.0, "{}", r.peak_force);
    // Quasi-statically (no rate overshoot) the box's ultimate load falls
    // with L/h towards the thesis' 1.7 Y h² at L/h = 1000 (measured 2.92,
    // 2.32 at L/h = 12, 25; 2.01 at 50, README), at compressions of
    // several per cent (0.16, 0.075), far beyond the can's classical
    // strain 1/(√(3(1−ν²)) R/h) (0.024 at R/h = 25).
    let qs = |size: f64| {
        let o = ShellOptions {
            size,
            strain: 0.3,
            samples: 60,
            loading: "quasistatic".into(),
            tolerance: 1e-4,
            ..ShellOptions::cube()
        };
        let r = shells::run(&o, |_, _, _| {}).unwrap();
        assert_eq!(r.unconverged, 0);
        let k = r.stiffness / r.membrane_stiffness;
        assert!((k - 1.0).abs() < 0.1, "L/h = {size}: stiffness / 4LhY = {k}");
        r
    };
    let (small, large) = (qs(12.0), qs(25.0));
    assert!(
        large.peak_force < 0.9 * small.peak_force,
        "{} vs {}",
        large.peak_force,
        small.peak_force
    );
    for r in [&small, &large] {
        assert!(r.peak_force > 1.5 && r.peak_force < 3.5, "{}", r.peak_force);
        assert!(r.peak_strain > 0.05, "{}", r.peak_strain);
    }
}

#[test]
fn a_force_controlled_can_carries_its_load_then_collapses_past_the_classical_load() {
    // The top plate is a free rigid body (a force-driven tool) under a load
    // ramped to 6 Y h² over the protocol time.
    let o = ShellOptions {
        size: 10.0,
        strain: 0.12,
        samples: 120,
        load: Some(6.0),
        ..ShellOptions::can()
    };
    let r = shells::run(&o, |_, _, _| {}).unwrap();
    let fc = r.reference_peak;
    // Quasi-static below the critical load: the moving plate carries the
    // applied load (3 %), and the walls follow membrane theory (5 %).
    let early: Vec<_> = r
        .samples
        .iter()
        .filter(|s| s.applied > 0.2 * fc && s.applied < 0.7 * fc)
        .collect();
    assert!(early.len() > 20, "{}", early.len());
    for s in &early {
        assert!(
            (s.top / s.applied - 1.0).abs() < 0.03,
            "top {} vs applied {}",
            s.top,
            s.applied
        );
    }
    let k = r.stiffness / r.membrane_stiffness;
    assert!((k - 1.0).abs() < 0.05, "stiffness / membrane = {k}");
    // Past the classical load the can cannot carry it: the run leaves the
    // strain window before the ramp ends, with the plate speeding up.
    let last = r.samples.last().unwrap();
    assert!(last.strain > o.strain, "{}", last.strain);
    assert!(last.applied < 6.0 && last.applied > fc, "{}", last.applied);
    let n = r.samples.len();
    let rate = |i: usize| r.samples[i + 1].strain - r.samples[i].strain;
    assert!(rate(n - 2) > 3.0 * rate(n / 4), "{} vs {}", rate(n - 2), rate(n / 4));
    assert!(r.balance_error < 1e-3, "{}", r.balance_error);
}

fn tiny_ridge() -> RidgeOptions {
    RidgeOptions {
        ratios: vec![50.0],
        nodes: 16,
        ..RidgeOptions::default()
    }
}

#[test]
fn ridge_with_the_continuum_elements_stores_the_lattice_ridges_energy_within_a_few_per_cent() {
    // X/h = 50, 16 lattice constants: the continuum membrane and plate on
    // the same lattice (measured at 40 lattice constants: E/κ 3–4 % below
    // the lattice's at X/h = 25–100, the same exponent 0.19; README).
    let o = tiny_ridge();
    let (_, lat) = ridge::run_quasi_static(50.0, &o).unwrap();
    let (_, con) = ridge::run_quasi_static(
        50.0,
        &RidgeOptions {
            elasticity: "continuum".into(),
            ..o.clone()
        },
    )
    .unwrap();
    let ratio = con.energy / lat.energy;
    assert!((0.9..1.02).contains(&ratio), "continuum / lattice ridge energy {ratio}");
    assert!(con.bending > 3.0 * con.stretching, "{con:?}");
    assert!(
        con.sag > 0.0 && (con.sag / lat.sag - 1.0).abs() < 0.1,
        "sag {} vs {}",
        con.sag,
        lat.sag
    );
}

#[test]
fn ridge_quasi_static_and_dynamic_loading_give_the_same_energy() {
    let o = tiny_ridge();
    let (_, qs) = ridge::run_quasi_static(50.0, &o).unwrap();
    let (_, dy) = ridge::run_dynamic(50.0, &o).unwrap();
    let ratio = dy.energy / qs.energy;
    assert!((ratio - 1.0).abs() < 0.02, "dynamic / quasi-static = {ratio}");
    assert!(qs.force_evaluations > 0 && dy.force_evaluations > 0);
    // A ridge: bending dominates, the crease rounds towards the inside of
    // the V, the energy is of the order of κ (X/h)^{1/3} φ^{7/3}.
    assert!(qs.bending_over_stretching > 3.0, "{}", qs.bending_over_stretching);
    assert!(qs.sag > 0.0 && qs.sag < 0.1, "{}", qs.sag);
    assert!(qs.scaled_energy > 0.3 && qs.scaled_energy < 1.5, "{}", qs.scaled_energy);
    assert!(qs.residual < o.tolerance, "{}", qs.residual);
}

#[test]
fn beam_ridges_elastic_and_elasto_plastic() {
    // The thesis' fig. 4.1 model: beam elements, elastic and with yield
    // stress σ_y/Y = 0.01, loaded dynamically.
    let o = RidgeOptions {
        loading: "dynamic".into(),
        model: "beam".into(),
        ..tiny_ridge()
    };
    let (_, el) = ridge::run_dynamic(50.0, &o).unwrap();
    assert_eq!(el.plastic_work, 0.0);
    assert!(el.scaled_energy > 0.3 && el.scaled_energy < 1.5, "{}", el.scaled_energy);
    assert!(el.bending_over_stretching > 3.0, "{}", el.bending_over_stretching);
    assert!(el.sag > 0.0 && el.sag < 0.1, "{}", el.sag);
    let (_, seung) = ridge::run_dynamic(
        50.0,
        &RidgeOptions {
            loading: "dynamic".into(),
            ..tiny_ridge()
        },
    )
    .unwrap();
    // The same continuum (κ, Y h, ν = 1/3): the same shape, energies within 35 %.
    let ratio = el.energy / seung.energy;
    assert!(ratio > 0.65 && ratio < 1.35, "beam / Seung ridge energy {ratio}");
    assert!(
        (el.sag / seung.sag - 1.0).abs() < 0.1,
        "sag {} vs {}",
        el.sag,
        seung.sag
    );
    let pl_o = RidgeOptions {
        yield_stress: Some(0.01),
        ..o
    };
    let (_, pl) = ridge::run_dynamic(50.0, &pl_o).unwrap();
    // Yielding: plastic work is done, less is stored, and the yield caps
    // the stresses, so imposing the same bend costs less work.
    assert!(pl.plastic_work > 0.0);
    assert!(pl.energy < el.energy, "{} vs {}", pl.energy, el.energy);
    assert!(
        pl.energy + pl.plastic_work < el.energy,
        "{} + {} vs {}",
        pl.energy,
        pl.plastic_work,
        el.energy
    );
}

#[test]
fn beam_ridge_quasi_static_and_dynamic_loading_give_the_same_energy() {
    // The dynamical FIRE relaxes positions and rotations: the quasi-static
    // beam ridge matches the slowly loaded one, with the same bits on one
    // and two threads.
    let o = RidgeOptions {
        model: "beam".into(),
        ..tiny_ridge()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| ridge::run_quasi_static(50.0, &o).unwrap().1)
    };
    let (qs, qs2) = (run(1), run(2));
    assert_eq!(qs.energy.to_bits(), qs2.energy.to_bits());
    assert_eq!(qs.force_evaluations, qs2.force_evaluations);
    let (_, dy) = ridge::run_dynamic(50.0, &o).unwrap();
    let ratio = dy.energy / qs.energy;
    eprintln!(
        "beam ridge X/h = 50, 16 lattice constants: E/κ quasi-static {:.5}, dynamic {:.5} (ratio {ratio:.5}); \
         force evaluations {} vs {} (dynamic / quasi-static {:.2})",
        qs.energy_over_kappa,
        dy.energy_over_kappa,
        qs.force_evaluations,
        dy.force_evaluations,
        dy.force_evaluations as f64 / qs.force_evaluations as f64
    );
    assert!((ratio - 1.0).abs() < 0.02, "dynamic / quasi-static = {ratio}");
    assert!(qs.residual < o.tolerance, "{}", qs.residual);
    assert_eq!(qs.plastic_work, 0.0);
    assert!(
        qs.bending_over_stretching > 3.0 && qs.sag > 0.0 && qs.sag < 0.1,
        "{qs:?}"
    );
    assert!((qs.sag / dy.sag - 1.0).abs() < 0.02, "sag {} vs {}", qs.sag, dy.sag);
}

#[test]
fn ridge_energy_focuses_as_eps_to_the_minus_five_quarters_over_the_ridges_densities() {
    // Thesis fig. 4.2: φ_A(ε) ∝ ε^(−5/4) over the ridge, from the density
    // at the middle of the ridge line up to four lattice constants from a
    // held side. Measured at X/h = 50, 40 lattice constants: −1.29 (80:
    // −1.21); tolerance ±0.25 on the exponent. The whole sheet's 1–30 %
    // of area is mostly the flanks and far shallower (−0.55).
    let o = RidgeOptions {
        nodes: 40,
        ..tiny_ridge()
    };
    let (ridge, r) = ridge::run_quasi_static(50.0, &o).unwrap();
    assert!(
        (r.focusing_slope + 1.25).abs() < 0.25,
        "ridge slope {}",
        r.focusing_slope
    );
    assert!(r.focusing_slope_sheet > -0.8, "sheet slope {}", r.focusing_slope_sheet);
    let [e_mid, e_vertex, f_mid, f_vertex] = r.focusing_window;
    // The window spans more than a decade of densities; the ridge is a
    // small part of the sheet, its vertex regions a much smaller one.
    assert!(e_vertex > 10.0 * e_mid, "{e_mid} {e_vertex}");
    assert!(f_mid < 0.1 && f_vertex < 0.1 * f_mid, "{f_mid} {f_vertex}");
    // The curve is the area fraction above each density: descending
    // densities, rising fractions, ending at the whole free sheet.
    let c = ridge.focusing().curve;
    assert!(c.windows(2).all(|w| w[0].0 >= w[1].0 && w[0].1 < w[1].1));
    assert!((c.last().unwrap().1 - 1.0).abs() < 1e-12);
    // The snapshot carries the density the curve is built from.
    let doc = ridge.snapshot();
    for name in ["energy_density", "held", "reference_position"] {
        assert!(doc.contains(&format!("Name=\"{name}\"")), "{name}");
    }
}

#[test]
fn ridge_energy_grows_with_length_and_is_the_same_on_one_and_two_threads() {
    let o = tiny_ridge();
    let run = |threads: usize, ratio: f64| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| ridge::run_quasi_static(ratio, &o).unwrap().1)
    };
    let (a, b) = (run(1, 50.0), run(2, 50.0));
    assert_eq!(a.energy.to_bits(), b.energy.to_bits());
    assert_eq!(a.force_evaluations, b.force_evaluations);
    let short = run(2, 20.0);
    // E/κ grows with X/h, more slowly than linearly.
    assert!(
        a.energy_over_kappa > short.energy_over_kappa,
        "{} {}",
        a.energy_over_kappa,
        short.energy_over_kappa
    );
    assert!(a.energy_over_kappa < short.energy_over_kappa * 2.5);
}

#[test]
fn scenario_cli_writes_its_files_and_refuses_bad_input_with_status_2() {
    let out = tmp("scenario", "ridge");
    let o = bin()
        .args(["scenario", "ridge", "--ratios", "30", "--nodes", "12", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("single ridge") && text.contains("ridge.csv"), "{text}");
    for f in ["ridge.csv", "ridge.json", "focusing_xh30.csv", "ridge_xh30.vtu"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("ridge.json")).unwrap()).unwrap();
    assert!(json["results"][0]["energy"].as_f64().unwrap() > 0.0);
    // The d-cone writes one snapshot per push depth and a ParaView series.
    let out_d = tmp("scenario", "dcone");
    let o = bin()
        .args([
            "scenario",
            "dcone",
            "--rp-over-h",
            "100",
            "--nodes",
            "10",
            "--eps",
            "0.2,0.25",
        ])
        .args(["--tolerance", "1e-2", "-o"])
        .arg(&out_d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "dcone.csv",
        "dcone.json",
        "dcone.pvd",
        "dcone_0000.vtu",
        "dcone_0001.vtu",
    ] {
        assert!(out_d.join(f).is_file(), "{f}");
    }
    let pvd = std::fs::read_to_string(out_d.join("dcone.pvd")).unwrap();
    assert!(
        pvd.contains("dcone_0001.vtu") && pvd.contains("timestep=\"2.5e-1\""),
        "{pvd}"
    );
    // One CSV row per push depth, as many fields as the header, with the
    // self-contact columns.
    let csv = std::fs::read_to_string(out_d.join("dcone.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(header.ends_with(&["self_contacts", "contact_energy_J"]), "{header:?}");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2, "{csv}");
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()), "{csv}");
    for (args, needle) in [
        (vec!["scenario", "ridge", "--nodes", "3"], "--nodes"),
        (vec!["scenario", "ridge", "--loading", "fast"], "--loading"),
        (vec!["scenario", "ridge", "--ratios", "2"], "--ratios"),
        (
            vec!["scenario", "ridge", "--model", "beam", "--increments", "0"],
            "--increments 0",
        ),
        (vec!["scenario", "ridge", "--model", "shell"], "--model shell"),
        (vec!["scenario", "ridge", "--yield-stress", "0.01"], "--yield-stress"),
        (
            vec![
                "scenario",
                "ridge",
                "--model",
                "beam",
                "--loading",
                "dynamic",
                "--yield-stress",
                "2",
            ],
            "--yield-stress 2",
        ),
        (vec!["scenario", "can", "--a-over-h", "0.5"], "--a-over-h"),
        (vec!["scenario", "can", "--speed", "0.5"], "--speed"),
        (vec!["scenario", "box", "--strain", "1.2"], "--strain"),
        (vec!["scenario", "can", "--load", "-1"], "--load"),
        (vec!["scenario", "can", "--loading", "slow"], "--loading"),
        (
            vec!["scenario", "can", "--loading", "quasistatic", "--load", "3"],
            "--load",
        ),
        (
            vec!["scenario", "can", "--loading", "quasistatic", "--tolerance", "0"],
            "tolerance",
        ),
        (
            vec!["scenario", "box", "--loading", "quasistatic", "--minimizer", "newton"],
            "allowed are lbfgs, lbfgs-laplacian, fire",
        ),
        (
            vec!["scenario", "dcone", "--minimizer", "cg"],
            "allowed are lbfgs, lbfgs-laplacian, fire",
        ),
        (
            vec!["scenario", "ridge", "--minimizer", "sd"],
            "allowed are lbfgs, lbfgs-laplacian, fire",
        ),
        (
            vec!["scenario", "can", "--ends", "bonded"],
            "allowed are lids, clamped, hinged, glued",
        ),
        (vec!["scenario", "box", "--ends", "clamped"], "cans only"),
        (vec!["scenario", "box", "--model", "shell"], "allowed are seung, beam"),
        (
            vec!["scenario", "can", "--model", "beam", "--section", "round"],
            "allowed are isotropic_plate, thesis, plate_calibrated",
        ),
        (vec!["scenario", "can", "--section", "thesis"], "for --model beam"),
        (vec!["scenario", "can", "--ends", "hinged", "--load", "3"], "--load"),
        (vec!["scenario", "dcone", "--eps", "0.1,0.05"], "--eps"),
        (vec!["scenario", "dcone", "--rim", "1.2"], "--rim"),
        (vec!["scenario", "dcone", "--hub", "-1"], "--hub"),
        // A point push needs a node at the push point.
        (
            vec!["scenario", "dcone", "--hub", "0", "--offset", "0.05", "--nodes", "16"],
            "no sheet node",
        ),
        (vec!["scenario", "dcone", "--nodes", "300"], "--nodes"),
        (
            vec!["scenario", "ridge", "--elasticity", "fem"],
            "allowed are lattice, continuum",
        ),
        (
            vec!["scenario", "ridge", "--model", "beam", "--elasticity", "continuum"],
            "seung only",
        ),
        (
            vec!["scenario", "dcone", "--disc", "voronoi"],
            "allowed are lattice, spiral",
        ),
        (
            vec!["scenario", "dcone", "--elasticity", "fem"],
            "allowed are lattice, continuum",
        ),
        (
            vec!["scenario", "dcone", "--disc", "spiral"],
            "needs --elasticity continuum",
        ),
    ] {
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // A non-empty output folder is refused and left as it was.
    let before = std::fs::read(out.join("ridge.csv")).unwrap();
    let o = bin()
        .args(["scenario", "ridge", "--ratios", "40", "--nodes", "12", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not empty"));
    assert_eq!(std::fs::read(out.join("ridge.csv")).unwrap(), before);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn ridge_command_fits_the_energy_exponent_of_e_over_kappa() {
    let o = RidgeOptions {
        ratios: vec![20.0, 40.0],
        nodes: 12,
        ..RidgeOptions::default()
    };
    let text = ridge::command(&o, None, false, false).unwrap();
    let line = text.lines().find(|l| l.starts_with("energy exponent")).unwrap();
    let slope: f64 = line
        .split('=')
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // Ridge theory 1/3; coarse small sheets give less, but never the
    // −2.7 that fitting E in joules (κ ∝ h³) would give.
    assert!(slope > 0.1 && slope < 0.5, "{line}");
}

#[test]
fn dcone_seeded_with_one_fold_relaxes_to_one_fold_of_the_same_width_from_two_seeds() {
    use crumple::scenario::dcone::{self, DconeOptions};
    // Rp/h = 100, 16 lattice constants along the radius (931 nodes), rim
    // R = Rp/2, pushed to d = 10h and 15h (ε = 0.2, 0.3) by L-BFGS.
    let o = DconeOptions {
        rp_over_h: 100.0,
        nodes: 16,
        eps: vec![0.2, 0.3],
        tolerance: 1e-3,
        ..DconeOptions::default()
    };
    let mut widths = Vec::new();
    for seed in [100.0, 180.0] {
        let (states, _, nodes) = dcone::run(&DconeOptions {
            seed_width: seed,
            ..o.clone()
        })
        .unwrap();
        assert_eq!(nodes, 931);
        for s in &states {
            assert!(s.converged && s.iterations < 50_000, "{s:?}");
            assert_eq!(s.folds, 1, "seed {seed}°: {s:?}");
            // The seeded fold stays where it was put (180°).
            assert!((s.fold_azimuth.to_degrees() - 180.0).abs() < 5.0, "{s:?}");
            // The fold is well described by the theory's profile, and the
            // cone is nearly inextensible (arc length of the generators 2π).
            assert!(s.fit_residual < 0.03 && (s.arc_length / (2.0 * std::f64::consts::PI) - 1.0).abs() < 0.01);
        }
        widths.push(states.iter().map(|s| s.free_width.to_degrees()).collect::<Vec<_>>());
    }
    // Robustness: both seeds (100° and 180°) relax to the same fold.
    for (a, b) in widths[0].iter().zip(&widths[1]) {
        assert!((a - b).abs() < 1.5, "fold widths from the two seeds: {widths:?}");
    }
    // Width against the theory's 139°: this size gives 115.5° at ε = 0.2
    // and 127° at ε = 0.3; the converged larger runs (README) give
    // 106–123° for d ≥ 10h: 2s_c is 12–24 % below 139°, so 20 % is the
    // tightest honest tolerance here.
    let th = dcone::theory_free_width().to_degrees();
    for w in &widths[0] {
        assert!((w / th - 1.0).abs() < 0.20, "2s_c = {w}° vs {th}°");
    }
    assert!(widths[0][1] > widths[0][0], "the fold widens with ε: {widths:?}");
}

#[test]
fn dcone_on_the_spiral_disc_costs_the_same_whichever_way_the_fold_points() {
    use crumple::scenario::dcone::{self, DconeOptions};
    // Rp/h = 100, node spacing Rp/16, ε = 0.3 (d = 15h), one fold seeded
    // at 180° or at 165° (15° off the lattice's symmetry directions). On
    // the spiral disc with the continuum elasticity the two cost the same
    // (measured: forces 0.16 % apart, energies 0.11 %); on the triangular
    // lattice (same elasticity) they differ by 5.7 % and 1.6 %, and a
    // fold pushed on pins to the lattice's 150° (README).
    let o = DconeOptions {
        rp_over_h: 100.0,
        nodes: 16,
        eps: vec![0.3],
        tolerance: 1e-3,
        disc: "spiral".into(),
        elasticity: "continuum".into(),
        ..DconeOptions::default()
    };
    let mut got = Vec::new();
    for az in [180.0, 165.0] {
        let (states, _, nodes) = dcone::run(&DconeOptions {
            seed_azimuth: az,
            ..o.clone()
        })
        .unwrap();
        assert!((900..1000).contains(&nodes), "{nodes} nodes");
        let s = &states[0];
        assert!(s.converged && s.folds == 1, "{s:?}");
        assert!(
            s.fit_residual < 0.03 && (s.arc_length / (2.0 * std::f64::consts::PI) - 1.0).abs() < 0.01,
            "{s:?}"
        );
        // The fold stays within 10° of where it was seeded (measured:
        // 174° and 171°).
        assert!(
            (s.fold_azimuth.to_degrees() - az).abs() < 10.0,
            "seeded at {az}°: {s:?}"
        );
        let th = dcone::theory_free_width().to_degrees();
        assert!(
            (s.free_width.to_degrees() / th - 1.0).abs() < 0.20,
            "2s_c {}°",
            s.free_width.to_degrees()
        );
        got.push((s.force, s.stretching + s.bending, s.free_width));
    }
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(got[0].0, got[1].0) < 0.015, "forces {got:?}");
    assert!(rel(got[0].1, got[1].1) < 0.005, "energies {got:?}");
    assert!(rel(got[0].2, got[1].2) < 0.05, "widths {got:?}");
}

#[test]
fn dcone_unseeded_with_an_off_centre_push_buckles_into_one_fold() {
    use crumple::scenario::dcone::{self, DconeOptions};
    // No fold seed: the axisymmetric cone of the first depth with random
    // heights (1 % of a), pushed 5 % of R off centre (an imperfection that
    // breaks the symmetry), Rp/h = 100, 16 lattice constants. At ε = 0.1
    // (d = 5h) the sheet is still axisymmetric; by ε = 0.2 it has buckled
    // into a single fold (README: 119.3° and 130.0° at ε = 0.2, 0.3, the
    // seeded runs' 115.8° and 127.0° within 4°).
    let (states, _, _) = dcone::run(&DconeOptions {
        rp_over_h: 100.0,
        nodes: 16,
        eps: vec![0.1, 0.2, 0.3],
        tolerance: 1e-3,
        seed_width: 0.0,
        offset: 0.05,
        ..DconeOptions::default()
    })
    .unwrap();
    assert!(states.iter().all(|s| s.converged), "{states:?}");
    assert_eq!(states[0].folds, 0, "still axisymmetric at d = 5h: {:?}", states[0]);
    let th = dcone::theory_free_width().to_degrees();
    for s in &states[1..] {
        assert_eq!(s.folds, 1, "{s:?}");
        assert!(s.fit_residual < 0.03, "{s:?}");
        let w = s.free_width.to_degrees();
        assert!((w / th - 1.0).abs() < 0.20, "2s_c = {w}° vs {th}°");
    }
    assert!(
        states[2].free_width > states[1].free_width,
        "the fold widens with ε: {states:?}"
    );
}

#[test]
fn dcone_fold_stands_up_tips_over_and_comes_to_rest_on_the_sheet_near_the_theory_s_collapse() {
    use crumple::scenario::dcone::{self, DconeOptions};
    // Rp/h = 100, 16 lattice constants, pushed to ε = 1.2 with self-contact.
    // Large-deflection theory (seed 001 §4g): the fold's central generator
    // rises from β₀ = 90° (flat) to vertical at ε = 0.478 and then tips
    // over towards the axis (β₀ < 0; −25.5° at ε = 0.7); the branch ends at
    // ε = 0.965 (θ_c = π/2), where "the conical shape will collapse on
    // itself with new regions of contact". Measured: 41.3°, 24.5°, 9.1°,
    // −1.8°, −7.9° at ε = 0.3 … 0.7 against 28.4°, 11.5°, −3.0°, −15.3°,
    // −25.5°: the same motion, vertical at ε ≈ 0.58. Beyond: the fold
    // touches the sheet from ε = 0.9 (3 pairs; 0 at 0.8), stops tipping at
    // ε = 1.05 (β = −38.8°) and the force turns up (76.4, 89.7, 121.1 κ/R
    // at ε = 1.0, 1.05, 1.1); without self-contact the sheet passes
    // through itself and the force collapses (78.5 κ/R at 1.05, 57.0 at
    // 1.1, 38.5 at 1.2; 78.3 → 35.7 from 1.05 to 1.1 before the chunked
    // L-BFGS sums).
    let eps = vec![0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.05, 1.1, 1.2];
    let o = DconeOptions {
        rp_over_h: 100.0,
        nodes: 16,
        eps: eps.clone(),
        tolerance: 1e-3,
        ..DconeOptions::default()
    };
    let (states, _, _) = dcone::run(&o).unwrap();
    let branch = crumple::theory::conical_elastica::cone_branch(0.01, 1.2, 119);
    let tilt: Vec<f64> = states.iter().map(|s| s.fold_tilt.to_degrees()).collect();
    let (rising, beyond) = states.split_at(6);
    assert!(tilt[..6].windows(2).all(|w| w[1] < w[0]), "{tilt:?}");
    assert!(
        tilt[3] > 0.0 && tilt[5] < 0.0,
        "vertical between ε = 0.5 and 0.7: {tilt:?}"
    );
    for (s, t) in rising.iter().zip(&tilt) {
        assert!(s.converged, "{s:?}");
        let th = dcone::theory_at_with_tilt(&branch, s.eps).2.to_degrees();
        // Within 20° of the theory (measured 11–19°, the sheet lags).
        assert!(*t > th && *t - th < 20.0, "ε = {}: β = {t}° vs {th}°", s.eps);
        // The fold is the one seeded at 180° (within one ray of 5°).
        assert!((s.fold_tilt_azimuth.to_degrees() - 180.0).abs() < 5.1, "{s:?}");
    }
    // The end of the one-fold branch, against the theory's ε = 0.965:
    // nothing touches up to ε = 0.8, the fold touches the sheet by 1.0.
    let collapse = crumple::theory::conical_elastica::cone_curve().eps_collapse;
    assert!((collapse - 0.965).abs() < 0.01, "{collapse}");
    fn at(ss: &[dcone::DconeState], e: f64) -> &dcone::DconeState {
        ss.iter().find(|s| (s.eps - e).abs() < 1e-9).unwrap()
    }
    for s in beyond {
        assert!(s.converged, "{s:?}");
        assert_eq!(
            s.self_contacts == 0,
            s.eps <= 0.8,
            "ε = {}: {} contact pairs",
            s.eps,
            s.self_contacts
        );
        assert_eq!(s.contact_energy > 0.0, s.self_contacts > 0, "{s:?}");
    }
    // The tip-over stops within 15 % of the theory's end (β at its most
    // negative at ε = 1.0–1.1, below −30°, and rising after it) …
    let (i_min, b_min) = tilt
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let e_min = states[i_min].eps;
    assert!(
        (e_min - collapse).abs() < 0.15 * collapse && b_min < -30.0 && tilt[tilt.len() - 1] > b_min + 3.0,
        "tip-over ends at ε = {e_min} (β = {b_min}°): {tilt:?}"
    );
    // … and the force, falling since ε = 0.4, turns up as the fold rests
    // on the sheet.
    let (f10, f11) = (at(&states, 1.0).force, at(&states, 1.1).force);
    assert!(f11 > 1.3 * f10, "F(1.1) = {f11} vs F(1.0) = {f10}");
    // Without self-contact the same path passes through itself past the
    // branch's end and the force collapses instead.
    let (phantom, _, _) = dcone::run(&DconeOptions { contacts: false, ..o }).unwrap();
    for e in [1.1, 1.2] {
        let (p, c) = (at(&phantom, e), at(&states, e));
        assert!(
            p.converged && p.force < 0.5 * c.force,
            "ε = {e}: {} (phantom) vs {}",
            p.force,
            c.force
        );
    }
    // Where past the branch's end the phantom path collapses depends on
    // the round-off of the minimiser (1.05 → 1.1 before the chunked L-BFGS
    // sums, 1.1 → 1.2 with them): it must have collapsed by 1.2.
    assert!(
        at(&phantom, 1.1).force.min(at(&phantom, 1.2).force) < 0.6 * at(&phantom, 1.05).force,
        "{:?}",
        phantom.iter().map(|s| s.force_scaled).collect::<Vec<_>>()
    );
}

#[test]
fn dcone_point_push_changes_the_force_but_not_the_fold_width() {
    use crumple::scenario::dcone::{self, DconeOptions};
    // `--hub 0` pushes with the one node at the centre instead of the
    // 7-node hub. Rp/h = 100, 16 lattice constants, ε = 0.2: the core is
    // smaller, so the force falls (README: 57.8 vs 74.7 κ/R), but the fold
    // keeps its width (115.2° vs 115.0°).
    let o = DconeOptions {
        rp_over_h: 100.0,
        nodes: 16,
        eps: vec![0.2],
        tolerance: 1e-3,
        ..DconeOptions::default()
    };
    let point = dcone::run(&DconeOptions { hub: 0.0, ..o.clone() }).unwrap().0;
    let hub = dcone::run(&o).unwrap().0;
    let (p, h) = (&point[0], &hub[0]);
    assert!(
        p.converged && h.converged && p.folds == 1 && h.folds == 1,
        "{p:?} {h:?}"
    );
    let (wp, wh) = (p.free_width.to_degrees(), h.free_width.to_degrees());
    assert!((wp - wh).abs() < 2.0, "2s_c {wp}° (point) vs {wh}° (hub)");
    assert!(
        p.force < 0.9 * h.force,
        "force {} (point) vs {} (hub)",
        p.force,
        h.force
    );
}

#[test]
fn an_imported_can_between_plates_has_the_membrane_stiffness_with_continuum_elasticity_too() {
    // The generated can (R/h = 10, a = 1.2 h), written as OBJ and read back as
    // `scenario plates --mesh`: with the lattice's constants and with the
    // continuum membrane and plate bending, the pre-buckling stiffness is
    // the membrane's 2πRhY within 3 %, and the two agree within 2 %.
    let d = tmp("scenario", "plates-continuum");
    std::fs::create_dir_all(&d).unwrap();
    let h = 0.01;
    let can = crumple::mesh::shells::closed_can(10.0 * h, 20.0 * h, 1.2 * h).unwrap();
    let path = d.join("can.obj");
    std::fs::write(&path, crumple::mesh::import::write_obj(&can.mesh)).unwrap();
    let mut k = Vec::new();
    for elasticity in ["lattice", "continuum"] {
        let o = ShellOptions {
            kind: "mesh".into(),
            mesh: Some(path.clone()),
            thickness: Some(h),
            strain: 0.006,
            samples: 3,
            loading: "quasistatic".into(),
            tolerance: 1e-4,
            elasticity: elasticity.into(),
            ..ShellOptions::can()
        };
        let r = shells::run(&o, |_, _, _| {}).unwrap();
        assert_eq!(r.unconverged, 0, "{elasticity}");
        // A mesh has no R of its own: 2πRhY with the scenario's Y = 1 GPa.
        k.push(r.stiffness / (2.0 * std::f64::consts::PI * 10.0 * h * h * 1e9));
    }
    // Measured: 0.981 (lattice), 0.995 (continuum).
    assert!(k.iter().all(|v| (v - 1.0).abs() < 0.03), "stiffness / membrane: {k:?}");
    assert!((k[0] - k[1]).abs() < 0.02, "{k:?}");
    let bad = ShellOptions {
        kind: "mesh".into(),
        mesh: Some(path),
        thickness: Some(h),
        elasticity: "fem".into(),
        ..ShellOptions::can()
    };
    let e = shells::run(&bad, |_, _, _| {}).unwrap_err().to_string();
    assert!(e.contains("--elasticity fem") && e.contains("continuum"), "{e}");
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn an_imported_uv_sphere_between_plates_is_resolved_with_the_time_step_of_its_poles() {
    // A UV sphere (24 × 12, 266 nodes): its poles have 24 neighbours and its
    // shortest edges are a third of the mean. The time step from the mean
    // edge and six neighbours let the pole move 0.1 h in one step (the run
    // stopped at step 452); with the degree and shortest edge of the mesh
    // it runs through with its books closed.
    let d = tmp("scenario", "plates-uv");
    std::fs::create_dir_all(&d).unwrap();
    let mesh = crumple::mesh::shells::uv_sphere(0.1, 12, 24, 0.0);
    let path = d.join("uv.obj");
    std::fs::write(&path, crumple::mesh::import::write_obj(&mesh)).unwrap();
    for elasticity in ["lattice", "continuum"] {
        let o = ShellOptions {
            kind: "mesh".into(),
            mesh: Some(path.clone()),
            thickness: Some(0.002),
            strain: 0.05,
            samples: 50,
            contacts: false,
            elasticity: elasticity.into(),
            ..ShellOptions::can()
        };
        let res = shells::run(&o, |_, _, _| {});
        let r = res.unwrap_or_else(|e| panic!("{elasticity}: {e}"));
        assert!(
            r.balance_error.abs() < 1e-2 && r.peak_force > 0.0,
            "{elasticity}: {}",
            r.balance_error
        );
    }
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_quasi_static_box_from_the_command_line_logs_each_relaxed_step_and_its_long_relaxations() {
    // stderr is a pipe here: a line per step (the progress bar only on a
    // terminal), ending at the strain asked for. With
    // CRUMPLE_HEARTBEAT_SECONDS=0, a progress line per force evaluation
    // besides (60 s apart by default), and the outputs the same bits.
    let d = tmp("scenario", "box-log");
    let run = |heartbeat: bool, out: &str| {
        let mut c = bin();
        if heartbeat {
            c.env("CRUMPLE_HEARTBEAT_SECONDS", "0");
        }
        let args = [
            "scenario",
            "box",
            "--size",
            "12",
            "--loading",
            "quasistatic",
            "--samples",
            "3",
        ];
        let o = c
            .args(args)
            .args(["--strain", "0.01", "-o"])
            .arg(d.join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = run(false, "quiet");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("box quasi-static step")).collect();
    assert_eq!(lines.len(), 3, "{err}");
    assert!(lines[2].contains("step 3/3: ε = 0.01000"), "{err}");
    assert!(!err.contains("relaxing ("), "{err}");
    let err = run(true, "beat");
    let beats: Vec<&str> = err.lines().filter(|l| l.starts_with("  relaxing (lbfgs): ")).collect();
    // Three relaxations, each counting its evaluations from 1.
    assert_eq!(
        beats.iter().filter(|l| l.contains(": 1 force evaluations")).count(),
        3,
        "{err}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("beat").join("box.json")).unwrap()).unwrap();
    assert_eq!(beats.len() as u64, json["result"]["steps"].as_u64().unwrap(), "{err}");
    let last = beats.last().unwrap();
    assert!(
        last.contains("× the tolerance, energy ") && last.ends_with(" J"),
        "{last}"
    );
    let n = visible_files(&d.join("quiet")).len();
    assert_same_files(&d.join("quiet"), &d.join("beat"), n);
    let _ = std::fs::remove_dir_all(d);
}

/// The names of the files in `dir` but hidden ones (an atomic write's
/// temporary).
fn visible_files(dir: &std::path::Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.'))
        .collect()
}

/// `full` and `cut` hold the same `count` files, byte for byte.
fn assert_same_files(full: &std::path::Path, cut: &std::path::Path, count: usize) {
    assert_eq!(std::fs::read_dir(cut).unwrap().count(), count);
    let mut names: Vec<_> = std::fs::read_dir(full)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names.len(), count, "{names:?}");
    for n in names {
        assert!(
            std::fs::read(full.join(&n)).unwrap() == std::fs::read(cut.join(&n)).unwrap(),
            "{n:?} differs after the resume"
        );
    }
}

#[test]
fn a_killed_quasi_static_can_resumes_from_its_state_file_to_the_same_bits() {
    // R/h = 25, H = R, a = 2h (2108 nodes), 12 quasi-static steps to
    // ε = 0.04 (peak and collapse). Killed (SIGKILL) once step 8 has
    // been logged (so step 7's state is kept), the folder holds only the
    // state file (and perhaps its atomic write's temporary); `--resume`
    // continues to every output file of the uninterrupted run, bit for
    // bit (positions, samples, snapshots, the work books), and removes
    // the state.
    let d = tmp("scenario", "resume");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let args = [
        "--threads",
        "1",
        "scenario",
        "can",
        "--size",
        "25",
        "--aspect",
        "1",
        "--a-over-h",
        "2",
        "--strain",
        "0.04",
        "--loading",
        "quasistatic",
        "--samples",
        "12",
        "--tolerance",
        "1e-4",
    ];
    let (full, cut) = (d.join("full"), d.join("cut"));
    let r = bin().args(args).arg("-o").arg(&full).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        !full.join(shells::STATE_FILE).exists(),
        "the state is removed at the end"
    );
    let log = d.join("cut.log");
    let mut child = bin()
        .args(args)
        .arg("-o")
        .arg(&cut)
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&log).unwrap_or_default().contains("step 8/12") {
        assert!(t0.elapsed().as_secs() < 120, "no step 8 logged");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(visible_files(&cut), [shells::STATE_FILE], "killed after step 8");
    // Refused (exit 2, the state kept): the folder without --resume; other
    // options; --resume where there is nothing to resume, or for a
    // dynamic run (whose state is another file).
    let state = std::fs::read(cut.join(shells::STATE_FILE)).unwrap();
    let refused: [(Vec<&str>, &std::path::Path, &str); 4] = [
        (args.to_vec(), &cut, "--resume continues it"),
        (
            [&args[..args.len() - 1], &["1e-3", "--resume"]].concat(),
            &cut,
            "other options",
        ),
        ([&args[..], &["--resume"]].concat(), &full, "holds no state"),
        (
            // A dynamic run keeps its own state file: none here.
            ["--threads", "1", "scenario", "can", "--size", "25", "--resume"].to_vec(),
            &cut,
            "holds no state",
        ),
    ];
    for (a, out, needle) in refused {
        let r = bin().args(&a).arg("-o").arg(out).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(needle), "{a:?}: {err}");
        assert_eq!(std::fs::read(cut.join(shells::STATE_FILE)).unwrap(), state);
    }
    let r = bin().args(args).arg("-o").arg(&cut).arg("--resume").output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{err}");
    assert!(err.contains("step 12/12") && !err.contains("step 7/12"), "{err}");
    assert!(!cut.join(shells::STATE_FILE).exists());
    // Nothing else is left behind: the same files as the uninterrupted run.
    assert_same_files(&full, &cut, 11);
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_killed_dynamic_can_resumes_from_its_state_file_to_the_same_bits() {
    // R/h = 10, compressed dynamically to ε = 0.06 in 60 samples (a state
    // every third). Killed (SIGKILL) half-way through the uninterrupted
    // run's wall time, once a state is kept; `--resume` continues to every
    // output file of the uninterrupted run, bit for bit (velocities,
    // contacts, the plates' drives and work books, samples, snapshots and
    // wall maps), and removes the state.
    let d = tmp("scenario", "resume_dynamic");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let args = [
        "--threads",
        "1",
        "scenario",
        "can",
        "--size",
        "10",
        "--strain",
        "0.06",
        "--samples",
        "60",
    ];
    let (full, cut) = (d.join("full"), d.join("cut"));
    let t0 = std::time::Instant::now();
    let r = bin().args(args).arg("-o").arg(&full).output().unwrap();
    let wall = t0.elapsed();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        !full.join(shells::DYNAMIC_STATE_FILE).exists(),
        "the state is removed at the end"
    );
    let mut child = bin().args(args).arg("-o").arg(&cut).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while !(cut.join(shells::DYNAMIC_STATE_FILE).exists() && t0.elapsed() > wall / 2) {
        assert!(t0.elapsed().as_secs() < 300, "no state kept");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        visible_files(&cut),
        [shells::DYNAMIC_STATE_FILE],
        "killed before the end"
    );
    // Other options are refused (exit 2), the state kept.
    let state = std::fs::read(cut.join(shells::DYNAMIC_STATE_FILE)).unwrap();
    let r = bin()
        .args([&args[..args.len() - 1], &["61", "--resume"]].concat())
        .arg("-o")
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains("other options"));
    assert_eq!(std::fs::read(cut.join(shells::DYNAMIC_STATE_FILE)).unwrap(), state);
    let r = bin().args(args).arg("-o").arg(&cut).arg("--resume").output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(!cut.join(shells::DYNAMIC_STATE_FILE).exists());
    assert_same_files(&full, &cut, 11);
    let _ = std::fs::remove_dir_all(d);
}

/// The CSV rows of `path` without the header, each without its `skip`th
/// field (wall-clock seconds, which differ between runs).
fn csv_rows_without(path: &std::path::Path, skip: Option<usize>) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| Some(*i) != skip)
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn a_d_cone_or_ridge_that_stops_part_way_writes_what_converged_and_exits_with_status_3() {
    let json =
        |p: std::path::PathBuf| -> serde_json::Value { serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap() };
    // The d-cone: the uninterrupted run first, for the evaluation counts.
    let dcone = [
        "scenario",
        "dcone",
        "--rp-over-h",
        "100",
        "--nodes",
        "10",
        "--eps",
        "0.2,0.25,0.6",
    ];
    let full = tmp("stopped", "dcone_full");
    let o = bin()
        .args(dcone)
        .args(["--tolerance", "1e-2", "-o"])
        .arg(&full)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let evals: Vec<u64> = json(full.join("dcone.json"))["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["iterations"].as_u64().unwrap())
        .collect();
    let limit = evals[0].max(evals[1]);
    assert!(
        evals[2] > limit,
        "the test needs ε = 0.6 to take the most evaluations: {evals:?}"
    );
    // With that limit the third push depth cannot converge.
    let part = tmp("stopped", "dcone_part");
    let o = bin()
        .args(dcone)
        .args(["--tolerance", "1e-2", "--max-evals", &limit.to_string(), "-o"])
        .arg(&part)
        .output()
        .unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(3), "{out}\n{err}");
    assert!(out.contains("STOPPED after 2 of 3 push depths"), "{out}");
    assert!(
        err.contains("ε = 0.6") && err.contains("did not converge") && err.contains("--max-evals raises the limit"),
        "{err}"
    );
    // The two converged rows are the uninterrupted run's (seconds aside),
    // with their snapshots; the summary says where it stopped.
    let seconds = Some(21);
    assert_eq!(
        csv_rows_without(&part.join("dcone.csv"), seconds),
        csv_rows_without(&full.join("dcone.csv"), seconds)[..2]
    );
    assert!(part.join("dcone_0001.vtu").is_file() && !part.join("dcone_0002.vtu").exists());
    assert!(
        std::fs::read_to_string(part.join("dcone.pvd"))
            .unwrap()
            .contains("dcone_0001.vtu")
    );
    let stopped = json(part.join("dcone.json"))["stopped"].as_str().unwrap().to_string();
    assert!(stopped.contains("ε = 0.6"), "{stopped}");
    assert!(json(full.join("dcone.json"))["stopped"].is_null());
    // The stopped run keeps its converged push depths; the complete one
    // leaves no state behind.
    assert!(err.contains("--resume"), "{err}");
    assert!(part.join("dcone_state.bin").is_file() && !full.join("dcone_state.bin").exists());
    // Its folder is refused without --resume, and --resume with another
    // option than --max-evals is refused, both with exit 2.
    let again = |extra: &[&str]| {
        bin()
            .args(dcone)
            .args(["--tolerance", "1e-2"])
            .args(extra)
            .arg("-o")
            .arg(&part)
            .output()
            .unwrap()
    };
    let o = again(&[]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume continues it"));
    let o = bin()
        .args(dcone)
        .args(["--tolerance", "1e-3", "--resume", "-o"])
        .arg(&part)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("other options"));
    // --resume with the default limit: the third push depth converges and
    // every file but the timings is the uninterrupted run's.
    let o = again(&["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        csv_rows_without(&part.join("dcone.csv"), seconds),
        csv_rows_without(&full.join("dcone.csv"), seconds)
    );
    for name in ["dcone_0000.vtu", "dcone_0001.vtu", "dcone_0002.vtu", "dcone.pvd"] {
        assert_eq!(
            std::fs::read(part.join(name)).unwrap(),
            std::fs::read(full.join(name)).unwrap(),
            "{name}"
        );
    }
    assert!(json(part.join("dcone.json"))["stopped"].is_null());
    assert!(!part.join("dcone_state.bin").exists());
    // The ridge: X/h = 10, then X/h = 40 with at most as many evaluations
    // per increment as the whole X/h = 10 ridge took.
    let first = tmp("stopped", "ridge_first");
    let o = bin()
        .args(["scenario", "ridge", "--ratios", "10", "--nodes", "12", "-o"])
        .arg(&first)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let limit = json(first.join("ridge.json"))["results"][0]["force_evaluations"]
        .as_u64()
        .unwrap();
    let part = tmp("stopped", "ridge_part");
    let o = bin()
        .args([
            "scenario",
            "ridge",
            "--ratios",
            "10,40",
            "--nodes",
            "12",
            "--max-evals",
            &limit.to_string(),
            "-o",
        ])
        .arg(&part)
        .output()
        .unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert_eq!(o.status.code(), Some(3), "{out}\n{err}");
    assert!(out.contains("STOPPED after 1 of 2 ridges"), "{out}");
    assert!(
        err.contains("X/h = 40") && err.contains("did not converge") && err.contains("--max-evals raises the limit"),
        "{err}"
    );
    assert_eq!(
        csv_rows_without(&part.join("ridge.csv"), None),
        csv_rows_without(&first.join("ridge.csv"), None)
    );
    assert!(part.join("ridge_xh10.vtu").is_file() && !part.join("ridge_xh40.vtu").exists());
    assert!(
        json(part.join("ridge.json"))["stopped"]
            .as_str()
            .unwrap()
            .contains("X/h = 40")
    );
    // The converged ridge is kept; --resume (with the default limit)
    // takes it from the state, runs X/h = 40 and leaves no state behind.
    assert!(err.contains("--resume"), "{err}");
    assert!(part.join("ridge_state.toml").is_file() && !first.join("ridge_state.toml").exists());
    let o = bin()
        .args([
            "scenario", "ridge", "--ratios", "10,40", "--nodes", "12", "--resume", "-o",
        ])
        .arg(&part)
        .output()
        .unwrap();
    let (out, err) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("resumed: X/h = 10 taken from ridge_state.toml"), "{out}");
    let rows = csv_rows_without(&part.join("ridge.csv"), None);
    assert_eq!(rows.len(), 2, "{rows:?}");
    assert_eq!(rows[..1], csv_rows_without(&first.join("ridge.csv"), None)[..]);
    assert_eq!(
        std::fs::read(part.join("ridge_xh10.vtu")).unwrap(),
        std::fs::read(first.join("ridge_xh10.vtu")).unwrap()
    );
    assert!(part.join("ridge_xh40.vtu").is_file() && !part.join("ridge_state.toml").exists());
    assert!(json(part.join("ridge.json"))["stopped"].is_null());
    // A first ridge that fails is an error with nothing to report.
    let none = tmp("stopped", "ridge_none");
    let o = bin()
        .args([
            "scenario",
            "ridge",
            "--ratios",
            "40",
            "--nodes",
            "12",
            "--max-evals",
            &limit.to_string(),
            "-o",
        ])
        .arg(&none)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(!none.join("ridge.csv").exists() && String::from_utf8_lossy(&o.stdout).is_empty());
}

#[test]
fn the_laplacian_preconditioned_lbfgs_finds_the_can_s_linear_equilibrium_in_fewer_evaluations() {
    // R/h = 25 (a = 2h), two plate steps in the linear regime, where the
    // equilibrium is unique. Reference: plain L-BFGS at 10⁻⁶ K/a.
    let at = |minimizer: &str, tolerance: f64| {
        let o = ShellOptions {
            size: 25.0,
            a_over_h: 2.0,
            strain: 0.004,
            samples: 2,
            loading: "quasistatic".into(),
            tolerance,
            minimizer: minimizer.into(),
            ..ShellOptions::can()
        };
        let r = shells::run(&o, |_, _, _| {}).unwrap();
        assert_eq!(r.unconverged, 0, "{minimizer} at {tolerance}");
        let evals: usize = r.samples.iter().map(|s| s.evals).sum();
        (r.samples.iter().map(|s| s.force).collect::<Vec<_>>(), evals)
    };
    let (exact, _) = at("lbfgs", 1e-6);
    for tolerance in [1e-4, 1e-6] {
        let (plain, plain_evals) = at("lbfgs", tolerance);
        let (pre, pre_evals) = at("lbfgs-laplacian", tolerance);
        for ((p, q), e) in plain.iter().zip(&pre).zip(&exact) {
            // The same equilibrium (measured: within 2.2·10⁻⁵ of the
            // reference at 10⁻⁴ K/a, both minimisers).
            assert!(
                (q - e).abs() < 1e-4 * e,
                "tolerance {tolerance}: {q} vs {e} (plain {p})"
            );
        }
        // Measured 237 vs 540 (10⁻⁴) and 457 vs 1328 (10⁻⁶).
        assert!(
            2 * pre_evals < plain_evals,
            "tolerance {tolerance}: {pre_evals} vs {plain_evals} force evaluations"
        );
        eprintln!(
            "tolerance {tolerance}: force evaluations {pre_evals} preconditioned, {plain_evals} plain; F {pre:?} vs {plain:?}, exact {exact:?}"
        );
    }
}

#[test]
fn the_ridge_relaxed_by_fire_and_by_both_lbfgs_stores_the_same_energy() {
    let fire = ridge::run_quasi_static(50.0, &tiny_ridge()).unwrap().1;
    for m in ["lbfgs", "lbfgs-laplacian"] {
        let o = RidgeOptions {
            minimizer: m.into(),
            ..tiny_ridge()
        };
        let r = ridge::run_quasi_static(50.0, &o).unwrap().1;
        // One equilibrium: the energies agree far inside the force
        // tolerance's reach (E/κ measured equal to 5 digits at X/h = 50–200).
        assert!(
            (r.energy / fire.energy - 1.0).abs() < 1e-4,
            "{m}: E = {} vs FIRE {}",
            r.energy,
            fire.energy
        );
        assert!((r.bending_over_stretching / fire.bending_over_stretching - 1.0).abs() < 1e-3);
        eprintln!(
            "{m}: {} force evaluations, FIRE {}",
            r.force_evaluations, fire.force_evaluations
        );
    }
}
