//! The shared Gaussian receptive-field network behind all four approximators.
//!
//! Every approximator of this crate is a special case of
//!
//! ```text
//! z_il = X_i + μ_il(t−T) · wʳ_il        (recurrent only; otherwise z_il = X_i)
//! F_il = (z_il − m_il) / v_il
//! r_l  = exp(−Σ_i F_il²)
//! y_o  = Σ_l r_l · Σ_t p_olt φ_t(X)
//! ```
//!
//! with φ(X) = `[1]` (singleton), `[X_1 … X_ni]` (paper TSK) or
//! `[1, X_1 … X_ni]` (affine TSK). Only this module holds numeric kernels.

use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{FcmacError, ParamGroup, ParamKind};

/// What the consequent of a rule multiplies (internal; the public TFCMAC form
/// is [`crate::ConsequentForm`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Terms {
    /// φ = [1]: one weight per rule and output.
    Constant,
    /// φ = X (Eq. (15)/(16), paper-literal).
    Linear,
    /// φ = [1, X]; term 0 is the constant.
    Affine,
}

impl Terms {
    pub(crate) fn count(self, n_i: usize) -> usize {
        match self {
            Terms::Constant => 1,
            Terms::Linear => n_i,
            Terms::Affine => n_i + 1,
        }
    }
}

/// Where the means or widths live: in θ (adaptive) or outside it (fixed).
#[derive(Debug, Clone, PartialEq)]
enum Store {
    Theta(Range<usize>),
    Fixed(Vec<f64>),
}

/// The shape a workspace is allocated for: two networks with equal layouts
/// can share one [`ApproxWorkspace`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Layout {
    n_i: usize,
    n_o: usize,
    n_l: usize,
    n_t: usize,
    n_theta: usize,
    /// Adaptive widths in θ (`n_l · n_i`) or none (`0`).
    n_cand_inv: usize,
    /// Part workspaces of a composite network ([`crate::PerOutput`]); `0`
    /// for a network of its own.
    parts: usize,
}

/// Which state of which network a workspace's contents belong to: the
/// network instance and a count (of its changes of θ and memory, or of its
/// resets).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    id: u64,
    count: u64,
}

/// A stamp no network has: a workspace that has computed nothing yet.
const NO_STAMP: Stamp = Stamp { id: 0, count: 0 };

/// Source of [`InstanceId`]s (never 0).
static IDS: AtomicU64 = AtomicU64::new(1);

/// The identity of one network instance, unique in the process: fresh on
/// construction and on clone (a clone is a network of its own, whose
/// changes are counted apart from the original's).
#[derive(Debug)]
struct InstanceId(u64);

impl InstanceId {
    fn fresh() -> Self {
        Self(IDS.fetch_add(1, Ordering::Relaxed))
    }
}

impl Clone for InstanceId {
    fn clone(&self) -> Self {
        Self::fresh()
    }
}

/// Scratch memory of the networks of this crate: the forward pass (`F`, `r`,
/// `φ`, the rule outputs `w`) cached for the VJP that follows an evaluation,
/// the VJP's per-rule scales, and the candidate θ of a validated step.
///
/// Get one from [`crate::Approximator::workspace`] (allocated once, then
/// reused: no evaluation allocates) and pass it to every call of the
/// network that computes something. It holds no parameters and no state
/// of the network: any workspace of the same layout (inputs, outputs, rules,
/// terms and parameter groups) gives the same bits. A workspace that does
/// not fit is rejected with [`FcmacError::DimensionMismatch`]
/// (`what: "workspace"`).
#[derive(Debug, Clone)]
pub struct ApproxWorkspace {
    layout: Layout,
    /// F_il, rule-major.
    f: Vec<f64>,
    /// r_l.
    r: Vec<f64>,
    /// φ_t(X).
    phi: Vec<f64>,
    /// Candidate θ for validated steps.
    cand: Vec<f64>,
    /// Candidate 1 / v_il for validated steps (adaptive widths only).
    cand_inv: Vec<f64>,
    /// Per-rule VJP scale 2 g_l r_l.
    gs: Vec<f64>,
    /// `gs_l F_il`, rule-major (the fused step's common factor of the means,
    /// widths and recurrent gradients).
    sf: Vec<f64>,
    /// The X of the last `forward` (valid while `fwd` is).
    x: Vec<f64>,
    /// The network state (`Core::state`) whose `forward(x)` `f`, `r` and
    /// `phi` hold ([`NO_STAMP`]: none).
    fwd: Stamp,
    /// w_ol = Σ_t p_olt φ_t of the last evaluation, output-major.
    w: Vec<f64>,
    /// Whether `w` belongs to the forward pass held.
    w_ok: bool,
    /// The network run (`Core::run`) in which `f` was computed
    /// ([`NO_STAMP`]: none): what [`Core::advance`] may move into the
    /// recurrent memory.
    last_run: Stamp,
    /// One workspace per part of a composite network ([`crate::PerOutput`]);
    /// empty otherwise.
    parts: Vec<ApproxWorkspace>,
}

impl ApproxWorkspace {
    /// The workspace of a composite network: one workspace per part, and
    /// `n_theta` entries of scratch (in `cand`) for gathering a part's share
    /// of a flat vector. No network of its own accepts it.
    pub(crate) fn of_parts(parts: Vec<ApproxWorkspace>, n_theta: usize) -> Self {
        let first = parts.first().map(|p| p.layout).unwrap_or(Layout {
            n_i: 0,
            n_o: 0,
            n_l: 0,
            n_t: 0,
            n_theta: 0,
            n_cand_inv: 0,
            parts: 0,
        });
        Self {
            layout: Layout {
                n_o: parts.len(),
                n_theta,
                parts: parts.len(),
                ..first
            },
            f: Vec::new(),
            r: Vec::new(),
            phi: Vec::new(),
            cand: vec![0.0; n_theta],
            cand_inv: Vec::new(),
            gs: Vec::new(),
            sf: Vec::new(),
            x: Vec::new(),
            fwd: NO_STAMP,
            w: Vec::new(),
            w_ok: false,
            last_run: NO_STAMP,
            parts,
        }
    }

    /// The part workspaces and the scratch of a composite workspace
    /// ([`ApproxWorkspace::of_parts`]; both empty for any other).
    pub(crate) fn parts_and_scratch(&mut self) -> (&mut [ApproxWorkspace], &mut [f64]) {
        if self.layout.parts == 0 {
            (&mut [], &mut [])
        } else {
            (&mut self.parts, &mut self.cand)
        }
    }

    /// The part workspaces of a composite workspace (empty for any other).
    pub(crate) fn parts(&self) -> &[ApproxWorkspace] {
        &self.parts
    }
}

