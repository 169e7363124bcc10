//! Rigid tools and clamps: the pieces the 3D confinement experiments are
//! built from (plates for boxes and cans, a rim and a pusher for the d-cone,
//! clamped and bent edges for the single ridge).
//!
//! A [`Tool`] is a rigid body of a given shape (plane, sphere, cylinder or
//! frame, ring) that moves with a prescribed velocity until a stop time.
//! Each node feels a frictionless penalty E = k δ²/2 where δ = reach − s is
//! how far the node's midplane is inside the reach of the tool's surface
//! (s the signed distance of the node from the surface, reach = h/2 plus a
//! ring's tube radius), so a plate touches the sheet at its outer face.
//! A [`Clamp`] holds a group of nodes on targets that follow a prescribed
//! rigid motion (translation + rotation about an axis), each by a stiff
//! spring E = k |x − x_target|²/2.
//!
//! Both are time-dependent force terms: the power fed into the sheet is
//! ∂E/∂t = Σ F_i · ẋ_target or (Σ F_i)·v for a tool, with F_i the force on
//! node i. It is booked with the trapezoidal rule between evaluations, as
//! the shell does (see [`crate::confinement`]), so work balances energy.

use crate::confinement::{Confinement, ConfinementObs};
use crate::forces::{EnergyKind, ForceTerm};
use crate::par;
use glam::{DQuat, DVec3};

/// The surface of a rigid tool, in the tool's frame (origin at its position).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// The plane through the origin; nodes stay on the side `normal` points to.
    Plane { normal: DVec3 },
    /// A solid ball; nodes stay outside.
    Sphere { radius: f64 },
    /// A solid infinite cylinder (nodes outside) or, with `inside`, a
    /// cylindrical frame or tube that nodes stay inside.
    Cylinder { axis: DVec3, radius: f64, inside: bool },
    /// A circle of radius `radius` in the plane normal to `axis` (a rim),
    /// thickened to a torus of tube radius `tube`.
    Ring { axis: DVec3, radius: f64, tube: f64 },
}

impl Shape {
    /// Signed distance of the point `q` (tool frame) from the surface and
    /// its gradient (unit vector), positive on the side the sheet belongs.
    #[inline]
    pub fn distance(&self, q: DVec3) -> (f64, DVec3) {
        match *self {
            Shape::Plane { normal } => (q.dot(normal), normal),
            Shape::Sphere { radius } => {
                let r = q.length();
                (r - radius, if r > 0.0 { q / r } else { DVec3::Z })
            }
            Shape::Cylinder { axis, radius, inside } => {
                let p = q - axis * q.dot(axis);
                let rho = p.length();
                let u = if rho > 0.0 {
                    p / rho
                } else {
                    axis.any_orthonormal_vector()
                };
                if inside { (radius - rho, -u) } else { (rho - radius, u) }
            }
            Shape::Ring { axis, radius, .. } => {
                let z = q.dot(axis);
                let p = q - axis * z;
                let rho = p.length();
                let u = if rho > 0.0 {
                    p / rho
                } else {
                    axis.any_orthonormal_vector()
                };
                let d = u * (rho - radius) + axis * z;
                let l = d.length();
                (l, if l > 0.0 { d / l } else { axis })
            }
        }
    }

    /// Extra reach beyond the sheet's half thickness (a ring's tube).
    pub fn tube(&self) -> f64 {
        match *self {
            Shape::Ring { tube, .. } => tube,
            _ => 0.0,
        }
    }

    /// Check the shape's parameters; the error names what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let unit = |v: DVec3, what: &str| {
            if v.is_finite() && (v.length() - 1.0).abs() < 1e-9 {
                Ok(())
            } else {
                Err(format!("{what} must be a unit vector, got {v}"))
            }
        };
        let pos = |v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{what} must be positive and finite, got {v}"))
            }
        };
        match *self {
            Shape::Plane { normal } => unit(normal, "plane normal"),
            Shape::Sphere { radius } => pos(radius, "sphere radius"),
            Shape::Cylinder { axis, radius, .. } => unit(axis, "cylinder axis").and(pos(radius, "cylinder radius")),
            Shape::Ring { axis, radius, tube } => unit(axis, "ring axis")
                .and(pos(radius, "ring radius"))
                .and(pos(tube, "ring tube radius")),
        }
    }
}

