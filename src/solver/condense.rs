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
//! fifth, and D⁻¹ C costs little with D banded after a reverse Cuthill–McKee ordering. The
//! blocks are scattered straight from the element values, so the n × n tangent is never
//! formed.

use crate::numerics::linalg::{dot, DenseLu};
use crate::shell::ShellModel;
use rayon::prelude::*;
use std::collections::VecDeque;

/// Column blocks of Y, solved in parallel: a fixed count (not the thread count), so that
/// the sums, and so the results, do not depend on the machine.
const Y_BLOCKS: usize = 2;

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
    /// Column ranges of Y ([`Y_BLOCKS`] of them): Y is stored block after block, each
    /// row-major, so that the blocks' band solves run in parallel (see [`Condenser::y_row`]).
    y_blocks: Vec<(usize, usize)>,
    /// Rows of B (one per translation position) as CSR over rotation positions.
    b_start: Vec<usize>,
    b_cols: Vec<usize>,
    /// Where each value of the assembled tangent (the model's pattern order) goes.
    dest: Vec<Dest>,
}

/// The block an entry of the tangent belongs to, with its index there.
#[derive(Clone, Copy)]
enum Dest {
    /// A, into S (row-major over translation positions).
    S(u32),
    /// B, into the CSR values.
    B(u32),
    /// C, into Y (row-major, rotation rows × translation columns): Y starts as C.
    Y(u32),
    /// D, into the band storage.
    D(u32),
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
        let mut b_rows = vec![Vec::new(); trans.len()];
        for dofs in &elements {
            for &a in dofs {
                for &b in dofs {
                    match (is_rot[a], is_rot[b]) {
                        (true, true) => band = band.max(rot_pos[a].abs_diff(rot_pos[b])),
                        (false, true) => b_rows[trans_pos[a]].push(rot_pos[b]),
                        _ => {}
                    }
                }
            }
        }
        let mut b_start = vec![0];
        let mut b_cols = Vec::new();
        for mut cols in b_rows {
            cols.sort_unstable();
            cols.dedup();
            b_cols.extend(cols);
            b_start.push(b_cols.len());
        }
        let (nt, w) = (trans.len(), band);
        let b_index = |i: usize, p: usize| {
            let row = &b_cols[b_start[i]..b_start[i + 1]];
            b_start[i] + row.binary_search(&p).expect("a B column of the pattern")
        };
        let parts = Y_BLOCKS.clamp(1, nt.max(1));
        let y_blocks: Vec<(usize, usize)> = (0..parts)
            .map(|b| (b * nt / parts, (b + 1) * nt / parts))
            .collect();
        let nr = rot.len();
        let y_index = |p: usize, q: usize| {
            let &block = y_blocks
                .iter()
                .find(|(c0, c1)| (*c0..*c1).contains(&q))
                .expect("a column block");
            y_row_start(nr, block, p) + q - block.0
        };
        // the assembled tangent lists, element by element, every pair of its free DOFs
        let mut dest = Vec::new();
        for dofs in &elements {
            for &a in dofs {
                for &b in dofs {
                    let to = match (is_rot[a], is_rot[b]) {
                        (false, false) => Dest::S((trans_pos[a] * nt + trans_pos[b]) as u32),
                        (false, true) => Dest::B(b_index(trans_pos[a], rot_pos[b]) as u32),
                        (true, false) => Dest::Y(y_index(rot_pos[a], trans_pos[b]) as u32),
                        (true, true) => {
                            let (p, q) = (rot_pos[a], rot_pos[b]);
                            Dest::D((p * (2 * w + 1) + q + w - p) as u32)
                        }
                    };
                    dest.push(to);
                }
            }
        }
        Condenser {
            trans,
            trans_fluid,
            fluid_dim: 3 * model.node_count(),
            rot,
            band,
            y_blocks,
            b_start,
            b_cols,
            dest,
        }
    }

    /// Half bandwidth of the rotation block in its band order.
    pub fn bandwidth(&self) -> usize {
        self.band
    }

    /// Solves `(K − K_f) x = r` over the free DOFs: `tangent` the structural tangent's values
    /// in the model's pattern order (`Assembled::tangent`), `kf` the fluid operator over all
    /// translations (row-major, 3N × 3N) if any. `None` when D has a pivot too small to
    /// eliminate without pivoting or S is singular; the caller then solves the full system.
    pub fn solve(&self, tangent: &[f64], kf: Option<&[f64]>, r: &[f64]) -> Option<Vec<f64>> {
        self.factor(tangent, kf)?.apply(self, r)
    }

    /// The condensed factorization of `K − K_f` (arguments as in [`Self::solve`]); `None`
    /// on a tiny pivot of D. The blocks are scattered straight from the element values: the
    /// dense n × n tangent is never formed.
    fn factor(&self, tangent: &[f64], kf: Option<&[f64]>) -> Option<CondensedFactor> {
        let (nt, nr, w) = (self.trans.len(), self.rot.len(), self.band);
        // S starts as −K_f over the free translations (zero without fluid), Y as C
        let mut s = vec![0.0; nt * nt];
        if let Some(kf) = kf {
            let m = self.fluid_dim;
            let all_free = nt == m;
            s.par_chunks_mut(nt.max(1))
                .enumerate()
                .for_each(|(i, srow)| {
                    let fi = self.trans_fluid[i];
                    let frow = &kf[fi * m..(fi + 1) * m];
                    if all_free {
                        // every translation free: the fluid numbering is S's
                        for (v, f) in srow.iter_mut().zip(frow) {
                            *v = -f;
                        }
                    } else {
                        for (v, &j) in srow.iter_mut().zip(&self.trans_fluid) {
                            *v = -frow[j];
                        }
                    }
                });
        }
        let mut y = vec![0.0; nr * nt];
        let mut b = vec![0.0; self.b_cols.len()];
        let mut d = BandLu {
            n: nr,
            w,
            a: vec![0.0; nr * (2 * w + 1)],
        };
        for (to, &v) in self.dest.iter().zip(tangent) {
            match *to {
                Dest::S(i) => s[i as usize] += v,
                Dest::B(i) => b[i as usize] += v,
                Dest::Y(i) => y[i as usize] += v,
                Dest::D(i) => d.a[i as usize] += v,
            }
        }
        d.factor()?;
        // Y = D⁻¹ C, block by block in parallel
        let mut blocks = Vec::with_capacity(self.y_blocks.len());
        let mut rest = y.as_mut_slice();
        for &(c0, c1) in &self.y_blocks {
            let (block, tail) = rest.split_at_mut(nr * (c1 - c0));
            blocks.push((block, c1 - c0));
            rest = tail;
        }
        blocks
            .into_par_iter()
            .for_each(|(block, width)| d.solve_rows(block, width));
        // S = A − K_f − B Y, rows in parallel
        s.par_chunks_mut(nt.max(1))
            .enumerate()
            .for_each(|(i, srow)| {
                let row = self.b_start[i]..self.b_start[i + 1];
                for (&p, &bv) in self.b_cols[row.clone()].iter().zip(&b[row]) {
                    for &block in &self.y_blocks {
                        let yrow = self.y_row(&y, block, p);
                        for (v, yv) in srow[block.0..block.1].iter_mut().zip(yrow) {
                            *v -= bv * yv;
                        }
                    }
                }
            });
        // row-major S read column-major is Sᵀ: factor that and solve transposed (one
        // thread: faer's two-thread LU of this size was measured twice as slow)
        let lu = DenseLu::new(s, nt);
        Some(CondensedFactor { d, y, b, lu })
    }
}

