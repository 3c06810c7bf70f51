//! Newton solves of the coupled tangent (Eq. 45) by condensing the rotations.
//!
//! Ordered as (translations, rotations) the tangent is `K = [A B; C D]`. The fluid
//! stiffness K_f fills A densely (Eq. 44 couples every node to every other), but the
//! rotation block D is sparse: rotations meet only inside elements. D is also well
//! conditioned: with the translations held, the transverse shear energy (Eq. 12) is positive
//! definite in the rotations, so it factors without pivoting. Static condensation then
//! leaves a dense system over the translations alone,
//!
//! `S x_t = r_t − B D⁻¹ r_r`,  `S = A − B D⁻¹ C`,  `x_r = D⁻¹ (r_r − C x_t)`,
//!
//! which for the paper's swimmer is 507 unknowns instead of 849: the dense LU costs a
//! fifth, and D⁻¹ C costs little with D banded after a reverse Cuthill–McKee ordering.

use crate::shell::ShellModel;
use faer::linalg::solvers::Solve;
use std::collections::VecDeque;

/// The block structure of a model's tangent, analysed once.
pub struct Condenser {
    /// Free indices of the free translations, and each one's index 3·node + component in
    /// the fluid operator.
    trans: Vec<usize>,
    trans_fluid: Vec<usize>,
    /// 3N, the fluid operator's dimension.
    fluid_dim: usize,
    /// Free indices of the rotations, in band (RCM) order.
    rot: Vec<usize>,
    /// Half bandwidth of D in that order.
    band: usize,
    /// Per translation position, the rotation positions its row of B touches.
    b_cols: Vec<Vec<usize>>,
    /// Per rotation position, the translation positions its row of C touches.
    c_cols: Vec<Vec<usize>>,
}

impl Condenser {
    /// Analyses the pattern of `model`'s tangent (from its element connectivity).
    pub fn new(model: &ShellModel) -> Condenser {
        let nfree = model.free_dofs();
        let mut trans = Vec::new();
        let mut trans_fluid = Vec::new();
        let mut rot_free = Vec::new();
        let mut is_rot = vec![false; nfree];
        for d in 0..model.full_dofs() {
            let Some(i) = model.free_index(d) else {
                continue;
            };
            if model.is_rotation(d) {
                is_rot[i] = true;
                rot_free.push(i);
            } else {
                trans.push(i);
                trans_fluid.push(3 * (d / 4) + d % 4);
            }
        }
        let elements: Vec<Vec<usize>> = (0..model.element_count())
            .map(|e| model.element_free_dofs(e))
            .collect();
        let rot = reverse_cuthill_mckee(&rot_free, &is_rot, &elements, nfree);
        let mut rot_pos = vec![usize::MAX; nfree];
        for (p, &i) in rot.iter().enumerate() {
            rot_pos[i] = p;
        }
        let mut trans_pos = vec![usize::MAX; nfree];
        for (p, &i) in trans.iter().enumerate() {
            trans_pos[i] = p;
        }
        let mut band = 0;
        let mut b_cols = vec![Vec::new(); trans.len()];
        let mut c_cols = vec![Vec::new(); rot.len()];
        for dofs in &elements {
            for &a in dofs {
                for &b in dofs {
                    match (is_rot[a], is_rot[b]) {
                        (true, true) => band = band.max(rot_pos[a].abs_diff(rot_pos[b])),
                        (false, true) => b_cols[trans_pos[a]].push(rot_pos[b]),
                        (true, false) => c_cols[rot_pos[a]].push(trans_pos[b]),
                        (false, false) => {}
                    }
                }
            }
        }
        for cols in b_cols.iter_mut().chain(c_cols.iter_mut()) {
            cols.sort_unstable();
            cols.dedup();
        }
        Condenser {
            trans,
            trans_fluid,
            fluid_dim: 3 * model.node_count(),
            rot,
            band,
            b_cols,
            c_cols,
        }
    }

