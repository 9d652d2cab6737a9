//! From a parsed URDF tree to a [`SerialChain`]: the tree, the base→tip path,
//! the merge of rigidly attached links and the chain's joints.

use std::collections::HashMap;

use urdf_rs::{Joint, JointType, Link, Robot};

use super::error::UrdfError;
use super::types::{JointLimits, UrdfChain, UrdfNote, UrdfOptions};
use crate::chain::validate_inertia;
use crate::rigid::{Body, M3, Pose, V3, norm, project_inertia};
use crate::{ChainSpec, DynamicsError, JointKind, JointSpec, LinkSpec, Origin, SerialChain};

/// Parses `xml` and builds the chain (errors carry no file name).
pub(super) fn load(xml: &str, opts: &UrdfOptions) -> Result<UrdfChain, UrdfError> {
    check_options(opts)?;
    let robot = urdf_rs::read_from_string(xml).map_err(|e| UrdfError::Parse {
        file: None,
        reason: e.to_string(),
    })?;
    check_numbers(&robot)?;
    let tree = Tree::new(&robot)?;
    tree.check_locked(opts)?;
    let base = tree.base(opts)?;
    let tip = tree.tip(base, opts)?;
    let path = tree.path(base, tip)?;
    let mut chain = Builder::new(&tree, opts, base).build(base, tip, &path)?;
    chain.robot = robot.name.clone();
    Ok(chain)
}

fn invalid_option(option: String, value: f64, reason: &'static str) -> UrdfError {
    UrdfError::InvalidOption {
        file: None,
        option,
        value,
        reason,
    }
}

fn check_options(opts: &UrdfOptions) -> Result<(), UrdfError> {
    if let Some(g) = opts.gravity.iter().find(|g| !g.is_finite()) {
        return Err(invalid_option("gravity".into(), *g, "must be finite"));
    }
    for (name, q) in &opts.locked {
        if !q.is_finite() {
            return Err(invalid_option(
                format!("locked[`{name}`]"),
                *q,
                "must be finite",
            ));
        }
    }
    Ok(())
}

fn invalid(element: &str, attribute: &str, value: f64, reason: &'static str) -> UrdfError {
    UrdfError::InvalidAttribute {
        file: None,
        element: element.to_owned(),
        attribute: attribute.to_owned(),
        value,
        reason,
    }
}

/// Every entry of `values` finite.
fn finite(element: &str, attribute: &str, values: &[f64]) -> Result<(), UrdfError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(invalid(element, attribute, *v, "must be finite")),
        None => Ok(()),
    }
}

/// Finite and non-negative.
fn non_negative(element: &str, attribute: &str, v: f64) -> Result<(), UrdfError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            element,
            attribute,
            v,
            "must be finite and non-negative",
        ))
    }
}

fn is_scalar(t: &JointType) -> bool {
    matches!(
        t,
        JointType::Revolute | JointType::Continuous | JointType::Prismatic
    )
}

fn type_name(t: &JointType) -> &'static str {
    match t {
        JointType::Revolute => "revolute",
        JointType::Continuous => "continuous",
        JointType::Prismatic => "prismatic",
        JointType::Fixed => "fixed",
        JointType::Floating => "floating",
        JointType::Planar => "planar",
        JointType::Spherical => "spherical",
    }
}

