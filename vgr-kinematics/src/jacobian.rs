//! The 4-DOF eye-in-hand interaction matrix (image Jacobian) and its inverse
//! (thesis §4.2, Eqs. 19–28).
//!
//! # Derivation
//!
//! The printed Eqs. 27–28 are garbled (a duplicated row, a missing column, a
//! `w` where a depth belongs), so the matrix is derived here from the camera
//! model of [`PinholeCamera`](crate::PinholeCamera) and
//! [`SideCamera`](crate::SideCamera) and checked against finite differences
//! of their `project` in the tests.
//!
//! Tool point `p`, heading `θ`; the camera heading is `α = θ + ψ` (`ψ` the
//! mount yaw) and its optical centre sits at `p + R(θ)·o` (`o` the mount
//! offset, `o_z` the camera height above the tool point). A target top at
//! world `T` has, in the camera-heading frame, `d = R(α)ᵀ(T − p) − R(−ψ)·o`,
//! depth `Z = −d_z` (camera height above the part top), and image
//! coordinates `u − c_u = f·d_x / Z`, `v − c_v = −f·d_y / Z`. With
//! `ū = u − c_u`, `v̄ = v − c_v`, `o' = R(−ψ)·o`, `c = cos α`, `s = sin α`,
//! differentiating with respect to the world tool motion `(dx, dy, dz, dθ)`:
//!
//! ```text
//!        dx         dy        dz       dθ
//! du [ −f·c/Z    −f·s/Z    −ū/Z    −v̄ + f·o'_y/Z ]
//! dv [ −f·s/Z     f·c/Z    −v̄/Z     ū + f·o'_x/Z ]
//! dw [   0          0        k          0        ]
//! dϑ [   0          0        0         −1        ]
//! ```
//!
//! `k = f_side / depth_side` (px/mm, the thesis' `c_z`): `w`, the side-camera
//! gap from the gripper's lowest point down to the part top, grows by `k`
//! pixels per millimetre the tool rises. `ϑ`, the image angle, is measured
//! counter-clockwise as the image is displayed (`atan2(−Δv, Δu)`), so it
//! equals the world angle of the target minus the camera heading and turns
//! by `−dθ`. The controller does not know `Z`: it estimates it from the side
//! camera as `Z = o_z + w / k` (camera height above the fingertips plus the
//! fingertips' height above the part top), which is why the thesis writes the
//! inverse in terms of `w`.
//!
//! The top-left 2×2 block is `(f/Z)·M` with `M = [[−c, −s], [−s, c]]`, a
//! reflection (`M⁻¹ = M`), so the inverse is closed-form:
//!
//! ```text
//! J⁻¹ = [ (Z/f)·M   −(Z/f)·M·b_z / k   (Z/f)·M·b_θ ]
//!       [   0             1/k               0      ]
//!       [   0              0               −1      ]
//! ```
//!
//! where `b_z`, `b_θ` are the `dz` and `dθ` columns of the `(u, v)` rows, and
//! `det J = k·(f/Z)²`.

use nalgebra::Matrix4;

use crate::camera::PinholeCamera;
use crate::error::{KinematicsError, ensure_finite};
use crate::side_camera::SideCamera;
use vgr_types::ImageState;

/// Below this `|det J|` the state is treated as singular: a command computed
/// there would be huge. `det J = k·(f/Z)²` is about 66 with the gripper on
/// the part and 0.24 two metres above it with the default cameras.
pub const MIN_DETERMINANT: f64 = 1e-9;

/// The nominal geometry the visual-servo controller uses to build its
/// interaction matrix (the `c_x`, `c_y`, `c_z` of §4.2 and the camera's
/// place on the tool). These are the controller's beliefs, not the truth:
/// a real or simulated cell may differ from them.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ServoGeometry {
    /// Eye-in-hand focal length, px (the thesis' `c_x = c_y`: square pixels).
    pub focal_px: f64,
    /// Eye-in-hand principal point `u`, px.
    pub cx: f64,
    /// Eye-in-hand principal point `v`, px.
    pub cy: f64,
    /// Optical centre relative to the tool point, tool frame, mm; `[2]` is
    /// the camera's height above the fingertips.
    pub mount_offset: [f64; 3],
    /// Believed camera misalignment about the optical axis, rad (0 when
    /// unknown).
    pub mount_yaw: f64,
    /// Side-camera scale `c_z`: pixels of `w` per millimetre of height at the
    /// work area, px/mm.
    pub side_px_per_mm: f64,
    /// The tool heading θ at which the matrix is evaluated, rad. The world
    /// `x`/`y` columns turn with the camera; set it from the arm's pose each
    /// step with [`ServoGeometry::at_heading`] (the thesis servoes with θ
    /// fixed, so 0 is the common case).
    pub tool_theta: f64,
}

