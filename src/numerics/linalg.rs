//! Thin facade over faer's sparse LU: a fixed sparsity pattern analysed once, refactored with
//! new values at every Newton iteration.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Conj, Par, Side};
use std::sync::Arc;

/// A square sparse pattern given as a list of (row, col) entries, duplicates allowed (summed).
/// Values are always supplied in the order of that list.
pub struct SparsePattern {
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    lu: SymbolicLu<usize>,
    llt: SymbolicLlt<usize>,
    ldlt: Arc<SymbolicCholesky<usize>>,
    entries: usize,
}

/// A factorised matrix, ready to solve.
pub enum SparseFactor {
    Llt(Llt<usize, f64>),
    /// LDLᵀ without pivoting of a symmetric matrix, with the matrix kept to check each solve.
    Ldlt {
        symbolic: Arc<SymbolicCholesky<usize>>,
        values: Vec<f64>,
        matrix: SparseColMat<usize, f64>,
        lu: Option<Box<Lu<usize, f64>>>,
    },
    Lu(Box<Lu<usize, f64>>),
}

#[derive(Debug, thiserror::Error)]
pub enum LinalgError {
    #[error("sparse pattern: {0}")]
    Pattern(String),
    #[error("sparse LU failed (singular or non-finite matrix): {0}")]
    Factor(String),
}

impl SparsePattern {
    pub fn new(n: usize, entries: &[(usize, usize)]) -> Result<Self, LinalgError> {
        let pairs: Vec<Pair<usize, usize>> = entries
            .iter()
            .map(|&(row, col)| Pair { row, col })
            .collect();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let lu = SymbolicLu::try_new(symbolic.as_ref())
            .map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let llt = SymbolicLlt::try_new(symbolic.as_ref(), Side::Lower)
            .map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let ldlt = factorize_symbolic_cholesky(
            symbolic.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        Ok(Self {
            symbolic,
            argsort,
            lu,
            llt,
            ldlt: Arc::new(ldlt),
            entries: entries.len(),
        })
    }

    pub fn entries(&self) -> usize {
        self.entries
    }

    /// Factorisation of the matrix with `values[k]` at entry `k` of the pattern. A matrix the
    /// caller knows to be symmetric is tried first by Cholesky (about twice as fast), which
    /// also fails on an indefinite matrix; that and every other matrix go to LU.
    pub fn factor(&self, values: &[f64], symmetric: bool) -> Result<SparseFactor, LinalgError> {
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(LinalgError::Factor(format!("entry {k} is {}", values[k])));
        }
        let mat = SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, values)
            .map_err(|e| LinalgError::Factor(format!("{e:?}")))?;
        if symmetric {
            if let Ok(llt) = Llt::try_new_with_symbolic(self.llt.clone(), mat.as_ref(), Side::Lower)
            {
                return Ok(SparseFactor::Llt(llt));
            }
            // indefinite (Newton far from equilibrium, or past a limit point): LDLᵀ without
            // pivoting costs about what Cholesky does, a seventh of faer's sparse LU here
            if let Some(values) = self.ldlt_values(&mat) {
                return Ok(SparseFactor::Ldlt {
                    symbolic: self.ldlt.clone(),
                    values,
                    matrix: mat,
                    lu: None,
                });
            }
        }
        let lu = Lu::try_new_with_symbolic(self.lu.clone(), mat.as_ref())
            .map_err(|e| LinalgError::Factor(format!("{e:?}")))?;
        Ok(SparseFactor::Lu(Box::new(lu)))
    }
}

impl SparsePattern {
    /// Numerical LDLᵀ values, `None` when a pivot breaks down (zero or non-finite).
    fn ldlt_values(&self, mat: &SparseColMat<usize, f64>) -> Option<Vec<f64>> {
        let sym = &*self.ldlt;
        let mut values = vec![0.0; sym.len_val()];
        let mut buf =
            MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()));
        sym.factorize_numeric_ldlt(
            &mut values,
            mat.as_ref(),
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .ok()?;
        values.iter().all(|v| v.is_finite()).then_some(values)
    }
}

impl SparseFactor {
    /// Solves `A x = b` in place (`b` is overwritten by `x`).
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        let n = b.len();
        let mat = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        match self {
            SparseFactor::Llt(f) => f.solve_in_place(mat),
            SparseFactor::Lu(f) => f.solve_in_place(mat),
            SparseFactor::Ldlt {
                symbolic,
                values,
                matrix,
                lu,
            } => {
                let rhs = b.to_vec();
                let mut buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
                LdltRef::new(symbolic, values).solve_in_place_with_conj(
                    Conj::No,
                    faer::MatMut::from_column_major_slice_mut(b, n, 1),
                    Par::Seq,
                    MemStack::new(&mut buf),
                );
                // without pivoting, LDLᵀ of an indefinite matrix can lose accuracy: check the
                // solve and redo it by LU when the residual is not small
                if residual_ratio(matrix, b, &rhs) > 1e-8 {
                    let lu = lu.get_or_insert_with(|| {
                        Box::new(matrix.sp_lu().expect("LU of a finite matrix"))
                    });
                    b.copy_from_slice(&rhs);
                    lu.solve_in_place(faer::MatMut::from_column_major_slice_mut(b, n, 1));
                }
            }
        }
    }
}

