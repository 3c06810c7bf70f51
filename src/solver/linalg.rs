//! Thin facade over faer's sparse LU: a fixed sparsity pattern analysed once, refactored with
//! new values at every Newton iteration.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::Side;

/// A square sparse pattern given as a list of (row, col) entries, duplicates allowed (summed).
/// Values are always supplied in the order of that list.
pub struct SparsePattern {
    n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    lu: SymbolicLu<usize>,
    llt: SymbolicLlt<usize>,
    entries: usize,
}

/// A factorised matrix, ready to solve.
pub enum SparseFactor {
    Llt(Llt<usize, f64>),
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
        Ok(Self {
            n,
            symbolic,
            argsort,
            lu,
            llt,
            entries: entries.len(),
        })
    }

    pub fn size(&self) -> usize {
        self.n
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
        }
        let lu = Lu::try_new_with_symbolic(self.lu.clone(), mat.as_ref())
            .map_err(|e| LinalgError::Factor(format!("{e:?}")))?;
        Ok(SparseFactor::Lu(Box::new(lu)))
    }
}

impl SparseFactor {
    /// Solves `A x = b` in place (`b` is overwritten by `x`).
    pub fn solve_in_place(&self, b: &mut [f64]) {
        let n = b.len();
        let mat = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        match self {
            SparseFactor::Llt(f) => f.solve_in_place(mat),
            SparseFactor::Lu(f) => f.solve_in_place(mat),
        }
    }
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
            let f = pat.factor(&[3.0, 1.0, 1.0, 1.0, 3.0], symmetric).unwrap();
            assert_eq!(matches!(f, SparseFactor::Llt(_)), symmetric);
            let mut b = [1.0, 2.0];
            f.solve_in_place(&mut b);
            // exact: x = [1/11, 7/11]
            assert!((b[0] - 1.0 / 11.0).abs() < 1e-14 && (b[1] - 7.0 / 11.0).abs() < 1e-14);
        }
        assert!(pat.factor(&[f64::NAN, 1.0, 1.0, 1.0, 3.0], true).is_err());
        // indefinite [[1, 2], [2, 1]]: Cholesky refuses, LU solves: x = A⁻¹ [3, 3] = [1, 1]
        let f = pat.factor(&[0.5, 0.5, 2.0, 2.0, 1.0], true).unwrap();
        assert!(matches!(f, SparseFactor::Lu(_)));
        let mut b = [3.0, 3.0];
        f.solve_in_place(&mut b);
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
    }
}
