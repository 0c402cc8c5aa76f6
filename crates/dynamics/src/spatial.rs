//! Spatial algebra: rigid transforms, twists, wrenches and rigid-body inertias.
//!
//! Conventions (as Pinocchio and Featherstone's *Rigid Body Dynamics
//! Algorithms*, with Pinocchio's ordering):
//!
//! * a [`Motion`] (twist) is `(v, ω)`: linear velocity of the point at the
//!   frame origin, then angular velocity, both in frame coordinates (m/s, rad/s);
//! * a [`Force`] (wrench) is `(f, n)`: force, then moment about the frame
//!   origin (N, N·m);
//! * a [`Transform`] `(R, p)` maps frame coordinates to parent coordinates,
//!   `x_parent = R x + p`: the columns of `R` are the frame's axes and `p` its
//!   origin, in the parent;
//! * an [`Inertia`] is stored as `(m, h, I_o)`: mass, first moment `h = m c`
//!   (`c` the centre of mass) and the rotational inertia about the frame
//!   **origin**; this form adds linearly (no division by the mass), so
//!   composite and merged inertias, massless bodies included, are plain sums.

use nalgebra::{Matrix3, Vector3};

/// 3-vector.
pub type Vec3 = Vector3<f64>;
/// 3×3 matrix.
pub type Mat3 = Matrix3<f64>;

/// `a · b` for 3 × 3 matrices, written out on scalars (the compiler keeps
/// them in registers; nalgebra's generic product shuffles SSE2 pairs).
#[inline(always)]
pub(crate) fn mat3_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    Mat3::new(
        a.m11 * b.m11 + a.m12 * b.m21 + a.m13 * b.m31,
        a.m11 * b.m12 + a.m12 * b.m22 + a.m13 * b.m32,
        a.m11 * b.m13 + a.m12 * b.m23 + a.m13 * b.m33,
        a.m21 * b.m11 + a.m22 * b.m21 + a.m23 * b.m31,
        a.m21 * b.m12 + a.m22 * b.m22 + a.m23 * b.m32,
        a.m21 * b.m13 + a.m22 * b.m23 + a.m23 * b.m33,
        a.m31 * b.m11 + a.m32 * b.m21 + a.m33 * b.m31,
        a.m31 * b.m12 + a.m32 * b.m22 + a.m33 * b.m32,
        a.m31 * b.m13 + a.m32 * b.m23 + a.m33 * b.m33,
    )
}

/// `a · v` for a 3 × 3 matrix, on scalars.
#[inline(always)]
pub(crate) fn mat3_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    Vec3::new(
        a.m11 * v.x + a.m12 * v.y + a.m13 * v.z,
        a.m21 * v.x + a.m22 * v.y + a.m23 * v.z,
        a.m31 * v.x + a.m32 * v.y + a.m33 * v.z,
    )
}

/// `aᵀ · v` for a 3 × 3 matrix, on scalars.
#[inline(always)]
pub(crate) fn mat3_tr_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    Vec3::new(
        a.m11 * v.x + a.m21 * v.y + a.m31 * v.z,
        a.m12 * v.x + a.m22 * v.y + a.m32 * v.z,
        a.m13 * v.x + a.m23 * v.y + a.m33 * v.z,
    )
}