/// ‖A x − b‖∞ / ‖b‖∞.
fn residual_ratio(a: &SparseColMat<usize, f64>, x: &[f64], b: &[f64]) -> f64 {
    let mut ax = vec![0.0; b.len()];
    let a = a.as_ref();
    for (j, xj) in x.iter().enumerate() {
        for (i, v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
            ax[i] += v * xj;
        }
    }
    let num = ax
        .iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    let den = b.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
    num / den
}

/// A dense LU with partial pivoting, factored in place on one thread and kept in the one
/// buffer: faer's `PartialPivLu` copies the matrix in and splits it into separate, zeroed
/// L and U, 6 MB written for each of the coupled solver's 507 × 507 factorizations.
pub(crate) struct DenseLu {
    n: usize,
    /// L (strictly below the diagonal, unit diagonal implied) and U, column-major.
    lu: Vec<f64>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
}

impl DenseLu {
    /// Factors the column-major `n × n` matrix `a` (taking its buffer).
    pub(crate) fn new(mut a: Vec<f64>, n: usize) -> DenseLu {
        use faer::linalg::lu::partial_pivoting::factor;
        let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
        let params = Default::default();
        let mut mem = MemBuffer::new(factor::lu_in_place_scratch::<usize, f64>(
            n,
            n,
            Par::Seq,
            params,
        ));
        factor::lu_in_place(
            faer::MatMut::from_column_major_slice_mut(&mut a, n, n),
            &mut perm,
            &mut perm_inv,
            Par::Seq,
            MemStack::new(&mut mem),
            params,
        );
        DenseLu {
            n,
            lu: a,
            perm,
            perm_inv,
        }
    }

    /// Overwrites `rhs` with A⁻¹ rhs (one thread).
    pub(crate) fn solve_in_place(&self, rhs: faer::MatMut<'_, f64>) {
        self.solve(rhs, false);
    }

    /// Overwrites `rhs` with A⁻ᵀ rhs (one thread).
    pub(crate) fn solve_transpose_in_place(&self, rhs: faer::MatMut<'_, f64>) {
        self.solve(rhs, true);
    }

    /// The triangular solves read L and U from the one buffer: the unit lower solve uses
    /// only its strict lower part, the upper solve only its upper part.
    fn solve(&self, rhs: faer::MatMut<'_, f64>, transpose: bool) {
        use faer::linalg::lu::partial_pivoting::solve;
        let lu = faer::MatRef::from_column_major_slice(&self.lu, self.n, self.n);
        let perm = faer::perm::PermRef::new_checked(&self.perm, &self.perm_inv, self.n);
        // both directions permute the rows once, so they need the same scratch
        let mut mem = MemBuffer::new(solve::solve_in_place_scratch::<usize, f64>(
            self.n,
            rhs.ncols(),
            Par::Seq,
        ));
        let stack = MemStack::new(&mut mem);
        if transpose {
            solve::solve_transpose_in_place(lu, lu, perm, rhs, Par::Seq, stack);
        } else {
            solve::solve_in_place(lu, lu, perm, rhs, Par::Seq, stack);
        }
    }
}

/// Σ a_i b_i with four partial sums, so that the loop vectorizes (a fixed order: the
/// result does not depend on the machine).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_small_system_with_duplicates() {
        // [[4, 1], [1, 3]] assembled from duplicated entries
        let entries = [(0, 0), (0, 0), (0, 1), (1, 0), (1, 1)];
        let pat = SparsePattern::new(2, &entries).unwrap();
        for symmetric in [true, false] {
            let mut f = pat.factor(&[3.0, 1.0, 1.0, 1.0, 3.0], symmetric).unwrap();
            assert_eq!(matches!(f, SparseFactor::Llt(_)), symmetric);
            let mut b = [1.0, 2.0];
            f.solve_in_place(&mut b);
            // exact: x = [1/11, 7/11]
            assert!((b[0] - 1.0 / 11.0).abs() < 1e-14 && (b[1] - 7.0 / 11.0).abs() < 1e-14);
        }
        assert!(pat.factor(&[f64::NAN, 1.0, 1.0, 1.0, 3.0], true).is_err());
        // indefinite [[1, 2], [2, 1]]: Cholesky refuses, LDLᵀ solves: x = A⁻¹ [3, 3] = [1, 1]
        let mut f = pat.factor(&[0.5, 0.5, 2.0, 2.0, 1.0], true).unwrap();
        assert!(matches!(f, SparseFactor::Ldlt { .. }));
        let mut b = [3.0, 3.0];
        f.solve_in_place(&mut b);
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
        // [[0, 1], [1, 0]]: a zero first pivot breaks LDLᵀ without pivoting, LU takes over
        let mut f = pat.factor(&[0.0, 0.0, 1.0, 1.0, 0.0], true).unwrap();
        let mut b = [2.0, 5.0];
        f.solve_in_place(&mut b);
        assert!(
            (b[0] - 5.0).abs() < 1e-14 && (b[1] - 2.0).abs() < 1e-14,
            "{b:?}"
        );
    }
}