impl Default for ServoGeometry {
    /// The default [`PinholeCamera`] and [`SideCamera`] with the work area at
    /// world `x = 0` (600 mm from the side camera: 1.5 px/mm), heading 0.
    fn default() -> Self {
        let camera = PinholeCamera::default();
        let side = SideCamera::default();
        Self {
            focal_px: camera.focal_px,
            cx: camera.cx,
            cy: camera.cy,
            mount_offset: camera.mount.offset,
            mount_yaw: camera.mount.yaw,
            side_px_per_mm: side.focal_px / (0.0 - side.position[0]),
            tool_theta: 0.0,
        }
    }
}

impl ServoGeometry {
    /// The nominal geometry of a camera pair: the eye-in-hand intrinsics and
    /// mount (offset and yaw; pitch and roll are taken as zero), and the
    /// side camera's scale at a work area `side_depth_mm` in front of it
    /// (along world `x`).
    pub fn from_cameras(
        camera: &PinholeCamera,
        side: &SideCamera,
        side_depth_mm: f64,
    ) -> Result<Self, KinematicsError> {
        camera.validate()?;
        let side_px_per_mm = side.px_per_mm_at_depth(side_depth_mm)?;
        let geometry = Self {
            focal_px: camera.focal_px,
            cx: camera.cx,
            cy: camera.cy,
            mount_offset: camera.mount.offset,
            mount_yaw: camera.mount.yaw,
            side_px_per_mm,
            tool_theta: 0.0,
        };
        geometry.validate()?;
        Ok(geometry)
    }

    /// This geometry evaluated at tool heading `theta` (rad).
    pub fn at_heading(self, theta: f64) -> Self {
        Self {
            tool_theta: theta,
            ..self
        }
    }

    /// Checks every constant is finite and the focal length, side scale and
    /// camera height are positive.
    pub fn validate(&self) -> Result<(), KinematicsError> {
        for (name, value) in [
            ("focal_px", self.focal_px),
            ("cx", self.cx),
            ("cy", self.cy),
            ("mount_offset.x", self.mount_offset[0]),
            ("mount_offset.y", self.mount_offset[1]),
            ("mount_offset.z", self.mount_offset[2]),
            ("mount_yaw", self.mount_yaw),
            ("side_px_per_mm", self.side_px_per_mm),
            ("tool_theta", self.tool_theta),
        ] {
            ensure_finite(name, value)?;
        }
        for (name, value) in [
            ("focal_px", self.focal_px),
            ("side_px_per_mm", self.side_px_per_mm),
            ("mount_offset.z", self.mount_offset[2]),
        ] {
            if value <= 0.0 {
                return Err(KinematicsError::InvalidParameter {
                    name,
                    reason: format!("must be positive, got {value}"),
                });
            }
        }
        Ok(())
    }

    /// The estimated depth of the part top below the camera, mm:
    /// camera height above the fingertips plus the fingertips' height above
    /// the part (`w / c_z`).
    pub fn target_depth(&self, w: f64) -> Result<f64, KinematicsError> {
        ensure_finite("w", w)?;
        let depth = self.mount_offset[2] + w / self.side_px_per_mm;
        if depth <= 1e-6 {
            return Err(KinematicsError::BehindCamera { depth });
        }
        // A finite but huge w overflows the depth.
        ensure_finite("depth", depth)
    }
}

/// The pieces both matrices are built from, computed once.
struct Terms {
    /// `f / Z`.
    scale: f64,
    c: f64,
    s: f64,
    /// `dz` column of the `(u, v)` rows.
    bz: [f64; 2],
    /// `dθ` column of the `(u, v)` rows.
    bt: [f64; 2],
    k: f64,
}