/// The cross-product matrix `[a]×`, with `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// `(sin x, cos x)` in one range reduction.
///
/// Cody–Waite reduction by π/4 with a three-part π/4 and the minimax
/// polynomials of Cephes (S. Moshier) on `[−π/4, π/4]`; within 1 ulp or so of
/// the correctly rounded result for `|x| ≤ 1e6` (the unit test compares it
/// with the platform's `sin`/`cos` to 2.3e-16 absolute), and the platform's
/// `sin_cos` beyond that. About twice as fast as calling `sin` and `cos`,
/// which matters because every joint of every algorithm needs one.
#[inline]
#[allow(clippy::excessive_precision)] // the published coefficients, digit for digit
pub fn sin_cos(x: f64) -> (f64, f64) {
    const FOUR_OVER_PI: f64 = 1.273_239_544_735_162_7;
    const DP1: f64 = 7.853_981_256_484_985_351_56E-1;
    const DP2: f64 = 3.774_894_707_930_798_176_68E-8;
    const DP3: f64 = 2.695_151_429_079_059_526_45E-15;
    const S: [f64; 6] = [
        1.589_623_015_765_465_680_60E-10,
        -2.505_074_776_285_780_728_66E-8,
        2.755_731_362_138_572_452_13E-6,
        -1.984_126_982_958_953_859_96E-4,
        8.333_333_333_322_118_588_78E-3,
        -1.666_666_666_666_663_072_95E-1,
    ];
    const C: [f64; 6] = [
        -1.135_853_652_138_768_173_00E-11,
        2.087_570_084_197_473_167_78E-9,
        -2.755_731_417_929_673_881_12E-7,
        2.480_158_728_885_170_453_48E-5,
        -1.388_888_888_887_305_641_16E-3,
        4.166_666_666_666_659_292_18E-2,
    ];
    let a = x.abs();
    if a.is_nan() || a > 1e6 {
        return x.sin_cos();
    }
    let mut y = (a * FOUR_OVER_PI).floor();
    // 0 ≤ y ≤ 1.3e6: adding 1.5·2⁵² puts y's integer value in the low
    // mantissa bits (exactly), cheaper than a saturating float-to-int cast
    let mut j = (y + 6_755_399_441_055_744.0).to_bits() & 7;
    if j & 1 == 1 {
        j += 1;
        y += 1.0;
    }
    let j = (j & 7) as u8;
    let z = ((a - y * DP1) - y * DP2) - y * DP3;
    let zz = z * z;
    let ps =
        z + z * zz * (((((S[0] * zz + S[1]) * zz + S[2]) * zz + S[3]) * zz + S[4]) * zz + S[5]);
    let pc = 1.0 - 0.5 * zz
        + zz * zz * (((((C[0] * zz + C[1]) * zz + C[2]) * zz + C[3]) * zz + C[4]) * zz + C[5]);
    let (jj, flip) = if j > 3 { (j - 4, true) } else { (j, false) };
    let swap = jj == 1 || jj == 2;
    let mut sin = if swap { pc } else { ps };
    let mut cos = if swap { ps } else { pc };
    if flip != (x < 0.0) {
        sin = -sin;
    }
    if flip != (jj > 1) {
        cos = -cos;
    }
    (sin, cos)
}

/// Rotation by `angle` (rad) about the unit `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = sin_cos(angle);
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Mat3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// Rotation from URDF roll–pitch–yaw: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
pub fn rpy(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The rotation vector `θ u` of a rotation matrix (the inverse of
/// [`axis_angle`]), robust near `θ = 0` and `θ = π`; `θ ∈ [0, π]`.
pub fn log3(r: &Mat3) -> Vec3 {
    let v = Vec3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = s.atan2(c);
    if s > 1e-6 {
        return v * (theta / s);
    }
    if c > 0.0 {
        // θ ≈ 0: θ/sin θ ≈ 1 + θ²/6
        return v * (1.0 + theta * theta / 6.0);
    }
    // θ ≈ π: R ≈ 2 u uᵀ − I; take the largest diagonal for u, sign from v
    let d = Vec3::new(r[(0, 0)], r[(1, 1)], r[(2, 2)]);
    let k = d.imax();
    let mut u = Vec3::zeros();
    u[k] = ((d[k] + 1.0) * 0.5).max(0.0).sqrt();
    for i in 0..3 {
        if i != k {
            u[i] = (r[(i, k)] + r[(k, i)]) / (4.0 * u[k]);
        }
    }
    let u = u.normalize();
    let u = if u.dot(&v) < 0.0 { -u } else { u };
    u * theta
}

/// A rigid transform `(R, p)`: `x_parent = R x + p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation: columns are the frame's axes in the parent.
    pub rot: Mat3,
    /// Translation: the frame's origin in the parent (m).
    pub trans: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Self = Self {
        rot: Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        trans: Vec3::new(0.0, 0.0, 0.0),
    };

    /// From rotation and translation.
    #[inline]
    pub fn new(rot: Mat3, trans: Vec3) -> Self {
        Self { rot, trans }
    }

    /// A URDF `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy_: [f64; 3]) -> Self {
        Self {
            rot: rpy(rpy_[0], rpy_[1], rpy_[2]),
            trans: Vec3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// Composition `self ∘ other`: maps `other`'s frame to `self`'s parent.
    #[inline]
    pub fn compose(&self, other: &Self) -> Self {
        Self {
            rot: mat3_mul(&self.rot, &other.rot),
            trans: mat3_vec(&self.rot, &other.trans) + self.trans,
        }
    }

    /// The inverse transform.
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rot.transpose();
        Self {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// Maps a point from frame to parent coordinates.
    #[inline]
    pub fn apply(&self, x: &Vec3) -> Vec3 {
        self.rot * x + self.trans
    }

    /// Motion from frame to parent coordinates.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = mat3_vec(&self.rot, &m.ang);
        Motion {
            lin: mat3_vec(&self.rot, &m.lin) + self.trans.cross(&w),
            ang: w,
        }
    }

    /// Motion from parent to frame coordinates.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: mat3_tr_vec(&self.rot, &(m.lin - self.trans.cross(&m.ang))),
            ang: mat3_tr_vec(&self.rot, &m.ang),
        }
    }

    /// Force from frame to parent coordinates.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = mat3_vec(&self.rot, &f.lin);
        Force {
            lin,
            ang: mat3_vec(&self.rot, &f.ang) + self.trans.cross(&lin),
        }
    }

    /// Force from parent to frame coordinates.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            lin: mat3_tr_vec(&self.rot, &f.lin),
            ang: mat3_tr_vec(&self.rot, &(f.ang - self.trans.cross(&f.lin))),
        }
    }
}

