//! Direction cosine matrices (docs/conventions.md §2, Eqs. 6, 9, 16-17).
//!
//! Active rotations, mapping rotated-frame components to parent components:
//!
//! ```text
//!   Rz(a) = [ c -s  0 ]   Ry(a) = [ c  0  s ]   Rx(a) = [ 1  0  0 ]
//!           [ s  c  0 ]           [ 0  1  0 ]           [ 0  c -s ]
//!           [ 0  0  1 ]           [-s  0  c ]           [ 0  s  c ]
//! ```
//!
//! `D = -dC/da` and `E = dD/da = -d²C/da²` (Eqs. 9, 17). A 3-2-1 body
//! `T = C1 C2 C3 = Rz(a1) Ry(a2) Rx(a3)` (body -> p components); a rod has no
//! twist, `T = Rz(a1) Ry(a2)`. Partials, e.g. `dT/da1 = -D1 C2 C3`,
//! `d²T/da1da2 = D1 D2 C3`, `d²T/da1² = -E1 C2 C3`.

use nalgebra::{Matrix3, Vector3};

/// Rotation about the 3-axis.
#[inline]
pub fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Rotation about the 2-axis.
#[inline]
pub fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about the 1-axis.
#[inline]
pub fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// `D = -dRz/da`.
#[inline]
pub fn dz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(s, c, 0.0, -c, s, 0.0, 0.0, 0.0, 0.0)
}

/// `D = -dRy/da`.
#[inline]
pub fn dy(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(s, 0.0, -c, 0.0, 0.0, 0.0, c, 0.0, s)
}

/// `D = -dRx/da`.
#[inline]
pub fn dx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(0.0, 0.0, 0.0, 0.0, s, c, 0.0, -c, s)
}

/// `E = dDz/da = -d²Rz/da²`.
#[inline]
pub fn ez(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 0.0)
}

/// `E = dDy/da = -d²Ry/da²`.
#[inline]
pub fn ey(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 0.0, 0.0, -s, 0.0, c)
}