fn terms(s: &ImageState, g: &ServoGeometry) -> Result<Terms, KinematicsError> {
    g.validate()?;
    ensure_finite("u", s.u)?;
    ensure_finite("v", s.v)?;
    ensure_finite("theta", s.theta)?;
    let depth = g.target_depth(s.w)?;
    let k = g.side_px_per_mm;
    let scale = g.focal_px / depth;
    let det = k * scale * scale;
    if !det.is_finite() || det < MIN_DETERMINANT {
        return Err(KinematicsError::Singular { determinant: det });
    }
    let (sin_psi, cos_psi) = g.mount_yaw.sin_cos();
    // o' = R(−ψ)·o: the mount offset in the camera-heading frame.
    let ox = cos_psi * g.mount_offset[0] + sin_psi * g.mount_offset[1];
    let oy = -sin_psi * g.mount_offset[0] + cos_psi * g.mount_offset[1];
    let (sa, ca) = (g.tool_theta + g.mount_yaw).sin_cos();
    let du = s.u - g.cx;
    let dv = s.v - g.cy;
    Ok(Terms {
        scale,
        c: ca,
        s: sa,
        bz: [-du / depth, -dv / depth],
        bt: [-dv + scale * oy, du + scale * ox],
        k,
    })
}

/// The interaction matrix `J`: `d(u, v, w, ϑ) = J · d(x, y, z, θ)` for a
/// world-frame tool motion, at image state `s` (see the module docs for the
/// derivation and conventions).
///
/// Errors: non-finite state or geometry (or an entry that overflows), a depth estimate at or behind the
/// camera, or `|det J|` below [`MIN_DETERMINANT`] (`Singular`).
///
/// ```
/// use vgr_kinematics::{ImageState, ServoGeometry, interaction_matrix};
/// let g = ServoGeometry::default();
/// let j = interaction_matrix(&ImageState::new(g.cx, g.cy, 60.0, 0.0), &g)?;
/// // Rising 1 mm opens the side-camera gap by c_z pixels.
/// assert!((j[(2, 2)] - g.side_px_per_mm).abs() < 1e-12);
/// # Ok::<(), vgr_kinematics::KinematicsError>(())
/// ```
pub fn interaction_matrix(
    s: &ImageState,
    g: &ServoGeometry,
) -> Result<Matrix4<f64>, KinematicsError> {
    Ok(matrix_pair(s, g)?.0)
}

/// The inverse interaction matrix `J⁻¹`, the plant model of the PD servo:
/// `d(x, y, z, θ) = J⁻¹ · d(u, v, w, ϑ)`. Closed form (module docs), no
/// allocation; the same errors as [`interaction_matrix`].
///
/// ```
/// use vgr_kinematics::{ImageState, ServoGeometry, inverse_jacobian};
/// use nalgebra::Vector4;
/// let g = ServoGeometry::default();
/// let s = ImageState::new(g.cx + 50.0, g.cy, 80.0, 0.0);
/// let motion = inverse_jacobian(&s, &g)? * Vector4::new(-10.0, 0.0, 0.0, 0.0);
/// // To move the target 10 px towards −u the tool moves along world +x.
/// assert!(motion[0] > 0.0);
/// # Ok::<(), vgr_kinematics::KinematicsError>(())
/// ```
pub fn inverse_jacobian(
    s: &ImageState,
    g: &ServoGeometry,
) -> Result<Matrix4<f64>, KinematicsError> {
    Ok(matrix_pair(s, g)?.1)
}

