//! The second multi-output reading of the paper: one complete network per
//! output.
//!
//! Eqs. (17) and (22)–(24) are written for a single output. The networks of
//! this crate read them for `n_o` outputs as **one** network whose receptive
//! fields (means and widths) are shared by all outputs, with one consequent
//! set per output. [`PerOutput`] is the other reading: `n_o` independent
//! single-output networks, each with its own means, widths and consequents
//! (and, for the recurrent CMAC, its own memory), evaluated on the same input.
//!
//! Its flat θ is laid out group by group, each group the concatenation of
//! that group over the outputs: for a TFCMAC `[p_0 … p_{n_o−1}, m_0 …, v_0 …]`.
//! The consequent block therefore has the layout of a shared network with
//! `n_o` outputs (`(o · n_rules + l) · n_terms + t`), so adaptive laws that
//! scale consequents per rule apply unchanged.

use crate::core::{ApproxWorkspace, check_len};
use crate::{Approximator, FcmacError, ParamGroup};

/// Where one parameter group of the parts lies in the composite θ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Block {
    /// Start of the group in the composite θ (output 0's share).
    start: usize,
    /// Length of the group in one part.
    len: usize,
    /// Start of the group in a part's θ.
    part_start: usize,
}

/// One complete single-output network per output (see the module docs),
/// itself an [`Approximator`] with `n_o = parts.len()` outputs.
///
/// # Example
///
/// ```
/// use fcmac::{Approximator, ConsequentForm, Init, PerOutput, Tfcmac, TfcmacSpec};
///
/// let spec = TfcmacSpec {
///     ranges: vec![[-1.0, 1.0]; 2],
///     layers: 2,
///     blocks: 3,
///     n_outputs: 1,
///     width_scale: 1.0,
///     consequent: ConsequentForm::Affine,
///     init: Init::Zeros,
/// };
/// let net = PerOutput::new(vec![Tfcmac::from_spec(&spec)?, Tfcmac::from_spec(&spec)?])?;
/// assert_eq!(net.n_outputs(), 2);
/// // Each output has its own means and widths: twice the parameters of one part.
/// assert_eq!(net.n_params(), 2 * net.parts()[0].n_params());
/// # Ok::<(), fcmac::FcmacError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PerOutput<A> {
    parts: Vec<A>,
    theta: Vec<f64>,
    groups: Vec<ParamGroup>,
    blocks: Vec<Block>,
    part_len: usize,
    /// A part's θ, for `set_params` and roll-backs (which get no workspace).
    scratch: Vec<f64>,
}

impl<A: Approximator> PerOutput<A> {
    /// Combines single-output networks of one layout (the same inputs, rules
    /// and parameter groups) into one network with an output per part.
    ///
    /// # Errors
    /// [`FcmacError::InvalidSpec`] for no parts, a part with more than one
    /// output, or parameter groups that do not partition θ;
    /// [`FcmacError::DimensionMismatch`] for parts of different layouts.
    pub fn new(parts: Vec<A>) -> Result<Self, FcmacError> {
        let first = parts.first().ok_or(FcmacError::InvalidSpec {
            field: "parts".into(),
            value: 0.0,
            reason: "at least one part (one output) is required",
        })?;
        for (o, p) in parts.iter().enumerate() {
            if p.n_outputs() != 1 {
                return Err(FcmacError::InvalidSpec {
                    field: format!("parts[{o}].n_outputs"),
                    value: p.n_outputs() as f64,
                    reason: "each part must have exactly one output",
                });
            }
            for (what, expected, got) in [
                ("part inputs", first.n_inputs(), p.n_inputs()),
                ("part rules", first.n_rules(), p.n_rules()),
                ("part parameters", first.n_params(), p.n_params()),
                (
                    "part parameter groups",
                    first.param_groups().len(),
                    p.param_groups().len(),
                ),
            ] {
                if expected != got {
                    return Err(FcmacError::DimensionMismatch {
                        what,
                        expected,
                        got,
                    });
                }
            }
            if p.param_groups() != first.param_groups() {
                return Err(FcmacError::InvalidSpec {
                    field: format!("parts[{o}]"),
                    value: o as f64,
                    reason: "parameter groups differ from those of parts[0]",
                });
            }
        }
        let n = parts.len();
        let part_len = first.n_params();
        let covered: usize = first.param_groups().iter().map(|g| g.range.len()).sum();
        let in_bounds = first.param_groups().iter().all(|g| g.range.end <= part_len);
        if covered != part_len || !in_bounds {
            return Err(FcmacError::InvalidSpec {
                field: "parts[0].param_groups".into(),
                value: covered as f64,
                reason: "the parameter groups must partition θ",
            });
        }
        let mut groups = Vec::with_capacity(first.param_groups().len());
        let mut blocks = Vec::with_capacity(groups.capacity());
        let mut start = 0;
        for g in first.param_groups() {
            let len = g.range.len();
            blocks.push(Block {
                start,
                len,
                part_start: g.range.start,
            });
            groups.push(ParamGroup {
                kind: g.kind,
                range: start..start + n * len,
            });
            start += n * len;
        }
        let mut net = Self {
            parts,
            theta: vec![0.0; n * part_len],
            groups,
            blocks,
            part_len,
            scratch: vec![0.0; part_len],
        };
        net.gather_all();
        Ok(net)
    }

    /// The single-output networks, output by output.
    pub fn parts(&self) -> &[A] {
        &self.parts
    }