/// A twist `(v, ω)` (spatial motion vector).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part `v` (velocity of the point at the frame origin).
    pub lin: Vec3,
    /// Angular part `ω`.
    pub ang: Vec3,
}

impl Motion {
    /// Zero twist.
    pub const ZERO: Self = Self {
        lin: Vec3::new(0.0, 0.0, 0.0),
        ang: Vec3::new(0.0, 0.0, 0.0),
    };

    /// From linear and angular parts.
    #[inline]
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Self { lin, ang }
    }

    /// Motion cross motion `self × m` (the Lie bracket).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// Motion cross force `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// The power pairing `self · f = v·f + ω·n`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }

    /// `self · s` with `s` read as a force (used on columns of motion subspaces).
    #[inline]
    pub fn scaled(&self, k: f64) -> Motion {
        Motion {
            lin: self.lin * k,
            ang: self.ang * k,
        }
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl std::ops::Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

impl std::ops::AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

/// A wrench `(f, n)` (spatial force vector).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force `f`.
    pub lin: Vec3,
    /// Moment `n` about the frame origin.
    pub ang: Vec3,
}

impl Force {
    /// Zero wrench.
    pub const ZERO: Self = Self {
        lin: Vec3::new(0.0, 0.0, 0.0),
        ang: Vec3::new(0.0, 0.0, 0.0),
    };

    /// From force and moment.
    #[inline]
    pub fn new(lin: Vec3, ang: Vec3) -> Self {
        Self { lin, ang }
    }

    /// Scaled by `k`.
    #[inline]
    pub fn scaled(&self, k: f64) -> Force {
        Force {
            lin: self.lin * k,
            ang: self.ang * k,
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

impl std::ops::SubAssign for Force {
    #[inline]
    fn sub_assign(&mut self, o: Force) {
        self.lin -= o.lin;
        self.ang -= o.ang;
    }
}

/// A rigid-body spatial inertia as `(m, h = m c, I_o)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass `m` (kg).
    pub mass: f64,
    /// First moment of mass `h = m c` (kg·m), `c` the centre of mass.
    pub first_moment: Vec3,
    /// Rotational inertia about the frame origin (kg·m²), symmetric.
    pub rot_origin: Mat3,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::ZERO
    }
}

impl Inertia {
    /// The massless body.
    pub const ZERO: Self = Self {
        mass: 0.0,
        first_moment: Vec3::new(0.0, 0.0, 0.0),
        rot_origin: Mat3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// From mass, centre of mass `c` and rotational inertia about the centre
    /// of mass `i_c` (all in this frame): `I_o = I_c + m [c]×ᵀ[c]×`.
    pub fn from_com(mass: f64, com: Vec3, i_c: Mat3) -> Self {
        let cx = skew(&com);
        Self {
            mass,
            first_moment: com * mass,
            rot_origin: i_c - cx * cx * mass,
        }
    }

    /// Centre of mass (`None` for a massless body).
    pub fn com(&self) -> Option<Vec3> {
        (self.mass > 0.0).then(|| self.first_moment / self.mass)
    }

    /// Rotational inertia about the centre of mass (zero for a massless body).
    pub fn rot_com(&self) -> Mat3 {
        match self.com() {
            Some(c) => {
                let cx = skew(&c);
                self.rot_origin + cx * cx * self.mass
            }
            None => self.rot_origin,
        }
    }

    /// The momentum `I v` of a body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let h = &self.first_moment;
        Force {
            lin: v.lin * self.mass - h.cross(&v.ang),
            ang: mat3_vec(&self.rot_origin, &v.ang) + h.cross(&v.lin),
        }
    }

