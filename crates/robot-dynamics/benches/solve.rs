//! Dense SPD solve `M x = b` without allocation: nalgebra's `Cholesky`
//! (consumes and hands back the buffer) against faer's in-place `LLᵀ` with a
//! preallocated `MemBuffer`, at several sizes, to find the crossover.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt;
use faer::{Conj, MatMut, MatRef, Par};
use nalgebra::{Cholesky, DMatrix, DVector};

fn spd(n: usize) -> DMatrix<f64> {
    let b = DMatrix::from_fn(n, n, |r, c| ((r * 7 + c * 13) as f64 * 0.37).sin());
    b.transpose() * &b + DMatrix::identity(n, n) * n as f64
}

/// Copies `a`, `rhs` into the buffers and solves in place with faer.
fn faer_solve(
    a: &DMatrix<f64>,
    rhs: &DVector<f64>,
    work: &mut [f64],
    x: &mut [f64],
    buf: &mut MemBuffer,
) {
    let n = a.nrows();
    work.copy_from_slice(a.as_slice());
    x.copy_from_slice(rhs.as_slice());
    let stack = MemStack::new(buf);
    llt::factor::cholesky_in_place(
        MatMut::from_column_major_slice_mut(work, n, n),
        Default::default(),
        Par::Seq,
        stack,
        Default::default(),
    )
    .expect("SPD");
    llt::solve::solve_in_place_with_conj(
        MatRef::from_column_major_slice(work, n, n),
        Conj::No,
        MatMut::from_column_major_slice_mut(x, n, 1),
        Par::Seq,
        stack,
    );
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("spd_solve");
    for n in [2usize, 4, 7, 12, 20, 30, 40, 50, 100, 200] {
        let a = spd(n);
        let rhs: DVector<f64> = DVector::from_fn(n, |i, _| (i as f64).cos());

        let mut work = a.clone();
        let mut x = rhs.clone();
        group.bench_with_input(BenchmarkId::new("nalgebra", n), &n, |bch, _| {
            bch.iter(|| {
                work.copy_from(&a);
                x.copy_from(&rhs);
                let m = std::mem::replace(&mut work, DMatrix::zeros(0, 0));
                let chol = Cholesky::new(m).expect("SPD");
                chol.solve_mut(&mut x);
                work = chol.unpack_dirty();
                black_box(&x);
            })
        });

        let mut fwork = a.as_slice().to_vec();
        let mut fx = rhs.as_slice().to_vec();
        let req = llt::factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default())
            .or(llt::solve::solve_in_place_scratch::<f64>(n, 1, Par::Seq));
        let mut buf = MemBuffer::new(req);
        // Both give the same solution (checked before timing).
        faer_solve(&a, &rhs, &mut fwork, &mut fx, &mut buf);
        let na = a.clone().cholesky().unwrap().solve(&rhs);
        let err = na
            .iter()
            .zip(&fx)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(err < 1e-10, "n = {n}: nalgebra and faer differ by {err}");
        group.bench_with_input(BenchmarkId::new("faer", n), &n, |bch, _| {
            bch.iter(|| {
                faer_solve(&a, &rhs, &mut fwork, &mut fx, &mut buf);
                black_box(&fx);
            })
        });
    }
    group.finish();
}

criterion_group!(solve, benches);
criterion_main!(solve);
