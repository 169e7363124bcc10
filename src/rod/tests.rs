//! Gradient and Hessian checks.

#![allow(clippy::needless_range_loop)]
use super::linalg::Hessian;
use super::model::*;
use super::terms::{self, V2};

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
}

/// Central-difference check of the gradient of `f` at `x`.
fn check_grad(f: &dyn Fn(&[f64]) -> f64, g: &[f64], x: &[f64], h: f64, tol: f64, what: &str) {
    let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    for i in 0..x.len() {
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[i] += h;
        xm[i] -= h;
        let fd = (f(&xp) - f(&xm)) / (2.0 * h);
        assert!(
            (fd - g[i]).abs() <= tol * gmax,
            "{what}: dof {i}: fd {fd} vs analytic {} (scale {gmax})",
            g[i]
        );
    }
}

fn flat(x: &[V2]) -> Vec<f64> {
    x.iter().flat_map(|p| [p[0], p[1]]).collect()
}
fn unflat(v: &[f64]) -> Vec<V2> {
    v.chunks(2).map(|c| [c[0], c[1]]).collect()
}

#[test]
fn kernel_gradients_and_hessians() {
    let mut r = Lcg(7);
    for _ in 0..50 {
        // well-separated random points (so that Hessian entries are O(1))
        let p: Vec<V2> = loop {
            let p: Vec<V2> = (0..3).map(|_| [r.sym(), r.sym()]).collect();
            let dmin = (0..3)
                .flat_map(|i| (0..i).map(move |j| (i, j)))
                .map(|(i, j)| terms::norm(terms::sub(p[i], p[j])))
                .fold(f64::MAX, f64::min);
            if dmin > 0.3 {
                break p;
            }
        };
        // spring
        let f = |v: &[f64]| terms::spring([v[0], v[1]], [v[2], v[3]], 0.7, 3.0).0;
        let (_, g, hh) = terms::spring(p[0], p[1], 0.7, 3.0);
        let gv = [g[0][0], g[0][1], g[1][0], g[1][1]];
        let x0 = [p[0][0], p[0][1], p[1][0], p[1][1]];
        check_grad(&f, &gv, &x0, 1e-6, 1e-6, "spring");
        check_hess(
            &|v| terms::spring([v[0], v[1]], [v[2], v[3]], 0.7, 3.0).1.concat(),
            &hh,
            &x0,
            "spring",
        );
        // hinge
        let th0 = 0.3 * r.sym();
        let f = |v: &[f64]| terms::hinge([v[0], v[1]], [v[2], v[3]], [v[4], v[5]], 1.3, th0).0;
        let (_, g, hh) = terms::hinge(p[0], p[1], p[2], 1.3, th0);
        let x0 = flat(&p);
        check_grad(&f, &g.concat(), &x0, 1e-6, 1e-6, "hinge");
        check_hess(
            &|v| {
                terms::hinge([v[0], v[1]], [v[2], v[3]], [v[4], v[5]], 1.3, th0)
                    .1
                    .concat()
            },
            &hh,
            &x0,
            "hinge",
        );
        // clamp hinge
        let dir = 3.0 * r.sym();
        let f = |v: &[f64]| terms::clamp_hinge([v[0], v[1]], [v[2], v[3]], dir, 2.1).0;
        let (_, g, hh) = terms::clamp_hinge(p[0], p[1], dir, 2.1);
        let x0 = [p[0][0], p[0][1], p[1][0], p[1][1]];
        check_grad(&f, &g.concat(), &x0, 1e-6, 1e-6, "clamp");
        check_hess(
            &|v| terms::clamp_hinge([v[0], v[1]], [v[2], v[3]], dir, 2.1).1.concat(),
            &hh,
            &x0,
            "clamp",
        );
        // point–segment distance and contact (distance 0.8 so some are active)
        let f = |v: &[f64]| terms::point_segment_distance([v[0], v[1]], [v[2], v[3]], [v[4], v[5]]).0;
        let (_, g, hh, _) = terms::point_segment_distance(p[0], p[1], p[2]);
        let x0 = flat(&p);
        check_grad(&f, &g.concat(), &x0, 1e-6, 1e-6, "point-seg");
        check_hess(
            &|v| {
                terms::point_segment_distance([v[0], v[1]], [v[2], v[3]], [v[4], v[5]])
                    .1
                    .concat()
            },
            &hh,
            &x0,
            "point-seg",
        );
        let f = |v: &[f64]| terms::node_segment_contact([v[0], v[1]], [v[2], v[3]], [v[4], v[5]], 0.8, 5.0).0;
        let (_, g, hh, _) = terms::node_segment_contact(p[0], p[1], p[2], 0.8, 5.0);
        check_grad(&f, &g.concat(), &x0, 1e-6, 1e-6, "node-seg contact");
        check_hess(
            &|v| {
                terms::node_segment_contact([v[0], v[1]], [v[2], v[3]], [v[4], v[5]], 0.8, 5.0)
                    .1
                    .concat()
            },
            &hh,
            &x0,
            "node-seg contact",
        );
        // walls
        for w in [
            Wall::Line {
                point: [0.1, 0.2],
                normal: [0.6, 0.8],
            },
            Wall::CircleInside {
                center: [0.1, -0.1],
                radius: 0.5,
            },
            Wall::CircleOutside {
                center: [0.1, -0.1],
                radius: 1.0,
            },
        ] {
            let f = |v: &[f64]| terms::wall_contact(&w, [v[0], v[1]], 0.05, 7.0).0;
            let (_, g, hh, _) = terms::wall_contact(&w, p[0], 0.05, 7.0);
            check_grad(&f, &g, &p[0], 1e-6, 1e-6, "wall");
            check_hess(
                &|v| terms::wall_contact(&w, [v[0], v[1]], 0.05, 7.0).1.to_vec(),
                &hh,
                &p[0],
                "wall",
            );
        }
    }
}