/// A rigid tool moving at `velocity` from `origin` until `stop_time`
/// (prescribed motion), or, when `drive` is set, a rigid body of a given
/// mass pushed by a prescribed force and by the sheet (prescribed force).
#[derive(Clone, Debug)]
pub struct Tool {
    pub name: String,
    pub shape: Shape,
    /// Position at time 0 (m).
    pub origin: DVec3,
    /// Prescribed velocity (m/s).
    pub velocity: DVec3,
    /// The tool stops at this time (s); f64::INFINITY: never.
    pub stop_time: f64,
    /// Penalty stiffness k per node (N/m).
    pub stiffness: f64,
    /// Prescribed force instead of prescribed motion.
    pub drive: Option<ForceDrive>,
}

/// A force-driven tool: mass M, applied force F and its current position
/// and velocity, advanced by M dv/dt = s(t) F + (force of the sheet on it)
/// (symplectic Euler in [`Confinement::advance`]), with s(t) = min(t/ramp, 1)
/// (ramp = 0: the full force from the start).
#[derive(Clone, Copy, Debug)]
pub struct ForceDrive {
    pub mass: f64,
    pub force: DVec3,
    pub position: DVec3,
    pub velocity: DVec3,
    /// Time over which the applied force grows linearly to `force` (s).
    pub ramp: f64,
}

impl ForceDrive {
    /// The applied force at time t.
    pub fn applied(&self, t: f64) -> DVec3 {
        if self.ramp > 0.0 {
            self.force * (t / self.ramp).min(1.0)
        } else {
            self.force
        }
    }
}

impl Tool {
    pub fn position(&self, t: f64) -> DVec3 {
        match &self.drive {
            Some(d) => d.position,
            None => self.origin + self.velocity * t.min(self.stop_time),
        }
    }
    fn velocity_at(&self, t: f64) -> DVec3 {
        match &self.drive {
            Some(d) => d.velocity,
            None if t < self.stop_time => self.velocity,
            None => DVec3::ZERO,
        }
    }
}

/// A group of nodes held on targets that follow a rigid motion: the target
/// of node i is c + v s + R(axis, ω s)(a_i − c) with s = min(t, stop_time).
#[derive(Clone, Debug)]
pub struct Clamp {
    pub name: String,
    pub nodes: Vec<u32>,
    /// Target positions at time 0 (m).
    pub anchors: Vec<DVec3>,
    /// Centre of the rotation (m).
    pub center: DVec3,
    /// Unit rotation axis.
    pub axis: DVec3,
    /// Rotation rate ω (rad/s).
    pub omega: f64,
    /// Translation velocity (m/s).
    pub velocity: DVec3,
    pub stop_time: f64,
    /// Spring stiffness k per node (N/m).
    pub stiffness: f64,
}

impl Clamp {
    fn rotation(&self, t: f64) -> DQuat {
        DQuat::from_axis_angle(self.axis, self.omega * t.min(self.stop_time))
    }
    /// Target of the clamp's k-th node at time t.
    pub fn target(&self, k: usize, t: f64) -> DVec3 {
        let s = t.min(self.stop_time);
        self.center + self.velocity * s + self.rotation(t) * (self.anchors[k] - self.center)
    }
    fn target_velocity(&self, k: usize, t: f64) -> DVec3 {
        if t >= self.stop_time {
            return DVec3::ZERO;
        }
        let r = self.rotation(t) * (self.anchors[k] - self.center);
        self.velocity + self.axis.cross(r) * self.omega
    }
}

/// What one tool or clamp feels at the last evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub struct ToolLoad {
    /// Force the sheet exerts on the tool (N).
    pub force: DVec3,
    /// Energy stored in its contact springs (J).
    pub energy: f64,
    /// Nodes in contact (tools) or held (clamps).
    pub contacts: u64,
    /// Deepest penetration of a node's midplane into the tool (m; tools).
    pub depth: f64,
}

/// Tools and clamps acting together on the sheet.
pub struct Tools {
    pub tools: Vec<Tool>,
    pub clamps: Vec<Clamp>,
    pub time: f64,
    /// Half thickness h/2 (m): plates touch the sheet's faces.
    pub offset: f64,
    loads: Vec<ToolLoad>,
    since: f64,
    prev_power: f64,
    work: f64,
    scratch: Vec<[f64; 6]>,
}