/// The parameter step of one adaptation, for
/// [`crate::Approximator::adapt_fused`]: the forward-Euler step of the
/// gradient law
///
/// ```text
/// s_k = (scale · η_g) · Γ_l · (d_k − c θ_k)   (consequents; Γ_l of the rule of entry k)
/// s_k = (scale · η_g) · (d_k − c θ_k)         (recurrent weights)
/// s_k = (scale · η_g) · d_k                   (means, widths)
/// ```
///
/// with `d = (∂y/∂θ)ᵀ c` and `c` the leakage coefficient, then projected
/// as `Π(θ_k + s_k) − θ_k` when `bound` or `floor` is set (the box
/// `[−bound, bound]` on every entry, then `max(·, floor)` on the widths),
/// and applied as `θ_k + s_k`. The operations, in this order, are those of
/// `adaptive_control::AdaptationLaw`, which is what the fused kernel
/// replaces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRule<'a> {
    /// The factor of every rate (the controller period `T_s`).
    pub scale: f64,
    /// `η` of the consequents / output weights.
    pub consequents: f64,
    /// `η` of the means.
    pub means: f64,
    /// `η` of the widths.
    pub widths: f64,
    /// `η` of the recurrent weights.
    pub recurrent: f64,
    /// `Γ_l` per rule on the consequents (length `n_rules`).
    pub gamma: &'a [f64],
    /// The leakage coefficient `c` (consequents and recurrent weights).
    pub leakage: f64,
    /// The box bound of the projection, if any.
    pub bound: Option<f64>,
    /// The width floor of the projection, if any.
    pub floor: Option<f64>,
}

/// Numeric core: the generic Gaussian receptive-field network (the model:
/// parameters, structure, values derived from θ, and the recurrent memory).
#[derive(Debug, Clone)]
pub(crate) struct Core {
    n_i: usize,
    n_o: usize,
    n_l: usize,
    terms: Terms,
    n_t: usize,
    theta: Vec<f64>,
    groups: Vec<ParamGroup>,
    cons: Range<usize>,
    means: Store,
    widths: Store,
    rec: Option<Range<usize>>,
    /// The recurrent memory μ_il(t−T): membership values of the previous
    /// time step (recurrent only; dynamic state of the network, not scratch).
    memory: Vec<f64>,
    /// 1 / v_il, refreshed whenever the widths change (no division in the
    /// hot paths).
    inv_w: Vec<f64>,
    /// `Σ θ_k²` by [`crate::sum_of_squares`], kept in step with θ.
    sq_norm: f64,
    /// This network instance.
    id: InstanceId,
    /// Counts the changes of θ and of the memory: with `id`, the state a
    /// workspace's cached forward pass belongs to.
    version: u64,
    /// Counts the resets of the recurrent memory: with `id`, the run whose
    /// firing [`Core::advance`] may move into the memory.
    epoch: u64,
    layout: Layout,
}

/// Construction parameters of [`Core`].
pub(crate) struct CoreParts {
    pub(crate) n_i: usize,
    pub(crate) n_o: usize,
    pub(crate) terms: Terms,
    pub(crate) means: Vec<f64>,
    pub(crate) widths: Vec<f64>,
    pub(crate) consequents: Vec<f64>,
    pub(crate) adaptive_means: bool,
    pub(crate) adaptive_widths: bool,
    /// Recurrent weights (rule-major like the means), if recurrent.
    pub(crate) recurrent: Option<Vec<f64>>,
}

