//! A scenario for any URDF arm, by the rules of the shipped arm scenarios
//! (`scenarios/ur5.toml`, `scenarios/panda.toml`): what `sim init` writes.
//!
//! [`ArmScenario::from_urdf`] derives every per-joint value from the URDF
//! and the reference it lays out, with the same rules as the shipped arm
//! scenarios' headers state:
//!
//! - **reference**: minimum-jerk moves of [`MOVE_TIME`] s through five
//!   waypoints `c, c + a, c − a, c + a/2, c` (at rest at each, back to the
//!   start). Per joint, `c` is the centre of the URDF's position limits
//!   (of one turn about their centre when they allow more, `[−π, π]` when
//!   the URDF gives none) less a margin of [`LIMIT_MARGIN`] (or a tenth of
//!   the range, if smaller) at each end; `a` is [`AMPLITUDE_SHARE`] of the
//!   half-range left, and at most half the largest move that keeps the
//!   minimum-jerk peak speed `1.875 D / T` within [`SPEED_SHARE`] of the
//!   velocity limit (the largest move is `2a`). The plant starts on the
//!   reference, at rest;
//! - **actuators**: the URDF's effort limits as `faults.torque_limit` (when
//!   every joint gives one), the error bound 1 rad; friction from the
//!   URDF's `<dynamics>` (`damping` viscous, `friction` Coulomb);
//! - **gains**: `Λ = 40`, `μ = 0.3` (the paper's) and
//!   `K_v,j = min(20 s⁻¹ · M_jj(q(0)), 100 s⁻¹ · min_t m_j(q_d(t)))` to three
//!   significant digits, with `m_j = 1 / (M⁻¹)_jj` (the inertia joint `j`
//!   moves with the others free) over the reference sampled at the
//!   scenario's sample time;
//! - **controllers**: PD, computed torque and the four networks of
//!   [`Scenario::paper`] with its structures, inputs and options, their
//!   learning rates times `min_j M_jj(q(0)) / 2.3 kg·m²` (2.3 is the
//!   paper arm's `M₂₂`), `n_outputs` the joints, and input ranges by the
//!   paper arm's rule: `|e| ≤ 0.1`, `|ė| ≤ 0.5`, `q_d` the reference's own
//!   range widened by 20 % about its centre, `q̇_d`, `q̈_d` within 1.2 times
//!   their largest magnitude; for `X = [q, q̇]` the same widened by 0.1 rad
//!   and 0.5 rad/s (rounded to 10⁻³).
//!
//! The shipped arm scenarios follow the same rules with waypoints chosen by
//! hand; their tests check both against the rules.

use std::f64::consts::{PI, TAU};
use std::path::Path;

use adaptive_control::{InputVector, MinJerkReference, ReferenceTrajectory};
use robot_dynamics::{CoulombFriction, FrictionModel, Inertia, JointLimits, ViscousFriction};

use super::{FaultSpec, ModelSpec, ReferenceSpec, Scenario, UrdfModel};
use crate::SimError;

/// Duration of each of the four moves (s).
pub const MOVE_TIME: f64 = 2.5;
/// Distance kept from each position limit (rad or m), or a tenth of the
/// range when that is smaller.
pub const LIMIT_MARGIN: f64 = 0.1;
/// The share of the half-range (inside the margins) the reference moves
/// each way from the centre, unless the velocity limit allows less.
pub const AMPLITUDE_SHARE: f64 = 0.4;
/// The share of the velocity limit the reference's peak speed may reach.
pub const SPEED_SHARE: f64 = 0.8;
/// `K_v,j / M_jj(q(0))`, the loop rate at the start (s⁻¹).
pub const START_RATE: f64 = 20.0;
/// The largest loop rate `K_v,j / m_j` along the reference (s⁻¹).
pub const RATE_CAP: f64 = 100.0;
/// `M₂₂` of the paper's arm (kg·m²), its lighter joint: the learning rates
/// of [`Scenario::paper`] are scaled by `min_j M_jj(q(0))` over it.
pub const PAPER_INERTIA: f64 = 2.3;

