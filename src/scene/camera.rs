//! The pinhole camera.
//!
//! Convention: `forward` points from the eye to the look-at point, `right = forward × up`
//! (normalized) and the image's up is `right × forward`. Pixel coordinates are continuous: `x` to
//! the right, `y` down, `(0, 0)` the top-left corner of the image, and pixel `(i, j)` covers
//! `[i, i+1) × [j, j+1)`, so its centre is `(i + 0.5, j + 0.5)`. Image row 0 is at the top. With
//! the eye at `(278, 273, −800)` looking towards `+z` and `up = +y`, `right` is `−x`: the Cornell
//! box's red wall (`x ≈ 550`) appears on the left, as in the published photographs.

use glam::Vec3;

use super::SceneError;
use crate::geometry::Ray;
use crate::simd::Isa;

/// `|forward × up|` below this (for unit vectors) means `up` is parallel to the view direction.
const PARALLEL_TOLERANCE: f32 = 1e-6;

/// A pinhole camera with a vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// `tan(vfov / 2)`: half the image height at distance 1.
    tan_half_fov: f32,
    /// Half the image width over half its height at distance 1: `w / h` for square pixels,
    /// `fy w / (fx h)` for focal lengths `fx`, `fy` in pixels.
    aspect: f32,
    /// The principal point's offset from the image centre at distance 1: `((w/2 − cx) / fx,
    /// (cy − h/2) / fy)`; zero for a centred one.
    shift: [f32; 2],
    vfov_degrees: f32,
    width: u32,
    height: u32,
}

impl Camera {
    /// A camera at `eye` looking at `look_at`, with `up` the approximate up direction, vertical field
    /// of view `vfov_degrees` in (0, 180) and an image of `width × height` pixels.
    pub fn look_at(
        eye: Vec3,
        look_at: Vec3,
        up: Vec3,
        vfov_degrees: f32,
        width: u32,
        height: u32,
    ) -> Result<Camera, SceneError> {
        let bad = |m: String| Err(SceneError::Camera(m));
        if !eye.is_finite() || !look_at.is_finite() || !up.is_finite() || !vfov_degrees.is_finite()
        {
            return bad(format!(
                "eye {eye}, look-at {look_at}, up {up} and fov {vfov_degrees} must be finite"
            ));
        }
        if !(vfov_degrees > 0.0 && vfov_degrees < 180.0) {
            return bad(format!(
                "vertical fov {vfov_degrees} degrees is outside (0, 180)"
            ));
        }
        if width == 0 || height == 0 {
            return bad(format!("image size {width}x{height} has no pixels"));
        }
        let view = look_at - eye;
        let dist = view.length();
        if !(dist > 0.0 && dist.is_finite()) {
            return bad(format!("eye and look-at are the same point {eye}"));
        }
        let forward = view / dist;
        let up_len = up.length();
        if !(up_len > 0.0 && up_len.is_finite()) {
            return bad(format!("up vector {up} has no direction"));
        }
        let side = forward.cross(up / up_len);
        let side_len = side.length();
        if side_len < PARALLEL_TOLERANCE {
            return bad(format!(
                "up vector {up} is parallel to the view direction {forward}"
            ));
        }
        let right = side / side_len;
        let up = right.cross(forward);
        Ok(Camera {
            eye,
            forward,
            right,
            up,
            tan_half_fov: (0.5 * vfov_degrees.to_radians()).tan(),
            aspect: width as f32 / height as f32,
            shift: [0.0; 2],
            vfov_degrees,
            width,
            height,
        })
    }