/// `Σ a_k b_k` with four independent accumulators (the single-chain sum is
/// latency-bound; this is what makes the consequent contraction fast).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// A sufficient flag for `x` or `y` not finite, in two floating-point
/// operations and a compare (`(x + y) · 0` is `±0` when the sum is finite, NaN
/// otherwise; a non-finite `x` or `y` makes the sum non-finite, and a false
/// alarm from an overflowing sum only costs the full scan). It vectorises
/// without the 64-bit integer compares of `is_finite` (SSE2 has none).
#[inline(always)]
fn either_non_finite(x: f64, y: f64) -> bool {
    (x + y) * 0.0 != 0.0
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), FcmacError> {
    // Branch-free scan first (vectorises); locate the entry only on failure.
    if !v.iter().fold(false, |bad, x| bad | !x.is_finite()) {
        return Ok(());
    }
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(FcmacError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn check_widths(v: &[f64]) -> Result<(), FcmacError> {
    match v.iter().position(|w| !(w.is_finite() && *w > 0.0)) {
        Some(k) => Err(FcmacError::InvalidSpec {
            field: format!("widths[{k}]"),
            value: v[k],
            reason: "widths must be finite and positive",
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), FcmacError> {
    if expected == got {
        Ok(())
    } else {
        Err(FcmacError::DimensionMismatch {
            what,
            expected,
            got,
        })
    }
}

impl Core {
    pub(crate) fn new(p: CoreParts) -> Result<Self, FcmacError> {
        if p.n_i == 0 {
            return Err(FcmacError::InvalidSpec {
                field: "n_inputs".into(),
                value: 0.0,
                reason: "at least one input is required",
            });
        }
        if p.n_o == 0 {
            return Err(FcmacError::InvalidSpec {
                field: "n_outputs".into(),
                value: 0.0,
                reason: "at least one output is required",
            });
        }
        if p.means.is_empty() || !p.means.len().is_multiple_of(p.n_i) {
            return Err(FcmacError::InvalidSpec {
                field: "means".into(),
                value: p.means.len() as f64,
                reason: "length must be a positive multiple of n_inputs (n_rules · n_inputs)",
            });
        }
        let n_l = p.means.len() / p.n_i;
        let n_t = p.terms.count(p.n_i);
        check_len("widths", n_l * p.n_i, p.widths.len())?;
        check_len("consequents", p.n_o * n_l * n_t, p.consequents.len())?;
        check_finite("means", &p.means)?;
        check_widths(&p.widths)?;
        check_finite("consequents", &p.consequents)?;
        if let Some(wr) = &p.recurrent {
            check_len("recurrent_weights", n_l * p.n_i, wr.len())?;
            check_finite("recurrent_weights", wr)?;
        }

        let mut theta = Vec::new();
        let mut groups = Vec::new();
        let mut push = |kind: ParamKind, v: &[f64]| -> Range<usize> {
            let start = theta.len();
            theta.extend_from_slice(v);
            let range = start..theta.len();
            groups.push(ParamGroup {
                kind,
                range: range.clone(),
            });
            range
        };
        let cons = push(ParamKind::Consequents, &p.consequents);
        let means = if p.adaptive_means {
            Store::Theta(push(ParamKind::Means, &p.means))
        } else {
            Store::Fixed(p.means)
        };
        let widths = if p.adaptive_widths {
            Store::Theta(push(ParamKind::Widths, &p.widths))
        } else {
            Store::Fixed(p.widths)
        };
        let rec = p
            .recurrent
            .as_ref()
            .map(|wr| push(ParamKind::RecurrentWeights, wr));
        let n_mem = n_l * p.n_i;
        let mem = if rec.is_some() { n_mem } else { 0 };
        let n_theta = theta.len();
        let sq_norm = crate::sum_of_squares(&theta);
        let n_cand_inv = if p.adaptive_widths { n_mem } else { 0 };
        let mut core = Core {
            n_i: p.n_i,
            n_o: p.n_o,
            n_l,
            terms: p.terms,
            n_t,
            theta,
            groups,
            cons,
            means,
            widths,
            rec,
            memory: vec![0.0; mem],
            inv_w: vec![0.0; n_mem],
            sq_norm,
            id: InstanceId::fresh(),
            version: 0,
            epoch: 0,
            layout: Layout {
                n_i: p.n_i,
                n_o: p.n_o,
                n_l,
                n_t,
                n_theta,
                n_cand_inv,
                parts: 0,
            },
        };
        core.refresh_inv();
        Ok(core)
    }

    /// A workspace for this network (and every network of the same layout).
    pub(crate) fn workspace(&self) -> ApproxWorkspace {
        let Layout {
            n_i,
            n_o,
            n_l,
            n_t,
            n_theta,
            n_cand_inv,
            parts: _,
        } = self.layout;
        ApproxWorkspace {
            layout: self.layout,
            f: vec![0.0; n_l * n_i],
            r: vec![0.0; n_l],
            phi: vec![0.0; n_t],
            cand: vec![0.0; n_theta],
            cand_inv: vec![0.0; n_cand_inv],
            gs: vec![0.0; n_l],
            sf: vec![0.0; n_l * n_i],
            x: vec![0.0; n_i],
            fwd: NO_STAMP,
            w: vec![0.0; n_o * n_l],
            w_ok: false,
            last_run: NO_STAMP,
            parts: Vec::new(),
        }
    }

    /// Rejects a workspace allocated for another layout.
    #[inline]
    fn check_ws(&self, ws: &ApproxWorkspace) -> Result<(), FcmacError> {
        if ws.layout == self.layout {
            Ok(())
        } else {
            Err(self.ws_mismatch(ws))
        }
    }

    /// The error for a workspace of another layout: the first dimension
    /// that differs, as `expected` (this network) and `got` (the workspace)
    /// of `what: "workspace"`.
    #[cold]
    fn ws_mismatch(&self, ws: &ApproxWorkspace) -> FcmacError {
        let (a, b) = (self.layout, ws.layout);
        let (expected, got) = [
            (a.n_i, b.n_i),
            (a.n_o, b.n_o),
            (a.n_l, b.n_l),
            (a.n_t, b.n_t),
            (a.n_theta, b.n_theta),
            (a.n_cand_inv, b.n_cand_inv),
            (a.parts, b.parts),
        ]
        .into_iter()
        .find(|(e, g)| e != g)
        .unwrap_or((0, 0));
        FcmacError::DimensionMismatch {
            what: "workspace",
            expected,
            got,
        }
    }

    /// Recomputes `inv_w` from the widths.
    fn refresh_inv(&mut self) {
        let widths: &[f64] = match &self.widths {
            Store::Theta(r) => &self.theta[r.clone()],
            Store::Fixed(v) => v,
        };
        for (q, w) in self.inv_w.iter_mut().zip(widths) {
            *q = 1.0 / w;
        }
    }

    pub(crate) fn n_inputs(&self) -> usize {
        self.n_i
    }
    pub(crate) fn n_outputs(&self) -> usize {
        self.n_o
    }
    pub(crate) fn n_rules(&self) -> usize {
        self.n_l
    }
    pub(crate) fn n_terms(&self) -> usize {
        self.n_t
    }
    pub(crate) fn params(&self) -> &[f64] {
        &self.theta
    }
    /// `Σ θ_k²` by [`crate::sum_of_squares`] (cached; see [`crate::Approximator::param_norm_squared`]).
    pub(crate) fn param_norm_squared(&self) -> f64 {
        self.sq_norm
    }
    pub(crate) fn param_groups(&self) -> &[ParamGroup] {
        &self.groups
    }
    pub(crate) fn consequents(&self) -> &[f64] {
        &self.theta[self.cons.clone()]
    }
    pub(crate) fn means(&self) -> &[f64] {
        match &self.means {
            Store::Theta(r) => &self.theta[r.clone()],
            Store::Fixed(v) => v,
        }
    }
    pub(crate) fn widths(&self) -> &[f64] {
        match &self.widths {
            Store::Theta(r) => &self.theta[r.clone()],
            Store::Fixed(v) => v,
        }
    }
    pub(crate) fn recurrent_weights(&self) -> &[f64] {
        match &self.rec {
            Some(r) => &self.theta[r.clone()],
            None => &[],
        }
    }
    /// μ(t−T), the recurrent memory (empty when not recurrent).
    pub(crate) fn memory(&self) -> &[f64] {
        &self.memory
    }

    fn check_x(&self, x: &[f64]) -> Result<(), FcmacError> {
        check_len("x", self.n_i, x.len())?;
        check_finite("x", x)
    }

    /// Marks θ or the recurrent memory changed: every workspace's cached
    /// forward pass of this network is stale.
    #[inline]
    fn invalidate(&mut self) {
        self.version += 1;
    }

    /// The present state of θ and the memory.
    #[inline]
    fn state(&self) -> Stamp {
        Stamp {
            id: self.id.0,
            count: self.version,
        }
    }

    /// The present run (since construction or the last reset).
    #[inline]
    fn run(&self) -> Stamp {
        Stamp {
            id: self.id.0,
            count: self.epoch,
        }
    }

    /// Computes F_il and r_l into the workspace, and φ(X); reuses them
    /// when X is bitwise the X of the last pass of `ws`, made for this
    /// network with nothing changed since (an evaluation followed by a VJP
    /// at the same input computes the exponentials once; the values are the
    /// same bits either way).
    fn forward(&self, ws: &mut ApproxWorkspace, x: &[f64]) {
        ws.last_run = self.run();
        if ws.fwd == self.state()
            && ws.x.len() == x.len()
            && ws.x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        {
            return;
        }
        ws.w_ok = false;
        ws.x.copy_from_slice(x);
        ws.fwd = self.state();
        struct Pass<'a> {
            core: &'a Core,
            ws: &'a mut ApproxWorkspace,
            x: &'a [f64],
        }
        impl crate::Kernel for Pass<'_> {
            type Output = ();
            #[inline(always)]
            fn run(self) {
                self.core.forward_pass(self.ws, self.x);
            }
        }
        crate::widest(Pass { core: self, ws, x });
    }

    /// The memberships and `φ(X)` of [`Core::forward`], computed.
    #[inline(always)]
    fn forward_pass(&self, ws: &mut ApproxWorkspace, x: &[f64]) {
        let n_i = self.n_i;
        let means: &[f64] = match &self.means {
            Store::Theta(r) => &self.theta[r.clone()],
            Store::Fixed(v) => v,
        };
        let wr: &[f64] = match &self.rec {
            Some(r) => &self.theta[r.clone()],
            None => &[],
        };
        let f_all = &mut ws.f[..self.n_l * n_i];
        let means = &means[..f_all.len()];
        let inv = &self.inv_w[..f_all.len()];
        if wr.is_empty() {
            let x = &x[..n_i];
            let rows = f_all
                .chunks_exact_mut(n_i)
                .zip(means.chunks_exact(n_i))
                .zip(inv.chunks_exact(n_i))
                .zip(ws.r.iter_mut());
            for (((f, m), q), r) in rows {
                let (f, m, q) = (&mut f[..n_i], &m[..n_i], &q[..n_i]);
                let mut s = 0.0;
                for k in 0..n_i {
                    let v = (x[k] - m[k]) * q[k];
                    f[k] = v;
                    s += v * v;
                }
                *r = (-s).exp();
            }
        } else {
            let wr = &wr[..f_all.len()];
            let prev = &self.memory[..f_all.len()];
            for (l, r) in ws.r.iter_mut().enumerate() {
                let mut s = 0.0;
                for i in 0..n_i {
                    let idx = l * n_i + i;
                    let z = x[i] + prev[idx] * wr[idx];
                    let f = (z - means[idx]) * inv[idx];
                    f_all[idx] = f;
                    s += f * f;
                }
                *r = (-s).exp();
            }
        }
        match self.terms {
            Terms::Constant => ws.phi[0] = 1.0,
            Terms::Linear => ws.phi.copy_from_slice(x),
            Terms::Affine => {
                ws.phi[0] = 1.0;
                ws.phi[1..].copy_from_slice(x);
            }
        }
    }

    pub(crate) fn evaluate_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        y: &mut [f64],
    ) -> Result<(), FcmacError> {
        self.check_ws(ws)?;
        self.check_x(x)?;
        check_len("y", self.n_o, y.len())?;
        self.forward(ws, x);
        struct Pass<'a> {
            core: &'a Core,
            ws: &'a mut ApproxWorkspace,
            y: &'a mut [f64],
        }
        impl crate::Kernel for Pass<'_> {
            type Output = ();
            #[inline(always)]
            fn run(self) {
                self.core.contract(self.ws, self.y);
            }
        }
        crate::widest(Pass { core: self, ws, y });
        ws.w_ok = true;
        check_finite("y", y)
    }

    /// `w_ol = Σ_t p_olt φ_t` into `ws.w` and `y_o = Σ_l w_ol r_l`, from the
    /// forward pass in `ws`.
    #[inline(always)]
    fn contract(&self, ws: &mut ApproxWorkspace, y: &mut [f64]) {
        let p = &self.theta[self.cons.clone()];
        let (n_l, n_t) = (self.n_l, self.n_t);
        let (phi, r) = (&ws.phi[..n_t], &ws.r[..n_l]);
        let outputs = y
            .iter_mut()
            .zip(p.chunks_exact(n_l * n_t))
            .zip(ws.w.chunks_exact_mut(n_l));
        for ((yo, po), wo) in outputs {
            let mut acc = 0.0;
            for ((pl, w), &rl) in po.chunks_exact(n_t).zip(wo.iter_mut()).zip(r) {
                let v = dot(pl, phi);
                *w = v;
                acc += v * rl;
            }
            *yo = acc;
        }
    }

    pub(crate) fn vjp_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        c: &[f64],
        grad: &mut [f64],
    ) -> Result<(), FcmacError> {
        self.check_ws(ws)?;
        self.check_x(x)?;
        check_len("c", self.n_o, c.len())?;
        check_finite("c", c)?;
        check_len("grad", self.theta.len(), grad.len())?;
        self.forward(ws, x);
        let (n_i, n_l, n_t) = (self.n_i, self.n_l, self.n_t);
        // Finiteness of the gradient without a second pass over it: `bad`
        // collects a sufficient condition for a non-finite entry, and only
        // then is `grad` scanned (so the error, index and value are those of
        // the full scan, and a false alarm costs one scan).
        let mut bad = false;
        // Consequents: ∂y_o/∂p_olt = r_l φ_t. φ is finite (x is checked), so
        // an entry `c_o r_l · φ_t` is non-finite only if `c_o r_l` is or the
        // product overflows; rounding is monotone, so
        // `|c_o r_l| · max_t |φ_t|` finite rules both out for the block.
        let phi_max = ws.phi.iter().fold(0.0f64, |m, p| m.max(p.abs()));
        let cons = self.cons.clone();
        for o in 0..self.n_o {
            for l in 0..n_l {
                let base = cons.start + (o * n_l + l) * n_t;
                let cr = c[o] * ws.r[l];
                bad |= !(cr.abs() * phi_max).is_finite();
                for (gt, ph) in grad[base..base + n_t].iter_mut().zip(&ws.phi) {
                    *gt = cr * ph;
                }
            }
        }
        // Antecedent groups: g_l = Σ_o c_o w_ol = ∂(cᵀy)/∂r_l. θ holds the
        // groups in the order consequents, means, widths, recurrent weights,
        // each present or not; split the rest of `grad` accordingly.
        let n_mem = n_l * n_i;
        let has_m = matches!(self.means, Store::Theta(_));
        let has_v = matches!(self.widths, Store::Theta(_));
        let has_r = self.rec.is_some();
        if has_m || has_v || has_r {
            let p = &self.theta[cons.clone()];
            // s_l = 2 g_l r_l, so that ∂(cᵀy)/∂m_il = s_l F_il / v_il.
            for l in 0..n_l {
                let mut g = 0.0;
                for o in 0..self.n_o {
                    let w = if ws.w_ok {
                        ws.w[o * n_l + l]
                    } else {
                        let base = (o * n_l + l) * n_t;
                        dot(&p[base..base + n_t], &ws.phi)
                    };
                    g += c[o] * w;
                }
                ws.gs[l] = 2.0 * g * ws.r[l];
            }
            let rest = &mut grad[cons.end..];
            let (gm, rest) = rest.split_at_mut(if has_m { n_mem } else { 0 });
            let (gv, rest) = rest.split_at_mut(if has_v { n_mem } else { 0 });
            let gw = &mut rest[..if has_r { n_mem } else { 0 }];
            let rows =
                ws.f.chunks_exact(n_i)
                    .zip(self.inv_w.chunks_exact(n_i))
                    .zip(&ws.gs)
                    .enumerate();
            for (l, ((f, q), &sl)) in rows {
                let span = l * n_i..(l + 1) * n_i;
                // ∂r_l/∂m_il = 2 r_l F_il / v_il and ∂r_l/∂v_il = 2 r_l F_il² / v_il
                // in one loop when both adapt (the shared `s_l F_il` is the
                // first product of either formula, so the bits are the same).
                if has_m && has_v {
                    for (((gm, gv), &f), q) in gm[span.clone()]
                        .iter_mut()
                        .zip(&mut gv[span.clone()])
                        .zip(f)
                        .zip(q)
                    {
                        let a = sl * f;
                        let (m, v) = (a * q, a * f * q);
                        *gm = m;
                        *gv = v;
                        bad |= either_non_finite(m, v);
                    }
                } else if has_m {
                    for ((g, f), q) in gm[span.clone()].iter_mut().zip(f).zip(q) {
                        let v = sl * f * q;
                        *g = v;
                        bad |= !v.is_finite();
                    }
                } else if has_v {
                    // ∂r_l/∂v_il = 2 r_l F_il² / v_il
                    for ((g, f), q) in gv[span.clone()].iter_mut().zip(f).zip(q) {
                        let v = sl * f * f * q;
                        *g = v;
                        bad |= !v.is_finite();
                    }
                }
                // ∂r_l/∂wʳ_il = −2 r_l F_il μ_il(t−T) / v_il
                if has_r {
                    let prev = &self.memory[span.clone()];
                    for (((g, f), q), m) in gw[span].iter_mut().zip(f).zip(q).zip(prev) {
                        let v = -sl * f * q * m;
                        *g = v;
                        bad |= !v.is_finite();
                    }
                }
            }
        }
        if bad {
            check_finite("grad", grad)
        } else {
            Ok(())
        }
    }

    /// r_l into `r` (length n_l).
    pub(crate) fn receptive_fields_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        r: &mut [f64],
    ) -> Result<(), FcmacError> {
        self.check_ws(ws)?;
        self.check_x(x)?;
        check_len("r", self.n_l, r.len())?;
        self.forward(ws, x);
        r.copy_from_slice(&ws.r);
        Ok(())
    }

    /// r, and the compact Jacobians ∂r_l/∂m_il, ∂r_l/∂v_il (rule-major).
    pub(crate) fn receptive_field_jacobians_into(
        &self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        r: &mut [f64],
        r_m: &mut [f64],
        r_v: &mut [f64],
    ) -> Result<(), FcmacError> {
        self.check_ws(ws)?;
        self.check_x(x)?;
        check_len("r", self.n_l, r.len())?;
        check_len("r_m", self.n_l * self.n_i, r_m.len())?;
        check_len("r_v", self.n_l * self.n_i, r_v.len())?;
        self.forward(ws, x);
        for l in 0..self.n_l {
            r[l] = ws.r[l];
            for i in 0..self.n_i {
                let idx = l * self.n_i + i;
                let f = ws.f[idx];
                let dm = 2.0 * ws.r[l] * f * self.inv_w[idx];
                r_m[idx] = dm;
                r_v[idx] = dm * f;
            }
        }
        Ok(())
    }

    /// Validates a full candidate θ.
    fn validate(&self, theta: &[f64]) -> Result<(), FcmacError> {
        check_finite("theta", theta)?;
        if let Store::Theta(r) = &self.widths {
            check_widths(&theta[r.clone()])?;
        }
        Ok(())
    }

    pub(crate) fn set_params(&mut self, theta: &[f64]) -> Result<(), FcmacError> {
        check_len("theta", self.theta.len(), theta.len())?;
        self.validate(theta)?;
        self.theta.copy_from_slice(theta);
        self.invalidate();
        self.sq_norm = crate::sum_of_squares(&self.theta);
        self.refresh_inv();
        Ok(())
    }

    pub(crate) fn apply_step(
        &mut self,
        ws: &mut ApproxWorkspace,
        step: &[f64],
    ) -> Result<(), FcmacError> {
        self.check_ws(ws)?;
        check_len("step", self.theta.len(), step.len())?;
        // Three branch-free passes that vectorise: the candidate θ + step;
        // over the adaptive widths, their positivity and 1 / v; and
        // `Σ θ_k²` by `sum_of_squares` (eight independent accumulators).
        // θ itself is always finite (checked at construction and by every
        // change), and a non-finite candidate makes the sum non-finite
        // (∞² = ∞, NaN stays NaN), so the sum doubles as the finiteness flag;
        // a sum that overflows with every entry finite only sends the step
        // through the full checks, which then accept it. On any failure the
        // full checks below run to report the same error as before.
        let (cand, cand_inv) = (&mut ws.cand, &mut ws.cand_inv);
        let n = self.theta.len();
        let (theta, step, out) = (&self.theta[..n], &step[..n], &mut cand[..n]);
        for ((c, t), s) in out.iter_mut().zip(theta).zip(step) {
            *c = t + s;
        }
        let wr = match &self.widths {
            Store::Theta(r) => r.clone(),
            Store::Fixed(_) => n..n,
        };
        let mut bad = false;
        for (q, &v) in cand_inv[..wr.len()].iter_mut().zip(&out[wr.clone()]) {
            // Not positive, or NaN.
            bad |= v.is_nan() | (v <= 0.0);
            *q = 1.0 / v;
        }
        let sq = crate::sum_of_squares(out);
        bad |= !sq.is_finite();
        let res = if bad {
            check_finite("step", step).and_then(|()| self.validate(cand))
        } else {
            Ok(())
        };
        if res.is_ok() {
            std::mem::swap(&mut self.theta, cand);
            if !wr.is_empty() {
                std::mem::swap(&mut self.inv_w, cand_inv);
            }
            self.sq_norm = sq;
            self.invalidate();
        }
        res
    }

    /// The fused adaptation step of [`crate::Approximator::adapt_fused`]:
    /// the VJP at `x` with cotangent `c`, the step of `rule` and its
    /// projection, and the validated `θ ← θ + step` of
    /// [`Core::apply_step`], in one pass over θ that writes only the
    /// candidate θ (no gradient or step vector). Every entry is computed
    /// with the operations of the unfused path (`vjp_into`, the caller's
    /// law, `apply_step`), so θ, `1/v` and `Σθ²` are the same bits.
    ///
    /// Returns `Ok(false)`, with θ unchanged, whenever the unfused path
    /// could report an error (a gradient entry, the step or the candidate
    /// possibly non-finite, a width not positive; `rule.gamma` not of
    /// length `n_rules`): the caller then runs that path, which reports it.
    pub(crate) fn adapt_fused(
        &mut self,
        ws: &mut ApproxWorkspace,
        x: &[f64],
        c: &[f64],
        rule: &StepRule<'_>,
    ) -> Result<bool, FcmacError> {
        self.check_ws(ws)?;
        self.check_x(x)?;
        check_len("c", self.n_o, c.len())?;
        check_finite("c", c)?;
        if rule.gamma.len() != self.n_l {
            return Ok(false);
        }
        self.forward(ws, x);
        // One monomorphic kernel per projection case (as in the caller's
        // law): `proj(θ, s)` for every group but the widths, `proj_w` for
        // the widths.
        let ok = match (rule.bound, rule.floor) {
            (None, None) => self.fused(ws, c, rule, |_, s| s, |_, s| s),
            (Some(b), None) => self.fused(
                ws,
                c,
                rule,
                move |t, s| (t + s).clamp(-b, b) - t,
                move |t, s| (t + s).clamp(-b, b) - t,
            ),
            (None, Some(f)) => self.fused(
                ws,
                c,
                rule,
                |t, s| (t + s) - t,
                move |t, s| Self::above(t + s, f) - t,
            ),
            (Some(b), Some(f)) => self.fused(
                ws,
                c,
                rule,
                move |t, s| (t + s).clamp(-b, b) - t,
                move |t, s| Self::above((t + s).clamp(-b, b), f) - t,
            ),
        };
        let Some(sq) = ok else {
            return Ok(false);
        };
        std::mem::swap(&mut self.theta, &mut ws.cand);
        if matches!(self.widths, Store::Theta(_)) {
            std::mem::swap(&mut self.inv_w, &mut ws.cand_inv);
        }
        self.sq_norm = sq;
        self.invalidate();
        Ok(true)
    }

    /// [`Core::fused_pass`] for one projection case, built for the widest
    /// vector instructions of this CPU ([`crate::widest`]).
    #[inline(always)]
    fn fused<P, W>(
        &self,
        ws: &mut ApproxWorkspace,
        c: &[f64],
        rule: &StepRule<'_>,
        proj: P,
        proj_w: W,
    ) -> Option<f64>
    where
        P: Fn(f64, f64) -> f64,
        W: Fn(f64, f64) -> f64,
    {
        struct Pass<'a, 'r, P, W> {
            core: &'a Core,
            ws: &'a mut ApproxWorkspace,
            c: &'a [f64],
            rule: &'a StepRule<'r>,
            proj: P,
            proj_w: W,
        }
        impl<P, W> crate::Kernel for Pass<'_, '_, P, W>
        where
            P: Fn(f64, f64) -> f64,
            W: Fn(f64, f64) -> f64,
        {
            type Output = Option<f64>;
            #[inline(always)]
            fn run(self) -> Option<f64> {
                self.core
                    .fused_pass(self.ws, self.c, self.rule, self.proj, self.proj_w)
            }
        }
        crate::widest(Pass {
            core: self,
            ws,
            c,
            rule,
            proj,
            proj_w,
        })
    }

    /// `max(u, f)` of the unfused projection wherever the fused pass keeps
    /// its result: the two differ only when `u` or `f` is NaN or both are
    /// zeros, and then the width is NaN or not positive, which the pass
    /// flags (`bad`), so the unfused path runs. One `maxpd`, where
    /// `f64::max`'s NaN rule takes five instructions.
    #[inline(always)]
    fn above(u: f64, f: f64) -> f64 {
        if u > f { u } else { f }
    }

    /// The pass of [`Core::adapt_fused`]: the candidate θ into `ws.cand`
    /// (and `1/v` into `ws.cand_inv`); `Some(Σθ²)` of the candidate, or
    /// `None` when a check of the unfused path might fail.
    #[inline(always)]
    fn fused_pass(
        &self,
        ws: &mut ApproxWorkspace,
        c: &[f64],
        rule: &StepRule<'_>,
        proj: impl Fn(f64, f64) -> f64,
        proj_w: impl Fn(f64, f64) -> f64,
    ) -> Option<f64> {
        let (n_i, n_l, n_t) = (self.n_i, self.n_l, self.n_t);
        let n = self.theta.len();
        let theta = &self.theta[..n];
        let cand = &mut ws.cand[..n];
        let phi = &ws.phi[..n_t];
        let r = &ws.r[..n_l];
        let gamma = &rule.gamma[..n_l];
        let lk = rule.leakage;
        // `bad`: a sufficient condition for an entry of the gradient (the
        // same test as `vjp_into`), of the step or of the candidate to be
        // non-finite, or of a width to be rejected.
        let mut bad = false;
        // Consequents: d = (c_o r_l) φ_t, s = gain_l (d − c θ) with
        // gain_l = (T_s η₁) Γ_l, the law's operations in its order.
        let phi_max = phi.iter().fold(0.0f64, |m, p| m.max(p.abs()));
        let cons = self.cons.clone();
        let scale_c = rule.scale * rule.consequents;
        {
            let th_c = &theta[cons.clone()];
            let ca_c = &mut cand[cons.clone()];
            let outputs = ca_c
                .chunks_exact_mut(n_l * n_t)
                .zip(th_c.chunks_exact(n_l * n_t))
                .zip(c);
            // Per rule: `c_o r_l` (and whether a gradient entry may be
            // non-finite) and the gain; per entry: the candidate.
            let factors = |co: f64, rl: f64, gl: f64| {
                let cr = co * rl;
                (cr, scale_c * gl, !(cr.abs() * phi_max).is_finite())
            };
            let entry =
                |t: f64, cr: f64, gain: f64, ph: f64| t + proj(t, gain * (cr * ph - lk * t));
            if n_t == 1 {
                // One term (constant consequents): one loop over the rules of
                // each output rather than a loop of length one per rule.
                let ph = phi[0];
                for ((out_o, th_o), &co) in outputs {
                    let rules = out_o.iter_mut().zip(th_o).zip(r.iter().zip(gamma));
                    for ((out, &t), (&rl, &gl)) in rules {
                        let (cr, gain, risky) = factors(co, rl, gl);
                        bad |= risky;
                        *out = entry(t, cr, gain, ph);
                    }
                }
            } else {
                for ((out_o, th_o), &co) in outputs {
                    let blocks = out_o
                        .chunks_exact_mut(n_t)
                        .zip(th_o.chunks_exact(n_t))
                        .zip(r.iter().zip(gamma));
                    for ((out, th), (&rl, &gl)) in blocks {
                        let (cr, gain, risky) = factors(co, rl, gl);
                        bad |= risky;
                        for ((out, &t), &ph) in out.iter_mut().zip(th).zip(phi) {
                            *out = entry(t, cr, gain, ph);
                        }
                    }
                }
            }
        }
        let n_mem = n_l * n_i;
        let has_m = matches!(self.means, Store::Theta(_));
        let has_v = matches!(self.widths, Store::Theta(_));
        let has_r = self.rec.is_some();
        let mut start = cons.end;
        if has_m || has_v || has_r {
            let p = &self.theta[cons.clone()];
            for l in 0..n_l {
                let mut g = 0.0;
                for (o, &co) in c.iter().enumerate() {
                    let w = if ws.w_ok {
                        ws.w[o * n_l + l]
                    } else {
                        let base = (o * n_l + l) * n_t;
                        dot(&p[base..base + n_t], phi)
                    };
                    g += co * w;
                }
                ws.gs[l] = 2.0 * g * r[l];
            }
            let (gain_m, gain_v, gain_r) = (
                rule.scale * rule.means,
                rule.scale * rule.widths,
                rule.scale * rule.recurrent,
            );
            // sf = gs_l F_il: the first product of every gradient below
            // (`(−gs_l) F_il` is `−sf` exactly), so that the three groups
            // run as flat loops over all rules.
            let q_all = &self.inv_w[..n_mem];
            let sf = &mut ws.sf[..n_mem];
            for ((row, fr), &sl) in sf
                .chunks_exact_mut(n_i)
                .zip(ws.f[..n_mem].chunks_exact(n_i))
                .zip(&ws.gs[..n_l])
            {
                for (o, &f) in row.iter_mut().zip(fr) {
                    *o = sl * f;
                }
            }
            let sf = &ws.sf[..n_mem];
            let f_all = &ws.f[..n_mem];
            if has_m {
                let (th, out) = (
                    &theta[start..start + n_mem],
                    &mut cand[start..start + n_mem],
                );
                for (((o, &t), &s), &q) in out.iter_mut().zip(th).zip(sf).zip(q_all) {
                    let d = s * q;
                    bad |= !d.is_finite();
                    *o = t + proj(t, gain_m * d);
                }
                start += n_mem;
            }
            if has_v {
                let (th, out) = (
                    &theta[start..start + n_mem],
                    &mut cand[start..start + n_mem],
                );
                let inv = &mut ws.cand_inv[..n_mem];
                let entries = out
                    .iter_mut()
                    .zip(inv.iter_mut())
                    .zip(th)
                    .zip(sf.iter().zip(f_all))
                    .zip(q_all);
                for ((((o, qo), &t), (&s, &f)), &q) in entries {
                    let d = (s * f) * q;
                    bad |= !d.is_finite();
                    let v = t + proj_w(t, gain_v * d);
                    // Not positive, or NaN (as `apply_step`).
                    bad |= v.is_nan() | (v <= 0.0);
                    *o = v;
                    *qo = 1.0 / v;
                }
                start += n_mem;
            }
            if has_r {
                let (th, out) = (
                    &theta[start..start + n_mem],
                    &mut cand[start..start + n_mem],
                );
                let prev = &self.memory[..n_mem];
                let entries = out.iter_mut().zip(th).zip(sf).zip(q_all).zip(prev);
                for ((((o, &t), &s), &q), &m) in entries {
                    let d = -s * q * m;
                    bad |= !d.is_finite();
                    *o = t + proj(t, gain_r * (d - lk * t));
                }
                start += n_mem;
            }
        }
        debug_assert_eq!(start, n);
        let sq = crate::sum_of_squares(cand);
        bad |= !sq.is_finite();
        (!bad).then_some(sq)
    }

    /// μ(t−T) ← exp(−F²) of the last evaluation of this network through
    /// `ws` (zeros if `ws` holds none since construction or the last reset).
    /// The memberships are computed here, once per time step, rather than in
    /// every evaluation.
    pub(crate) fn advance(&mut self, ws: &ApproxWorkspace) {
        if self.memory.is_empty() {
            return;
        }
        self.invalidate();
        // A match means `ws.f` was computed by this network (so of its
        // layout) since the last reset.
        if ws.last_run == self.run() {
            for (p, f) in self.memory.iter_mut().zip(&ws.f) {
                *p = (-(f * f)).exp();
            }
        } else {
            self.memory.fill(0.0);
        }
    }

    pub(crate) fn reset_state(&mut self) {
        self.memory.fill(0.0);
        self.epoch += 1;
        self.invalidate();
    }

    /// Replaces the recurrent memory (validated: finite, right length).
    pub(crate) fn set_memory(&mut self, mem: &[f64]) -> Result<(), FcmacError> {
        check_len("memory", self.memory.len(), mem.len())?;
        check_finite("memory", mem)?;
        self.memory.copy_from_slice(mem);
        self.invalidate();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn core(terms: Terms, means: &[f64], widths: &[f64], cons: &[f64], adaptive: bool) -> Core {
        Core::new(CoreParts {
            n_i: means.len(),
            n_o: 1,
            terms,
            means: means.to_vec(),
            widths: widths.to_vec(),
            consequents: cons.to_vec(),
            adaptive_means: adaptive,
            adaptive_widths: adaptive,
            recurrent: None,
        })
        .unwrap()
    }

    /// What the full scan of the gradient reports (the reference for the
    /// shortcut in `vjp_into`).
    fn full_scan(grad: &[f64]) -> Result<(), FcmacError> {
        match grad.iter().position(|g| !g.is_finite()) {
            Some(index) => Err(FcmacError::NonFinite {
                what: "grad",
                index,
                value: grad[index],
            }),
            None => Ok(()),
        }
    }

    /// The three dispatched passes (memberships, contraction, fused step),
    /// each on the widest instruction set of this CPU and on the x86-64
    /// baseline, from the same state: the same bits. At the Panda's size
    /// (35 inputs, 20 rules, 7 outputs, affine consequents, adaptive means
    /// and widths), with and without the projection.
    #[cfg(feature = "simd")]
    #[test]
    fn the_dispatched_passes_give_the_baselines_bits() {
        struct Forward<'a>(&'a Core, &'a mut ApproxWorkspace, &'a [f64]);
        impl crate::Kernel for Forward<'_> {
            type Output = ();
            #[inline(always)]
            fn run(self) {
                self.0.forward_pass(self.1, self.2);
            }
        }
        struct Contract<'a>(&'a Core, &'a mut ApproxWorkspace, &'a mut [f64]);
        impl crate::Kernel for Contract<'_> {
            type Output = ();
            #[inline(always)]
            fn run(self) {
                self.0.contract(self.1, self.2);
            }
        }
        struct Step<'a>(&'a Core, &'a mut ApproxWorkspace, &'a [f64], StepRule<'a>);
        impl crate::Kernel for Step<'_> {
            type Output = Option<f64>;
            #[inline(always)]
            fn run(self) -> Option<f64> {
                let b = self.3.bound.unwrap_or(f64::INFINITY);
                let f = self.3.floor.unwrap_or(f64::NEG_INFINITY);
                self.0.fused_pass(
                    self.1,
                    self.2,
                    &self.3,
                    move |t, s| (t + s).clamp(-b, b) - t,
                    move |t, s| Core::above((t + s).clamp(-b, b), f) - t,
                )
            }
        }
        let arch = pulp::Arch::new();
        if matches!(arch, pulp::Arch::Scalar) {
            eprintln!("this CPU has no AVX2 + FMA: both paths are the baseline");
        }
        let (n_i, n_l, n_o) = (35, 20, 7);
        // Deterministic, irregular values (a Weyl sequence).
        let seq =
            |k: usize, a: f64, b: f64| a + (b - a) * ((k as f64 * 0.618_033_988_749_895).fract());
        let means: Vec<f64> = (0..n_i * n_l).map(|k| seq(k, -1.0, 1.0)).collect();
        let widths: Vec<f64> = (0..n_i * n_l).map(|k| seq(k + 7, 2.0, 9.0)).collect();
        let cons: Vec<f64> = (0..n_o * n_l * (n_i + 1))
            .map(|k| seq(k + 3, -0.5, 0.5))
            .collect();
        let net = Core::new(CoreParts {
            n_i,
            n_o,
            terms: Terms::Affine,
            means,
            widths,
            consequents: cons,
            adaptive_means: true,
            adaptive_widths: true,
            recurrent: None,
        })
        .unwrap();
        let x: Vec<f64> = (0..n_i).map(|k| seq(k + 11, -1.2, 1.2)).collect();
        let c: Vec<f64> = (0..n_o).map(|k| seq(k + 5, -3.0, 3.0)).collect();
        let gamma = vec![1.5; n_l];
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (bound, floor) in [(None, None), (Some(0.4), Some(2.5))] {
            let rule = StepRule {
                scale: 1e-3,
                consequents: 10.0,
                means: 40.0,
                widths: 40.0,
                recurrent: 0.0,
                gamma: &gamma,
                leakage: 0.01,
                bound,
                floor,
            };
            let mut out = Vec::new();
            for on in [arch, pulp::Arch::Scalar] {
                let mut ws = net.workspace();
                let mut y = vec![0.0; n_o];
                crate::widest_on(on, Forward(&net, &mut ws, &x));
                crate::widest_on(on, Contract(&net, &mut ws, &mut y));
                ws.w_ok = true;
                let sq = crate::widest_on(on, Step(&net, &mut ws, &c, rule));
                out.push((
                    bits(&ws.f),
                    bits(&ws.r),
                    bits(&y),
                    bits(&ws.cand),
                    bits(&ws.cand_inv),
                    sq.map(f64::to_bits),
                ));
            }
            assert!(out[0].5.is_some(), "the step was refused");
            assert!(out[0] == out[1], "bound {bound:?}, floor {floor:?}");
        }
    }

    #[test]
    fn vjp_reports_an_overflowing_consequent_gradient() {
        // One rule, r = exp(−0.01); ∂y/∂p_0 = c r x_0 = 1e10 · 0.99 · 1e300 = ∞.
        let net = core(
            Terms::Linear,
            &[0.0, 0.0],
            &[1e301, 1.0],
            &[0.0, 0.0],
            false,
        );
        let mut ws = net.workspace();
        let mut grad = [0.0; 2];
        let err = net
            .vjp_into(&mut ws, &[1e300, 0.0], &[1e10], &mut grad)
            .unwrap_err();
        assert_eq!(Err(err), full_scan(&grad));
        assert!(matches!(
            full_scan(&grad),
            Err(FcmacError::NonFinite { index: 0, value, .. }) if value == f64::INFINITY
        ));
        // The same network at a moderate cotangent: finite, no error.
        net.vjp_into(&mut ws, &[1e300, 0.0], &[1e-10], &mut grad)
            .unwrap();
        assert!(grad.iter().all(|g| g.is_finite()) && grad[0] != 0.0);
    }

    #[test]
    fn vjp_reports_an_overflowing_antecedent_gradient() {
        // Finite consequent gradient (c r = e⁻¹), but ∂y/∂m = 2 p r F / v
        // = 2 · 1e10 · e⁻¹ · 1 · 1e300 = ∞ (and ∂y/∂v likewise).
        let net = core(Terms::Constant, &[0.0], &[1e-300], &[1e10], true);
        let mut ws = net.workspace();
        let mut grad = [0.0; 3];
        let err = net
            .vjp_into(&mut ws, &[1e-300], &[1.0], &mut grad)
            .unwrap_err();
        assert!(grad[0].is_finite());
        assert_eq!(Err(err), full_scan(&grad));
        assert!(matches!(
            full_scan(&grad),
            Err(FcmacError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn param_norm_squared_is_sum_of_squares_after_steps() {
        let mut net = core(
            Terms::Affine,
            &[0.1, -0.2],
            &[0.5, 0.7],
            &[0.3, -1.0, 2.5],
            true,
        );
        let mut ws = net.workspace();
        let in_order = crate::sum_of_squares;
        let step: Vec<f64> = (0..net.params().len())
            .map(|k| 1e-3 * (k as f64 + 0.5).sin())
            .collect();
        for _ in 0..5 {
            net.apply_step(&mut ws, &step).unwrap();
            assert_eq!(
                net.param_norm_squared().to_bits(),
                in_order(net.params()).to_bits()
            );
        }
        // A rejected step (a width would turn negative) leaves θ and the norm.
        let before = net.params().to_vec();
        let mut bad = vec![0.0; before.len()];
        bad[net.cons.end + 2] = -10.0;
        assert!(net.apply_step(&mut ws, &bad).is_err());
        assert_eq!(net.params(), &before[..]);
        assert_eq!(
            net.param_norm_squared().to_bits(),
            in_order(&before).to_bits()
        );
    }
}
