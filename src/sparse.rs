//! Sparse matrices for clarabel's cone programs (the team's allocation and the MPC's QP).

use clarabel::algebra::CscMatrix;

/// A CSC matrix from (row, column, value) triplets (sorted here by column, then row).
pub(crate) fn csc(
    rows: usize,
    cols: usize,
    triplets: &mut [(usize, usize, f64)],
) -> CscMatrix<f64> {
    triplets.sort_by_key(|t| (t.1, t.0));
    let mut colptr = vec![0; cols + 1];
    for &(_, c, _) in triplets.iter() {
        colptr[c + 1] += 1;
    }
    for c in 0..cols {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(
        rows,
        cols,
        colptr,
        triplets.iter().map(|t| t.0).collect(),
        triplets.iter().map(|t| t.2).collect(),
    )
}
