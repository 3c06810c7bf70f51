//! Nodal triads (V1, V2, Vn) and their updates (paper Eqs. 6, 8, 9 and 18).

use nalgebra::{Matrix3, Vector3};

/// An orthonormal nodal triad: the director `vn` and the two rotation axes `v1`, `v2`,
/// with `v1 × v2 = vn`. The rotational DOFs α, β are rotations about `v1`, `v2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triad {
    pub v1: Vector3<f64>,
    pub v2: Vector3<f64>,
    pub vn: Vector3<f64>,
}

impl Triad {
    /// Triad of a free node from its director (Eqs. 8–9): `V1 = e2 × Vn / ‖e2 × Vn‖`,
    /// `V2 = Vn × V1`; when `e2` and `Vn` are collinear, `V1 = e3` (made orthogonal to Vn).
    pub fn from_director(vn: Vector3<f64>) -> Triad {
        let vn = vn.normalize();
        let c = Vector3::y().cross(&vn);
        let v1 = if c.norm() > 1e-8 {
            c.normalize()
        } else {
            let e3 = Vector3::z();
            (e3 - vn * vn.dot(&e3)).normalize()
        };
        Triad {
            v1,
            v2: vn.cross(&v1),
            vn,
        }
    }

    /// Triad of a hinge node (Eq. 18): `V2` follows the hinge axis, `V1 = V2 × Vn`. The director
    /// is kept as it is (the shared α may tilt it along the axis: the hinge line bends), so V2
    /// is the axis made orthogonal to the director, the closest unit vector to it in that plane.
    pub fn from_hinge_axis(vn: Vector3<f64>, axis: Vector3<f64>) -> Triad {
        let vn = vn.normalize();
        let v2 = (axis - vn * axis.dot(&vn)).normalize();
        Triad {
            v1: v2.cross(&vn),
            v2,
            vn,
        }
    }

    /// The whole triad turned by the rotation `α V1 + β V2` (exact, Eq. 6 with Rodrigues'
    /// formula), re-orthonormalized against round-off. The axes V1, V2 then
    /// move with the material instead of being rebuilt from the director by Eq. 8, whose
    /// `e2 × Vn` is singular at a director along e2 (an arm folded by 90° about x): there the
    /// rebuilt axes turn about the director by an angle set by round-off, and although the
    /// converged state does not depend on them, the Newton path does (the magnetic couple's
    /// tangent is not a tensor in α, β), so two solves of one motion could part there.
    pub fn rotated(&self, alpha: f64, beta: f64) -> Triad {
        let q = rotation_matrix(&(self.v1 * alpha + self.v2 * beta));
        let vn = (q * self.vn).normalize();
        let v1 = q * self.v1;
        let v1 = (v1 - vn * vn.dot(&v1)).normalize();
        Triad {
            v1,
            v2: vn.cross(&v1),
            vn,
        }
    }
}

/// Rotation tensor `Q = exp(θ×)` of a rotation vector θ (Rodrigues).
pub fn rotation_matrix(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t = theta.norm();
    let w = theta.cross_matrix();
    // sin(t)/t and (1 − cos t)/t² with their series near t = 0 (no 0/0)
    let (a, b) = if t < 1e-4 {
        (1.0 - t * t / 6.0, 0.5 - t * t / 24.0)
    } else {
        (t.sin() / t, (1.0 - t.cos()) / (t * t))
    };
    Matrix3::identity() + w * a + w * w * b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triads_are_orthonormal_right_handed() {
        for vn in [
            Vector3::z(),
            Vector3::y(),
            Vector3::new(0.3, -0.8, 0.2),
            -Vector3::x(),
        ] {
            let t = Triad::from_director(vn);
            assert!((t.v1.cross(&t.v2) - t.vn).norm() < 1e-14);
            assert!((t.v1.norm() - 1.0).abs() < 1e-14 && (t.v2.norm() - 1.0).abs() < 1e-14);
        }
        let h = Triad::from_hinge_axis(Vector3::new(0.0, 0.1, 1.0), Vector3::x());
        assert!((h.v2 - Vector3::x()).norm() < 1e-14);
        assert!((h.v1.cross(&h.v2) - h.vn).norm() < 1e-14);
        assert!(h.vn.dot(&h.v2).abs() < 1e-14);
        // a director tilted along the axis is kept; V2 leaves the axis only by that tilt
        let vn = Vector3::new(0.1, 0.0, 1.0).normalize();
        let h = Triad::from_hinge_axis(vn, Vector3::x());
        assert!((h.vn - vn).norm() < 1e-14 && h.vn.dot(&h.v2).abs() < 1e-14);
        assert!((h.v2.dot(&Vector3::x()) - vn.z).abs() < 1e-14);
    }

    #[test]
    fn a_turned_triad_keeps_its_axes_through_a_director_along_e2() {
        // folding about x through 90° in small increments takes Vn = z to y; the axes turn
        // with it (V1 stays x, V2 = Vn × V1 = −z), where Eq. 8 rebuilt from Vn near y would
        // take V1 = e2 × Vn, whose direction at a director along e2 only round-off sets
        let mut t = Triad::from_director(Vector3::z());
        let steps = 97;
        for _ in 0..steps {
            t = t.rotated(-std::f64::consts::FRAC_PI_2 / steps as f64, 0.0);
        }
        assert!((t.vn - Vector3::y()).norm() < 1e-13, "{}", t.vn);
        assert!((t.v1 - Vector3::x()).norm() < 1e-13, "{}", t.v1);
        assert!((t.v2 + Vector3::z()).norm() < 1e-13, "{}", t.v2);
        // a general turn: the triad is R applied to each axis, orthonormal and right-handed
        let t0 = Triad::from_director(Vector3::new(0.3, -0.8, 0.2));
        let (a, b) = (0.4, -1.3);
        let r = rotation_matrix(&(t0.v1 * a + t0.v2 * b));
        let t = t0.rotated(a, b);
        assert!((t.vn - r * t0.vn).norm() < 1e-14);
        assert!((t.v1 - r * t0.v1).norm() < 1e-14 && (t.v2 - r * t0.v2).norm() < 1e-14);
        assert!((t.v1.cross(&t.v2) - t.vn).norm() < 1e-14);
    }

    #[test]
    fn rotation_matches_axis_angle() {
        // 90° about x takes z to −y
        let q = rotation_matrix(&(Vector3::x() * std::f64::consts::FRAC_PI_2));
        assert!((q * Vector3::z() + Vector3::y()).norm() < 1e-14);
        let q = rotation_matrix(&Vector3::new(1e-6, 0.0, 0.0));
        assert!((q * Vector3::z() - Vector3::new(0.0, -1e-6, 1.0)).norm() < 1e-12);
    }
}
