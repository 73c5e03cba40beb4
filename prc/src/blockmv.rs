//! The hot-path kernel of the per-sample updates (controller observer step, plant ZOH
//! step): one diagonal block of a block-diagonal state update,
//!
//!   out = A x + Σ_k Σ_c col_k,c · w_k[c],
//!
//! with A small (s × s, column-major, contiguous) and a few extra columns (Bm·v and
//! Kob·e in the observer, Γ·v in the plant). Every entry is accumulated in exactly the
//! order and rounding of the `nalgebra` formulation it replaces, `gemv(1, A, x, 0)`
//! followed by `gemv(1, B, w, 1)` per extra matrix (column by column: t = a·x + t), so
//! results are bit-identical to it; only the schedule differs: for s ≤ 16 the block's
//! accumulators live in registers across all columns (const-generic, fully unrolled),
//! instead of being loaded and stored once per column.

/// Extra columns added after A x: column `c` is `data[c·ld .. c·ld + s]`, weight `w[c]`.
#[derive(Clone, Copy)]
pub(crate) struct Cols<'a> {
    pub data: &'a [f64],
    pub ld: usize,
    pub w: &'a [f64],
}

#[inline(always)]
fn fixed<const S: usize>(out: &mut [f64], a: &[f64], x: &[f64], extra: &[Cols<'_>]) {
    let out: &mut [f64; S] = out.try_into().expect("block size");
    let x: &[f64; S] = x.try_into().expect("block size");
    let (a0, rest) = a.split_at(S);
    let mut acc = [0.0f64; S];
    for i in 0..S {
        acc[i] = a0[i] * x[0];
    }
    for (aj, &xj) in rest.chunks_exact(S).zip(&x[1..]) {
        for i in 0..S {
            acc[i] += aj[i] * xj;
        }
    }
    for cols in extra {
        for (c, &w) in cols.w.iter().enumerate() {
            let col: &[f64; S] = cols.data[c * cols.ld..c * cols.ld + S]
                .try_into()
                .expect("block size");
            for i in 0..S {
                acc[i] += col[i] * w;
            }
        }
    }
    *out = acc;
}

#[inline(always)]
fn dynamic(out: &mut [f64], a: &[f64], x: &[f64], extra: &[Cols<'_>]) {
    let s = out.len();
    let mut cols = a.chunks_exact(s).zip(x);
    if let Some((a0, &x0)) = cols.next() {
        for (t, &ai) in out.iter_mut().zip(a0) {
            *t = ai * x0;
        }
    }
    for (aj, &xj) in cols {
        for (t, &ai) in out.iter_mut().zip(aj) {
            *t += ai * xj;
        }
    }
    for k in extra {
        for (c, &w) in k.w.iter().enumerate() {
            for (t, &bi) in out.iter_mut().zip(&k.data[c * k.ld..c * k.ld + s]) {
                *t += bi * w;
            }
        }
    }
}

/// `out = A x + Σ extra` for one block (s = `out.len()` = `x.len()`, `a` holds s·s
/// values column-major). `out` and `x` must not overlap (they cannot: `&mut`).
///
/// Always inlined, so that inside [`crate::simd::wide`] it is compiled for the wide
/// registers of the caller's variant.
///
/// # Panics
/// If `a`, `x` or an extra column is shorter than stated.
#[inline(always)]
pub(crate) fn block_mv(out: &mut [f64], a: &[f64], x: &[f64], extra: &[Cols<'_>]) {
    assert!(a.len() >= out.len() * out.len() && x.len() == out.len());
    sized(out, a, x, extra);
}

/// The dispatch on the block size, inlined into each instruction-set variant.
#[inline(always)]
fn sized(out: &mut [f64], a: &[f64], x: &[f64], extra: &[Cols<'_>]) {
    macro_rules! dispatch {
        ($($s:literal)*) => {
            match out.len() {
                $($s => fixed::<$s>(out, &a[..$s * $s], x, extra),)*
                _ => dynamic(out, a, x, extra),
            }
        };
    }
    dispatch!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// Bit-identical to nalgebra's gemv / axpy sequence for every dispatched size and the
    /// dynamic fallback.
    #[test]
    fn equals_nalgebra_bit_for_bit() {
        let mut rnd = crate::test_rng::uniform(0x9e37_79b9_7f4a_7c15u64);
        for s in 1..=20 {
            let a = DMatrix::from_fn(s, s, |_, _| rnd());
            let x = DVector::from_fn(s, |_, _| rnd() * 10.0);
            let b = DMatrix::from_fn(s, 2, |_, _| rnd());
            let v = DVector::from_fn(2, |_, _| rnd());
            let g = DVector::from_fn(s, |_, _| rnd());
            let w = [rnd()];
            let mut expect = DVector::zeros(s);
            expect.gemv(1.0, &a, &x, 0.0);
            expect.gemv(1.0, &b, &v, 1.0);
            expect.axpy(w[0], &g, 1.0);
            let extra = [
                Cols {
                    data: b.as_slice(),
                    ld: s,
                    w: v.as_slice(),
                },
                Cols {
                    data: g.as_slice(),
                    ld: s,
                    w: &w,
                },
            ];
            // Both variants: as compiled for any processor, and inside `simd::wide` (with
            // AVX where this processor has it).
            let mut variants: Vec<(&str, Vec<f64>)> = Vec::new();
            let mut out = vec![0.0; s];
            block_mv(&mut out, a.as_slice(), x.as_slice(), &extra);
            variants.push(("portable", out.clone()));
            crate::simd::wide(|| block_mv(&mut out, a.as_slice(), x.as_slice(), &extra));
            variants.push(("wide", out.clone()));
            for (name, out) in &variants {
                for i in 0..s {
                    assert_eq!(
                        out[i].to_bits(),
                        expect[i].to_bits(),
                        "{name}: s = {s}, i = {i}"
                    );
                }
            }
        }
    }
}