    /// This inertia expressed in the parent frame of `x` (`x` maps this frame
    /// to the parent): with `h̃ = R h`, `m' = m`, `h' = h̃ + m p` and
    /// `I_o' = R I_o Rᵀ + 2 (h̃·p) E − (p h̃ᵀ + h̃ pᵀ) + m (|p|² E − p pᵀ)`
    /// (the parallel-axis theorem in first-moment form), written out on the
    /// six independent entries of the symmetric result.
    #[inline]
    pub fn transformed(&self, x: &Transform) -> Inertia {
        let r = &x.rot;
        let p = &x.trans;
        let m = self.mass;
        let h = mat3_vec(r, &self.first_moment);
        // A = R I_o, then S = A Rᵀ (symmetric: six entries)
        let a = mat3_mul(r, &self.rot_origin);
        let (r00, r01, r02) = (r.m11, r.m12, r.m13);
        let (r10, r11, r12) = (r.m21, r.m22, r.m23);
        let (r20, r21, r22) = (r.m31, r.m32, r.m33);
        let (px, py, pz) = (p.x, p.y, p.z);
        let (hx, hy, hz) = (h.x, h.y, h.z);
        let d = 2.0 * (hx * px + hy * py + hz * pz) + m * (px * px + py * py + pz * pz);
        let s00 = a.m11 * r00 + a.m12 * r01 + a.m13 * r02 - 2.0 * px * hx - m * px * px + d;
        let s11 = a.m21 * r10 + a.m22 * r11 + a.m23 * r12 - 2.0 * py * hy - m * py * py + d;
        let s22 = a.m31 * r20 + a.m32 * r21 + a.m33 * r22 - 2.0 * pz * hz - m * pz * pz + d;
        let s01 = a.m11 * r10 + a.m12 * r11 + a.m13 * r12 - (px * hy + hx * py) - m * px * py;
        let s02 = a.m11 * r20 + a.m12 * r21 + a.m13 * r22 - (px * hz + hx * pz) - m * px * pz;
        let s12 = a.m21 * r20 + a.m22 * r21 + a.m23 * r22 - (py * hz + hy * pz) - m * py * pz;
        Inertia {
            mass: m,
            first_moment: h + p * m,
            rot_origin: Mat3::new(s00, s01, s02, s01, s11, s12, s02, s12, s22),
        }
    }
}

impl std::ops::Add for Inertia {
    type Output = Inertia;
    #[inline]
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            rot_origin: self.rot_origin + o.rot_origin,
        }
    }
}