/// A one-thread rayon pool for dense factorizations of a few hundred unknowns, which faer
/// runs faster on one thread than on two here (built once).
pub fn single_thread() -> &'static rayon::ThreadPool {
    &solo_pools()[0]
}

/// One one-thread pool per core, for the calling thread's lane (built once per lane):
/// independent dense solves run side by side, each on one thread. A lane is the calling
/// thread's index in its rayon pool (modulo the core count; 0 outside a pool), so runs side
/// by side on different threads of a pool, as the points of a sweep are, get pools of
/// their own instead of queueing on one set.
pub fn solo_pools() -> &'static [rayon::ThreadPool] {
    type Lane = std::sync::OnceLock<Vec<rayon::ThreadPool>>;
    static LANES: std::sync::OnceLock<Vec<Lane>> = std::sync::OnceLock::new();
    let cores = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 8);
    let lanes = LANES.get_or_init(|| (0..cores).map(|_| Lane::new()).collect());
    let lane = rayon::current_thread_index().unwrap_or(0) % lanes.len();
    lanes[lane].get_or_init(|| {
        (0..cores)
            .map(|_| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .expect("a one-thread pool")
            })
            .collect()
    })
}

/// Where row `p` of the Y block `(c0, c1)` starts in the blocked storage.
fn y_row_start(nr: usize, (c0, c1): (usize, usize), p: usize) -> usize {
    nr * c0 + p * (c1 - c0)
}