    /// Half bandwidth of the rotation block in its band order.
    pub fn bandwidth(&self) -> usize {
        self.band
    }

    /// Solves `(K − K_f) x = r`: `k` the dense structural tangent over the free DOFs
    /// (row-major, n × n), `kf` the fluid operator over all translations (row-major,
    /// 3N × 3N) if any. `None` when D has a pivot too small to eliminate without pivoting
    /// or S is singular; the caller then solves the full system.
    pub fn solve(&self, k: &[f64], n: usize, kf: Option<&[f64]>, r: &[f64]) -> Option<Vec<f64>> {
        let (nt, nr) = (self.trans.len(), self.rot.len());
        let d = self.factor_rotations(k, n)?;
        // Y = D⁻¹ C (rotation rows × translation columns) and z = D⁻¹ r_r
        let mut y = vec![0.0; nr * nt];
        for (p, cols) in self.c_cols.iter().enumerate() {
            let row = &k[self.rot[p] * n..(self.rot[p] + 1) * n];
            for &q in cols {
                y[p * nt + q] = row[self.trans[q]];
            }
        }
        d.solve_rows(&mut y, nt);
        let mut z: Vec<f64> = self.rot.iter().map(|&i| r[i]).collect();
        d.solve_rows(&mut z, 1);
        // S = A − K_f − B Y (row-major) and g = r_t − B z
        let mut s = vec![0.0; nt * nt];
        let mut g = vec![0.0; nt];
        for (i, srow) in s.chunks_exact_mut(nt).enumerate() {
            let krow = &k[self.trans[i] * n..(self.trans[i] + 1) * n];
            for (v, &j) in srow.iter_mut().zip(&self.trans) {
                *v = krow[j];
            }
            if let Some(kf) = kf {
                let m = self.fluid_dim;
                let frow = &kf[self.trans_fluid[i] * m..(self.trans_fluid[i] + 1) * m];
                for (v, &j) in srow.iter_mut().zip(&self.trans_fluid) {
                    *v -= frow[j];
                }
            }
            g[i] = r[self.trans[i]];
            for &p in &self.b_cols[i] {
                let b = krow[self.rot[p]];
                for (v, w) in srow.iter_mut().zip(&y[p * nt..(p + 1) * nt]) {
                    *v -= b * w;
                }
                g[i] -= b * z[p];
            }
        }
        // row-major S read column-major is Sᵀ: factor that and solve transposed
        let mut xt = faer::Mat::from_fn(nt, 1, |i, _| g[i]);
        let lu = faer::MatRef::from_column_major_slice(&s, nt, nt).partial_piv_lu();
        lu.solve_transpose_in_place(xt.as_mut());
        let mut x = vec![0.0; n];
        for (i, &t) in self.trans.iter().enumerate() {
            x[t] = xt[(i, 0)];
        }
        for (p, &ri) in self.rot.iter().enumerate() {
            let yrow = &y[p * nt..(p + 1) * nt];
            x[ri] = z[p] - (0..nt).map(|j| yrow[j] * xt[(j, 0)]).sum::<f64>();
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }

    /// D in band storage, LU-factored without pivoting; `None` on a tiny pivot.
    fn factor_rotations(&self, k: &[f64], n: usize) -> Option<BandLu> {
        let nr = self.rot.len();
        let w = self.band;
        let mut lu = BandLu {
            n: nr,
            w,
            a: vec![0.0; nr * (2 * w + 1)],
        };
        for (p, &i) in self.rot.iter().enumerate() {
            for q in p.saturating_sub(w)..(p + w + 1).min(nr) {
                *lu.at(p, q) = k[i * n + self.rot[q]];
            }
        }
        let scale = (0..nr).map(|p| lu.get(p, p).abs()).fold(0.0, f64::max);
        for c in 0..nr {
            let pivot = lu.get(c, c);
            if pivot.is_nan() || pivot.abs() <= 1e-12 * scale {
                return None;
            }
            let end = (c + w + 1).min(nr);
            for i in c + 1..end {
                let l = lu.get(i, c) / pivot;
                *lu.at(i, c) = l;
                if l != 0.0 {
                    for j in c + 1..end {
                        let u = lu.get(c, j);
                        *lu.at(i, j) -= l * u;
                    }
                }
            }
        }
        Some(lu)
    }
}

/// A banded LU factorization (L unit lower, U upper, half bandwidth `w`), stored by rows.
struct BandLu {
    n: usize,
    w: usize,
    a: Vec<f64>,
}

impl BandLu {
    fn get(&self, i: usize, j: usize) -> f64 {
        self.a[i * (2 * self.w + 1) + j + self.w - i]
    }

