//! The canonical z-form of a serial revolute chain (ARCHITECTURE.md, "Kinematics").
//!
//! Every chain is stored as
//!
//! ```text
//! T_tip(q) = F_0 Rz(q_0) F_1 Rz(q_1) ... F_{n-1} Rz(q_{n-1}) F_tip
//! ```
//!
//! with `F_i = (R_i, p_i)` fixed rigid transforms and `Rz(q) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]`.
//! A URDF joint `A_i Rot(a_i, q_i)` (origin `A_i`, unit axis `a_i`) is rewritten with a fixed
//! rotation `Q_i` that maps `e_z` onto `a_i`: `Rot(a, q) = Q Rz(q) Q^T`, hence
//! `F_0 = A_0 Q_0`, `F_i = Q_{i-1}^T A_i Q_i`, `F_tip = Q_{n-1}^T A_tip` (fixed joints are
//! multiplied into the `A`s). `Q = I` for `a = +z`, `Q = Rx(pi)` for `a = -z`, otherwise
//! the Rodrigues rotation about `e_z x a`.

/// A fixed rigid transform `x -> rot * x + trans`; `rot` is row-major (`rot[row][col]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fixed {
    /// Rotation matrix, row-major.
    pub rot: [[f64; 3]; 3],
    /// Translation in metres.
    pub trans: [f64; 3],
}

/// A serial revolute chain in z-form: `fixed` holds `F_0 .. F_{n-1}` then `F_tip`
/// (`n + 1` entries); `elbow` is the joint whose origin is the elbow point.
#[derive(Clone, Debug, PartialEq)]
pub struct ZChain {
    /// `F_0, ..., F_{n-1}, F_tip`.
    pub fixed: Vec<Fixed>,
    /// Index of the elbow joint (`0 <= elbow < n`).
    pub elbow: usize,
}

impl ZChain {
    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.fixed.len() - 1
    }
}

impl Default for Fixed {
    fn default() -> Self {
        Fixed::IDENTITY
    }
}

impl Fixed {
    /// The identity transform.
    pub const IDENTITY: Fixed = Fixed {
        rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        trans: [0.0; 3],
    };

    /// A pure translation.
    pub fn translation(t: [f64; 3]) -> Fixed {
        Fixed {
            rot: Fixed::IDENTITY.rot,
            trans: t,
        }
    }

    /// A pure rotation.
    pub fn rotation(rot: [[f64; 3]; 3]) -> Fixed {
        Fixed {
            rot,
            trans: [0.0; 3],
        }
    }

    /// URDF `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`, then translate by `xyz`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Fixed {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        let rot = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ];
        Fixed { rot, trans: xyz }
    }

    /// Rotation about local z by `q`.
    pub fn rot_z(q: f64) -> Fixed {
        let (s, c) = q.sin_cos();
        Fixed::rotation([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    }

    /// The rotation `Q` with `Q e_z = axis` (axis must be a unit vector), chosen as
    /// documented in the module: identity for `+z`, `Rx(pi)` for `-z`, else Rodrigues.
    pub fn z_to_axis(axis: [f64; 3]) -> Fixed {
        let [x, y, z] = axis;
        if x == 0.0 && y == 0.0 {
            return if z > 0.0 {
                Fixed::IDENTITY
            } else {
                Fixed::rotation([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
            };
        }
        // Rotation about k = (e_z x a)/|e_z x a| = (-y, x, 0)/sin by angle theta, cos = z.
        let s = (x * x + y * y).sqrt();
        let c = z;
        let (kx, ky) = (-y / s, x / s);
        let v = 1.0 - c;
        // R = c I + s [k]x + v k k^T with kz = 0.
        let rot = [
            [c + v * kx * kx, v * kx * ky, s * ky],
            [v * kx * ky, c + v * ky * ky, -s * kx],
            [-s * ky, s * kx, c],
        ];
        Fixed::rotation(rot)
    }

    /// Composition `self * other` (apply `other` first).
    pub fn then(&self, other: &Fixed) -> Fixed {
        Fixed {
            rot: mat_mul(&self.rot, &other.rot),
            trans: add(self.apply_rot(other.trans), self.trans),
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Fixed {
        let rt = transpose(&self.rot);
        let t = mat_vec(&rt, self.trans);
        Fixed {
            rot: rt,
            trans: [-t[0], -t[1], -t[2]],
        }
    }

    /// `rot * v`.
    pub fn apply_rot(&self, v: [f64; 3]) -> [f64; 3] {
        mat_vec(&self.rot, v)
    }

    /// `rot * v + trans`.
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        add(self.apply_rot(v), self.trans)
    }

    /// As a nalgebra isometry.
    pub fn to_isometry(&self) -> nalgebra::Isometry3<f64> {
        let r = &self.rot;
        let m = nalgebra::Matrix3::new(
            r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
        );
        let rot = nalgebra::UnitQuaternion::from_matrix(&m);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(self.trans[0], self.trans[1], self.trans[2]),
            rot,
        )
    }

    /// Snaps entries within `1e-15` of 0 or ±1 to those values (keeps `cos(pi/2)` noise out
    /// of the z-form, so an axis-aligned chain stays exactly axis-aligned).
    pub fn cleaned(mut self) -> Fixed {
        for row in self.rot.iter_mut() {
            for v in row.iter_mut() {
                for target in [0.0, 1.0, -1.0] {
                    if (*v - target).abs() < 1e-15 {
                        *v = target;
                    }
                }
            }
        }
        for v in self.trans.iter_mut() {
            if v.abs() < 1e-16 {
                *v = 0.0;
            }
        }
        self
    }
}

pub(crate) fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    m
}

pub(crate) fn mat_vec(a: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

pub(crate) fn transpose(a: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}

pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        (0..3).all(|i| (a[i] - b[i]).abs() < 1e-12)
    }

    #[test]
    fn z_to_axis_maps_z_onto_axis() {
        for axis in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
            [0.6, 0.0, 0.8],
            [0.48, -0.6, -0.64],
        ] {
            let q = Fixed::z_to_axis(axis);
            assert!(close(q.apply_rot([0.0, 0.0, 1.0]), axis), "{axis:?}");
            let qtq = mat_mul(&transpose(&q.rot), &q.rot);
            assert!(
                close(qtq[0], [1.0, 0.0, 0.0])
                    && close(qtq[1], [0.0, 1.0, 0.0])
                    && close(qtq[2], [0.0, 0.0, 1.0])
            );
        }
    }

    #[test]
    fn rpy_matches_nalgebra_euler() {
        let f = Fixed::from_xyz_rpy([0.1, 0.2, 0.3], [0.3, -0.7, 1.1]);
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        for i in 0..3 {
            for j in 0..3 {
                assert!((f.rot[i][j] - r[(i, j)]).abs() < 1e-14);
            }
        }
        let inv = f.inverse().then(&f);
        assert!(close(inv.trans, [0.0; 3]) && close(inv.rot[0], [1.0, 0.0, 0.0]));
    }
}