/// A scenario derived from a URDF arm ([`ArmScenario::from_urdf`]), with
/// the values it derived.
#[derive(Debug, Clone)]
pub struct ArmScenario {
    scenario: Scenario,
    derived: Derived,
}

/// The per-joint values an [`ArmScenario`] derived, for its header.
#[derive(Debug, Clone, PartialEq)]
struct Derived {
    centre: Vec<f64>,
    amplitude: Vec<f64>,
    speed_bound: Vec<bool>,
    m_start: Vec<f64>,
    m_free: Vec<f64>,
    rate_scale: f64,
}

/// `x` to `digits` significant digits.
fn significant(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(digits - 1 - x.abs().log10().floor() as i32);
    (x * scale).round() / scale
}

/// `x` to three decimals.
fn milli(x: f64) -> f64 {
    (x * 1e3).round() / 1e3
}

/// `x` to three decimals, towards zero (an amplitude stays within its
/// bounds).
fn milli_down(x: f64) -> f64 {
    (x * 1e3).floor() / 1e3
}

/// The position interval the reference may use for a joint: the URDF's
/// limits (one turn about their centre at most, `[−π, π]` without them).
fn one_turn(l: &JointLimits) -> (f64, f64) {
    match (l.lower, l.upper) {
        (Some(lo), Some(hi)) if hi - lo <= TAU => (lo, hi),
        (Some(lo), Some(hi)) => {
            let c = 0.5 * (lo + hi);
            (c - PI, c + PI)
        }
        _ => (-PI, PI),
    }
}

impl ArmScenario {
    /// Loads the URDF `file` (the chain from `options.base` to
    /// `options.tip`, see `robot_dynamics::UrdfOptions`) and derives its
    /// scenario ([`ArmScenario::from_urdf`]). A loading error is
    /// [`SimError::InvalidOption`] naming the option it is about (`base`,
    /// `tip`, `lock`, else `urdf`) with the loader's message, which names the
    /// file and the element.
    pub fn from_urdf_file(
        file: &Path,
        options: robot_dynamics::UrdfOptions,
    ) -> Result<Self, SimError> {
        let urdf = UrdfModel::load(file, options).map_err(|e| SimError::InvalidOption {
            option: match UrdfModel::key_of(&e) {
                "base" => "base",
                "tip" => "tip",
                "locked" => "lock",
                _ => "urdf",
            },
            reason: e.to_string(),
        })?;
        Self::from_urdf(urdf)
    }