    /// A pinhole camera from its frame and intrinsics (Hartley & Zisserman §6.1): the eye, the
    /// unit image axes `right` and `up` and the unit view direction `forward` (orthonormal, with
    /// `forward × up = right`, as [`Camera::look_at`] builds them), focal lengths `fx`, `fy` and
    /// principal point `(cx, cy)` in pixels (x right, y down, as in the module doc). The ray
    /// through `(x, y)` points along `forward + (x − cx)/fx · right + (cy − y)/fy · up`.
    #[allow(clippy::too_many_arguments)]
    pub fn from_frame(
        eye: Vec3,
        [right, up, forward]: [Vec3; 3],
        [fx, fy]: [f32; 2],
        [cx, cy]: [f32; 2],
        width: u32,
        height: u32,
    ) -> Result<Camera, SceneError> {
        let bad = |m: String| Err(SceneError::Camera(m));
        let values = [fx, fy, cx, cy];
        if !eye.is_finite() || !values.iter().all(|v| v.is_finite()) {
            return bad(format!(
                "eye {eye}, focal lengths ({fx}, {fy}) and principal point ({cx}, {cy}) must be finite"
            ));
        }
        if !(fx > 0.0 && fy > 0.0) {
            return bad(format!("focal lengths ({fx}, {fy}) must be positive"));
        }
        if width == 0 || height == 0 {
            return bad(format!("image size {width}x{height} has no pixels"));
        }
        let frame_ok = [right, up, forward]
            .iter()
            .all(|v| v.is_finite() && (v.length() - 1.0).abs() < 1e-4)
            && right.dot(up).abs() < 1e-4
            && right.dot(forward).abs() < 1e-4
            && up.dot(forward).abs() < 1e-4
            && forward.cross(up).dot(right) > 0.0;
        if !frame_ok {
            return bad(format!(
                "right {right}, up {up} and forward {forward} are not a right-handed orthonormal frame"
            ));
        }
        let (w, h) = (width as f32, height as f32);
        let tan_half_fov = 0.5 * h / fy;
        Ok(Camera {
            eye,
            forward,
            right,
            up,
            tan_half_fov,
            aspect: 0.5 * w / fx / tan_half_fov,
            shift: [(0.5 * w - cx) / fx, (cy - 0.5 * h) / fy],
            vfov_degrees: 2.0 * tan_half_fov.atan().to_degrees(),
            width,
            height,
        })
    }

    /// Focal lengths `(fx, fy)` in pixels (see [`Camera::from_frame`]).
    pub fn focal_lengths(&self) -> [f32; 2] {
        let fy = 0.5 * self.height as f32 / self.tan_half_fov;
        [
            0.5 * self.width as f32 / (self.tan_half_fov * self.aspect),
            fy,
        ]
    }

    /// The principal point `(cx, cy)` in pixels (see [`Camera::from_frame`]).
    pub fn principal_point(&self) -> [f32; 2] {
        let [fx, fy] = self.focal_lengths();
        let (w, h) = (self.width as f32, self.height as f32);
        [0.5 * w - self.shift[0] * fx, 0.5 * h + self.shift[1] * fy]
    }

    /// The primary ray through continuous pixel coordinates `(x, y)` (see the module doc), from the
    /// eye, with a unit direction.
    pub fn generate_ray(&self, x: f32, y: f32) -> Ray {
        let [dx, dy, dz] = self.direction(x, y);
        Ray::new(self.eye, Vec3::new(dx, dy, dz))
    }

    /// The unit direction through `(x, y)`, component by component so that the lane kernel
    /// runs the same operations: forward + sx · right + sy · up, times 1 / its length. (The
    /// shifts are zero for a centred principal point, and adding zero rounds nothing.)
    #[inline(always)]
    fn direction(&self, x: f32, y: f32) -> [f32; 3] {
        let (w, h) = (self.width as f32, self.height as f32);
        let sy = (1.0 - 2.0 * y / h) * self.tan_half_fov + self.shift[1];
        let sx = (2.0 * x / w - 1.0) * self.tan_half_fov * self.aspect + self.shift[0];
        let (f, r, u) = (self.forward, self.right, self.up);
        let v = [
            f.x + sx * r.x + sy * u.x,
            f.y + sx * r.y + sy * u.y,
            f.z + sx * r.z + sy * u.z,
        ];
        let inv = 1.0 / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|c| c * inv)
    }

    /// [`Camera::generate_ray`]'s directions for the pixel coordinates `(xs[i] + jx[i],
    /// ys[i] + jy[i])`, computed in lanes with `isa` into `(dx[i], dy[i], dz[i])`: the same
    /// [`Camera::direction`], so the same values bit for bit (a test compares them).
    pub fn ray_directions(
        &self,
        isa: Isa,
        (xs, ys): (&[u32], &[u32]),
        (jx, jy): (&[f32], &[f32]),
        (dx, dy, dz): (&mut [f32], &mut [f32], &mut [f32]),
    ) {
        isa.run(Directions {
            camera: self,
            xs,
            ys,
            jx,
            jy,
            dx,
            dy,
            dz,
        });
    }

    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// Unit view direction.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// Unit image right direction.
    pub fn right(&self) -> Vec3 {
        self.right
    }

    /// Unit image up direction (orthogonal to `forward` and `right`).
    pub fn up(&self) -> Vec3 {
        self.up
    }

    pub fn vfov_degrees(&self) -> f32 {
        self.vfov_degrees
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }
}