/// NaN and infinities anywhere, negative masses, limits and dynamics, zero
/// axes of scalar joints, `lower > upper`. Limits may be infinite (no limit).
fn check_numbers(robot: &Robot) -> Result<(), UrdfError> {
    for l in &robot.links {
        let e = format!("link `{}`", l.name);
        let i = &l.inertial;
        finite(&e, "inertial origin xyz", &i.origin.xyz[..])?;
        finite(&e, "inertial origin rpy", &i.origin.rpy[..])?;
        non_negative(&e, "inertial mass", i.mass.value)?;
        let t = &i.inertia;
        finite(
            &e,
            "inertial inertia",
            &[t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz],
        )?;
        let shapes = l
            .visual
            .iter()
            .map(|v| (&v.origin, &v.geometry, "visual"))
            .chain(
                l.collision
                    .iter()
                    .map(|c| (&c.origin, &c.geometry, "collision")),
            );
        for (origin, geometry, what) in shapes {
            finite(&e, &format!("{what} origin xyz"), &origin.xyz[..])?;
            finite(&e, &format!("{what} origin rpy"), &origin.rpy[..])?;
            let dims: Vec<f64> = match geometry {
                urdf_rs::Geometry::Box { size } => size.to_vec(),
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => vec![*radius, *length],
                urdf_rs::Geometry::Sphere { radius } => vec![*radius],
                urdf_rs::Geometry::Mesh { scale, .. } => {
                    scale.map(|s| s.to_vec()).unwrap_or_default()
                }
            };
            finite(&e, &format!("{what} geometry"), &dims)?;
        }
    }
    for j in &robot.joints {
        let e = format!("joint `{}`", j.name);
        finite(&e, "origin xyz", &j.origin.xyz[..])?;
        finite(&e, "origin rpy", &j.origin.rpy[..])?;
        finite(&e, "axis xyz", &j.axis.xyz[..])?;
        if is_scalar(&j.joint_type) && norm(&j.axis.xyz) < 1e-12 {
            return Err(invalid(
                &e,
                "axis xyz",
                norm(&j.axis.xyz),
                "must be non-zero",
            ));
        }
        let l = &j.limit;
        for (name, v) in [
            ("limit lower", l.lower),
            ("limit upper", l.upper),
            ("limit effort", l.effort),
            ("limit velocity", l.velocity),
            ("limit acceleration", l.acceleration),
            ("limit deceleration", l.deceleration),
            ("limit jerk", l.jerk),
        ] {
            if v.is_nan() {
                return Err(invalid(&e, name, v, "must be a number"));
            }
        }
        for (name, v) in [("limit effort", l.effort), ("limit velocity", l.velocity)] {
            if v < 0.0 {
                return Err(invalid(&e, name, v, "must not be negative"));
            }
        }
        if l.lower > l.upper && j.joint_type != JointType::Continuous {
            return Err(invalid(
                &e,
                "limit lower",
                l.lower,
                "is above the upper limit",
            ));
        }
        if let Some(d) = &j.dynamics {
            non_negative(&e, "dynamics damping", d.damping)?;
            non_negative(&e, "dynamics friction", d.friction)?;
        }
        if let Some(m) = &j.mimic {
            finite(
                &e,
                "mimic",
                &[m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0)],
            )?;
        }
        if let Some(s) = &j.safety_controller {
            finite(
                &e,
                "safety_controller",
                &[
                    s.soft_lower_limit,
                    s.soft_upper_limit,
                    s.k_position,
                    s.k_velocity,
                ],
            )?;
        }
        if let Some(c) = &j.calibration {
            finite(
                &e,
                "calibration",
                &[c.rising.unwrap_or(0.0), c.falling.unwrap_or(0.0)],
            )?;
        }
    }
    Ok(())
}

/// The links and joints as a tree, by index.
struct Tree<'a> {
    links: &'a [Link],
    joints: &'a [Joint],
    link_index: HashMap<&'a str, usize>,
    joint_index: HashMap<&'a str, usize>,
    /// Parent joint of each link.
    parent: Vec<Option<usize>>,
    /// Child joints of each link, in document order.
    children: Vec<Vec<usize>>,
    /// Parent and child link of each joint.
    ends: Vec<(usize, usize)>,
}