impl Tools {
    pub fn new(tools: Vec<Tool>, clamps: Vec<Clamp>, thickness: f64, nodes: usize) -> Self {
        let n = tools.len() + clamps.len();
        Tools {
            tools,
            clamps,
            time: 0.0,
            offset: 0.5 * thickness,
            loads: vec![ToolLoad::default(); n],
            since: 0.0,
            prev_power: 0.0,
            work: 0.0,
            scratch: vec![[0.0; 6]; par::chunks_for(nodes)],
        }
    }

    /// Loads of the tools, then of the clamps, in order, at the last evaluation.
    pub fn loads(&self) -> &[ToolLoad] {
        &self.loads
    }

    /// Name of each entry of [`Tools::loads`].
    pub fn names(&self) -> Vec<&str> {
        self.tools
            .iter()
            .map(|t| t.name.as_str())
            .chain(self.clamps.iter().map(|c| c.name.as_str()))
            .collect()
    }

    /// The work books between evaluations: the time since the last
    /// booking, the power then and the work not yet taken (for a
    /// quasi-static run that continues from a saved state).
    pub fn books(&self) -> [f64; 3] {
        [self.since, self.prev_power, self.work]
    }

    /// Restore [`Tools::books`].
    pub fn set_books(&mut self, b: [f64; 3]) {
        [self.since, self.prev_power, self.work] = b;
    }

    /// Set the protocol time directly (quasi-static loading); the next
    /// evaluation books the trapezoidal work over the jump.
    pub fn set_time(&mut self, t: f64) {
        self.since += t - self.time;
        self.time = t;
    }

    /// Whether node `i` is held by a clamp.
    pub fn held_mask(&self, nodes: usize) -> Vec<bool> {
        let mut m = vec![false; nodes];
        for c in &self.clamps {
            for &i in &c.nodes {
                m[i as usize] = true;
            }
        }
        m
    }

    fn tool_node(tool: &Tool, reach: f64, p: DVec3, x: DVec3) -> Option<(f64, DVec3, f64)> {
        let (s, g) = tool.shape.distance(x - p);
        let d = reach - s;
        (d > 0.0).then(|| (0.5 * tool.stiffness * d * d, g * (tool.stiffness * d), d))
    }

    /// Evaluate everything at time `t`; adds forces into `f` if given.
    /// Returns (energy, power ∂E/∂t).
    fn evaluate(&mut self, x: &[DVec3], mut f: Option<&mut [DVec3]>, t: f64) -> (f64, f64) {
        let (mut energy, mut power) = (0.0, 0.0);
        let mut scratch = std::mem::take(&mut self.scratch);
        for (k, tool) in self.tools.iter().enumerate() {
            let reach = self.offset + tool.shape.tube();
            let p = tool.position(t);
            let fp = f.as_deref_mut().map(par::SharedMut::new);
            // [E, Fx, Fy, Fz on the nodes, contacts, deepest]
            let s = par::chunked_reduce(
                x.len(),
                &mut scratch,
                [0.0; 6],
                |a, b| {
                    [
                        a[0] + b[0],
                        a[1] + b[1],
                        a[2] + b[2],
                        a[3] + b[3],
                        a[4] + b[4],
                        a[5].max(b[5]),
                    ]
                },
                |range| {
                    let mut s = [0.0; 6];
                    for i in range {
                        if let Some((e, fi, d)) = Self::tool_node(tool, reach, p, x[i]) {
                            s[0] += e;
                            s[1] += fi.x;
                            s[2] += fi.y;
                            s[3] += fi.z;
                            s[4] += 1.0;
                            s[5] = s[5].max(d - reach);
                            if let Some(fp) = &fp {
                                // SAFETY: node i is written by its own chunk only.
                                unsafe { *fp.get(i) += fi };
                            }
                        }
                    }
                    s
                },
            );
            let on_nodes = DVec3::new(s[1], s[2], s[3]);
            energy += s[0];
            power += on_nodes.dot(tool.velocity_at(t));
            self.loads[k] = ToolLoad {
                force: -on_nodes,
                energy: s[0],
                contacts: s[4] as u64,
                depth: s[5],
            };
        }
        let nt = self.tools.len();
        for (k, c) in self.clamps.iter().enumerate() {
            let mut load = ToolLoad::default();
            for (j, &i) in c.nodes.iter().enumerate() {
                let i = i as usize;
                let dx = x[i] - c.target(j, t);
                let fi = dx * -c.stiffness;
                load.energy += 0.5 * c.stiffness * dx.length_squared();
                load.force -= fi;
                power += fi.dot(c.target_velocity(j, t));
                if let Some(f) = f.as_deref_mut() {
                    f[i] += fi;
                }
            }
            load.contacts = c.nodes.len() as u64;
            energy += load.energy;
            self.loads[nt + k] = load;
        }
        self.scratch = scratch;
        (energy, power)
    }
}

