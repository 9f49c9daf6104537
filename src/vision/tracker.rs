//! The tracker of one run: the arithmetic of `python/uavtrack/sim/tracker.py` (`NCVPredictor`,
//! `PositionUpdater`, `MahalanobisGate`, `nearest_neighbour`, `MOfNInitiator`, `TrackDeleter`,
//! `Tracker`, `kinematics`) for one track slot, in the same order (docs/vision.md, "The
//! tracker"). State (x, ẋ, y, ẏ) in m and m/s, covariances in m², m²/s, m²/s²; times in s.

use super::camera::Detections;

/// A 4-vector (x, ẋ, y, ẏ).
pub type Vec4 = [f64; 4];
/// A 4 × 4 matrix, `m[row][col]`.
pub type Mat4 = [[f64; 4]; 4];

/// No track.
pub const NONE: i64 = 0;
/// A tentative track (not yet confirmed by M of N).
pub const TENTATIVE: i64 = 1;
/// A confirmed track.
pub const CONFIRMED: i64 = 2;

/// Seconds: times that differ by less are equal (`tracker._TIME_EPS`).
const TIME_EPS: f64 = 1e-9;
/// m/s: a velocity below max(this, 2σ of its own error) gives no heading
/// (`tracker.STOPPED_SPEED`).
pub const STOPPED_SPEED: f64 = 0.5;

/// The tracker's constants, as `tracker.Tracker` derives them from the `[sensor]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerParams {
    /// The NCV white-acceleration PSD q, m²/s³.
    pub accel_psd: f64,
    /// The χ²₂ gate on νᵀS⁻¹ν: −2 ln(1 − gate_probability).
    pub gate_threshold: f64,
    /// M of M-of-N: hits that confirm a tentative track.
    pub confirm_hits: i64,
    /// N of M-of-N: frames within which they must come.
    pub confirm_window: i64,
    /// A confirmed track without an update for longer is deleted, s.
    pub coast_s: f64,
    /// A confirmed track with tr P_pos above this is deleted: 2·max_position_sd², m².
    pub max_trace: f64,
    /// Variance of each velocity component of a new tentative track, m²/s².
    pub init_speed_var: f64,
}

fn mat4_mul(a: &Mat4, b: &Mat4) -> Mat4 {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] + a[i][3] * b[3][j]
        })
    })
}

fn transpose4(a: &Mat4) -> Mat4 {
    std::array::from_fn(|i| std::array::from_fn(|j| a[j][i]))
}

/// F and Q of the NCV model for a step `dt` (s): F = [[1, Δt], [0, 1]] and
/// Q = q·[[Δt³/3, Δt²/2], [Δt²/2, Δt]] per axis (`NCVPredictor.matrices`).
fn ncv(q: f64, dt: f64) -> (Mat4, Mat4) {
    let mut f = [[0.0; 4]; 4];
    let mut qm = [[0.0; 4]; 4];
    for a in [0, 2] {
        f[a][a] = 1.0;
        f[a + 1][a + 1] = 1.0;
        f[a][a + 1] = dt;
        qm[a][a] = q * dt.powf(3.0) / 3.0;
        qm[a][a + 1] = q * (dt * dt) / 2.0;
        qm[a + 1][a] = qm[a][a + 1];
        qm[a + 1][a + 1] = q * dt;
    }
    (f, qm)
}

/// The state and covariance `dt` seconds later: F x, F P Fᵀ + Q (`NCVPredictor.predict`).
pub fn predict(q: f64, x: &Vec4, p: &Mat4, dt: f64) -> (Vec4, Mat4) {
    let (f, qm) = ncv(q, dt);
    let x1 =
        std::array::from_fn(|i| f[i][0] * x[0] + f[i][1] * x[1] + f[i][2] * x[2] + f[i][3] * x[3]);
    let fp = mat4_mul(&mat4_mul(&f, p), &transpose4(&f));
    let p1 = std::array::from_fn(|i| std::array::from_fn(|j| fp[i][j] + qm[i][j]));
    (x1, p1)
}

/// What a controller gets of a track: the heading (rad; `last_heading` held while the target
/// is slow or stopped) and the speed √max(|v̂|² − tr P_v, 0) (m/s) (`tracker.kinematics`).
pub fn kinematics(x: &Vec4, p: &Mat4, last_heading: f64) -> (f64, f64) {
    let v2 = x[1] * x[1] + x[3] * x[3];
    let pv = p[1][1] + p[3][3];
    let speed = (v2 - pv).max(0.0).sqrt();
    let moving = v2.sqrt() > STOPPED_SPEED.max(2.0 * (0.5 * pv).sqrt());
    let heading = if moving {
        x[3].atan2(x[1])
    } else {
        last_heading
    };
    (heading, speed)
}

/// One run's track slot (`tracker.Tracker`, one row).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// State (x, ẋ, y, ẏ) as of `t`.
    pub x: Vec4,
    /// Its covariance.
    pub p: Mat4,
    /// The time of the state, s.
    pub t: f64,
    /// [`NONE`], [`TENTATIVE`] or [`CONFIRMED`].
    pub status: i64,
    /// The time of the last update, s.
    pub last_update: f64,
    /// Associated frames of a tentative track.
    pub hits: i64,
    /// Frames of a tentative track.
    pub frames: i64,
}

impl Track {
    /// A confirmed track at the cue position `xy` ± `sd` (m) and velocity `vel` ± `speed_sd`
    /// (m/s) as of time `t` (s), which counts as an update (`Tracker.cue`).
    pub fn cue(t: f64, xy: [f64; 2], vel: [f64; 2], sd: f64, speed_sd: f64) -> Track {
        let mut p = [[0.0; 4]; 4];
        p[0][0] = sd * sd;
        p[1][1] = speed_sd * speed_sd;
        p[2][2] = sd * sd;
        p[3][3] = speed_sd * speed_sd;
        Track {
            x: [xy[0], vel[0], xy[1], vel[1]],
            p,
            t,
            status: CONFIRMED,
            last_update: t,
            hits: 0,
            frames: 0,
        }
    }

