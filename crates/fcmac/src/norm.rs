//! The one sum of squares behind every `‖θ‖` of the workspace.

/// Number of independent accumulators of [`sum_of_squares`].
const SQ_LANES: usize = 8;

/// `acc[k mod 8] += v_k²` for `v` starting at a multiple of [`SQ_LANES`].
#[inline]
fn accumulate_squares(acc: &mut [f64; SQ_LANES], v: &[f64]) {
    let mut chunks = v.chunks_exact(SQ_LANES);
    for c in &mut chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x * x;
        }
    }
    for (a, x) in acc.iter_mut().zip(chunks.remainder()) {
        *a += x * x;
    }
}

/// `((a₀+a₁)+(a₂+a₃)) + ((a₄+a₅)+(a₆+a₇))`.
#[inline]
fn combine_lanes(a: &[f64; SQ_LANES]) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// `Σ v_k²`, summed in a fixed order: eight accumulators, `v_k²` going to
/// lane `k mod 8`, combined pairwise as `((a₀+a₁)+(a₂+a₃)) + ((a₄+a₅)+(a₆+a₇))`.
///
/// The order is fixed, so the result is deterministic to the last bit, and
/// the approximators' cached [`crate::Approximator::param_norm_squared`]
/// equals it exactly. Eight independent chains instead of one let the sum
/// run at the machine's throughput rather than at the latency of one
/// addition per entry, and its rounding error bound (`≈ (n/8 + 3)·ε·Σv²`)
/// is smaller than the single in-order chain's (`≈ n·ε·Σv²`).
///
/// ```
/// let v = [3.0, 4.0];
/// assert_eq!(fcmac::sum_of_squares(&v), 25.0);
/// assert_eq!(fcmac::sum_of_squares(&[]), 0.0);
/// ```
#[must_use]
#[inline]
pub fn sum_of_squares(v: &[f64]) -> f64 {
    let mut acc = [0.0; SQ_LANES];
    accumulate_squares(&mut acc, v);
    combine_lanes(&acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact-ish reference: Neumaier-compensated in-order sum.
    fn compensated(v: &[f64]) -> f64 {
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for x in v {
            let y = x * x;
            let t = s + y;
            c += if s.abs() >= y.abs() {
                (s - t) + y
            } else {
                (y - t) + s
            };
            s = t;
        }
        s + c
    }

    #[test]
    fn lanes_and_order_are_as_documented() {
        // Entry k only in lane k mod 8: a value in lane 3 and one in lane 11
        // add before anything else.
        let mut v = vec![0.0; 19];
        for (k, x) in v.iter_mut().enumerate() {
            *x = (k as f64 + 1.0).sqrt();
        }
        let mut lanes = [0.0; SQ_LANES];
        for (k, x) in v.iter().enumerate() {
            lanes[k % SQ_LANES] += x * x;
        }
        let expected = ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]))
            + ((lanes[4] + lanes[5]) + (lanes[6] + lanes[7]));
        assert_eq!(sum_of_squares(&v).to_bits(), expected.to_bits());
    }

    #[test]
    fn blockwise_accumulation_equals_the_whole_sum() {
        let v: Vec<f64> = (0..965)
            .map(|k| (0.37 * k as f64).sin() * 10f64.powi(k % 9 - 4))
            .collect();
        let mut acc = [0.0; SQ_LANES];
        for block in v.chunks(16) {
            accumulate_squares(&mut acc, block);
        }
        assert_eq!(combine_lanes(&acc).to_bits(), sum_of_squares(&v).to_bits());
        // A block boundary off the lane grid is a different sum: the
        // precondition matters (and the test can tell).
        let mut off = [0.0; SQ_LANES];
        accumulate_squares(&mut off, &v[..3]);
        accumulate_squares(&mut off, &v[3..]);
        assert_ne!(combine_lanes(&off).to_bits(), sum_of_squares(&v).to_bits());
    }

    #[test]
    fn accurate_against_a_compensated_sum() {
        for n in [0usize, 1, 7, 8, 9, 960, 10_000] {
            let v: Vec<f64> = (0..n)
                .map(|k| (1.3 * k as f64).cos() * 10f64.powi((k % 7) as i32 - 3))
                .collect();
            let r = compensated(&v);
            let got = sum_of_squares(&v);
            let bound = (n as f64 / 8.0 + 4.0) * f64::EPSILON * r;
            assert!((got - r).abs() <= bound, "n={n}: {got} vs {r}");
        }
    }
}