/// The lane kernel of [`Camera::ray_directions`].
struct Directions<'a> {
    camera: &'a Camera,
    xs: &'a [u32],
    ys: &'a [u32],
    jx: &'a [f32],
    jy: &'a [f32],
    dx: &'a mut [f32],
    dy: &'a mut [f32],
    dz: &'a mut [f32],
}

impl pulp::WithSimd for Directions<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let c = self.camera;
        let n = self.xs.len();
        let (xs, ys, jx, jy) = (&self.xs[..n], &self.ys[..n], &self.jx[..n], &self.jy[..n]);
        let (dx, dy, dz) = (&mut self.dx[..n], &mut self.dy[..n], &mut self.dz[..n]);
        // Blocks of a constant number of lanes, copied in and out: a loop of `0..n` lanes
        // (n = 8 for a packet) stays scalar, as LLVM's vector loop wants more iterations.
        const B: usize = 8;
        let mut start = 0;
        while start < n {
            let m = (n - start).min(B);
            let r = start..start + m;
            let (mut x, mut y) = ([0f32; B], [0f32; B]);
            for (k, i) in r.clone().enumerate() {
                (x[k], y[k]) = (xs[i] as f32 + jx[i], ys[i] as f32 + jy[i]);
            }
            let mut d = [[0f32; B]; 3];
            for k in 0..B {
                [d[0][k], d[1][k], d[2][k]] = c.direction(x[k], y[k]);
            }
            dx[r.clone()].copy_from_slice(&d[0][..m]);
            dy[r.clone()].copy_from_slice(&d[1][..m]);
            dz[r].copy_from_slice(&d[2][..m]);
            start += m;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CORNELL_FOV: f32 = 39.3077;

    fn cornell(width: u32, height: u32) -> Camera {
        Camera::look_at(
            Vec3::new(278.0, 273.0, -800.0),
            Vec3::new(278.0, 273.0, 0.0),
            Vec3::Y,
            CORNELL_FOV,
            width,
            height,
        )
        .unwrap()
    }

    /// Where the ray through `(x, y)` crosses the plane z = 0.
    fn on_plane_z0(cam: &Camera, x: f32, y: f32) -> Vec3 {
        let r = cam.generate_ray(x, y);
        r.at(-r.o.z / r.d.z)
    }

    #[test]
    fn red_wall_is_on_the_left_and_row_zero_at_the_top() {
        let cam = cornell(512, 512);
        let left = on_plane_z0(&cam, 0.0, 256.0);
        let right = on_plane_z0(&cam, 512.0, 256.0);
        assert!(left.x > 278.0 + 100.0, "left edge sees x = {}", left.x);
        assert!(right.x < 278.0 - 100.0, "right edge sees x = {}", right.x);
        // The point (550, 273, 0) projects into the left half of the image.
        let p = Vec3::new(550.0, 273.0, 0.0);
        let dir = (p - cam.eye()).normalize();
        assert!(dir.dot(cam.right()) < 0.0);
        let top = on_plane_z0(&cam, 256.0, 0.0);
        let bottom = on_plane_z0(&cam, 256.0, 512.0);
        assert!(top.y > bottom.y);
    }

    #[test]
    fn centre_ray_and_field_of_view() {
        let cam = cornell(512, 256);
        let c = cam.generate_ray(256.0, 128.0);
        assert!((c.d - Vec3::Z).length() < 1e-6);
        assert!((c.d.length() - 1.0).abs() < 1e-6);
        // Top edge: angle to the axis is half the vertical fov.
        let t = cam.generate_ray(256.0, 0.0);
        let half = t.d.dot(Vec3::Z).acos().to_degrees();
        assert!((half - CORNELL_FOV / 2.0).abs() < 1e-3, "{half}");
        // Aspect 2: the horizontal half-extent is twice the vertical one at distance 1.
        let r = cam.generate_ray(512.0, 128.0);
        let tan_h = (r.d.x / r.d.z).abs();
        let tan_v = (t.d.y / t.d.z).abs();
        assert!((tan_h / tan_v - 2.0).abs() < 1e-4);
        // The centre of pixel (0, 0) is inside the top-left quadrant.
        let p = on_plane_z0(&cam, 0.5, 0.5);
        assert!(p.x > 278.0 && p.y > 273.0);
    }

    #[test]
    fn rejects_bad_parameters() {
        let e = Vec3::new(1.0, 2.0, 3.0);
        let err = |r: Result<Camera, SceneError>| matches!(r, Err(SceneError::Camera(_)));
        assert!(err(Camera::look_at(e, e, Vec3::Y, 40.0, 8, 8)));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Y,
            Vec3::Y * 3.0,
            40.0,
            8,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Z,
            Vec3::ZERO,
            40.0,
            8,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Z,
            Vec3::Y,
            0.0,
            8,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Z,
            Vec3::Y,
            180.0,
            8,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Z,
            Vec3::Y,
            f32::NAN,
            8,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::new(f32::INFINITY, 0.0, 0.0),
            Vec3::Z,
            Vec3::Y,
            40.0,
            8,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Z,
            Vec3::Y,
            40.0,
            0,
            8
        )));
        assert!(err(Camera::look_at(
            Vec3::ZERO,
            Vec3::Z,
            Vec3::Y,
            40.0,
            8,
            0
        )));
        assert!(Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 40.0, 8, 8).is_ok());
    }

    #[test]
    fn from_frame_with_centred_intrinsics_is_look_at_and_reads_them_back() {
        let a = cornell(64, 48);
        let fy = 0.5 * 48.0 / (0.5 * CORNELL_FOV.to_radians()).tan();
        let b = Camera::from_frame(
            a.eye(),
            [a.right(), a.up(), a.forward()],
            [fy, fy],
            [32.0, 24.0],
            64,
            48,
        )
        .unwrap();
        for (x, y) in [(0.0, 0.0), (31.5, 20.25), (64.0, 48.0), (3.0, 40.0)] {
            let (ra, rb) = (a.generate_ray(x, y), b.generate_ray(x, y));
            assert!((ra.d - rb.d).length() < 1e-6, "({x}, {y})");
        }
        // An off-centre principal point and non-square pixels: the ray through (cx, cy) is the
        // axis, and one pixel right of it leaves at atan(1 / fx).
        let c = Camera::from_frame(
            a.eye(),
            [a.right(), a.up(), a.forward()],
            [50.0, 40.0],
            [20.0, 30.0],
            64,
            48,
        )
        .unwrap();
        assert!((c.generate_ray(20.0, 30.0).d - a.forward()).length() < 1e-6);
        let d = c.generate_ray(21.0, 30.0).d;
        assert!((d.dot(a.forward()).acos() - (1.0f32 / 50.0).atan()).abs() < 1e-5);
        assert!(d.dot(a.right()) > 0.0);
        let up = c.generate_ray(20.0, 29.0).d;
        assert!((up.dot(a.forward()).acos() - (1.0f32 / 40.0).atan()).abs() < 1e-5);
        assert!(up.dot(a.up()) > 0.0);
        let [fx, fy] = c.focal_lengths();
        let [cx, cy] = c.principal_point();
        assert!((fx - 50.0).abs() < 1e-3 && (fy - 40.0).abs() < 1e-3);
        assert!((cx - 20.0).abs() < 1e-3 && (cy - 30.0).abs() < 1e-3);
        // A frame that is not right-handed and orthonormal is refused.
        let bad = [a.right(), a.forward(), a.up()];
        assert!(Camera::from_frame(a.eye(), bad, [50.0, 50.0], [32.0, 24.0], 64, 48).is_err());
        assert!(Camera::from_frame(
            a.eye(),
            [a.right(), a.up(), a.forward()],
            [0.0, 50.0],
            [32.0, 24.0],
            64,
            48
        )
        .is_err());
    }

    #[test]
    fn lane_directions_are_generate_rays_directions() {
        let cam = Camera::look_at(
            Vec3::new(0.3, 1.0, 3.5),
            Vec3::new(0.0, 0.8, 0.0),
            Vec3::Y,
            39.3,
            37,
            23,
        )
        .unwrap();
        let (xs, ys): (Vec<u32>, Vec<u32>) =
            (0..23).flat_map(|y| (0..37).map(move |x| (x, y))).unzip();
        let n = xs.len();
        let jx: Vec<f32> = (0..n).map(|i| (i * 7919 % 1000) as f32 / 1000.0).collect();
        let jy: Vec<f32> = (0..n).map(|i| (i * 104_729 % 997) as f32 / 997.0).collect();
        for isa in [Some(Isa::Scalar), Isa::avx2(), Isa::avx512()]
            .into_iter()
            .flatten()
        {
            let (mut dx, mut dy, mut dz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            cam.ray_directions(isa, (&xs, &ys), (&jx, &jy), (&mut dx, &mut dy, &mut dz));
            for i in 0..n {
                let r = cam.generate_ray(xs[i] as f32 + jx[i], ys[i] as f32 + jy[i]);
                assert_eq!(Vec3::new(dx[i], dy[i], dz[i]), r.d, "{isa} pixel {i}");
            }
        }
    }
}