    fn at(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.a[i * (2 * self.w + 1) + j + self.w - i]
    }

    /// Overwrites the `n × m` row-major block `b` with D⁻¹ b; rows are combined whole, so
    /// the inner loops run along the m columns.
    fn solve_rows(&self, b: &mut [f64], m: usize) {
        let (n, w) = (self.n, self.w);
        for i in 0..n {
            let (done, rest) = b.split_at_mut(i * m);
            let row = &mut rest[..m];
            for k in i.saturating_sub(w)..i {
                let l = self.get(i, k);
                if l != 0.0 {
                    for (v, u) in row.iter_mut().zip(&done[k * m..(k + 1) * m]) {
                        *v -= l * u;
                    }
                }
            }
        }
        for i in (0..n).rev() {
            let (head, tail) = b.split_at_mut((i + 1) * m);
            let row = &mut head[i * m..];
            for k in i + 1..(i + w + 1).min(n) {
                let u = self.get(i, k);
                if u != 0.0 {
                    for (v, x) in row.iter_mut().zip(&tail[(k - i - 1) * m..(k - i) * m]) {
                        *v -= u * x;
                    }
                }
            }
            let inv = 1.0 / self.get(i, i);
            for v in row.iter_mut() {
                *v *= inv;
            }
        }
    }
}

/// Reverse Cuthill–McKee order of the rotation DOFs `nodes` (free indices) on the graph of
/// shared elements: breadth first from a lowest-degree DOF, neighbours by increasing degree,
/// then reversed; every component in turn. It keeps D's bandwidth near the mesh width.
fn reverse_cuthill_mckee(
    nodes: &[usize],
    is_member: &[bool],
    elements: &[Vec<usize>],
    n: usize,
) -> Vec<usize> {
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for dofs in elements {
        for &a in dofs.iter().filter(|&&a| is_member[a]) {
            adj[a].extend(dofs.iter().filter(|&&b| b != a && is_member[b]));
        }
    }
    for list in &mut adj {
        list.sort_unstable();
        list.dedup();
    }
    let mut seen = vec![false; n];
    let mut order = Vec::with_capacity(nodes.len());
    let mut by_degree = nodes.to_vec();
    by_degree.sort_by_key(|&a| (adj[a].len(), a));
    for &first in &by_degree {
        if seen[first] {
            continue;
        }
        let start = peripheral(first, &adj);
        let component = breadth_first(start, &adj, &mut seen);
        order.extend(component);
    }
    order.reverse();
    order
}

/// The Cuthill–McKee sweep from `start` over its unseen component, marking it seen.
fn breadth_first(start: usize, adj: &[Vec<usize>], seen: &mut [bool]) -> Vec<usize> {
    let mut order = Vec::new();
    seen[start] = true;
    let mut queue = VecDeque::from([start]);
    while let Some(a) = queue.pop_front() {
        order.push(a);
        let mut next: Vec<usize> = adj[a].iter().copied().filter(|&b| !seen[b]).collect();
        next.sort_by_key(|&b| (adj[b].len(), b));
        for b in next {
            seen[b] = true;
            queue.push_back(b);
        }
    }
    order
}

/// A pseudo-peripheral vertex of `start`'s component (George–Liu): repeatedly jump to the
/// lowest-degree vertex of the last breadth-first level while the depth grows. Starting the
/// sweep at one end of a long body (an arm tip) rather than its middle halves the band.
fn peripheral(start: usize, adj: &[Vec<usize>]) -> usize {
    let mut best = start;
    let mut depth = 0;
    for _ in 0..8 {
        let last_level = deepest_level(best, adj);
        let (d, candidate) = last_level;
        if d <= depth && depth > 0 {
            break;
        }
        depth = d;
        if candidate == best {
            break;
        }
        best = candidate;
    }
    best
}

/// The depth of a breadth-first sweep from `start` and the lowest-degree vertex of its last
/// level.
fn deepest_level(start: usize, adj: &[Vec<usize>]) -> (usize, usize) {
    let mut level = vec![usize::MAX; adj.len()];
    level[start] = 0;
    let mut queue = VecDeque::from([start]);
    let mut last = (0, start);
    while let Some(a) = queue.pop_front() {
        let key = (
            level[a],
            std::cmp::Reverse(adj[a].len()),
            std::cmp::Reverse(a),
        );
        let best = (
            last.0,
            std::cmp::Reverse(adj[last.1].len()),
            std::cmp::Reverse(last.1),
        );
        if key > best {
            last = (level[a], a);
        }
        for &b in &adj[a] {
            if level[b] == usize::MAX {
                level[b] = level[a] + 1;
                queue.push_back(b);
            }
        }
    }
    last
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::SwimmerGeometry;
    use crate::shell::Material;
    use nalgebra::Vector3;

    /// On the paper's swimmer with its magnetic couples and a dense SPD stand-in for K_f, the
    /// condensed solve equals a dense LU of the whole tangent.
    #[test]
    fn condensed_solve_matches_the_full_system() {
        let sw = SwimmerGeometry::default().build().unwrap();
        let mut model =
            ShellModel::new(sw.mesh.clone(), Material::new(0.5, 0.3), 0.1, &sw.hinges).unwrap();
        model.set_fixed(&[]).unwrap();
        model
            .add_magnetic_region(&sw.magnetic_plus, sw.m0_plus, 62.9)
            .unwrap();
        model.set_field(Vector3::new(0.0, 1e-4, -2e-4));
        let (_, k) = model.assemble_dense();
        let n = model.free_dofs();
        let m = 3 * model.node_count();
        // K_f stand-in: −(c I + small symmetric coupling), negative definite like Eq. 44's
        let kf: Vec<f64> = (0..m * m)
            .map(|ij| {
                let (i, j) = (ij / m, ij % m);
                let c = if i == j { 1e-3 } else { 0.0 };
                -(c + 1e-6 / (1.0 + (i as f64 - j as f64).abs()))
            })
            .collect();
        let r: Vec<f64> = (0..n)
            .map(|i| ((i * 37 % 101) as f64 - 50.0) * 1e-3)
            .collect();
        let cond = Condenser::new(&model);
        assert!(cond.bandwidth() < 60, "bandwidth {}", cond.bandwidth());
        let x = cond.solve(&k, n, Some(&kf), &r).unwrap();
        // the full matrix K − K_f and its residual at x
        let mut full = k.clone();
        for d in 0..model.full_dofs() {
            for e in 0..model.full_dofs() {
                if model.is_rotation(d) || model.is_rotation(e) {
                    continue;
                }
                let (i, j) = (model.free_index(d).unwrap(), model.free_index(e).unwrap());
                full[i * n + j] -= kf[(3 * (d / 4) + d % 4) * m + 3 * (e / 4) + e % 4];
            }
        }
        let res = (0..n)
            .map(|i| {
                let ax: f64 = (0..n).map(|j| full[i * n + j] * x[j]).sum();
                (ax - r[i]).abs()
            })
            .fold(0.0, f64::max);
        let scale = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(res <= 1e-9 * scale, "residual {res:e} vs {scale:e}");
    }
}