/// Central-difference check of a Hessian against its gradient.
fn check_hess(gf: &dyn Fn(&[f64]) -> Vec<f64>, h: &[f64], x: &[f64], what: &str) {
    let m = x.len();
    let hmax = h.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-12);
    let eps = 1e-6;
    for j in 0..m {
        let mut xp = x.to_vec();
        let mut xm = x.to_vec();
        xp[j] += eps;
        xm[j] -= eps;
        let (gp, gm) = (gf(&xp), gf(&xm));
        for i in 0..m {
            let fd = (gp[i] - gm[i]) / (2.0 * eps);
            // kinks (penalty switch-on, foot clamping) can sit inside the stencil
            assert!(
                (fd - h[i * m + j]).abs() <= 1e-6 * hmax,
                "{what}: H[{i},{j}] fd {fd} vs {} (scale {hmax})",
                h[i * m + j]
            );
        }
    }
}

fn random_rod(r: &mut Lcg, closed: bool) -> (Rod, Vec<V2>) {
    let n_seg = 24;
    let mut rod = if closed {
        Rod::ring(1.0, n_seg, 0.3, 50.0)
    } else {
        Rod::open(
            1.0,
            n_seg,
            0.3,
            50.0,
            End::Clamped {
                pos: [0.0, 0.0],
                angle: 0.2,
            },
            End::Pinned([0.9, 0.05]),
        )
    };
    rod.walls = vec![
        Wall::Line {
            point: [0.0, -0.02],
            normal: [0.0, 1.0],
        },
        Wall::CircleInside {
            center: [0.45, 0.0],
            radius: 0.4,
        },
    ];
    rod.k_wall = 1e4;
    rod.wall_offset = 0.01;
    rod.self_contact = Some(SelfContact {
        distance: 0.08,
        k: 1e4,
        exclude: 2,
    });
    rod.theta0 = (0..rod.n_nodes()).map(|_| 0.1 * r.sym()).collect();
    rod.anchors = vec![
        Anchor {
            node: 5,
            wall: 0,
            s0: 0.2,
        },
        Anchor {
            node: 9,
            wall: 1,
            s0: 0.3,
        },
    ];
    rod.k_fric = 30.0;
    let n = rod.n_nodes();
    // a crumpled zig-zag so that walls and self-contact are active
    let x: Vec<V2> = (0..n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let (c, s) = (6.0 * t).sin_cos();
            [0.45 + 0.35 * t * c + 0.02 * r.sym(), 0.35 * t * s + 0.02 * r.sym()]
        })
        .collect();
    (rod, x)
}