impl Condenser {
    /// Row `p` of Y restricted to the columns of `block`.
    fn y_row<'a>(&self, y: &'a [f64], block: (usize, usize), p: usize) -> &'a [f64] {
        let start = y_row_start(self.rot.len(), block, p);
        &y[start..start + block.1 - block.0]
    }
}

/// `K − K_f` factored by condensing the rotations (see the module notes).
struct CondensedFactor {
    d: BandLu,
    /// D⁻¹ C, rotation rows × translation columns, in the condenser's column blocks.
    y: Vec<f64>,
    /// The values of B, in the condenser's CSR order.
    b: Vec<f64>,
    /// LU of Sᵀ (S row-major read column-major).
    lu: DenseLu,
}

impl CondensedFactor {
    /// x = (K − K_f)⁻¹ r of the factored tangent: `S x_t = r_t − B D⁻¹ r_r`, then
    /// `x_r = D⁻¹ r_r − Y x_t`; `None` if S was singular (a non-finite solution).
    fn apply(&self, c: &Condenser, r: &[f64]) -> Option<Vec<f64>> {
        let nt = c.trans.len();
        let mut z: Vec<f64> = c.rot.iter().map(|&i| r[i]).collect();
        self.d.solve_rows(&mut z, 1);
        let mut xt = faer::Mat::from_fn(nt, 1, |i, _| {
            let bz: f64 = (c.b_start[i]..c.b_start[i + 1])
                .map(|k| self.b[k] * z[c.b_cols[k]])
                .sum();
            r[c.trans[i]] - bz
        });
        self.lu.solve_transpose_in_place(xt.as_mut());
        let xt: Vec<f64> = (0..nt).map(|i| xt[(i, 0)]).collect();
        let mut x = vec![0.0; r.len()];
        for (&t, &v) in c.trans.iter().zip(&xt) {
            x[t] = v;
        }
        for (p, &ri) in c.rot.iter().enumerate() {
            let mut yx = 0.0;
            for &block in &c.y_blocks {
                yx += dot(c.y_row(&self.y, block, p), &xt[block.0..block.1]);
            }
            x[ri] = z[p] - yx;
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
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

    /// LU without pivoting in place; `None` on a pivot below 1e-12 of the largest diagonal
    /// entry (or NaN).
    fn factor(&mut self) -> Option<()> {
        let (n, w) = (self.n, self.w);
        let scale = (0..n).map(|p| self.get(p, p).abs()).fold(0.0, f64::max);
        for c in 0..n {
            let pivot = self.get(c, c);
            if pivot.is_nan() || pivot.abs() <= 1e-12 * scale {
                return None;
            }
            let end = (c + w + 1).min(n);
            for i in c + 1..end {
                let l = self.get(i, c) / pivot;
                *self.at(i, c) = l;
                if l != 0.0 {
                    for j in c + 1..end {
                        let u = self.get(c, j);
                        *self.at(i, j) -= l * u;
                    }
                }
            }
        }
        Some(())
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
        let t = crate::table1::TABLE1;
        let sw = SwimmerGeometry::paper_mesh().build().unwrap();
        let material = Material::new(t.youngs_modulus, t.poisson_ratio);
        let mut model =
            ShellModel::new(sw.mesh.clone(), material, t.thickness, &sw.hinges).unwrap();
        model.set_fixed(&[]).unwrap();
        crate::magnet::couple::magnetize(&mut model, &sw.magnetic_plus, sw.m0_plus, t.remanence)
            .unwrap();
        model.set_field(Vector3::new(0.0, 1e-4, -2e-4));
        let asm = model.assemble();
        let k = model.dense_tangent(&asm);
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
        let x = cond.solve(&asm.tangent, Some(&kf), &r).unwrap();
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