/// `E = dDx/da = -d²Rx/da²`.
#[inline]
pub fn ex(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(0.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// `T = Rz(a1) Ry(a2) Rx(a3)` with its first and second partials.
#[derive(Debug, Clone, Copy)]
pub struct Rot321 {
    /// `T` (body -> parent components).
    pub t: Matrix3<f64>,
    /// `dT/da_k`.
    pub dt: [Matrix3<f64>; 3],
    /// `d²T/da_j da_k` (symmetric in j, k).
    pub ddt: [[Matrix3<f64>; 3]; 3],
}

impl Rot321 {
    /// Build from the three angles (a1 about 3, a2 about 2, a3 about 1).
    pub fn new(a: [f64; 3]) -> Self {
        let (c1, c2, c3) = (rz(a[0]), ry(a[1]), rx(a[2]));
        let (d1, d2, d3) = (dz(a[0]), dy(a[1]), dx(a[2]));
        let (e1, e2, e3) = (ez(a[0]), ey(a[1]), ex(a[2]));
        let c23 = c2 * c3;
        let c12 = c1 * c2;
        let t = c1 * c23;
        let dt = [-(d1 * c23), -(c1 * d2 * c3), -(c12 * d3)];
        let d12 = d1 * d2 * c3;
        let d13 = d1 * c2 * d3;
        let d23 = c1 * d2 * d3;
        let ddt = [
            [-(e1 * c23), d12, d13],
            [d12, -(c1 * e2 * c3), d23],
            [d13, d23, -(c12 * e3)],
        ];
        Rot321 { t, dt, ddt }
    }

    /// `dT/dt = sum_k a_dot_k dT/da_k`.
    pub fn rate(&self, ad: [f64; 3]) -> Matrix3<f64> {
        self.dt[0] * ad[0] + self.dt[1] * ad[1] + self.dt[2] * ad[2]
    }

    /// `d²T/dt²` at zero angular accelerations: `sum_jk a_dot_j a_dot_k d²T/da_j da_k` (Eq. 16).
    pub fn accel0(&self, ad: [f64; 3]) -> Matrix3<f64> {
        let mut m = Matrix3::zeros();
        for j in 0..3 {
            for k in 0..3 {
                m += self.ddt[j][k] * (ad[j] * ad[k]);
            }
        }
        m
    }
}

/// `T = Rz(a1) Ry(a2)` (a rod) with its first and second partials.
#[derive(Debug, Clone, Copy)]
pub struct Rot32 {
    pub t: Matrix3<f64>,
    pub dt: [Matrix3<f64>; 2],
    pub ddt: [[Matrix3<f64>; 2]; 2],
}

impl Rot32 {
    pub fn new(a: [f64; 2]) -> Self {
        let (c1, c2) = (rz(a[0]), ry(a[1]));
        let (d1, d2) = (dz(a[0]), dy(a[1]));
        let (e1, e2) = (ez(a[0]), ey(a[1]));
        let d12 = d1 * d2;
        Rot32 {
            t: c1 * c2,
            dt: [-(d1 * c2), -(c1 * d2)],
            ddt: [[-(e1 * c2), d12], [d12, -(c1 * e2)]],
        }
    }
}

/// A rod's axis `b = T e1 = (c1 c2, s1 c2, -s2)` and its partials, in closed
/// form (the first column of [`Rot32`] and of its partials).
#[derive(Debug, Clone, Copy)]
pub struct RodAxis {
    /// `b = T e1`.
    pub b: Vector3<f64>,
    /// `db/da_k`.
    pub db: [Vector3<f64>; 2],
    /// `d²b/da_j da_k`: `[11, 12, 22]`.
    pub ddb: [Vector3<f64>; 3],
    /// `u2 = Rz(a1) e2 = (-s1, c1, 0)` and `du2/da1 = (-c1, -s1, 0)`.
    pub u2: Vector3<f64>,
    pub du2: Vector3<f64>,
    /// cos a2, for the singularity guard.
    pub cos2: f64,
}

impl RodAxis {
    #[inline]
    pub fn new(a1: f64, a2: f64) -> Self {
        let (s1, c1) = a1.sin_cos();
        let (s2, c2) = a2.sin_cos();
        RodAxis {
            b: Vector3::new(c1 * c2, s1 * c2, -s2),
            db: [Vector3::new(-s1 * c2, c1 * c2, 0.0), Vector3::new(-c1 * s2, -s1 * s2, -c2)],
            ddb: [
                Vector3::new(-c1 * c2, -s1 * c2, 0.0),
                Vector3::new(s1 * s2, -c1 * s2, 0.0),
                Vector3::new(-c1 * c2, -s1 * c2, s2),
            ],
            u2: Vector3::new(-s1, c1, 0.0),
            du2: Vector3::new(-c1, -s1, 0.0),
            cos2: c2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 1e-5;

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).abs().max() < tol
    }

    #[test]
    fn d_and_e_are_minus_first_and_second_derivatives() {
        for &a in &[0.0, 0.3, -1.2, 2.9, 4.4] {
            for (c, d, e) in [
                (rz as fn(f64) -> Matrix3<f64>, dz as fn(f64) -> Matrix3<f64>, ez as fn(f64) -> Matrix3<f64>),
                (ry, dy, ey),
                (rx, dx, ex),
            ] {
                let fd = -(c(a + H) - c(a - H)) / (2.0 * H);
                assert!(close(&fd, &d(a), 1e-9), "D at {a}");
                let fde = (d(a + H) - d(a - H)) / (2.0 * H);
                assert!(close(&fde, &e(a), 1e-9), "E at {a}");
                // orthogonality
                assert!(close(&(c(a) * c(a).transpose()), &Matrix3::identity(), 1e-15));
            }
        }
    }

    #[test]
    fn rot321_partials_match_finite_differences() {
        let a = [0.7, -0.4, 1.9];
        let r = Rot321::new(a);
        assert!(close(&r.t, &(rz(a[0]) * ry(a[1]) * rx(a[2])), 1e-15));
        for k in 0..3 {
            let mut ap = a;
            let mut am = a;
            ap[k] += H;
            am[k] -= H;
            let (rp, rm) = (Rot321::new(ap), Rot321::new(am));
            assert!(close(&((rp.t - rm.t) / (2.0 * H)), &r.dt[k], 1e-9), "dT/da{k}");
            for j in 0..3 {
                let fd = (rp.dt[j] - rm.dt[j]) / (2.0 * H);
                assert!(close(&fd, &r.ddt[k][j], 1e-9), "d2T/da{k}da{j}");
            }
        }
    }

    #[test]
    fn rod_axis_is_first_column_of_rot32() {
        let a = [2.1, 0.6];
        let r = Rot32::new(a);
        let ax = RodAxis::new(a[0], a[1]);
        let e1 = Vector3::x();
        assert!((r.t * e1 - ax.b).norm() < 1e-15);
        assert!((r.dt[0] * e1 - ax.db[0]).norm() < 1e-15);
        assert!((r.dt[1] * e1 - ax.db[1]).norm() < 1e-15);
        assert!((r.ddt[0][0] * e1 - ax.ddb[0]).norm() < 1e-15);
        assert!((r.ddt[0][1] * e1 - ax.ddb[1]).norm() < 1e-15);
        assert!((r.ddt[1][1] * e1 - ax.ddb[2]).norm() < 1e-15);
        assert!((rz(a[0]) * Vector3::y() - ax.u2).norm() < 1e-15);
        for k in 0..2 {
            let mut ap = a;
            let mut am = a;
            ap[k] += H;
            am[k] -= H;
            let (rp, rm) = (Rot32::new(ap), Rot32::new(am));
            assert!(close(&((rp.t - rm.t) / (2.0 * H)), &r.dt[k], 1e-9));
            for j in 0..2 {
                assert!(close(&((rp.dt[j] - rm.dt[j]) / (2.0 * H)), &r.ddt[k][j], 1e-9));
            }
        }
    }
}