impl<'a> Tree<'a> {
    fn new(robot: &'a Robot) -> Result<Self, UrdfError> {
        let (links, joints) = (&robot.links[..], &robot.joints[..]);
        if links.is_empty() {
            return Err(UrdfError::NoLinks { file: None });
        }
        let mut link_index = HashMap::new();
        for (k, l) in links.iter().enumerate() {
            if link_index.insert(l.name.as_str(), k).is_some() {
                return Err(UrdfError::DuplicateName {
                    file: None,
                    element: "link",
                    name: l.name.clone(),
                });
            }
        }
        let mut joint_index = HashMap::new();
        for (k, j) in joints.iter().enumerate() {
            if joint_index.insert(j.name.as_str(), k).is_some() {
                return Err(UrdfError::DuplicateName {
                    file: None,
                    element: "joint",
                    name: j.name.clone(),
                });
            }
        }
        let find = |name: &str, element: String| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| UrdfError::UnknownLink {
                    file: None,
                    link: name.to_owned(),
                    element,
                })
        };
        let mut parent: Vec<Option<usize>> = vec![None; links.len()];
        let mut children = vec![Vec::new(); links.len()];
        let mut ends = Vec::with_capacity(joints.len());
        for (k, j) in joints.iter().enumerate() {
            let p = find(&j.parent.link, format!("joint `{}` parent", j.name))?;
            let c = find(&j.child.link, format!("joint `{}` child", j.name))?;
            if p == c {
                return Err(UrdfError::Loop {
                    file: None,
                    link: j.child.link.clone(),
                });
            }
            if let Some(other) = parent[c] {
                return Err(UrdfError::MultipleParents {
                    file: None,
                    link: j.child.link.clone(),
                    joints: vec![joints[other].name.clone(), j.name.clone()],
                });
            }
            parent[c] = Some(k);
            children[p].push(k);
            ends.push((p, c));
        }
        let tree = Self {
            links,
            joints,
            link_index,
            joint_index,
            parent,
            children,
            ends,
        };
        // With one parent per link, a loop is a link whose ancestors never end.
        for l in 0..links.len() {
            let (mut k, mut steps) = (l, 0);
            while let Some(j) = tree.parent[k] {
                k = tree.ends[j].0;
                steps += 1;
                if steps > links.len() {
                    return Err(UrdfError::Loop {
                        file: None,
                        link: links[l].name.clone(),
                    });
                }
            }
        }
        Ok(tree)
    }

    fn link(&self, name: &str, element: &str) -> Result<usize, UrdfError> {
        self.link_index
            .get(name)
            .copied()
            .ok_or_else(|| UrdfError::UnknownLink {
                file: None,
                link: name.to_owned(),
                element: element.to_owned(),
            })
    }

    fn check_locked(&self, opts: &UrdfOptions) -> Result<(), UrdfError> {
        for name in opts.locked.keys() {
            let Some(&j) = self.joint_index.get(name.as_str()) else {
                return Err(UrdfError::UnknownJoint {
                    file: None,
                    joint: name.clone(),
                    element: "options.locked".into(),
                });
            };
            let t = &self.joints[j].joint_type;
            if !is_scalar(t) {
                return Err(UrdfError::UnsupportedJoint {
                    file: None,
                    joint: name.clone(),
                    joint_type: type_name(t).into(),
                    reason: "has no scalar position to lock at",
                });
            }
        }
        Ok(())
    }

    fn base(&self, opts: &UrdfOptions) -> Result<usize, UrdfError> {
        if let Some(b) = &opts.base {
            return self.link(b, "options.base");
        }
        let roots: Vec<usize> = (0..self.links.len())
            .filter(|&l| self.parent[l].is_none())
            .collect();
        match roots[..] {
            [root] => Ok(root),
            _ => Err(UrdfError::MultipleRoots {
                file: None,
                roots: roots.iter().map(|&r| self.links[r].name.clone()).collect(),
            }),
        }
    }

    /// A joint that becomes a chain joint (scalar and not locked).
    fn moves(&self, j: usize, opts: &UrdfOptions) -> bool {
        let joint = &self.joints[j];
        is_scalar(&joint.joint_type) && !opts.locked.contains_key(&joint.name)
    }

    fn tip(&self, base: usize, opts: &UrdfOptions) -> Result<usize, UrdfError> {
        if let Some(t) = &opts.tip {
            return self.link(t, "options.tip");
        }
        // Leaves below the base, depth first in document order.
        let mut leaves = Vec::new();
        let mut stack = vec![base];
        while let Some(l) = stack.pop() {
            if self.children[l].is_empty() {
                leaves.push(l);
            }
            stack.extend(self.children[l].iter().rev().map(|&j| self.ends[j].1));
        }
        // For each leaf, the link moved by the lowest moving joint above it.
        let mut ends: Vec<usize> = Vec::new();
        for &leaf in &leaves {
            let mut k = leaf;
            while k != base {
                let Some(j) = self.parent[k] else { break };
                let t = &self.joints[j].joint_type;
                if self.moves(j, opts) || (!is_scalar(t) && *t != JointType::Fixed) {
                    if !ends.contains(&k) {
                        ends.push(k);
                    }
                    break;
                }
                k = self.ends[j].0;
            }
        }
        match ends[..] {
            [tip] => Ok(tip),
            [] => Err(UrdfError::NoMovingJoint {
                file: None,
                base: self.links[base].name.clone(),
                tip: leaves
                    .iter()
                    .map(|&l| self.links[l].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
            _ => Err(UrdfError::AmbiguousTip {
                file: None,
                leaves: leaves.iter().map(|&l| self.links[l].name.clone()).collect(),
            }),
        }
    }

    /// The joints from `base` down to `tip`.
    fn path(&self, base: usize, tip: usize) -> Result<Vec<usize>, UrdfError> {
        let mut path = Vec::new();
        let mut k = tip;
        while k != base {
            match self.parent[k] {
                Some(j) => {
                    path.push(j);
                    k = self.ends[j].0;
                }
                None => {
                    return Err(UrdfError::TipNotBelowBase {
                        file: None,
                        base: self.links[base].name.clone(),
                        tip: self.links[tip].name.clone(),
                    });
                }
            }
        }
        path.reverse();
        Ok(path)
    }
}

/// The inertia tensor of a URDF `<inertia>`, row-major.
fn tensor(i: &urdf_rs::Inertia) -> M3 {
    [
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ]
}

fn origin_pose(j: &Joint) -> Pose {
    Pose::from_xyz_rpy(*j.origin.xyz, *j.origin.rpy)
}

fn unit_axis(j: &Joint) -> V3 {
    let a = *j.axis.xyz;
    let n = norm(&a);
    a.map(|x| x / n)
}

/// The placement of a joint's child frame in its joint frame at position `q`.
fn motion(j: &Joint, q: f64) -> Pose {
    match j.joint_type {
        JointType::Revolute | JointType::Continuous => Pose::rotation(&unit_axis(j), q),
        JointType::Prismatic => Pose::translation(unit_axis(j).map(|a| a * q)),
        _ => Pose::IDENTITY,
    }
}

fn limits(j: &Joint) -> JointLimits {
    let l = &j.limit;
    let given = |v: f64| v.is_finite().then_some(v);
    let positive = |v: f64| (v.is_finite() && v > 0.0).then_some(v);
    let (lower, upper) =
        if j.joint_type == JointType::Continuous || (l.lower == 0.0 && l.upper == 0.0) {
            (None, None)
        } else {
            (given(l.lower), given(l.upper))
        };
    JointLimits {
        lower,
        upper,
        velocity: positive(l.velocity),
        effort: positive(l.effort),
        damping: j.dynamics.as_ref().map(|d| d.damping),
        friction: j.dynamics.as_ref().map(|d| d.friction),
    }
}

/// Walks the path, creating one chain body per moving joint and merging
/// every rigidly attached link into the body it moves with.
struct Builder<'t, 'a> {
    tree: &'t Tree<'a>,
    opts: &'t UrdfOptions,
    base_name: String,
    bodies: Vec<Body>,
    joints: Vec<JointSpec>,
    joint_names: Vec<String>,
    link_names: Vec<String>,
    limits: Vec<JointLimits>,
    notes: Vec<UrdfNote>,
}

impl<'t, 'a> Builder<'t, 'a> {
    fn new(tree: &'t Tree<'a>, opts: &'t UrdfOptions, base: usize) -> Self {
        Self {
            tree,
            opts,
            base_name: tree.links[base].name.clone(),
            bodies: Vec::new(),
            joints: Vec::new(),
            joint_names: Vec::new(),
            link_names: Vec::new(),
            limits: Vec::new(),
            notes: Vec::new(),
        }
    }

    fn build(mut self, base: usize, tip: usize, path: &[usize]) -> Result<UrdfChain, UrdfError> {
        let tree = self.tree;
        for &j in path {
            let joint = &tree.joints[j];
            if !is_scalar(&joint.joint_type) && joint.joint_type != JointType::Fixed {
                return Err(UrdfError::UnsupportedJoint {
                    file: None,
                    joint: joint.name.clone(),
                    joint_type: type_name(&joint.joint_type).into(),
                    reason: "floating, planar and spherical joints are not supported between base and tip",
                });
            }
            if tree.moves(j, self.opts) && joint.mimic.is_some() {
                return Err(UrdfError::UnsupportedJoint {
                    file: None,
                    joint: joint.name.clone(),
                    joint_type: type_name(&joint.joint_type).into(),
                    reason: "mimic joints are not supported between base and tip (lock it or choose another tip)",
                });
            }
        }
        if !path.iter().any(|&j| tree.moves(j, self.opts)) {
            return Err(UrdfError::NoMovingJoint {
                file: None,
                base: tree.links[base].name.clone(),
                tip: tree.links[tip].name.clone(),
            });
        }
        // `pose`: the current URDF link's frame in the current body's frame
        // (`None` for the current body: the base, fixed). `verbatim`: `pose`
        // is the identity, so the next joint's origin is copied as written.
        let mut body: Option<usize> = None;
        let mut pose = Pose::IDENTITY;
        let mut verbatim = true;
        self.absorb(base, pose, body, path.first().copied(), false)?;
        for (k, &j) in path.iter().enumerate() {
            let joint = &tree.joints[j];
            let child = tree.ends[j].1;
            let next = path.get(k + 1).copied();
            if tree.moves(j, self.opts) {
                let origin = if verbatim {
                    Origin {
                        xyz: *joint.origin.xyz,
                        rpy: *joint.origin.rpy,
                    }
                } else {
                    let p = pose.then(&origin_pose(joint));
                    Origin {
                        xyz: p.pos,
                        rpy: p.rpy(),
                    }
                };
                let kind = if joint.joint_type == JointType::Prismatic {
                    JointKind::Prismatic
                } else {
                    JointKind::Revolute
                };
                self.joints.push(JointSpec {
                    kind,
                    origin,
                    axis: *joint.axis.xyz,
                });
                self.joint_names.push(joint.name.clone());
                self.link_names.push(tree.links[child].name.clone());
                self.limits.push(limits(joint));
                self.bodies.push(Body::default());
                body = Some(self.bodies.len() - 1);
                pose = Pose::IDENTITY;
                verbatim = true;
                self.absorb(child, pose, body, next, false)?;
            } else {
                let q = self.lock(j);
                pose = pose.then(&origin_pose(joint)).then(&motion(joint, q));
                verbatim = false;
                self.absorb(child, pose, body, next, true)?;
            }
        }
        if let Some(k) = (0..self.bodies.len())
            .rev()
            .take_while(|&k| self.bodies[k].mass == 0.0)
            .last()
        {
            return Err(UrdfError::MasslessSubchain {
                file: None,
                joint: self.joint_names[k].clone(),
            });
        }
        let spec = ChainSpec {
            joints: self.joints,
            links: self
                .bodies
                .iter()
                .map(|b| LinkSpec {
                    mass: b.mass,
                    com: b.com,
                    inertia: b.inertia,
                })
                .collect(),
            gravity: self.opts.gravity,
        };
        let chain =
            SerialChain::new(spec).map_err(|source| UrdfError::Chain { file: None, source })?;
        Ok(UrdfChain {
            chain,
            robot: String::new(),
            base: tree.links[base].name.clone(),
            tip: tree.links[tip].name.clone(),
            joint_names: self.joint_names,
            link_names: self.link_names,
            limits: self.limits,
            notes: self.notes,
        })
    }

    /// The position a non-moving joint is held at (noted for scalar joints).
    fn lock(&mut self, j: usize) -> f64 {
        let joint = &self.tree.joints[j];
        if joint.joint_type == JointType::Fixed {
            return 0.0;
        }
        let q = self.opts.locked.get(&joint.name).copied().unwrap_or(0.0);
        self.notes.push(UrdfNote::Locked {
            joint: joint.name.clone(),
            position: q,
        });
        q
    }

    /// The name of chain body `body` for notes (the base when `None`).
    fn body_name(&self, body: Option<usize>) -> String {
        body.map_or_else(|| self.base_name.clone(), |b| self.link_names[b].clone())
    }

    /// Merges link `link` (at `pose` in the body's frame) and everything
    /// hanging from it except the path joint `skip` into `body` (`None`: the
    /// base, whose links do not move and are not evaluated).
    fn absorb(
        &mut self,
        link: usize,
        pose: Pose,
        body: Option<usize>,
        skip: Option<usize>,
        note_first: bool,
    ) -> Result<(), UrdfError> {
        let tree = self.tree;
        let into = self.body_name(body);
        let mut stack = vec![(link, pose, note_first)];
        while let Some((l, pose, note)) = stack.pop() {
            if note {
                self.notes.push(UrdfNote::Merged {
                    link: tree.links[l].name.clone(),
                    into: into.clone(),
                });
            }
            if let Some(b) = body {
                let part = self.link_body(l)?.placed(&pose);
                self.bodies[b].merge(&part);
            }
            for &j in tree.children[l].iter().rev() {
                if Some(j) == skip {
                    continue;
                }
                let joint = &tree.joints[j];
                let q = self.lock(j);
                let child_pose = pose.then(&origin_pose(joint)).then(&motion(joint, q));
                stack.push((tree.ends[j].1, child_pose, true));
            }
        }
        Ok(())
    }

    /// Link `l`'s inertia in its own frame, checked (or projected).
    fn link_body(&mut self, l: usize) -> Result<Body, UrdfError> {
        let tree = self.tree;
        let link = &tree.links[l];
        let inertial = &link.inertial;
        let mut i = tensor(&inertial.inertia);
        let size = tree.children[l]
            .iter()
            .map(|&j| norm(&tree.joints[j].origin.xyz))
            .fold(norm(&inertial.origin.xyz), f64::max);
        if let Err(e) = validate_inertia(&link.name, &i, inertial.mass.value, size) {
            let (value, reason) = match e {
                DynamicsError::InvalidParameter { value, reason, .. } => (value, reason),
                _ => (f64::NAN, "is not physical"),
            };
            if !self.opts.project_inertia {
                return Err(UrdfError::NonPhysicalInertia {
                    file: None,
                    link: link.name.clone(),
                    value,
                    reason,
                });
            }
            let (projected, change) = project_inertia(&i);
            i = projected;
            self.notes.push(UrdfNote::ProjectedInertia {
                link: link.name.clone(),
                change,
            });
        }
        let body = Body {
            mass: inertial.mass.value,
            com: [0.0; 3],
            inertia: i,
        };
        Ok(body.placed(&Pose::from_xyz_rpy(
            *inertial.origin.xyz,
            *inertial.origin.rpy,
        )))
    }
}