impl ForceTerm for Tools {
    fn name(&self) -> &'static str {
        "tools"
    }
    fn kind(&self) -> EnergyKind {
        EnergyKind::Wall
    }
    fn add_forces(&mut self, x: &[DVec3], f: &mut [DVec3]) -> f64 {
        let (e, p) = self.evaluate(x, Some(f), self.time);
        self.work += 0.5 * (self.prev_power + p) * self.since;
        self.since = 0.0;
        self.prev_power = p;
        e
    }
    fn energy(&self, x: &[DVec3]) -> f64 {
        let mut e = vec![0.0; x.len()];
        self.node_energies(x, &mut e);
        e.iter().sum()
    }
    fn node_energies(&self, x: &[DVec3], out: &mut [f64]) {
        let t = self.time;
        for tool in &self.tools {
            let (reach, p) = (self.offset + tool.shape.tube(), tool.position(t));
            for (xi, o) in x.iter().zip(out.iter_mut()) {
                if let Some((e, _, _)) = Self::tool_node(tool, reach, p, *xi) {
                    *o += e;
                }
            }
        }
        for c in &self.clamps {
            for (j, &i) in c.nodes.iter().enumerate() {
                out[i as usize] += 0.5 * c.stiffness * (x[i as usize] - c.target(j, t)).length_squared();
            }
        }
    }
}