    /// Copies every part's θ into the composite θ.
    fn gather_all(&mut self) {
        for o in 0..self.parts.len() {
            let src = self.parts[o].params();
            for b in &self.blocks {
                let at = b.start + o * b.len;
                self.theta[at..at + b.len]
                    .copy_from_slice(&src[b.part_start..b.part_start + b.len]);
            }
        }
    }

    /// Writes part `o`'s share of the composite vector `flat` into `out`
    /// (a part's layout).
    fn scatter_part(&self, o: usize, flat: &[f64], out: &mut [f64]) {
        for b in &self.blocks {
            let at = b.start + o * b.len;
            out[b.part_start..b.part_start + b.len].copy_from_slice(&flat[at..at + b.len]);
        }
    }

    /// Part `o`'s share of a part-layout vector `part` into the composite
    /// vector `flat`.
    fn gather_part(&self, o: usize, part: &[f64], flat: &mut [f64]) {
        for b in &self.blocks {
            let at = b.start + o * b.len;
            flat[at..at + b.len].copy_from_slice(&part[b.part_start..b.part_start + b.len]);
        }
    }

    /// The part workspaces and scratch of `ws`, rejecting one of another
    /// network.
    fn split<'w>(
        &self,
        ws: &'w mut ApproxWorkspace,
    ) -> Result<(&'w mut [ApproxWorkspace], &'w mut [f64]), FcmacError> {
        let (parts, scratch) = ws.parts_and_scratch();
        if parts.len() != self.parts.len() || scratch.len() < self.part_len {
            return Err(FcmacError::DimensionMismatch {
                what: "workspace",
                expected: self.parts.len(),
                got: parts.len(),
            });
        }
        Ok((parts, scratch))
    }

    /// Restores parts `0..k` to the composite θ (after part `k` refused a
    /// change).
    #[cold]
    fn roll_back(&mut self, k: usize) {
        let mut old = std::mem::take(&mut self.scratch);
        for o in 0..k {
            self.scatter_part(o, &self.theta, &mut old);
            // `old` is the θ the part held before: valid by construction.
            let restored = self.parts[o].set_params(&old);
            debug_assert!(restored.is_ok());
        }
        self.scratch = old;
    }
}

impl<A: Approximator> Approximator for PerOutput<A> {
    fn n_inputs(&self) -> usize {
        self.parts[0].n_inputs()
    }
    fn n_outputs(&self) -> usize {
        self.parts.len()
    }
    fn n_rules(&self) -> usize {
        self.parts[0].n_rules()
    }
    fn params(&self) -> &[f64] {
        &self.theta
    }
    fn param_groups(&self) -> &[ParamGroup] {
        &self.groups
    }
    fn workspace(&self) -> ApproxWorkspace {
        let parts = self.parts.iter().map(Approximator::workspace).collect();
        ApproxWorkspace::of_parts(parts, self.part_len)
    }
    fn evaluate_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        y: &mut [f64],
    ) -> Result<(), FcmacError> {
        check_len("y", self.parts.len(), y.len())?;
        let (wss, _) = self.split(ws)?;
        for ((p, w), yo) in self.parts.iter().zip(wss).zip(y.chunks_exact_mut(1)) {
            p.evaluate_into(w, x, yo)?;
        }
        Ok(())
    }
    fn vjp_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        c: &[f64],
        grad: &mut [f64],
    ) -> Result<(), FcmacError> {
        check_len("c", self.parts.len(), c.len())?;
        check_len("grad", self.theta.len(), grad.len())?;
        let (wss, scratch) = self.split(ws)?;
        let g = &mut scratch[..self.part_len];
        for (o, (p, w)) in self.parts.iter().zip(wss).enumerate() {
            p.vjp_into(w, x, &c[o..=o], g)?;
            self.gather_part(o, g, grad);
        }
        Ok(())
    }
    fn set_params(&mut self, theta: &[f64]) -> Result<(), FcmacError> {
        check_len("theta", self.theta.len(), theta.len())?;
        let mut part = std::mem::take(&mut self.scratch);
        let mut result = Ok(());
        for o in 0..self.parts.len() {
            self.scatter_part(o, theta, &mut part);
            if let Err(e) = self.parts[o].set_params(&part) {
                result = Err((o, e));
                break;
            }
        }
        self.scratch = part;
        match result {
            Ok(()) => {
                self.theta.copy_from_slice(theta);
                Ok(())
            }
            Err((o, e)) => {
                self.roll_back(o);
                Err(e)
            }
        }
    }
    fn apply_step(&mut self, ws: &mut ApproxWorkspace, step: &[f64]) -> Result<(), FcmacError> {
        check_len("step", self.theta.len(), step.len())?;
        let n = self.parts.len();
        let (wss, scratch) = self.split(ws)?;
        let s = &mut scratch[..self.part_len];
        for o in 0..n {
            self.scatter_part(o, step, s);
            if let Err(e) = self.parts[o].apply_step(&mut wss[o], s) {
                self.roll_back(o);
                return Err(e);
            }
        }
        self.gather_all();
        Ok(())
    }
    fn advance(&mut self, ws: &ApproxWorkspace) {
        let wss = ws.parts();
        for (o, p) in self.parts.iter_mut().enumerate() {
            // A workspace of another network carries no firing of this one:
            // the part then clears its memory, as a network of its own does.
            p.advance(wss.get(o).unwrap_or(ws));
        }
    }
    fn reset_state(&mut self) {
        for p in &mut self.parts {
            p.reset_state();
        }
    }
}
