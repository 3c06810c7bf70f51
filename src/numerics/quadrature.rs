//! Quadrature rules shared by the shell elements, the boundary elements and the reference
//! solutions: the triangle rules in barycentric coordinates and Gauss–Legendre on an interval.

/// A rule on the triangle: barycentric points and weights summing to 1 (the integral over a
/// triangle of area A is `A Σ w f(p)`).
#[derive(Clone, Debug)]
pub struct TriangleRule {
    pub bary: Vec<[f64; 3]>,
    pub weight: Vec<f64>,
}

/// Radon's 7-point rule, exact for polynomials of degree 5 (Stroud 1971, T2:5-1): the
/// centroid and two orbits of three points, `(b, a, a)` and its cyclic permutations with
/// `a = (6 ∓ √15)/21`, `b = (9 ± 2√15)/21` (= 1 − 2a, each rounded once), weights 9/40 and `(155 ∓ √15)/1200`.
pub fn triangle_radon7() -> TriangleRule {
    let s15 = 15f64.sqrt();
    let orbits = [
        (6.0 - s15, 9.0 + 2.0 * s15, 155.0 - s15),
        (6.0 + s15, 9.0 - 2.0 * s15, 155.0 + s15),
    ]
    .map(|(a, b, w)| (a / 21.0, b / 21.0, w / 1200.0));
    let mut bary = vec![[1.0 / 3.0; 3]];
    let mut weight = vec![9.0 / 40.0];
    for (a, b, w) in orbits {
        for k in 0..3 {
            let mut p = [a; 3];
            p[k] = b;
            bary.push(p);
            weight.push(w);
        }
    }
    TriangleRule { bary, weight }
}

/// The 3-point rule at (2/3, 1/6, 1/6) and its permutations, exact for degree 2 (Stroud
/// T2:2-1).
pub fn triangle_three() -> TriangleRule {
    let mut bary = Vec::new();
    for k in 0..3 {
        let mut p = [1.0 / 6.0; 3];
        p[k] = 2.0 / 3.0;
        bary.push(p);
    }
    TriangleRule {
        bary,
        weight: vec![1.0 / 3.0; 3],
    }
}

/// The 3-point Gauss rule on [−1, 1] (exact for degree 5): the shells' through-thickness rule.
pub fn gauss_legendre_3() -> [(f64, f64); 3] {
    let g = (0.6f64).sqrt();
    [(-g, 5.0 / 9.0), (0.0, 8.0 / 9.0), (g, 5.0 / 9.0)]
}

/// Gauss–Legendre nodes and weights on [0, 1], increasing: the roots of P_n by Newton's
/// method from Tricomi's guess cos(π(i + ¾)/(n + ½)), P_n by the three-term recurrence
/// k P_k = (2k − 1) x P_{k−1} − (k − 1) P_{k−2}, P_n' = n (x P_n − P_{n−1}) / (x² − 1), weights
/// 2 / ((1 − x²) P_n'²) on [−1, 1] (Abramowitz & Stegun 1964, 25.4.29 and 22.7.10), halved.
pub fn gauss_legendre_01(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            let p = if n == 0 { 1.0 } else { p1 };
            dp = n as f64 * (x * p - p0) / (x * x - 1.0);
            let step = p / dp;
            x -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out.push((0.5 * (1.0 - x), 0.5 * w));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// ∫ₐᵇ f by the n-point Gauss–Legendre rule (exact for polynomials of degree 2n − 1).
pub fn integrate_gauss_legendre(
    rule: &[(f64, f64)],
    a: f64,
    b: f64,
    f: impl Fn(f64) -> f64,
) -> f64 {
    (b - a)
        * rule
            .iter()
            .map(|&(x, w)| w * f(a + (b - a) * x))
            .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ over the unit right triangle of r^i s^j = i! j! / (i + j + 2)!.
    fn monomial(i: i32, j: i32) -> f64 {
        let fact = |n: i32| (1..=n).map(f64::from).product::<f64>();
        fact(i) * fact(j) / fact(i + j + 2)
    }

    #[test]
    fn triangle_rules_are_exact_to_their_degree() {
        for (rule, degree) in [(triangle_radon7(), 5), (triangle_three(), 2)] {
            for i in 0..=degree {
                for j in 0..=degree - i {
                    let q: f64 = rule
                        .bary
                        .iter()
                        .zip(&rule.weight)
                        .map(|(p, w)| 0.5 * w * p[1].powi(i) * p[2].powi(j))
                        .sum();
                    assert!((q - monomial(i, j)).abs() < 1e-15, "r^{i} s^{j}: {q}");
                }
            }
        }
    }

    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        let rule = gauss_legendre_01(32);
        let q = integrate_gauss_legendre(&rule, 0.0, 2.0, |x| x.powi(62)) / 2f64.powi(63);
        assert!((q - 1.0 / 63.0).abs() < 1e-14 / 63.0, "{q}");
        let q = integrate_gauss_legendre(&rule, 0.0, std::f64::consts::PI, f64::sin);
        assert!((q - 2.0).abs() < 1e-14);
        let sum: f64 = rule.iter().map(|p| p.1).sum();
        assert!((sum - 1.0).abs() < 1e-14);
        let three = gauss_legendre_01(3);
        for (g, (x, w)) in gauss_legendre_3().iter().zip(three) {
            assert!((0.5 * (1.0 - g.0) - x).abs() < 1e-15 || (0.5 * (1.0 + g.0) - x).abs() < 1e-15);
            assert!((0.5 * g.1 - w).abs() < 1e-15);
        }
    }
}
