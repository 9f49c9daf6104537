//! The camera on its pan-tilt gimbal for one run and one frame: the arithmetic of
//! `python/uavtrack/sim/sensor.py` (`body_to_world`, `_camera_axes`, `Camera.aim`,
//! `Camera.project`, `Camera.p_detect`, `Camera.rays`, `Camera.geolocate`,
//! `Camera.covariance`, `Camera.frame`), term by term and in the same order, so that the two
//! engines agree at roundoff (docs/vision.md, "The camera", steps 1–6).
//!
//! Frames: world x, y (the ground plane) and z up; body x forward, y right, z down (the
//! aerospace 3-2-1 angles, PAPER_NOTES.md "Frames and signs"); camera x the boresight, y right,
//! z down. A `Mat3` is row-major, `m[row][col]`; a rotation maps its frame's coordinates to the
//! next frame's (body to world, camera to body). Units: m, rad, px.

use super::Frame;

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A 3 × 3 matrix, `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// At most this many false detections in one frame (`sensor.MAX_FALSE`: the Poisson draws are
/// clipped to it).
pub const MAX_FALSE: usize = 8;
/// Detection slots of one frame: the target's own (slot 0) and the false ones.
pub const SLOTS: usize = 1 + MAX_FALSE;

/// The camera's constants, as `sensor.Camera` derives them from the `[sensor]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraParams {
    /// Half the image size (W/2, H/2), px.
    pub half: [f64; 2],
    /// Focal lengths f_x = (W/2)/tan(FOV_x/2), f_y likewise, px.
    pub focal: [f64; 2],
    /// Pan limits [θ_ℓ, θ_u] (Section 4.1), rad.
    pub pan_limits: [f64; 2],
    /// Tilt limits, rad (down from the body x-y plane).
    pub tilt_limits: [f64; 2],
    /// Slew rates of pan and tilt, rad/s.
    pub slew: [f64; 2],
    /// The target's footprint L·W, m².
    pub area: f64,
    /// Attitude error variance σ_att², rad².
    pub att_var: f64,
    /// Gimbal reading error variance σ_g², rad².
    pub gim_var: f64,
    /// Pixel noise variance σ_px², px².
    pub pix_var: f64,
    /// GPS horizontal error variance per axis σ_xy², m².
    pub xy_var: f64,
    /// Height error variance σ_h², m².
    pub h_var: f64,
    /// sin of the least depression of a geolocated ray (`MIN_DEPRESSION_DEG`).
    pub min_down: f64,
    /// P_D's plateau pd_max (step 3).
    pub pd_max: f64,
    /// P_D's half point n½, px.
    pub pd_half_px: f64,
    /// P_D's width w, px.
    pub pd_width_px: f64,
}

/// A UAV's pose at one frame: position `xy` (m), `height` above the target's ground (m), and
/// the body-to-world rotation `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, m.
    pub xy: [f64; 2],
    /// Height above the target's ground, m.
    pub height: f64,
    /// Body to world: v_world = b·v_body.
    pub b: Mat3,
}

impl Pose {
    /// The pose at `xy`, `height` (m) with body heading ψ (counter-clockwise from +x), pitch
    /// θ and roll φ (rad).
    pub fn of(xy: [f64; 2], height: f64, heading: f64, pitch: f64, roll: f64) -> Pose {
        Pose {
            xy,
            height,
            b: body_to_world(heading, pitch, roll),
        }
    }
}

/// The detections of one frame of one run (`sensor.Detections`, one row): `count` slots in
/// use, slot 0 the target's own detection, slots 1.. the false ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detections {
    /// The image's time, s.
    pub t: f64,
    /// Slots in use (1 + the false detections drawn).
    pub count: usize,
    /// Geolocated ground points, m.
    pub xy: [[f64; 2]; SLOTS],
    /// Their covariances (R_xx, R_xy, R_yy), m².
    pub cov: [[f64; 3]; SLOTS],
    /// Which slots hold a detection (detected, or a false one, and geolocated).
    pub valid: [bool; SLOTS],
    /// Each detection's distance from the image centre, px.
    pub centre: [f64; SLOTS],
    /// Whether the target was inside the image.
    pub in_image: bool,
}

