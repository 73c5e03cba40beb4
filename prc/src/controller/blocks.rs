//! The block-diagonal structure of Am that the structured observer step uses.

use super::DesignError;
use nalgebra::DMatrix;

/// Finest partition of 0..n into contiguous diagonal blocks of `a` (entries outside the
/// blocks are exactly zero), as (offset, size).
pub fn detect_blocks(a: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let n = a.nrows();
    // reach[r]: the largest index coupled to r in either direction.
    let reach: Vec<usize> = (0..n)
        .map(|r| {
            (0..n)
                .rev()
                .find(|&j| a[(r, j)] != 0.0 || a[(j, r)] != 0.0)
                .unwrap_or(r)
                .max(r)
        })
        .collect();
    let mut blocks = Vec::new();
    let mut start = 0;
    while start < n {
        let mut end = reach[start];
        let mut r = start;
        while r <= end {
            end = end.max(reach[r]);
            r += 1;
        }
        blocks.push((start, end + 1 - start));
        start = end + 1;
    }
    blocks
}

pub(super) fn check_blocks(a: &DMatrix<f64>, blocks: &[(usize, usize)]) -> Result<(), DesignError> {
    let n = a.nrows();
    let mut next = 0;
    let mut owner = vec![0usize; n];
    for (b, &(off, size)) in blocks.iter().enumerate() {
        if off != next || size == 0 {
            return Err(DesignError::Blocks(format!(
                "block {b} = ({off}, {size}) does not start at {next} or is empty"
            )));
        }
        for o in owner.iter_mut().skip(off).take(size) {
            *o = b;
        }
        next = off + size;
    }
    if next != n {
        return Err(DesignError::Blocks(format!(
            "blocks cover {next} of {n} states"
        )));
    }
    for i in 0..n {
        for j in 0..n {
            if owner[i] != owner[j] && a[(i, j)] != 0.0 {
                return Err(DesignError::Blocks(format!(
                    "Am[{i}, {j}] = {} lies outside the blocks",
                    a[(i, j)]
                )));
            }
        }
    }
    Ok(())
}

/// The diagonal blocks (offset, size) of `a`, each column-major, one after the other.
pub(super) fn pack_blocks(a: &DMatrix<f64>, blocks: &[(usize, usize)]) -> Vec<f64> {
    let mut packed = Vec::with_capacity(blocks.iter().map(|&(_, s)| s * s).sum());
    for &(off, size) in blocks {
        for j in 0..size {
            packed.extend(a.view((off, off + j), (size, 1)).iter());
        }
    }
    packed
}