impl Confinement for Tools {
    fn advance(&mut self, dt: f64) {
        let t = self.time;
        self.time += dt;
        self.since += dt;
        for (tool, load) in self.tools.iter_mut().zip(&self.loads) {
            if let Some(d) = &mut tool.drive {
                d.velocity += (d.applied(t) + load.force) * (dt / d.mass);
                d.position += d.velocity * dt;
            }
        }
    }
    fn take_work(&mut self) -> f64 {
        std::mem::take(&mut self.work)
    }
    /// `force`: the resistance of the sheet to the moving tools and clamps,
    /// Σ −F·v̂ over those that translate (N); `wall_contacts`: nodes touching tools.
    fn observables(&self) -> ConfinementObs {
        let mut force = 0.0;
        let mut contacts = 0;
        for (k, tool) in self.tools.iter().enumerate() {
            contacts += self.loads[k].contacts;
            if tool.velocity != DVec3::ZERO {
                force += self.loads[k].force.dot(tool.velocity.normalize());
            }
        }
        let nt = self.tools.len();
        for (k, c) in self.clamps.iter().enumerate() {
            if c.velocity != DVec3::ZERO {
                force += self.loads[nt + k].force.dot(c.velocity.normalize());
            }
        }
        ConfinementObs {
            radius: 0.0,
            force: -force,
            pressure: 0.0,
            wall_contacts: contacts,
        }
    }
    /// Deepest a node's midplane has gone behind a tool's surface (m).
    fn escape_depth(&self, x: &[DVec3]) -> f64 {
        let t = self.time;
        let mut depth = f64::NEG_INFINITY;
        for tool in &self.tools {
            let p = tool.position(t);
            let tube = tool.shape.tube();
            for xi in x {
                depth = depth.max(tube - tool.shape.distance(*xi - p).0);
            }
        }
        depth
    }
    fn save_state(&self) -> Vec<f64> {
        let mut s = vec![self.time];
        for d in self.tools.iter().filter_map(|t| t.drive.as_ref()) {
            s.extend(d.position.to_array());
            s.extend(d.velocity.to_array());
        }
        s
    }
    fn as_tools(&self) -> Option<&Tools> {
        Some(self)
    }
    fn as_tools_mut(&mut self) -> Option<&mut Tools> {
        Some(self)
    }
    fn restore_state(&mut self, s: &[f64]) -> Result<(), String> {
        let driven = self.tools.iter().filter(|t| t.drive.is_some()).count();
        if s.len() != 1 + 6 * driven {
            return Err(format!(
                "tools state has {} values, expected {}",
                s.len(),
                1 + 6 * driven
            ));
        }
        let mut k = 1;
        for d in self.tools.iter_mut().filter_map(|t| t.drive.as_mut()) {
            d.position = DVec3::new(s[k], s[k + 1], s[k + 2]);
            d.velocity = DVec3::new(s[k + 3], s[k + 4], s[k + 5]);
            k += 6;
        }
        let t = s[0];
        self.time = t;
        self.since = 0.0;
        self.prev_power = 0.0;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::fd;
    use crate::lattice::keyed_uniform;

    fn cloud(n: usize, seed: u64) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let i = i as u64;
                DVec3::new(
                    keyed_uniform(seed, 0, i),
                    keyed_uniform(seed, 1, i),
                    keyed_uniform(seed, 2, i),
                )
            })
            .collect()
    }

    fn all_tools(n: usize) -> Tools {
        let ax = DVec3::new(0.3, -0.2, 0.9).normalize();
        let mk = |name: &str, shape, v: DVec3| Tool {
            name: name.into(),
            shape,
            origin: DVec3::new(0.05, -0.03, 0.02),
            velocity: v,
            stop_time: 10.0,
            stiffness: 3.0,
            drive: None,
        };
        let tools = vec![
            mk("plate", Shape::Plane { normal: ax }, ax * -0.4),
            mk("ball", Shape::Sphere { radius: 0.3 }, DVec3::new(0.1, 0.2, 0.0)),
            mk(
                "rod",
                Shape::Cylinder {
                    axis: DVec3::Y,
                    radius: 0.2,
                    inside: false,
                },
                DVec3::X * 0.3,
            ),
            mk(
                "frame",
                Shape::Cylinder {
                    axis: DVec3::Z,
                    radius: 0.7,
                    inside: true,
                },
                DVec3::ZERO,
            ),
            mk(
                "rim",
                Shape::Ring {
                    axis: ax,
                    radius: 0.5,
                    tube: 0.15,
                },
                ax * 0.2,
            ),
        ];
        let clamp = Clamp {
            name: "edge".into(),
            nodes: (0..n as u32).step_by(7).collect(),
            anchors: cloud(n.div_ceil(7), 9),
            center: DVec3::new(0.1, 0.0, -0.1),
            axis: DVec3::X,
            omega: 0.8,
            velocity: DVec3::new(0.0, 0.0, 0.2),
            stop_time: 10.0,
            stiffness: 5.0,
        };
        for t in &tools {
            t.shape.validate().unwrap();
        }
        Tools::new(tools, vec![clamp], 0.04, n)
    }

    #[test]
    fn tool_and_clamp_forces_are_the_energy_gradient() {
        let x = cloud(400, 5);
        let mut t = all_tools(x.len());
        t.set_time(0.3);
        let mut f = vec![DVec3::ZERO; x.len()];
        t.add_forces(&x, &mut f);
        // Every tool touches something.
        assert!(t.loads().iter().all(|l| l.contacts > 0), "{:?}", t.loads());
        let nodes: Vec<usize> = (0..x.len()).collect();
        let err = fd::max_rel_error(&mut t, &x, &nodes, 1e-7);
        assert!(err < 1e-6, "relative error {err}");
    }

    #[test]
    fn booked_work_is_the_energy_change_at_fixed_positions_and_loads_balance() {
        let x = cloud(400, 6);
        let mut t = all_tools(x.len());
        let mut f = vec![DVec3::ZERO; x.len()];
        let e0 = t.add_forces(&x, &mut f);
        t.take_work();
        let (mut w, mut e1) = (0.0, e0);
        for _ in 0..100 {
            t.advance(1e-3);
            f.iter_mut().for_each(|v| *v = DVec3::ZERO);
            e1 = t.add_forces(&x, &mut f);
            w += t.take_work();
        }
        assert!((e1 - e0).abs() > 1e-3, "the tools must do work: {e0} {e1}");
        assert!(
            (w - (e1 - e0)).abs() < 1e-5 * (e1 - e0).abs(),
            "work {w} vs ΔE {}",
            e1 - e0
        );
        // Action and reaction: the loads sum to minus the node forces.
        let on_tools: DVec3 = t.loads().iter().map(|l| l.force).sum();
        let on_nodes: DVec3 = f.iter().copied().sum();
        assert!((on_tools + on_nodes).length() < 1e-12 * on_nodes.length().max(1.0));
        // Stopped tools do no work.
        t.set_time(20.0);
        t.add_forces(&x, &mut f);
        t.take_work();
        t.advance(1.0);
        t.add_forces(&x, &mut f);
        assert_eq!(t.take_work(), 0.0);
    }

    #[test]
    fn a_plate_touches_the_sheet_face_and_bad_shapes_are_named() {
        let plate = Tool {
            name: "p".into(),
            shape: Shape::Plane { normal: DVec3::NEG_Z },
            origin: DVec3::new(0.0, 0.0, 1.0),
            velocity: DVec3::ZERO,
            stop_time: f64::INFINITY,
            stiffness: 1.0,
            drive: None,
        };
        let mut t = Tools::new(vec![plate], vec![], 0.2, 2);
        // Midplane at z = 0.95: its upper face (0.1 above) is 0.05 inside.
        let x = [DVec3::new(0.0, 0.0, 0.95), DVec3::new(0.0, 0.0, 0.5)];
        let mut f = vec![DVec3::ZERO; 2];
        let e = t.add_forces(&x, &mut f);
        assert!((e - 0.5 * 0.05 * 0.05).abs() < 1e-15 && (f[0].z + 0.05).abs() < 1e-15 && f[1] == DVec3::ZERO);
        assert!((t.escape_depth(&x) + 0.05).abs() < 1e-15);
        let e = Shape::Sphere { radius: -1.0 }.validate().unwrap_err();
        assert!(e.contains("sphere radius"), "{e}");
        let e = Shape::Plane { normal: DVec3::X * 2.0 }.validate().unwrap_err();
        assert!(e.contains("unit"), "{e}");
    }

    #[test]
    fn a_force_driven_plate_conserves_its_energy_and_balances_the_load() {
        // Fixed nodes; a plate of mass M pushed down by F onto them. With no
        // damping, E_contact + ½Mv² − F·p is conserved (to O(Δt²)); the
        // time-averaged contact force equals F.
        let x: Vec<DVec3> = cloud(300, 8).iter().map(|p| DVec3::new(p.x, p.y, 0.05 * p.z)).collect();
        let (m, f) = (2.0, DVec3::new(0.0, 0.0, -0.5));
        let plate = Tool {
            name: "weight".into(),
            shape: Shape::Plane { normal: DVec3::NEG_Z },
            origin: DVec3::ZERO,
            velocity: DVec3::ZERO,
            stop_time: f64::INFINITY,
            stiffness: 50.0,
            drive: Some(ForceDrive {
                mass: m,
                force: f,
                position: DVec3::new(0.0, 0.0, 0.1),
                velocity: DVec3::ZERO,
                ramp: 0.0,
            }),
        };
        let mut t = Tools::new(vec![plate], vec![], 0.02, x.len());
        let mut fx = vec![DVec3::ZERO; x.len()];
        let total = |t: &Tools, e: f64| {
            let d = t.tools[0].drive.unwrap();
            e + 0.5 * m * d.velocity.length_squared() - f.dot(d.position)
        };
        let mut e = t.add_forces(&x, &mut fx);
        let h0 = total(&t, e);
        let (mut h_err, mut mean_force, mut n, mut touched) = (0.0f64, 0.0, 0, 0);
        let dt = 2e-3;
        for step in 0..20_000 {
            // Kick-drift (symplectic Euler) through `advance`.
            t.advance(dt);
            e = t.add_forces(&x, &mut fx);
            h_err = h_err.max((total(&t, e) - h0).abs());
            touched = touched.max(t.loads()[0].contacts);
            if step >= 5_000 {
                mean_force += t.loads()[0].force.z;
                n += 1;
            }
        }
        assert!(touched > 0, "the plate must reach the nodes");
        assert!(h_err < 2e-2 * f.length() * 0.1, "energy drift {h_err}");
        let mean = mean_force / n as f64;
        assert!(
            (mean + f.z).abs() < 0.05 * f.z.abs(),
            "mean contact force {mean} vs {}",
            -f.z
        );
        // The drive state is checkpointed.
        let s = t.save_state();
        let mut u = Tools::new(t.tools.clone(), vec![], 0.02, x.len());
        u.restore_state(&s).unwrap();
        assert_eq!(u.tools[0].drive.unwrap().position, t.tools[0].drive.unwrap().position);
        assert!(u.restore_state(&s[..1]).is_err());
    }
}