impl std::ops::AddAssign for Inertia {
    #[inline]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.first_moment += o.first_moment;
        self.rot_origin += o.rot_origin;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_inertia() -> Inertia {
        let i_c = Mat3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.015, -0.02, 0.015, 0.2);
        Inertia::from_com(2.5, Vec3::new(0.1, -0.05, 0.2), i_c)
    }

    fn sample_transform() -> Transform {
        Transform::new(rpy(0.3, -0.7, 1.1), Vec3::new(0.4, -0.2, 0.9))
    }

    #[test]
    fn rpy_and_axis_angle_agree() {
        let r = rpy(0.0, 0.0, 0.7);
        let a = axis_angle(&Vec3::z(), 0.7);
        assert!((r - a).norm() < 1e-15);
        let r = rpy(0.4, 0.0, 0.0);
        let a = axis_angle(&Vec3::x(), 0.4);
        assert!((r - a).norm() < 1e-15);
        let r = rpy(0.1, 0.2, 0.3);
        let composed =
            axis_angle(&Vec3::z(), 0.3) * axis_angle(&Vec3::y(), 0.2) * axis_angle(&Vec3::x(), 0.1);
        assert!((r - composed).norm() < 1e-15);
        assert!((r * r.transpose() - Mat3::identity()).norm() < 1e-15);
    }

    #[test]
    fn sin_cos_matches_the_platform() {
        let mut worst: f64 = 0.0;
        let mut x = -200.0;
        while x < 200.0 {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        for k in -64..=64 {
            // multiples of π/4 and their neighbours, where the branches switch
            for d in [-1e-15, 0.0, 1e-15] {
                let x = k as f64 * std::f64::consts::FRAC_PI_4 + d;
                let (s, c) = sin_cos(x);
                worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            }
        }
        for x in [
            1e5 + 0.3,
            -7.77e5,
            1e6,
            1e7,
            f64::MIN_POSITIVE,
            -0.0,
            1e-300,
        ] {
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst <= 2.3e-16, "worst absolute difference {worst:e}");
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }

    #[test]
    fn log3_inverts_axis_angle_everywhere() {
        let axis = Vec3::new(0.3, -0.5, 0.81).normalize();
        for &theta in &[
            0.0,
            1e-9,
            1e-4,
            0.3,
            1.5,
            3.0,
            std::f64::consts::PI - 1e-7,
            std::f64::consts::PI,
        ] {
            let w = log3(&axis_angle(&axis, theta));
            assert!(
                (w - axis * theta).norm() < 1e-9 || theta > 3.0,
                "θ = {theta}: {w}"
            );
            let u = if w.norm() > 0.0 { w.normalize() } else { axis };
            assert!(
                (axis_angle(&u, w.norm()) - axis_angle(&axis, theta)).norm() < 1e-9,
                "θ = {theta}"
            );
        }
    }

    #[test]
    fn power_is_frame_invariant() {
        let x = sample_transform();
        let v = Motion::new(Vec3::new(1.0, -2.0, 0.5), Vec3::new(0.3, 0.1, -0.7));
        let f = Force::new(Vec3::new(-0.4, 2.0, 1.5), Vec3::new(0.9, -1.1, 0.2));
        let p_child = v.dot(&f);
        let p_parent = x.act_motion(&v).dot(&x.act_force(&f));
        assert!((p_child - p_parent).abs() < 1e-13);
        let back = x.inv_act_motion(&x.act_motion(&v));
        assert!((back.lin - v.lin).norm() + (back.ang - v.ang).norm() < 1e-14);
        let back = x.inv_act_force(&x.act_force(&f));
        assert!((back.lin - f.lin).norm() + (back.ang - f.ang).norm() < 1e-14);
        let xi = x.inverse().compose(&x);
        assert!((xi.rot - Mat3::identity()).norm() + xi.trans.norm() < 1e-14);
    }

    #[test]
    fn inertia_transform_commutes_with_momentum() {
        // (X I) (X v) = X (I v): momentum transforms as a force.
        let i = sample_inertia();
        let x = sample_transform();
        let v = Motion::new(Vec3::new(0.2, 0.1, -0.3), Vec3::new(1.0, -0.5, 0.25));
        let lhs = i.transformed(&x).mul_motion(&x.act_motion(&v));
        let rhs = x.act_force(&i.mul_motion(&v));
        assert!((lhs.lin - rhs.lin).norm() + (lhs.ang - rhs.ang).norm() < 1e-13);
        // the centre-of-mass inertia is invariant up to rotation
        let t = i.transformed(&x);
        let ic = x.rot * i.rot_com() * x.rot.transpose();
        assert!((t.rot_com() - ic).norm() < 1e-13);
        assert!((t.com().unwrap() - x.apply(&i.com().unwrap())).norm() < 1e-14);
    }

    #[test]
    fn cross_products_are_dual() {
        // (v × m) · f = −m · (v ×* f)
        let v = Motion::new(Vec3::new(0.3, -0.1, 0.8), Vec3::new(-0.2, 0.5, 0.4));
        let m = Motion::new(Vec3::new(1.0, 0.2, -0.6), Vec3::new(0.7, -0.3, 0.1));
        let f = Force::new(Vec3::new(0.5, 0.5, -1.0), Vec3::new(-0.2, 0.9, 0.3));
        let lhs = v.cross(&m).dot(&f);
        let rhs = -m.dot(&v.cross_force(&f));
        assert!((lhs - rhs).abs() < 1e-14);
    }
}