impl Detections {
    /// Detections of the target (0 or 1).
    pub fn true_count(&self) -> i64 {
        i64::from(self.valid[0])
    }

    /// False detections.
    pub fn false_count(&self) -> i64 {
        self.valid[1..self.count.min(SLOTS)]
            .iter()
            .map(|&v| i64::from(v))
            .sum()
    }
}

/// a·b of two 3 × 3 matrices (sums in index order).
pub fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

/// mᵀ·v (the world-to-frame direction of a frame-to-world rotation m).
fn transpose_apply(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| m[0][i] * v[0] + m[1][i] * v[1] + m[2][i] * v[2])
}

/// Angles wrapped into [−π, π) (`_utils.angles.wrap_angle`), rad.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::PI;
    (a + PI).rem_euclid(2.0 * PI) - PI
}

/// The rotation B with v_world = B·v_body (`sensor.body_to_world`): body = R_x(φ)·R_y(θ)·L·world
/// with L the level frame of heading ψ (rows forward (cos ψ, sin ψ, 0), right (sin ψ, −cos ψ,
/// 0), down (0, 0, −1)); angles in rad.
pub fn body_to_world(heading: f64, pitch: f64, roll: f64) -> Mat3 {
    let (sp, cp) = heading.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let (sr, cr) = roll.sin_cos();
    let f = [cp, sp, 0.0];
    let r = [sp, -cp, 0.0];
    let d = [0.0, 0.0, -1.0];
    // R_y(θ)·L: x' = cos θ·f − sin θ·d, z' = sin θ·f + cos θ·d; R_x(φ): y'' = cos φ·y' +
    // sin φ·z', z'' = −sin φ·y' + cos φ·z'.
    let x1: Vec3 = std::array::from_fn(|k| ct * f[k] - st * d[k]);
    let z1: Vec3 = std::array::from_fn(|k| st * f[k] + ct * d[k]);
    let mut w2b = [[0.0; 3]; 3];
    for k in 0..3 {
        w2b[0][k] = x1[k];
        w2b[1][k] = cr * r[k] + sr * z1[k];
        w2b[2][k] = -sr * r[k] + cr * z1[k];
    }
    std::array::from_fn(|i| std::array::from_fn(|j| w2b[j][i]))
}

/// The camera-to-body rotation of the gimbal at (`pan`, `tilt`), rad (`sensor._camera_axes`):
/// columns boresight, right, down; pan about the body z axis, tilt down from it.
pub fn camera_axes(pan: f64, tilt: f64) -> Mat3 {
    let (sp, cp) = pan.sin_cos();
    let (st, ct) = tilt.sin_cos();
    [
        [ct * cp, -sp, -st * cp],
        [ct * sp, cp, -st * sp],
        [st, 0.0, ct],
    ]
}

impl CameraParams {
    /// The pan within the limits nearest the azimuth `az` (rad): `az` inside [θ_ℓ, θ_u], else
    /// the nearer limit by wrapped distance (`Camera._pan_of`).
    fn pan_of(&self, az: f64) -> f64 {
        let [lo, hi] = self.pan_limits;
        if az >= lo && az <= hi {
            az
        } else if wrap_angle(az - lo).abs() <= wrap_angle(az - hi).abs() {
            lo
        } else {
            hi
        }
    }

    /// The pan and tilt (rad) that point the boresight at the ground point `aim_xy` (m), within
    /// the limits (`Camera.aim`).
    pub fn aim(&self, pose: &Pose, aim_xy: [f64; 2]) -> (f64, f64) {
        let rel = [aim_xy[0] - pose.xy[0], aim_xy[1] - pose.xy[1], -pose.height];
        let los = transpose_apply(&pose.b, &rel); // world to body: Bᵀ·rel
        let az = los[1].atan2(los[0]);
        let el = los[2].atan2(los[0].hypot(los[1]));
        (
            self.pan_of(az),
            el.max(self.tilt_limits[0]).min(self.tilt_limits[1]),
        )
    }