#[test]
fn assembled_gradient_matches_energy() {
    let mut r = Lcg(11);
    for closed in [false, true] {
        for _ in 0..3 {
            let (rod, mut x) = random_rod(&mut r, closed);
            rod.apply_ends(&mut x);
            let mut g = vec![0.0; 2 * x.len()];
            let en = rod.eval(&x, Some(&mut g), None);
            assert!(en.wall > 0.0 && en.self_contact > 0.0 && en.friction > 0.0, "{en:?}");
            let f = |v: &[f64]| rod.eval(&unflat(v), None, None).total();
            check_grad(&f, &g, &flat(&x), 1e-7, 1e-6, "assembled");
            // each term separately, so that a small term cannot hide
            for (k, name) in ["stretch", "bend", "wall", "self", "friction"].iter().enumerate() {
                let part = |e: Energy| [e.stretch, e.bend, e.wall, e.self_contact, e.friction][k];
                let mut rr = rod.clone();
                let keep = |rr: &mut Rod| {
                    if k != 2 {
                        rr.k_wall = 0.0;
                    }
                    if k != 3 {
                        rr.self_contact = None;
                    }
                    if k != 4 {
                        rr.anchors.clear();
                    }
                    if k != 0 {
                        rr.ea = 0.0;
                    }
                    if k != 1 {
                        rr.bw = 0.0;
                    }
                };
                keep(&mut rr);
                let mut g = vec![0.0; 2 * x.len()];
                let e = rr.eval(&x, Some(&mut g), None);
                assert!(part(e) > 0.0, "{name} inactive");
                let f = |v: &[f64]| rr.eval(&unflat(v), None, None).total();
                check_grad(&f, &g, &flat(&x), 1e-7, 1e-6, name);
            }
        }
    }
}