/// `J` and `J⁻¹` together, both checked finite: with extreme but finite
/// input one can overflow while the other does not, and the two public
/// functions must agree on which states they accept.
fn matrix_pair(
    s: &ImageState,
    g: &ServoGeometry,
) -> Result<(Matrix4<f64>, Matrix4<f64>), KinematicsError> {
    let t = terms(s, g)?;
    let f = t.scale;
    let jacobian = Matrix4::new(
        -f * t.c,
        -f * t.s,
        t.bz[0],
        t.bt[0], //
        -f * t.s,
        f * t.c,
        t.bz[1],
        t.bt[1], //
        0.0,
        0.0,
        t.k,
        0.0, //
        0.0,
        0.0,
        0.0,
        -1.0,
    );
    let r = 1.0 / t.scale;
    // (Z/f)·M with M = [[−c, −s], [−s, c]].
    let a = [[-r * t.c, -r * t.s], [-r * t.s, r * t.c]];
    let mul = |b: [f64; 2]| {
        [
            a[0][0] * b[0] + a[0][1] * b[1],
            a[1][0] * b[0] + a[1][1] * b[1],
        ]
    };
    let z_col = mul(t.bz);
    let t_col = mul(t.bt);
    let inv_k = 1.0 / t.k;
    let inverse = Matrix4::new(
        a[0][0],
        a[0][1],
        -z_col[0] * inv_k,
        t_col[0], //
        a[1][0],
        a[1][1],
        -z_col[1] * inv_k,
        t_col[1], //
        0.0,
        0.0,
        inv_k,
        0.0, //
        0.0,
        0.0,
        0.0,
        -1.0,
    );
    Ok((finite(jacobian)?, finite(inverse)?))
}

