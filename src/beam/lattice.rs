//! Flat triangular lattices (spacing a) in the x–y plane, numbered row by
//! row so that bonded nodes are close in memory (small bandwidth), as in
//! crumple's `lattice.rs`.

use crate::beam::math::Vec3;

#[derive(Clone, Debug)]
pub struct Lattice {
    pub x: Vec<Vec3>,
    /// Unique edges (i < j).
    pub edges: Vec<[u32; 2]>,
    /// Counter-clockwise triangles.
    pub triangles: Vec<[u32; 3]>,
}

fn edges_of(tris: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut e: Vec<[u32; 2]> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]))
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// `nx` nodes per row, `ny` rows; rows `a√3/2` apart, odd rows shifted by a/2.
pub fn rectangle(nx: usize, ny: usize, a: f64) -> Lattice {
    let rh = a * 3f64.sqrt() / 2.0;
    let id = |i: usize, j: usize| (j * nx + i) as u32;
    let mut x = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            x.push([a * (i as f64 + 0.5 * (j % 2) as f64), rh * j as f64, 0.0]);
        }
    }
    let mut tris = Vec::new();
    for j in 0..ny.saturating_sub(1) {
        for i in 0..nx - 1 {
            if j % 2 == 0 {
                // Row j+1 is shifted right: node (i, j+1) sits above the gap i..i+1.
                tris.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                tris.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            } else {
                // Row j is shifted right: node (i+1, j+1) sits above the gap i..i+1.
                tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
    }
    let edges = edges_of(&tris);
    Lattice {
        x,
        edges,
        triangles: tris,
    }
}

/// Regular hexagon of `r` bonds from centre to corner, aligned with the
/// lattice (corners on the x axis); the three bond directions occur equally
/// often.
pub fn hexagon(r: i64, a: f64) -> Lattice {
    let inside = |u: i64, v: i64| u.abs() <= r && v.abs() <= r && (u + v).abs() <= r;
    let mut index = std::collections::HashMap::new();
    let mut x = Vec::new();
    for v in -r..=r {
        for u in -r..=r {
            if inside(u, v) {
                index.insert((u, v), x.len() as u32);
                x.push([a * (u as f64 + 0.5 * v as f64), a * 3f64.sqrt() / 2.0 * v as f64, 0.0]);
            }
        }
    }
    let mut tris = Vec::new();
    for v in -r..=r {
        for u in -r..=r {
            let g = |p: i64, q: i64| index.get(&(p, q)).copied();
            if let (Some(a0), Some(b0), Some(c0)) = (g(u, v), g(u + 1, v), g(u, v + 1)) {
                tris.push([a0, b0, c0]);
            }
            if let (Some(a0), Some(b0), Some(c0)) = (g(u + 1, v), g(u + 1, v + 1), g(u, v + 1)) {
                tris.push([a0, b0, c0]);
            }
        }
    }
    let edges = edges_of(&tris);
    Lattice {
        x,
        edges,
        triangles: tris,
    }
}

/// A straight chain of `n` beams (n + 1 nodes) along x.
pub fn chain(n: usize, a: f64) -> Lattice {
    Lattice {
        x: (0..=n).map(|i| [a * i as f64, 0.0, 0.0]).collect(),
        edges: (0..n as u32).map(|i| [i, i + 1]).collect(),
        triangles: Vec::new(),
    }
}