    /// The pixel (u, v) of the ground point `xy` (m) seen from the true `pose` with the gimbal
    /// at (`pan`, `tilt`), whether it is in the image, and its slant range (m)
    /// (`Camera.project`; u = f_x·y_c/x_c, v = f_y·z_c/x_c).
    pub fn project(&self, pose: &Pose, pan: f64, tilt: f64, xy: [f64; 2]) -> (f64, f64, bool, f64) {
        let c = matmul(&pose.b, &camera_axes(pan, tilt)); // camera to world
        let rel = [xy[0] - pose.xy[0], xy[1] - pose.xy[1], -pose.height];
        let cam = transpose_apply(&c, &rel);
        let depth = cam[0];
        let safe = if depth > 1e-9 { depth } else { 1.0 };
        let u = self.focal[0] * cam[1] / safe;
        let v = self.focal[1] * cam[2] / safe;
        let inside = depth > 1e-9 && u.abs() <= self.half[0] && v.abs() <= self.half[1];
        let slant = (rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2]).sqrt();
        (u, v, inside, slant)
    }

    /// P_D of the target at slant range `slant` (m) from `height` (m) above it (step 3:
    /// P_D = pd_max / (1 + exp(−(n − n½)/w)), n = f̄·√(L·W·sin ε)/r, px).
    pub fn p_detect(&self, slant: f64, height: f64) -> f64 {
        let r = slant.max(1e-9);
        let sin_dep = (height / r).clamp(0.0, 1.0);
        let size = (self.focal[0] * self.focal[1]).sqrt() * (self.area * sin_dep).sqrt() / r;
        self.pd_max / (1.0 + (-(size - self.pd_half_px) / self.pd_width_px).exp())
    }

    /// The first-order covariance (R_xx, R_xy, R_yy), m², of the ground point of the unit ray
    /// `d` (world frame) from `height` (m) above the ground, |n| = `norm` of its camera-frame
    /// ray (1, u/f_x, v/f_y), with the believed body-to-world rotation `b` and camera-to-world
    /// rotation `c` (step 6, `Camera.covariance`): R = σ_att²·M Mᵀ + σ_g²·(m_p m_pᵀ +
    /// m_t m_tᵀ) + σ_px²·(g_u g_uᵀ + g_v g_vᵀ) + σ_xy²·I + σ_h²·g gᵀ, with M = −A[d]ₓ,
    /// A = [h/(−d_z)·I₂, h·d_xy/d_z²] and g = d_xy/(−d_z).
    fn covariance(&self, height: f64, b: &Mat3, c: &Mat3, d: &Vec3, norm: f64) -> [f64; 3] {
        let [dx, dy, dz] = *d;
        let down = (-dz).max(self.min_down);
        let a0 = height / down;
        let ax2 = a0 * dx / down;
        let ay2 = a0 * dy / down;
        let apply_a = |v: &Vec3| (a0 * v[0] + ax2 * v[2], a0 * v[1] + ay2 * v[2]);
        // [d]ₓ columns: (0, dz, −dy), (−dz, 0, dx), (dy, −dx, 0); M's columns (negated: the
        // sign squares away).
        let m0 = apply_a(&[0.0, dz, -dy]);
        let m1 = apply_a(&[-dz, 0.0, dx]);
        let m2 = apply_a(&[dy, -dx, 0.0]);
        let mx = [m0.0, m1.0, m2.0];
        let my = [m0.1, m1.1, m2.1];
        let dot = |a: &Vec3, b: &Vec3| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let mut rxx = self.att_var * dot(&mx, &mx);
        let mut rxy = self.att_var * dot(&mx, &my);
        let mut ryy = self.att_var * dot(&my, &my);
        let a_p = [b[0][2], b[1][2], b[2][2]]; // the pan axis: body z, world frame
        let a_t = [c[0][1], c[1][1], c[2][1]]; // the tilt axis: the camera's right axis
        for axis in [a_p, a_t] {
            let (px, py) = (dot(&mx, &axis), dot(&my, &axis));
            rxx += self.gim_var * px * px;
            rxy += self.gim_var * px * py;
            ryy += self.gim_var * py * py;
        }
        for (k, f) in [(1, self.focal[0]), (2, self.focal[1])] {
            let e = [c[0][k], c[1][k], c[2][k]]; // camera right (u) or down (v), world frame
            let ed = dot(&e, d);
            let j: Vec3 = std::array::from_fn(|i| (e[i] - ed * d[i]) / (f * norm)); // ∂d/∂u, ∂d/∂v
            let (gx, gy) = apply_a(&j);
            rxx += self.pix_var * gx * gx;
            rxy += self.pix_var * gx * gy;
            ryy += self.pix_var * gy * gy;
        }
        let (gx, gy) = (dx / down, dy / down);
        [
            rxx + self.xy_var + self.h_var * gx * gx,
            rxy + self.h_var * gx * gy,
            ryy + self.xy_var + self.h_var * gy * gy,
        ]
    }

    /// The detections of one frame at time `t` (s): the target at `target_xy` (m) seen from
    /// the true `pose` with the gimbal at (`pan`, `tilt`) (rad), with the frame's pre-drawn
    /// errors `e` (steps 2–6, `Camera.frame`).
    pub fn frame(
        &self,
        t: f64,
        pose: &Pose,
        pan: f64,
        tilt: f64,
        target_xy: [f64; 2],
        e: &Frame<'_>,
    ) -> Detections {
        let (u, v, inside, slant) = self.project(pose, pan, tilt, target_xy);
        let hit = inside && e.detect < self.p_detect(slant, pose.height);
        let count = 1 + e.false_count.min(MAX_FALSE);
        let mut pix = [[0.0; 2]; SLOTS];
        pix[0] = [u + e.pixel[0], v + e.pixel[1]];
        for (p, fp) in pix[1..count].iter_mut().zip(e.false_pixel) {
            *p = [
                (2.0 * fp[0] - 1.0) * self.half[0],
                (2.0 * fp[1] - 1.0) * self.half[1],
            ];
        }
        // What the aircraft believes: attitude, gimbal readings and position with their errors.
        let b_est = matmul(&pose.b, e.turn);
        let pan_e = pan + e.gimbal[0];
        let tilt_e = tilt + e.gimbal[1];
        let xy_e = [pose.xy[0] + e.position[0], pose.xy[1] + e.position[1]];
        let h_e = pose.height + e.position[2];
        let c = matmul(&b_est, &camera_axes(pan_e, tilt_e));
        let mut out = Detections {
            t,
            count,
            xy: [[0.0; 2]; SLOTS],
            cov: [[0.0; 3]; SLOTS],
            valid: [false; SLOTS],
            centre: [0.0; SLOTS],
            in_image: inside,
        };
        for (k, &[pu, pv]) in pix.iter().enumerate().take(count) {
            // The ray (step 5): n = (1, u/f_x, v/f_y), d = c·n/|n|.
            let n = [1.0, pu / self.focal[0], pv / self.focal[1]];
            let norm = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            let d: Vec3 =
                std::array::from_fn(|i| (c[i][0] * n[0] + c[i][1] * n[1] + c[i][2] * n[2]) / norm);
            // Flat ground at the believed height: G = P + h·d_xy/(−d_z).
            let down = -d[2];
            let ok = down >= self.min_down;
            let s = h_e / if ok { down } else { 1.0 };
            out.xy[k] = [xy_e[0] + s * d[0], xy_e[1] + s * d[1]];
            out.valid[k] = ok && if k == 0 { hit } else { true };
            out.cov[k] = self.covariance(h_e, &b_est, &c, &d, norm);
            out.centre[k] = pu.hypot(pv);
        }
        out
    }
}