/// Finite inputs can still overflow (a state or principal point near
/// `f64::MAX`): an error rather than a matrix of infinities and NaN.
fn finite(m: Matrix4<f64>) -> Result<Matrix4<f64>, KinematicsError> {
    match m.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(KinematicsError::NotFinite {
            name: "matrix entry",
            value,
        }),
        None => Ok(m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::point_image_state;
    use nalgebra::Point3;
    use proptest::prelude::*;
    use vgr_types::WorldPose;

    /// Cameras with a misaligned eye-in-hand mount (yaw only: the nominal
    /// model has no pitch or roll) and a side camera at height `side_z`.
    fn cameras(yaw: f64, offset: [f64; 3], side_z: f64) -> (PinholeCamera, SideCamera) {
        let mut camera = PinholeCamera::default();
        camera.mount.yaw = yaw;
        camera.mount.offset = offset;
        camera.focal_px = 750.0;
        camera.cx = 330.0;
        camera.cy = 236.0;
        let side = SideCamera {
            position: [-600.0, 0.0, side_z],
            ..SideCamera::default()
        };
        (camera, side)
    }

    fn geometry_for(camera: &PinholeCamera, side: &SideCamera, tool: &WorldPose) -> ServoGeometry {
        ServoGeometry::from_cameras(camera, side, tool.x - side.position[0])
            .expect("valid cameras")
            .at_heading(tool.theta)
    }

    /// Central differences of the point projection in each world tool axis.
    fn numeric_jacobian(
        camera: &PinholeCamera,
        side: &SideCamera,
        target: &Point3<f64>,
        angle: f64,
        tool: &WorldPose,
    ) -> Matrix4<f64> {
        let mut j = Matrix4::zeros();
        for axis in 0..4 {
            let h = if axis == 3 { 1e-6 } else { 1e-4 };
            let mut plus = tool.to_vector();
            let mut minus = tool.to_vector();
            plus[axis] += h;
            minus[axis] -= h;
            let sp = point_image_state(camera, side, target, angle, &WorldPose::from_vector(&plus))
                .expect("visible")
                .to_vector();
            let sm =
                point_image_state(camera, side, target, angle, &WorldPose::from_vector(&minus))
                    .expect("visible")
                    .to_vector();
            j.set_column(axis, &((sp - sm) / (2.0 * h)));
        }
        j
    }

    fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
        assert!(
            (a - b).abs() <= tol * (1.0 + b.abs()),
            "{what}: analytic {a} vs numeric {b}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// The u, v and ϑ rows match finite differences of `project` at the
        /// true depth (the state's w made consistent with it), for any
        /// heading, mount yaw and off-axis offset.
        #[test]
        fn image_rows_match_finite_differences(
            x in -80.0..80.0f64, y in -80.0..80.0f64, z in 30.0..250.0f64,
            theta in -3.0..3.0f64, yaw in -0.1..0.1f64,
            ox in -60.0..60.0f64, oy in -60.0..60.0f64, oz in 60.0..160.0f64,
            tx in -30.0..30.0f64, ty in -30.0..30.0f64, tz in 0.0..25.0f64,
            angle in -1.0..1.0f64,
        ) {
            let (camera, side) = cameras(yaw, [ox, oy, oz], 120.0);
            let tool = WorldPose::new(x, y, z, theta);
            let target = Point3::new(tx, ty, tz);
            let depth = camera.world_to_camera(&tool, &target).z;
            prop_assume!(depth > 20.0);
            let g = geometry_for(&camera, &side, &tool);
            let mut s = point_image_state(&camera, &side, &target, angle, &tool).expect("visible");
            s.w = g.side_px_per_mm * (depth - oz);
            prop_assert!((g.target_depth(s.w).expect("in front") - depth).abs() < 1e-9);
            let analytic = interaction_matrix(&s, &g).expect("regular");
            let numeric = numeric_jacobian(&camera, &side, &target, angle, &tool);
            for row in [0, 1, 3] {
                for col in 0..4 {
                    assert_close(analytic[(row, col)], numeric[(row, col)], 1e-5,
                        &format!("J[{row},{col}]"));
                }
            }
        }

        /// J · J⁻¹ = I over random states and geometries.
        #[test]
        fn inverse_is_the_inverse(
            u in -200.0..900.0f64, v in -200.0..700.0f64, w in 0.0..3000.0f64,
            theta in -4.0..4.0f64, heading in -4.0..4.0f64, yaw in -0.2..0.2f64,
            ox in -80.0..80.0f64, oy in -80.0..80.0f64, oz in 50.0..200.0f64,
            focal in 200.0..2000.0f64, k in 0.3..5.0f64,
        ) {
            let g = ServoGeometry {
                focal_px: focal,
                cx: 320.0,
                cy: 240.0,
                mount_offset: [ox, oy, oz],
                mount_yaw: yaw,
                side_px_per_mm: k,
                tool_theta: heading,
            };
            let s = ImageState::new(u, v, w, theta);
            let j = interaction_matrix(&s, &g).expect("regular");
            let inv = inverse_jacobian(&s, &g).expect("regular");
            let product = j * inv;
            let reverse = inv * j;
            for r in 0..4 {
                for c in 0..4 {
                    let expected = if r == c { 1.0 } else { 0.0 };
                    prop_assert!((product[(r, c)] - expected).abs() < 1e-9, "J·J⁻¹ = {product}");
                    prop_assert!((reverse[(r, c)] - expected).abs() < 1e-9, "J⁻¹·J = {reverse}");
                }
            }
            prop_assert!((j.determinant() - k * (focal / g.target_depth(w).expect("ok")).powi(2)).abs()
                < 1e-6 * j.determinant().abs());
        }

        /// No input panics; every failure is a typed error.
        #[test]
        fn arbitrary_inputs_never_panic(
            u in proptest::num::f64::ANY, v in proptest::num::f64::ANY,
            w in proptest::num::f64::ANY, theta in proptest::num::f64::ANY,
            k in proptest::num::f64::ANY, oz in proptest::num::f64::ANY,
        ) {
            let g = ServoGeometry { side_px_per_mm: k, mount_offset: [40.0, 0.0, oz], ..ServoGeometry::default() };
            let s = ImageState::new(u, v, w, theta);
            let a = interaction_matrix(&s, &g);
            let b = inverse_jacobian(&s, &g);
            prop_assert_eq!(a.is_ok(), b.is_ok());
            if let (Ok(a), Ok(b)) = (a, b) {
                prop_assert!(a.iter().chain(b.iter()).all(|x| x.is_finite()));
            }
        }
    }

    /// Found by the proptest above: `J` stays finite here while `J⁻¹`
    /// overflows, and both functions must refuse the state alike.
    #[test]
    fn extreme_state_is_refused_by_both_matrices() {
        let g = ServoGeometry {
            side_px_per_mm: 2.8015528591581955e306,
            mount_offset: [40.0, 0.0, 8.628916152786473e114],
            ..ServoGeometry::default()
        };
        let s = ImageState::new(0.0, -7.054977692652554e226, 0.0, 0.0);
        assert!(interaction_matrix(&s, &g).is_err());
        assert!(inverse_jacobian(&s, &g).is_err());
    }

    /// The w row against the side camera: rising opens the gap by exactly
    /// `k` px/mm, sideways motion and rotation leave it alone, and with the
    /// fingertips at the side camera's height (where the nominal model's
    /// neglected perspective term vanishes) the whole row matches.
    #[test]
    fn w_row_matches_the_side_camera() {
        let (camera, side) = cameras(0.02, [40.0, 10.0, 120.0], 90.0);
        let tool = WorldPose::new(12.0, -7.0, 90.0, 0.4);
        let target = Point3::new(-10.0, 5.0, 18.0);
        let g = geometry_for(&camera, &side, &tool);
        let s = point_image_state(&camera, &side, &target, 0.0, &tool).expect("visible");
        let analytic = interaction_matrix(&s, &g).expect("regular");
        let numeric = numeric_jacobian(&camera, &side, &target, 0.0, &tool);
        for col in 0..4 {
            assert_close(
                analytic[(2, col)],
                numeric[(2, col)],
                1e-6,
                &format!("J[2,{col}]"),
            );
        }
        assert!((analytic[(2, 2)] - 900.0 / 612.0).abs() < 1e-12);
    }

    /// With the part straight in front of the fingertips in the side view
    /// (same world x), the depth estimated from w is the true depth.
    #[test]
    fn depth_from_w_is_exact_when_part_and_gripper_share_x() {
        let (camera, side) = cameras(0.0, [40.0, 0.0, 120.0], 120.0);
        let tool = WorldPose::new(0.0, 0.0, 150.0, 0.0);
        let target = Point3::new(0.0, 3.0, 22.0);
        let g = geometry_for(&camera, &side, &tool);
        let s = point_image_state(&camera, &side, &target, 0.0, &tool).expect("visible");
        let depth = camera.world_to_camera(&tool, &target).z;
        assert!((g.target_depth(s.w).expect("in front") - depth).abs() < 1e-9);
        assert!((depth - (150.0 + 120.0 - 22.0)).abs() < 1e-9);
    }

    /// Turning the tool counter-clockwise turns the image angle clockwise.
    #[test]
    fn image_angle_turns_against_the_tool() {
        let g = ServoGeometry::default();
        let j = interaction_matrix(&ImageState::new(300.0, 200.0, 50.0, 0.2), &g).expect("regular");
        assert_eq!(j[(3, 3)], -1.0);
        let (camera, side) = (PinholeCamera::default(), SideCamera::default());
        let target = Point3::new(0.0, 0.0, 10.0);
        let a = point_image_state(
            &camera,
            &side,
            &target,
            0.5,
            &WorldPose::new(-40.0, 0.0, 100.0, 0.0),
        )
        .expect("visible");
        let b = point_image_state(
            &camera,
            &side,
            &target,
            0.5,
            &WorldPose::new(-40.0, 0.0, 100.0, 0.1),
        )
        .expect("visible");
        assert!((b.theta - a.theta + 0.1).abs() < 1e-9);
    }

    #[test]
    fn far_or_impossible_depths_are_errors() {
        let g = ServoGeometry::default();
        let far = ImageState::new(320.0, 240.0, 1e12, 0.0);
        assert!(matches!(
            inverse_jacobian(&far, &g),
            Err(KinematicsError::Singular { .. })
        ));
        // The gripper 200 mm below the part top puts the part behind the camera.
        let below = ImageState::new(320.0, 240.0, -300.0, 0.0);
        assert!(matches!(
            interaction_matrix(&below, &g),
            Err(KinematicsError::BehindCamera { .. })
        ));
        let nan = ImageState::new(f64::NAN, 240.0, 10.0, 0.0);
        assert!(matches!(
            interaction_matrix(&nan, &g),
            Err(KinematicsError::NotFinite { name: "u", .. })
        ));
        let bad = ServoGeometry {
            side_px_per_mm: 0.0,
            ..g
        };
        assert!(matches!(
            inverse_jacobian(&ImageState::default(), &bad),
            Err(KinematicsError::InvalidParameter { .. })
        ));
    }
}