    /// The state and covariance predicted to `t` (s) without changing the track
    /// (`Tracker.predicted`; no step at all when `t` is not later).
    pub fn predicted(&self, q: f64, t: f64) -> (Vec4, Mat4) {
        let dt = (t - self.t).max(0.0);
        if dt > 0.0 {
            predict(q, &self.x, &self.p, dt)
        } else {
            (self.x, self.p)
        }
    }

    /// The Kalman update by the point `z` (m) of covariance `r` (R_xx, R_xy, R_yy), m²
    /// (`PositionUpdater.update`: K = P Hᵀ S⁻¹, P⁺ = P − K S Kᵀ made symmetric).
    fn update(&mut self, z: [f64; 2], r: [f64; 3]) {
        let (x, p) = (&self.x, &self.p);
        let ph: [[f64; 2]; 4] = std::array::from_fn(|i| [p[i][0], p[i][2]]);
        let s = [
            [ph[0][0] + r[0], ph[0][1] + r[1]],
            [ph[2][0] + r[1], ph[2][1] + r[2]],
        ];
        let (a, b, c, d) = (s[0][0], s[0][1], s[1][0], s[1][1]);
        let det = a * d - b * c;
        let inv = [[d / det, -b / det], [-c / det, a / det]];
        let k: [[f64; 2]; 4] = std::array::from_fn(|i| {
            std::array::from_fn(|j| ph[i][0] * inv[0][j] + ph[i][1] * inv[1][j])
        });
        let nu = [z[0] - x[0], z[1] - x[2]];
        let x1: Vec4 = std::array::from_fn(|i| x[i] + (k[i][0] * nu[0] + k[i][1] * nu[1]));
        let ks: [[f64; 2]; 4] =
            std::array::from_fn(|i| std::array::from_fn(|j| k[i][0] * s[0][j] + k[i][1] * s[1][j]));
        let p1: Mat4 = std::array::from_fn(|i| {
            std::array::from_fn(|j| p[i][j] - (ks[i][0] * k[j][0] + ks[i][1] * k[j][1]))
        });
        self.x = x1;
        self.p = std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (p1[i][j] + p1[j][i])));
    }

    /// One frame's detections `det` (`Tracker.step`): a live track is predicted to the image's
    /// time, updated by the nearest valid detection inside the χ²₂ gate, confirmed by M of N or
    /// deleted (coasting past `coast_s`, or tr P_pos above `max_trace`); without a track before
    /// the frame, the valid detection nearest the image centre starts one.
    pub fn step(&mut self, par: &TrackerParams, det: &Detections) {
        let t = det.t;
        let live = self.status > NONE;
        let count = det.count.min(det.valid.len());
        if live {
            let (x, p) = predict(par.accel_psd, &self.x, &self.p, t - self.t);
            self.x = x;
            self.p = p;
            // The gate and the nearest neighbour: νᵀS⁻¹ν with S = H P Hᵀ + R.
            let mut best: Option<(usize, f64)> = None;
            for k in 0..count {
                if !det.valid[k] {
                    continue;
                }
                let r = det.cov[k];
                let a = self.p[0][0] + r[0];
                let b = self.p[0][2] + r[1];
                let dd = self.p[2][2] + r[2];
                let nx = det.xy[k][0] - self.x[0];
                let ny = det.xy[k][1] - self.x[2];
                let d2 = (dd * nx * nx - 2.0 * b * nx * ny + a * ny * ny) / (a * dd - b * b);
                if d2 < par.gate_threshold && best.is_none_or(|(_, bd)| d2 < bd) {
                    best = Some((k, d2));
                }
            }
            let hit = best.is_some();
            if let Some((k, _)) = best {
                self.update(det.xy[k], det.cov[k]);
                self.last_update = t;
            }
            let tent = self.status == TENTATIVE;
            if tent {
                self.frames += 1;
                if hit {
                    self.hits += 1;
                }
            }
            let confirm = tent && self.hits >= par.confirm_hits;
            let drop = tent
                && !confirm
                && (par.confirm_window - self.frames) < (par.confirm_hits - self.hits);
            let stale = (t - self.last_update) > par.coast_s + TIME_EPS;
            let wide = (self.p[0][0] + self.p[2][2]) > par.max_trace;
            let gone = self.status == CONFIRMED && (stale || wide);
            if confirm {
                self.status = CONFIRMED;
            }
            if drop || gone {
                self.status = NONE;
            }
        }
        self.t = t;
        if !live {
            // The valid detection nearest the image centre starts a tentative track at rest.
            let mut best: Option<(usize, f64)> = None;
            for k in 0..count {
                if det.valid[k] && best.is_none_or(|(_, bc)| det.centre[k] < bc) {
                    best = Some((k, det.centre[k]));
                }
            }
            if let Some((k, _)) = best {
                let [z0, z1] = det.xy[k];
                let [rxx, rxy, ryy] = det.cov[k];
                self.x = [z0, 0.0, z1, 0.0];
                let mut p = [[0.0; 4]; 4];
                p[0][0] = rxx;
                p[0][2] = rxy;
                p[2][0] = rxy;
                p[2][2] = ryy;
                p[1][1] = par.init_speed_var;
                p[3][3] = par.init_speed_var;
                self.p = p;
                self.last_update = t;
                self.hits = 1;
                self.frames = 1;
                self.status = if 1 >= par.confirm_hits {
                    CONFIRMED
                } else {
                    TENTATIVE
                };
            }
        }
    }
}
