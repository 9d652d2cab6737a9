//! faer's dense Cholesky for [`crate::DynamicsWorkspace`] from
//! [`crate::FAER_MIN_DOF`] joints (the `faer` feature).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt;
use faer::{Conj, MatMut, MatRef, Par};
use nalgebra::{DMatrix, DVector};

/// faer's scratch memory; `Clone` allocates a fresh buffer of the same size.
pub(crate) struct FaerScratch {
    req: StackReq,
    buf: MemBuffer,
}

impl FaerScratch {
    pub(crate) fn new(n: usize) -> Self {
        let req = llt::factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default())
            .or(llt::solve::solve_in_place_scratch::<f64>(n, 1, Par::Seq));
        Self {
            req,
            buf: MemBuffer::new(req),
        }
    }

    /// Factorises `m` in place (`L` in its lower triangle) and overwrites
    /// `rhs` with `m⁻¹ rhs`. Returns `false`, leaving `rhs` unsolved, when the
    /// factorisation fails or `is_singular` rejects the factor.
    pub(crate) fn solve_in_place(
        &mut self,
        m: &mut DMatrix<f64>,
        rhs: &mut DVector<f64>,
        is_singular: impl Fn(&DMatrix<f64>) -> bool,
    ) -> bool {
        let n = m.nrows();
        let stack = MemStack::new(&mut self.buf);
        let factor = llt::factor::cholesky_in_place(
            MatMut::from_column_major_slice_mut(m.as_mut_slice(), n, n),
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        if factor.is_err() || is_singular(m) {
            return false;
        }
        llt::solve::solve_in_place_with_conj(
            MatRef::from_column_major_slice(m.as_slice(), n, n),
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs.as_mut_slice(), n, 1),
            Par::Seq,
            stack,
        );
        true
    }
}

impl Clone for FaerScratch {
    fn clone(&self) -> Self {
        Self {
            req: self.req,
            buf: MemBuffer::new(self.req),
        }
    }
}

impl std::fmt::Debug for FaerScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FaerScratch")
            .field("req", &self.req)
            .finish()
    }
}