#[test]
fn assembled_hessian_matches_gradient() {
    let mut r = Lcg(5);
    for closed in [false, true] {
        let (rod, mut x) = random_rod(&mut r, closed);
        rod.apply_ends(&mut x);
        let n = x.len();
        let mut h = Hessian::new(0, 0);
        let mut g0 = vec![0.0; 2 * n];
        rod.eval(&x, Some(&mut g0), Some(&mut h));
        let eps = 1e-7;
        let mut e = vec![0.0; 2 * n];
        let mut col = vec![0.0; 2 * n];
        for node in 0..n {
            if rod.is_fixed(node) {
                continue;
            }
            for c in 0..2 {
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[node][c] += eps;
                xm[node][c] -= eps;
                let mut gp = vec![0.0; 2 * n];
                let mut gm = vec![0.0; 2 * n];
                rod.eval(&xp, Some(&mut gp), None);
                rod.eval(&xm, Some(&mut gm), None);
                // H e_j in band order
                e.iter_mut().for_each(|v| *v = 0.0);
                e[2 * rod.pos(node) + c] = 1.0;
                h.matvec(&e, &mut col, 0.0);
                for m in 0..n {
                    if rod.is_fixed(m) {
                        continue;
                    }
                    for cc in 0..2 {
                        let fd = (gp[2 * m + cc] - gm[2 * m + cc]) / (2.0 * eps);
                        let an = col[2 * rod.pos(m) + cc];
                        assert!(
                            (fd - an).abs() <= 1e-5 * (1.0 + fd.abs()) * 100.0,
                            "closed={closed} H[{m}.{cc},{node}.{c}] fd {fd} vs {an}"
                        );
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Scenario tests (scaled down so the whole suite stays well under 60 s).

#[test]
fn euler_buckling_load_within_one_percent() {
    use super::euler::*;
    let r = run(&EulerParams {
        n_seg: 60,
        ..Default::default()
    });
    assert!((r.t_crit / r.t_theory - 1.0).abs() < 0.01, "{r:?}");
    // discrete clamp is second order: the error at n = 60 is ~1e-3, not ~1/n
    assert!((r.t_crit / r.t_theory - 1.0).abs() < 2e-3, "{r:?}");
    // post-buckled branch reached through the saddle escape
    assert!(r.escapes >= 1);
    assert!((r.mid_deflection / r.mid_deflection_theory - 1.0).abs() < 0.02, "{r:?}");
    assert!((r.t_post / r.t_theory - 1.0).abs() < 0.01, "{r:?}");
    // reaction force = dE/dΔ
    assert!((r.t_post / r.dedelta_post - 1.0).abs() < 1e-3, "{r:?}");
}

#[test]
fn elastic_loop_constant_within_one_percent() {
    use super::elastic_loop::*;
    let r = run(&LoopParams {
        n_seg: 120,
        ..Default::default()
    });
    assert!(r.converged && r.stable);
    assert!((r.a / r.a_theory - 1.0).abs() < 0.01, "a = {} vs {}", r.a, r.a_theory);
    assert!((r.alpha_deg - 27.54).abs() < 0.5, "{}", r.alpha_deg);
    assert!((r.b_over_l - 0.163).abs() < 0.003, "{}", r.b_over_l);
}

#[test]
fn puckered_cylinder_small_eps_within_two_percent() {
    use super::cylinder::*;
    use crate::theory::puckered_cylinder as pc;
    let p = CylinderParams {
        n_seg: 600,
        eps_path: vec![0.1, 0.07, 0.05],
        ..Default::default()
    };
    let r = run(&p);
    for q in &r.points {
        assert!(q.converged && q.stable, "{:?}", (q.eps, q.converged, q.stable));
        let t = pc::solve_eps(q.eps_eff).unwrap();
        assert!(
            (q.theta_c / t.theta_c - 1.0).abs() < 0.02,
            "eps {}: {} vs {}",
            q.eps,
            q.theta_c,
            t.theta_c
        );
        assert!((q.kc / t.kc - 1.0).abs() < 0.02, "eps {}: {} vs {}", q.eps, q.kc, t.kc);
        assert!(q.asymmetry < 1e-4, "{}", q.asymmetry);
        assert!((q.chi_ratio - 1.0).abs() < 0.02, "{}", q.chi_ratio);
        // the nominal ε and the excess-length ε agree closely (stiff stretching)
        assert!((q.eps_eff / q.eps - 1.0).abs() < 2e-3);
    }
}

#[test]
fn bilateral_first_transition_and_eq6() {
    use super::bilateral::*;
    let mut p = BilateralParams::seed002(0.0235, 120);
    p.delta_max = 0.06 * p.l0;
    let r = run(&p);
    // point contact with the top wall when the free-buckling amplitude reaches h
    let he = p.h_eff();
    let d_touch = r.points.iter().find(|q| q.n_contact_motifs == 1).unwrap().delta;
    let d_th = PI * PI * he * he / (4.0 * p.l0);
    assert!((d_touch / d_th - 1.0).abs() < 0.05, "{d_touch} vs {d_th}");
    // the first motif transition n = 1 → 2 is a snap-through inside eq. 7
    let tr = r.transitions();
    assert!(
        !tr.is_empty(),
        "no transition: {:?}",
        r.snaps.iter().map(|s| s.delta_before).collect::<Vec<_>>()
    );
    let t = &tr[0];
    assert_eq!(t.n, 1);
    assert!(t.x_paper >= t.lo && t.x_paper <= t.hi, "{t:?}");
    assert!(t.t_after < 0.9 * t.t_before, "{t:?}");
    // between snap-throughs T follows eq. 6: within 15 % (the linear theory's
    // slope error at Δ/h ≲ 0.5) and within 2 % of the exact elastica (0.3 %
    // at n_seg = 200; this coarse run is at 120)
    let f = r.branch_fits();
    let f1 = f.iter().find(|b| b.n == 1).expect("n = 1 branch");
    assert!(f1.ratio_min > 0.85 && f1.ratio_max < 1.0, "{f1:?}");
    assert!(
        (f1.exact_min - 1.0).abs() < 0.02 && (f1.exact_max - 1.0).abs() < 0.02,
        "{f1:?}"
    );
    // the reaction equals dE/dΔ on smooth steps
    assert!(r.work_check() < 0.05, "{}", r.work_check());
}

use std::f64::consts::PI;