    /// Derives the scenario of `urdf` by the rules of the module docs.
    ///
    /// Errors: [`SimError::InvalidOption`] (`urdf`) when a joint's limits
    /// leave no room to move or its velocity limit is not positive, and any
    /// error of the scenario's own checks or of the dynamics.
    ///
    /// ```
    /// # fn main() -> Result<(), Box<dyn std::error::Error>> {
    /// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot-dynamics/robots/ur5.urdf");
    /// let urdf = sim::spec::UrdfModel::load(file, Default::default())?;
    /// let arm = sim::spec::arm::ArmScenario::from_urdf(urdf)?;
    /// assert_eq!(arm.scenario().dof(), 6);
    /// assert_eq!(arm.scenario().controller_names().len(), 6);
    /// # Ok(())
    /// # }
    /// ```
    pub fn from_urdf(urdf: UrdfModel) -> Result<Self, SimError> {
        let loaded = urdf.chain();
        let n = loaded.joint_names.len();
        let bad = |j: usize, why: String| SimError::InvalidOption {
            option: "urdf",
            reason: format!("joint `{}`: {why}", loaded.joint_names[j]),
        };
        // The reference.
        let (mut centre, mut amplitude, mut speed_bound) =
            (vec![0.0; n], vec![0.0; n], vec![false; n]);
        for (j, l) in loaded.limits.iter().enumerate() {
            let (lo, hi) = one_turn(l);
            let margin = LIMIT_MARGIN.min(0.1 * (hi - lo));
            let (lo, hi) = (lo + margin, hi - margin);
            if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
                return Err(bad(
                    j,
                    format!("its position limits [{lo}, {hi}] leave no room to move"),
                ));
            }
            centre[j] = milli(0.5 * (lo + hi));
            let mut a = AMPLITUDE_SHARE * 0.5 * (hi - lo);
            if let Some(v) = l.velocity {
                if v.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return Err(bad(j, format!("its velocity limit {v} is not positive")));
                }
                let largest_move = SPEED_SHARE * v * MOVE_TIME / 1.875;
                if 0.5 * largest_move < a {
                    a = 0.5 * largest_move;
                    speed_bound[j] = true;
                }
            }
            amplitude[j] = milli_down(a);
        }
        let waypoint = |k: f64| -> Vec<f64> {
            centre
                .iter()
                .zip(&amplitude)
                .map(|(c, a)| milli(c + k * a))
                .collect()
        };
        let waypoints = vec![
            waypoint(0.0),
            waypoint(1.0),
            waypoint(-1.0),
            waypoint(0.5),
            waypoint(0.0),
        ];
        let reference = MinJerkReference::new(waypoints, vec![MOVE_TIME; 4])?;
        let q0 = reference.waypoints[0].clone();

        // The reference sampled at the paper's sample time.
        let paper = Scenario::paper().into_spec();
        let ts = paper.sample_time;
        let duration = 4.0 * MOVE_TIME;
        let samples = crate::engine::intervals(duration, ts) + 1;
        let (mut q, mut dq, mut ddq) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut q_range = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
        let (mut dq_max, mut ddq_max) = (vec![0.0f64; n], vec![0.0f64; n]);
        let chain = &loaded.chain;
        let mut m_free = vec![f64::INFINITY; n];
        for k in 0..samples {
            reference.sample_into(k as f64 * ts, &mut q, &mut dq, &mut ddq);
            for j in 0..n {
                q_range[j] = (q_range[j].0.min(q[j]), q_range[j].1.max(q[j]));
                dq_max[j] = dq_max[j].max(dq[j].abs());
                ddq_max[j] = ddq_max[j].max(ddq[j].abs());
            }
            let inv = chain
                .inertia(&q)?
                .try_inverse()
                .ok_or_else(|| SimError::InvalidOption {
                    option: "urdf",
                    reason: format!("the inertia matrix is singular at q = {q:?}"),
                })?;
            for (j, m) in m_free.iter_mut().enumerate() {
                *m = m.min(1.0 / inv[(j, j)]);
            }
        }
        let m = chain.inertia(&q0)?;
        let m_start: Vec<f64> = (0..n).map(|j| m[(j, j)]).collect();
        let kv: Vec<f64> = (0..n)
            .map(|j| significant((START_RATE * m_start[j]).min(RATE_CAP * m_free[j]), 3))
            .collect();
        let rate_scale = m_start.iter().copied().fold(f64::INFINITY, f64::min) / PAPER_INERTIA;

        // The input ranges, by input vector.
        let widened = |(lo, hi): (f64, f64), extra: f64| {
            let (c, h) = (0.5 * (lo + hi), 0.6 * (hi - lo));
            [milli(c - h - extra), milli(c + h + extra)]
        };
        let sym = |x: f64| [milli(-x), milli(x)];
        let lewis: Vec<[f64; 2]> = (0..n)
            .map(|_| [-0.1, 0.1])
            .chain((0..n).map(|_| [-0.5, 0.5]))
            .chain(q_range.iter().map(|&r| widened(r, 0.0)))
            .chain(dq_max.iter().map(|&v| sym(1.2 * v)))
            .chain(ddq_max.iter().map(|&v| sym(1.2 * v)))
            .collect();
        let state: Vec<[f64; 2]> = q_range
            .iter()
            .map(|&r| widened(r, 0.1))
            .chain(dq_max.iter().map(|&v| sym(1.2 * v + 0.5)))
            .collect();

        // Friction and actuators from the URDF.
        let of = |f: fn(&JointLimits) -> Option<f64>| -> Vec<f64> {
            loaded.limits.iter().map(|l| f(l).unwrap_or(0.0)).collect()
        };
        let (damping, coulomb) = (of(|l| l.damping), of(|l| l.friction));
        let mut friction = Vec::new();
        if damping.iter().any(|&d| d != 0.0) {
            friction.push(FrictionModel::Viscous(ViscousFriction::new(damping)?));
        }
        if coulomb.iter().any(|&c| c != 0.0) {
            friction.push(FrictionModel::Coulomb(CoulombFriction::new(coulomb)?));
        }
        let friction = match friction.len() {
            0 => FrictionModel::None,
            1 => friction.remove(0),
            _ => FrictionModel::Sum(friction),
        };
        let effort: Option<Vec<f64>> = loaded
            .limits
            .iter()
            .map(|l| l.effort.filter(|e| *e > 0.0))
            .collect();

        let mut spec = paper;
        spec.description = format!(
            "{}: minimum-jerk moves through 5 waypoints, every controller (derived by `sim init`)",
            loaded.robot
        );
        spec.duration = duration;
        spec.plant.model = ModelSpec::Urdf(urdf.clone());
        spec.plant.friction = friction;
        spec.plant.disturbance = crate::engine::DisturbanceModel::None;
        spec.initial_state.q = q0;
        spec.initial_state.dq = vec![0.0; n];
        spec.reference = ReferenceSpec::MinJerk(reference);
        spec.faults = Some(FaultSpec {
            torque_limit: effort,
            error_bound: Some(1.0),
            ..FaultSpec::default()
        });
        spec.sweep = None;
        for c in &mut spec.controllers {
            c.gains.kv = kv.clone();
            c.gains.lambda = vec![40.0; n];
            c.gains.mu = 0.3;
            if let Some(r) = &mut c.rates {
                r.consequents *= rate_scale;
                r.means *= rate_scale;
                r.widths *= rate_scale;
                r.recurrent *= rate_scale;
            }
            let ranges = match c.input {
                Some(InputVector::State) => &state,
                _ => &lewis,
            };
            if let Some(a) = &mut c.approximator {
                *a.ranges_mut() = ranges.clone();
                a.set_n_outputs(n);
            }
        }
        Ok(Self {
            scenario: Scenario::new(spec)?,
            derived: Derived {
                centre,
                amplitude,
                speed_bound,
                m_start,
                m_free,
                rate_scale,
            },
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The scenario as a file to write at `file`: a header stating what was
    /// derived and how, then the TOML, with `plant.model.urdf.path` relative
    /// to `file`'s directory (absolute when no relative path leads there).
    pub fn to_toml_file_text(&self, file: &Path) -> Result<String, SimError> {
        let text = self.scenario.to_toml_string()?;
        let urdf = self
            .scenario
            .plant
            .model
            .urdf()
            .expect("an arm scenario has a URDF plant");
        let path = relative_path(urdf.file(), file.parent().unwrap_or(Path::new(".")));
        let value = toml::Value::String(path.to_string_lossy().into_owned()).to_string();
        // The one `path` key of the `[plant.model.urdf]` table.
        let mut in_urdf = false;
        let mut replaced = false;
        let mut out = String::with_capacity(text.len() + 64);
        for line in text.lines() {
            if line.starts_with('[') {
                in_urdf = line.trim() == "[plant.model.urdf]";
            }
            if in_urdf && !replaced && line.starts_with("path = ") {
                out.push_str(&format!("path = {value}\n"));
                replaced = true;
            } else {
                out.push_str(line);
                out.push('\n');
            }
        }
        if !replaced {
            return Err(SimError::InvalidOption {
                option: "urdf",
                reason: "the written scenario has no `plant.model.urdf.path`".to_owned(),
            });
        }
        Ok(format!("{}\n{out}", self.header()))
    }

    /// The header comment of [`ArmScenario::to_toml_file_text`].
    fn header(&self) -> String {
        let d = &self.derived;
        let s = &self.scenario;
        let u = s
            .plant
            .model
            .urdf()
            .expect("an arm scenario has a URDF plant");
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{}", significant(*x, 3)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let kv = &s.controllers[0].gains.kv;
        let bound: Vec<&str> = u
            .chain()
            .joint_names
            .iter()
            .zip(&d.speed_bound)
            .filter(|(_, b)| **b)
            .map(|(n, _)| n.as_str())
            .collect();
        format!(
            "# {robot} ({n} joints, `{base}` -> `{tip}`): every controller of the paper's\n\
             # comparison, derived from the URDF by `sim init` (sim::spec::arm has the rules).\n\
             #\n\
             # Reference: minimum-jerk moves of {T} s through c, c + a, c - a, c + a/2, c\n\
             # per joint (at rest at each), inside the URDF's position limits (one turn at\n\
             # most) less {margin} at each end, a = {share} of the half-range left or less, so\n\
             # that the peak speed stays within {speed} of the velocity limit{speed_note}.\n\
             #   c = [{c}]\n\
             #   a = [{a}]\n\
             # Gains: Lambda = 40, mu = 0.3; K_v,j = min({r0} s^-1 * M_jj(q(0)), {cap} s^-1 * min_t m_j)\n\
             #   M_jj(q(0)) = [{m0}] kg m^2\n\
             #   min_t m_j  = [{mf}] kg m^2  (m_j = 1 / (M^-1)_jj along the reference)\n\
             #   K_v        = [{kv}]\n\
             # Neural controllers: paper.toml's structures and inputs, its rates times\n\
             # min_j M_jj(q(0)) / {pi} = {scale}; input ranges from the reference by the paper\n\
             # arm's rule. Untuned starting points: tune before judging a scheme (in this\n\
             # project's repository: `cargo xtask arms --scenario FILE --payload KG`).\n",
            robot = u.chain().robot,
            n = s.dof(),
            base = u.chain().base,
            tip = u.chain().tip,
            T = MOVE_TIME,
            margin = LIMIT_MARGIN,
            share = AMPLITUDE_SHARE,
            speed = SPEED_SHARE,
            speed_note = if bound.is_empty() {
                String::new()
            } else {
                format!(" (which sets a for {})", bound.join(", "))
            },
            c = list(&d.centre),
            a = list(&d.amplitude),
            r0 = START_RATE,
            cap = RATE_CAP,
            m0 = list(&d.m_start),
            mf = list(&d.m_free),
            kv = list(kv),
            pi = PAPER_INERTIA,
            scale = significant(d.rate_scale, 6),
        )
    }
}

/// `target` relative to the directory `from` when both can be made absolute
/// (through the current directory), otherwise `target` as it is.
fn relative_path(target: &Path, from: &Path) -> std::path::PathBuf {
    let absolute = |p: &Path| std::path::absolute(p).ok();
    let (Some(t), Some(f)) = (absolute(target), absolute(from)) else {
        return target.to_path_buf();
    };
    let (t, f): (Vec<_>, Vec<_>) = (t.components().collect(), f.components().collect());
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    // Nothing in common but the root: the absolute path says more.
    if common <= 1 {
        return t.iter().collect();
    }
    let mut out = std::path::PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_to_the_common_directory() {
        let p = relative_path(Path::new("/a/b/robots/x.urdf"), Path::new("/a/b/scen"));
        assert_eq!(p, Path::new("../robots/x.urdf"));
        let p = relative_path(Path::new("/a/x.urdf"), Path::new("/a"));
        assert_eq!(p, Path::new("x.urdf"));
        let p = relative_path(Path::new("/tmp/x.urdf"), Path::new("/work/s"));
        assert_eq!(p, Path::new("/tmp/x.urdf"));
    }

    #[test]
    fn rounding_keeps_the_stated_digits() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(significant(31.04, 3), 31.0));
        assert!(close(significant(0.008514, 3), 0.00851));
        assert!(close(milli(-1.2344), -1.234));
        assert!(close(milli_down(1.2349), 1.234));
    }
}
