//! The camera-in-the-loop frame step (issue 22), compiled: the `[sensor] engine = "rust"` of
//! `python/uavtrack/sim/vision.py` (`CameraObserver`).
//!
//! An [`Observer`] holds the whole state of N runs across frames: per run the gimbal
//! ([`gimbal::Servo`]), the track ([`tracker::Track`]), the queue of detections still in the
//! downlink (`latency_frames` frames), the search state and what was recorded at every sample.
//! [`Observer::frames`] takes one recorded chunk of the aircraft's samples and runs, at every
//! sample, what `CameraObserver.frames` runs: at each frame time the gimbal turns towards the
//! aim point, the camera ([`camera::CameraParams::frame`]) detects and geolocates, the
//! detections of `latency_frames` frames ago reach the tracker; at every sample the estimate is
//! recorded (docs/vision.md, "The camera" and "The tracker"). It reproduces the numpy engine's
//! arithmetic term by term; the random draws are numpy's (`sensor.draw_errors`), handed over as
//! [`FrameErrors`]: no random numbers are drawn here.
//!
//! The runs are independent (as in the numpy engine, where they only share array calls), so
//! each run is stepped through the chunk on its own.

pub mod camera;
pub mod gimbal;
pub mod tracker;

use std::collections::VecDeque;

use crate::{Error, Result};
use camera::{CameraParams, Detections, Mat3, Pose, MAX_FALSE};
use gimbal::Servo;
use tracker::{kinematics, Track, TrackerParams, Vec4, CONFIRMED, NONE};

/// Every constant of the frame step, in SI units (rad, m, s, px), as the numpy engine derives
/// them (`Camera`, `Tracker` and `CameraObserver` of the `[sensor]` table): flat `f64` fields
/// so that the bindings fill them from one dict. The counts (`every`, `latency_frames`,
/// `confirm_hits`, `confirm_window`) must be whole numbers; [`Observer::new`] checks them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisionParams {
    /// Half the image width W/2, px.
    pub half_width: f64,
    /// Half the image height H/2, px.
    pub half_height: f64,
    /// f_x = (W/2)/tan(FOV_x/2), px.
    pub fx: f64,
    /// f_y = (H/2)/tan(FOV_y/2), px.
    pub fy: f64,
    /// Pan limit θ_ℓ (Section 4.1), rad.
    pub pan_lo: f64,
    /// Pan limit θ_u, rad.
    pub pan_hi: f64,
    /// Lower tilt limit, rad.
    pub tilt_lo: f64,
    /// Upper tilt limit, rad.
    pub tilt_hi: f64,
    /// Pan slew rate, rad/s.
    pub slew_pan: f64,
    /// Tilt slew rate, rad/s.
    pub slew_tilt: f64,
    /// The target's footprint L·W, m².
    pub area: f64,
    /// σ_att², rad².
    pub att_var: f64,
    /// σ_g², rad².
    pub gim_var: f64,
    /// σ_px², px².
    pub pix_var: f64,
    /// σ_xy², m².
    pub xy_var: f64,
    /// σ_h², m².
    pub h_var: f64,
    /// sin of the least depression of a geolocated ray.
    pub min_down: f64,
    /// P_D plateau.
    pub pd_max: f64,
    /// P_D half point n½, px.
    pub pd_half_px: f64,
    /// P_D width w, px.
    pub pd_width_px: f64,
    /// NCV acceleration PSD q, m²/s³.
    pub accel_psd: f64,
    /// The χ²₂ gate threshold on νᵀS⁻¹ν.
    pub gate_threshold: f64,
    /// M of M-of-N (a whole number ≥ 1).
    pub confirm_hits: f64,
    /// N of M-of-N (a whole number ≥ `confirm_hits`).
    pub confirm_window: f64,
    /// Coast time before a confirmed track is deleted, s.
    pub coast_s: f64,
    /// 2·max_position_sd², m².
    pub max_trace: f64,
    /// init_speed_sd², m²/s².
    pub init_speed_var: f64,
    /// The cue's position standard deviation, m.
    pub cue_sd: f64,
    /// The cue's velocity standard deviation per axis, m/s.
    pub cue_speed_sd: f64,
    /// The search spiral's growth speed, m/s.
    pub search_speed: f64,
    /// The search spiral's largest radius, m.
    pub search_radius: f64,
    /// The search spiral's angular rate 2π/search_period_s, rad/s.
    pub omega: f64,
    /// Seconds between frames, 1/frame_rate_hz.
    pub frame_period: f64,
    /// Seconds between recorded samples.
    pub log_dt: f64,
    /// Samples per frame (a whole number ≥ 1).
    pub every: f64,
    /// The downlink latency in frames (a whole number ≥ 0).
    pub latency_frames: f64,
    /// The kinematic truth model's flight height above the target's ground, m (poses without
    /// a recorded attitude).
    pub altitude: f64,
}

/// The pre-drawn random numbers of every frame of N runs (`sensor.FrameErrors`), row-major
/// flat arrays: `detect` (N, F) uniforms, `pixel` (N, F, 2) px, `turn` (N, F, 3, 3) the
/// attitude errors as rotations, `gimbal` (N, F, 2) rad, `position` (N, F, 3) m (x, y,
/// height), `false_count` (N, F) (0..=MAX_FALSE), `false_pixel` (N, F, MAX_FALSE, 2) uniforms.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameErrors {
    runs: usize,
    frames: usize,
    detect: Vec<f64>,
    pixel: Vec<f64>,
    turn: Vec<f64>,
    gimbal: Vec<f64>,
    position: Vec<f64>,
    false_count: Vec<usize>,
    false_pixel: Vec<f64>,
}

/// One frame's draws of one run (a view into [`FrameErrors`]).
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    /// The detection uniform, compared with P_D.
    pub detect: f64,
    /// The pixel noise (u, v), px.
    pub pixel: [f64; 2],
    /// The attitude error as a rotation (body frame).
    pub turn: &'a Mat3,
    /// The pan and tilt reading errors, rad.
    pub gimbal: [f64; 2],
    /// The GPS errors (x, y, height), m.
    pub position: [f64; 3],
    /// False detections in this frame (at most MAX_FALSE).
    pub false_count: usize,
    /// Their pixel uniforms on [0, 1).
    pub false_pixel: &'a [[f64; 2]],
}

/// An array's shape checked against the expected one, or [`Error::ArrayShape`] naming it.
fn expect_shape(name: &str, shape: &[usize], expected: &[usize], form: &str) -> Result<()> {
    if shape == expected {
        Ok(())
    } else {
        Err(Error::ArrayShape {
            name: name.to_string(),
            shape: shape.to_vec(),
            expected: form.to_string(),
        })
    }
}

/// A shaped array as it arrives from the bindings: its shape and its row-major entries.
#[derive(Debug, Clone, PartialEq)]
pub struct Shaped<T> {
    /// The shape.
    pub shape: Vec<usize>,
    /// The entries, row-major (as many as the shape's product).
    pub data: Vec<T>,
}

impl<T> Shaped<T> {
    /// The entries, checked against the shape `expected` (`form` describes it), or an error
    /// naming the array.
    fn checked(self, name: &str, expected: &[usize], form: &str) -> Result<Vec<T>> {
        expect_shape(name, &self.shape, expected, form)?;
        if self.data.len() != expected.iter().product::<usize>() {
            return Err(Error::Shape(format!(
                "{name}: {} entries for shape {:?}",
                self.data.len(),
                self.shape
            )));
        }
        Ok(self.data)
    }
}

/// The inputs of [`FrameErrors::new`], one shaped array per draw.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameErrorArrays {
    /// (N, F) uniforms.
    pub detect: Shaped<f64>,
    /// (N, F, 2) px.
    pub pixel: Shaped<f64>,
    /// (N, F, 3, 3) rotations.
    pub turn: Shaped<f64>,
    /// (N, F, 2) rad.
    pub gimbal: Shaped<f64>,
    /// (N, F, 3) m.
    pub position: Shaped<f64>,
    /// (N, F) counts.
    pub false_count: Shaped<i64>,
    /// (N, F, MAX_FALSE, 2) uniforms.
    pub false_pixel: Shaped<f64>,
}

impl FrameErrors {
    /// The draws, every array checked against the (N, F) of `detect`; the false-detection
    /// counts must lie in 0..=MAX_FALSE, every entry must be finite.
    pub fn new(a: FrameErrorArrays) -> Result<FrameErrors> {
        let (runs, frames) = match a.detect.shape[..] {
            [n, f] => (n, f),
            _ => {
                return Err(Error::ArrayShape {
                    name: "detect".into(),
                    shape: a.detect.shape.clone(),
                    expected: "(N, F)".into(),
                })
            }
        };
        let detect = a.detect.checked("detect", &[runs, frames], "(N, F)")?;
        let pixel = a.pixel.checked("pixel", &[runs, frames, 2], "(N, F, 2)")?;
        let turn = a
            .turn
            .checked("turn", &[runs, frames, 3, 3], "(N, F, 3, 3)")?;
        let gimbal = a
            .gimbal
            .checked("gimbal", &[runs, frames, 2], "(N, F, 2)")?;
        let position = a
            .position
            .checked("position", &[runs, frames, 3], "(N, F, 3)")?;
        let counts = a
            .false_count
            .checked("false_count", &[runs, frames], "(N, F)")?;
        let false_pixel = a.false_pixel.checked(
            "false_pixel",
            &[runs, frames, MAX_FALSE, 2],
            "(N, F, MAX_FALSE = 8, 2)",
        )?;
        let mut false_count = Vec::with_capacity(counts.len());
        for &k in &counts {
            match usize::try_from(k) {
                Ok(k) if k <= MAX_FALSE => false_count.push(k),
                _ => {
                    return Err(Error::invalid(
                        "false_count",
                        k,
                        "false detections per frame in 0..=8 (MAX_FALSE)",
                    ))
                }
            }
        }
        for (name, v) in [
            ("detect", &detect),
            ("pixel", &pixel),
            ("turn", &turn),
            ("gimbal", &gimbal),
            ("position", &position),
            ("false_pixel", &false_pixel),
        ] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(Error::NotFinite {
                    name: name.into(),
                    expected: "finite pre-drawn errors".into(),
                });
            }
        }
        Ok(FrameErrors {
            runs,
            frames,
            detect,
            pixel,
            turn,
            gimbal,
            position,
            false_count,
            false_pixel,
        })
    }

    /// Runs N.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// Frames F per run.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Frame `f` of run `r` (both in range: [`Observer::frames`] checks).
    fn at(&self, r: usize, f: usize) -> Frame<'_> {
        let i = r * self.frames + f;
        let turn: &Mat3 = {
            let s = &self.turn[9 * i..9 * i + 9];
            // The nine entries as three rows: a fixed-size view of the slice.
            let rows: &[[f64; 3]] = s.as_chunks::<3>().0;
            <&[[f64; 3]; 3]>::try_from(rows).unwrap_or(&IDENTITY)
        };
        let fp = &self.false_pixel[2 * MAX_FALSE * i..2 * MAX_FALSE * (i + 1)];
        Frame {
            detect: self.detect[i],
            pixel: [self.pixel[2 * i], self.pixel[2 * i + 1]],
            turn,
            gimbal: [self.gimbal[2 * i], self.gimbal[2 * i + 1]],
            position: [
                self.position[3 * i],
                self.position[3 * i + 1],
                self.position[3 * i + 2],
            ],
            false_count: self.false_count[i],
            false_pixel: fp.as_chunks::<2>().0,
        }
    }
}

const IDENTITY: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// One recorded chunk of the aircraft and the true targets, row-major flat arrays: `uav`
/// (N, m, 4) (x, y, ψ, φ: m, m, rad, rad) of samples `i0`.., optionally the truth model's
/// `attitude` (N, m, 3) (ψ body, θ, β; rad) with its `altitude` (N, m) (m above the target's
/// ground), and the true targets `track` (N, n_track, 4) (x, y, ψ, v), filled at least to
/// sample `i0 + m − 1`.
#[derive(Debug, Clone, Copy)]
pub struct Chunk<'a> {
    /// The first sample's index.
    pub i0: usize,
    /// Samples in the chunk.
    pub m: usize,
    /// (N, m, 4).
    pub uav: &'a [f64],
    /// (N, m, 3) and (N, m), or neither.
    pub attitude: Option<(&'a [f64], &'a [f64])>,
    /// (N, n_track, 4).
    pub track: &'a [f64],
    /// n_track.
    pub track_len: usize,
}

/// One run's state across frames (`CameraObserver`'s attributes, one row).
#[derive(Debug, Clone)]
struct RunState {
    servo: Servo,
    track: Track,
    /// Detections still in the downlink, oldest first.
    queue: VecDeque<Detections>,
    /// The last confirmed estimate (m): the fallback and the search centre.
    last_xy: [f64; 2],
    /// The heading held (rad).
    last_heading: f64,
    /// When the track was last lost (s).
    lost_at: f64,
    /// The track as of the last sample, and that sample's time (s).
    x: Vec4,
    t_x: f64,
}

/// What was recorded at every sample of N runs, row-major (N, n[, 4]) (`CameraObserver.record`).
#[derive(Debug, Clone, PartialEq)]
pub struct Records {
    /// Samples per run n.
    pub n: usize,
    /// What the controller saw (x, y, ψ, v), (N, n, 4).
    pub estimate: Vec<f64>,
    /// Position standard deviation √(tr P_pos / 2), m; NaN without a confirmed track.
    pub sd: Vec<f64>,
    /// The position NEES; NaN without a confirmed track.
    pub nees: Vec<f64>,
    /// Track status (0 none, 1 tentative, 2 confirmed).
    pub status: Vec<i64>,
    /// Detections of the target per image (at the image's sample).
    pub detections: Vec<i64>,
    /// False detections per image.
    pub false_detections: Vec<i64>,
    /// Gimbal pan, rad.
    pub pan: Vec<f64>,
    /// Gimbal tilt, rad.
    pub tilt: Vec<f64>,
    /// Whether the target was in the last image.
    pub in_image: Vec<bool>,
}

/// The camera and the tracker of N runs in the closed loop (the module notes).
#[derive(Debug, Clone)]
pub struct Observer {
    camera: CameraParams,
    tracker: TrackerParams,
    p: VisionParams,
    every: usize,
    latency: usize,
    errors: FrameErrors,
    runs: Vec<RunState>,
    rec: Records,
}

/// A whole number ≥ `min` held in an `f64` parameter, or an error naming it.
fn count_param(name: &str, v: f64, min: f64) -> Result<usize> {
    if v.is_finite() && v >= min && v.fract() == 0.0 && v <= 1e12 {
        Ok(v as usize)
    } else {
        Err(Error::invalid(name, v, &format!("a whole number >= {min}")))
    }
}

impl Observer {
    /// The observer of N runs (N from `errors`) recording `n` samples: every run's track is
    /// the cue `cue_xy` (m) ± `cue_sd`, `cue_velocity` (m/s) ± `cue_speed_sd` as of t = 0,
    /// its held heading `heading` (rad), its gimbal at mid-range.
    pub fn new(
        p: VisionParams,
        errors: FrameErrors,
        n: usize,
        cue_xy: &[[f64; 2]],
        cue_velocity: &[[f64; 2]],
        heading: &[f64],
    ) -> Result<Observer> {
        let every = count_param("every", p.every, 1.0)?;
        let latency = count_param("latency_frames", p.latency_frames, 0.0)?;
        let hits = count_param("confirm_hits", p.confirm_hits, 1.0)?;
        let window = count_param("confirm_window", p.confirm_window, p.confirm_hits)?;
        let nr = errors.runs();
        for (name, len) in [
            ("cue_xy", cue_xy.len()),
            ("cue_velocity", cue_velocity.len()),
            ("heading", heading.len()),
        ] {
            if len != nr {
                return Err(Error::Shape(format!(
                    "{name}: {len} runs; the errors have {nr}"
                )));
            }
        }
        if n > 0 && (n - 1) / every >= errors.frames() {
            return Err(Error::Shape(format!(
                "{} frames of errors for {n} samples at {every} samples a frame (expected {})",
                errors.frames(),
                (n - 1) / every + 1
            )));
        }
        let camera = CameraParams {
            half: [p.half_width, p.half_height],
            focal: [p.fx, p.fy],
            pan_limits: [p.pan_lo, p.pan_hi],
            tilt_limits: [p.tilt_lo, p.tilt_hi],
            slew: [p.slew_pan, p.slew_tilt],
            area: p.area,
            att_var: p.att_var,
            gim_var: p.gim_var,
            pix_var: p.pix_var,
            xy_var: p.xy_var,
            h_var: p.h_var,
            min_down: p.min_down,
            pd_max: p.pd_max,
            pd_half_px: p.pd_half_px,
            pd_width_px: p.pd_width_px,
        };
        let tracker = TrackerParams {
            accel_psd: p.accel_psd,
            gate_threshold: p.gate_threshold,
            confirm_hits: hits as i64,
            confirm_window: window as i64,
            coast_s: p.coast_s,
            max_trace: p.max_trace,
            init_speed_var: p.init_speed_var,
        };
        let runs = (0..nr)
            .map(|r| {
                let track = Track::cue(0.0, cue_xy[r], cue_velocity[r], p.cue_sd, p.cue_speed_sd);
                RunState {
                    servo: Servo::new(&camera),
                    track,
                    queue: VecDeque::with_capacity(latency + 1),
                    last_xy: cue_xy[r],
                    last_heading: heading[r],
                    lost_at: 0.0,
                    x: track.predicted(p.accel_psd, 0.0).0,
                    t_x: 0.0,
                }
            })
            .collect();
        let size = nr
            .checked_mul(n)
            .ok_or_else(|| Error::invalid("n", n, "a record of N·n samples that fits in memory"))?;
        let what = "the camera's records";
        let rec = Records {
            n,
            estimate: crate::error::try_filled(4 * size, 0.0, what)?,
            sd: crate::error::try_filled(size, f64::NAN, what)?,
            nees: crate::error::try_filled(size, f64::NAN, what)?,
            status: crate::error::try_filled(size, 0, what)?,
            detections: crate::error::try_filled(size, 0, what)?,
            false_detections: crate::error::try_filled(size, 0, what)?,
            pan: crate::error::try_filled(size, 0.0, what)?,
            tilt: crate::error::try_filled(size, 0.0, what)?,
            in_image: crate::error::try_filled(size, false, what)?,
        };
        Ok(Observer {
            camera,
            tracker,
            p,
            every,
            latency,
            errors,
            runs,
            rec,
        })
    }

    /// Runs N.
    pub fn runs(&self) -> usize {
        self.runs.len()
    }

    /// What was recorded so far.
    pub fn records(&self) -> &Records {
        &self.rec
    }

    /// The target states (x, y, ψ, v) the controller sees at sample `i`, one per run
    /// (`CameraObserver.observe`).
    pub fn estimate(&self, i: usize) -> Result<Vec<[f64; 4]>> {
        let n = self.rec.n;
        if i >= n {
            return Err(Error::invalid("i", i, &format!("a sample index below {n}")));
        }
        Ok((0..self.runs.len())
            .map(|r| {
                let k = 4 * (r * n + i);
                [
                    self.rec.estimate[k],
                    self.rec.estimate[k + 1],
                    self.rec.estimate[k + 2],
                    self.rec.estimate[k + 3],
                ]
            })
            .collect())
    }

    /// The samples `chunk.i0`.. of one recorded chunk (`CameraObserver.frames`): a frame at
    /// each frame time, the estimate at every sample. Shapes are checked before any state
    /// changes.
    pub fn frames(&mut self, chunk: &Chunk<'_>) -> Result<()> {
        let nr = self.runs.len();
        let (i0, m) = (chunk.i0, chunk.m);
        if m == 0 {
            return Ok(());
        }
        let end = i0.saturating_add(m);
        if end > self.rec.n {
            return Err(Error::Shape(format!(
                "samples {i0}..{end} past the {} recorded",
                self.rec.n
            )));
        }
        if end > chunk.track_len {
            return Err(Error::Shape(format!(
                "samples {i0}..{end}: the true targets are filled to {}",
                chunk.track_len
            )));
        }
        let want = |len: usize, per: usize, name: &str, form: &str| {
            if len == nr * m * per {
                Ok(())
            } else {
                Err(Error::Shape(format!(
                    "{name}: {len} entries; expected {form} = ({nr}, {m}, {per})"
                )))
            }
        };
        want(chunk.uav.len(), 4, "uav", "(N, m, 4)")?;
        if let Some((att, alt)) = chunk.attitude {
            want(att.len(), 3, "attitude", "(N, m, 3)")?;
            want(alt.len(), 1, "altitude", "(N, m)")?;
        }
        if chunk.track.len() != nr * chunk.track_len * 4 {
            return Err(Error::Shape(format!(
                "track: {} entries; expected (N, n_track, 4) = ({nr}, {}, 4)",
                chunk.track.len(),
                chunk.track_len
            )));
        }
        for r in 0..nr {
            self.run_chunk(r, chunk);
        }
        Ok(())
    }

    /// Run `r` through the (checked) chunk.
    fn run_chunk(&mut self, r: usize, chunk: &Chunk<'_>) {
        let p = &self.p;
        let n = self.rec.n;
        let dt = p.frame_period;
        let st = &mut self.runs[r];
        for j in 0..chunk.m {
            let s = chunk.i0 + j;
            let t = s as f64 * p.log_dt;
            let at = r * n + s;
            if s.is_multiple_of(self.every) {
                let pose = pose(chunk, r, j, p.altitude);
                let aim = aim(st, p, t);
                let (pan, tilt) = st.servo.point(&self.camera, &pose, aim, dt);
                let k = 4 * (r * chunk.track_len + s);
                let target = [chunk.track[k], chunk.track[k + 1]];
                let frame = self.errors.at(r, s / self.every);
                let det = self.camera.frame(t, &pose, pan, tilt, target, &frame);
                self.rec.detections[at] = det.true_count();
                self.rec.false_detections[at] = det.false_count();
                self.rec.in_image[at] = det.in_image;
                st.queue.push_back(det);
                if st.queue.len() > self.latency {
                    if let Some(d) = st.queue.pop_front() {
                        let before = st.track.status > NONE;
                        st.track.step(&self.tracker, &d);
                        if before && st.track.status == NONE {
                            st.lost_at = t;
                        }
                    }
                }
            } else if at > 0 {
                self.rec.in_image[at] = self.rec.in_image[at - 1];
            }
            self.rec.pan[at] = st.servo.pan;
            self.rec.tilt[at] = st.servo.tilt;
            // The estimate (`CameraObserver._estimate`): the track predicted to now.
            let (x, pm) = st.track.predicted(p.accel_psd, t);
            st.x = x;
            st.t_x = t;
            let conf = st.track.status == CONFIRMED;
            if conf {
                st.last_xy = [x[0], x[2]];
            }
            let (heading, speed) = kinematics(&x, &pm, st.last_heading);
            if conf {
                st.last_heading = heading;
            }
            let e = &mut self.rec.estimate[4 * at..4 * at + 4];
            e[0] = st.last_xy[0];
            e[1] = st.last_xy[1];
            e[2] = st.last_heading;
            e[3] = if conf { speed } else { 0.0 };
            let k = 4 * (r * chunk.track_len + s);
            let (ex, ey) = (x[0] - chunk.track[k], x[2] - chunk.track[k + 1]);
            let (a, b, d) = (pm[0][0], pm[0][2], pm[2][2]);
            let nees = (d * (ex * ex) - 2.0 * b * ex * ey + a * (ey * ey)) / (a * d - b * b);
            self.rec.sd[at] = if conf {
                (0.5 * (a + d)).sqrt()
            } else {
                f64::NAN
            };
            self.rec.nees[at] = if conf { nees } else { f64::NAN };
            self.rec.status[at] = st.track.status;
        }
    }
}

/// The true pose of run `r` at sample `j` of the chunk (`sensor.poses`): the truth model's
/// recorded attitude and height where it has one, else the air heading and roll at zero
/// pitch at the config's altitude (m).
fn pose(chunk: &Chunk<'_>, r: usize, j: usize, altitude: f64) -> Pose {
    let i = r * chunk.m + j;
    let u = &chunk.uav[4 * i..4 * i + 4];
    match chunk.attitude {
        Some((att, alt)) => Pose::of([u[0], u[1]], alt[i], att[3 * i], att[3 * i + 1], u[3]),
        None => Pose::of([u[0], u[1]], 0.0 + altitude, u[2], 0.0, u[3]),
    }
}

/// Where the gimbal looks at time `t` (s) (`CameraObserver._aim`): a live track predicted to
/// `t` on its velocity, else the search point, the last confirmed estimate plus a spiral of
/// radius min(search_speed·τ, search_radius) turning at ω (τ: time since the loss).
fn aim(st: &RunState, p: &VisionParams, t: f64) -> [f64; 2] {
    if st.track.status > NONE {
        let h = t - st.t_x;
        [st.x[0] + h * st.x[1], st.x[2] + h * st.x[3]]
    } else {
        let tau = t - st.lost_at;
        let r = (p.search_speed * tau).min(p.search_radius);
        let (s, c) = (p.omega * tau).sin_cos();
        [st.last_xy[0] + r * c, st.last_xy[1] + r * s]
    }
}

#[cfg(test)]
mod tests {
    use super::camera::{body_to_world, matmul, CameraParams, Pose};
    use super::tracker::{Track, CONFIRMED};
    use super::*;

    fn camera() -> CameraParams {
        CameraParams {
            half: [320.0, 240.0],
            focal: [1046.7, 1039.6],
            pan_limits: [-2.356, 0.262],
            tilt_limits: [0.0, std::f64::consts::FRAC_PI_2],
            slew: [1.57, 1.57],
            area: 8.1,
            att_var: 7.6e-5,
            gim_var: 1.2e-5,
            pix_var: 1.0,
            xy_var: 2.25,
            h_var: 9.0,
            min_down: 0.0349,
            pd_max: 0.95,
            pd_half_px: 6.0,
            pd_width_px: 1.5,
        }
    }

    #[test]
    fn body_to_world_is_a_rotation_with_the_heading_forward() {
        let b = body_to_world(0.7, 0.1, -0.3);
        let btb = matmul(
            &std::array::from_fn(|i| std::array::from_fn(|j| b[j][i])),
            &b,
        );
        for (i, row) in btb.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                assert!((v - f64::from(u8::from(i == j))).abs() < 1e-12);
            }
        }
        let level = body_to_world(0.7, 0.0, 0.0);
        assert!((level[0][0] - 0.7f64.cos()).abs() < 1e-15);
        assert!((level[1][0] - 0.7f64.sin()).abs() < 1e-15);
        assert!((level[2][2] + 1.0).abs() < 1e-15); // body z is down
    }

    #[test]
    fn the_aimed_point_is_at_the_image_centre() {
        let cam = camera();
        let pose = Pose::of([0.0, 0.0], 170.0, 0.3, 0.05, -0.4);
        let aim = [60.0, 120.0]; // ahead and to the left, inside the pan and tilt limits
        let (pan, tilt) = cam.aim(&pose, aim);
        let (u, v, inside, slant) = cam.project(&pose, pan, tilt, aim);
        assert!(inside && u.abs() < 1e-9 && v.abs() < 1e-9, "{u} {v}");
        assert!(
            (slant - (60.0f64.powi(2) + 120.0f64.powi(2) + 170.0f64.powi(2)).sqrt()).abs() < 1e-9
        );
    }

    #[test]
    fn a_cue_is_a_confirmed_track_that_predicts_on_its_velocity() {
        let t = Track::cue(0.0, [1.0, 2.0], [3.0, -4.0], 10.0, 2.0);
        assert_eq!(t.status, CONFIRMED);
        let (x, p) = t.predicted(10.0, 2.0);
        assert_eq!(x, [7.0, 3.0, -6.0, -4.0]);
        assert!(p[0][0] > 100.0 && (p[0][2]).abs() < 1e-12);
        assert_eq!(t.predicted(10.0, 0.0).0, t.x);
    }

    #[test]
    fn bad_shapes_are_errors_not_panics() {
        let (n, f) = (2, 3);
        let sh = |shape: Vec<usize>| Shaped {
            data: vec![0.0; shape.iter().product()],
            shape,
        };
        let arrays = |false_count: i64| FrameErrorArrays {
            detect: sh(vec![n, f]),
            pixel: sh(vec![n, f, 2]),
            turn: sh(vec![n, f, 3, 3]),
            gimbal: sh(vec![n, f, 2]),
            position: sh(vec![n, f, 3]),
            false_count: Shaped {
                shape: vec![n, f],
                data: vec![false_count; n * f],
            },
            false_pixel: sh(vec![n, f, MAX_FALSE, 2]),
        };
        assert!(FrameErrors::new(arrays(9)).is_err());
        assert!(FrameErrors::new(arrays(-1)).is_err());
        let mut bad = arrays(0);
        bad.pixel = sh(vec![n, f, 3]);
        assert!(matches!(
            FrameErrors::new(bad),
            Err(Error::ArrayShape { .. })
        ));
        let errors = FrameErrors::new(arrays(0)).unwrap();
        let c = camera();
        let p = VisionParams {
            half_width: c.half[0],
            half_height: c.half[1],
            fx: c.focal[0],
            fy: c.focal[1],
            pan_lo: c.pan_limits[0],
            pan_hi: c.pan_limits[1],
            tilt_lo: c.tilt_limits[0],
            tilt_hi: c.tilt_limits[1],
            slew_pan: c.slew[0],
            slew_tilt: c.slew[1],
            area: c.area,
            att_var: c.att_var,
            gim_var: c.gim_var,
            pix_var: c.pix_var,
            xy_var: c.xy_var,
            h_var: c.h_var,
            min_down: c.min_down,
            pd_max: c.pd_max,
            pd_half_px: c.pd_half_px,
            pd_width_px: c.pd_width_px,
            accel_psd: 10.0,
            gate_threshold: 13.8,
            confirm_hits: 3.0,
            confirm_window: 5.0,
            coast_s: 5.0,
            max_trace: 1250.0,
            init_speed_var: 64.0,
            cue_sd: 10.0,
            cue_speed_sd: 2.0,
            search_speed: 5.0,
            search_radius: 150.0,
            omega: 1.0,
            frame_period: 0.1,
            log_dt: 0.1,
            every: 1.0,
            latency_frames: 2.0,
            altitude: 170.0,
        };
        let xy = [[0.0, 0.0]; 2];
        assert!(Observer::new(
            VisionParams { every: 0.5, ..p },
            errors.clone(),
            3,
            &xy,
            &xy,
            &[0.0; 2]
        )
        .is_err());
        assert!(Observer::new(p, errors.clone(), 4, &xy, &xy, &[0.0; 2]).is_err()); // 3 frames, 4 samples
        let mut obs = Observer::new(p, errors, 3, &xy, &xy, &[0.0; 2]).unwrap();
        let uav = [60.0, 0.0, 0.0, 0.0, 60.0, 0.0, 0.0, 0.0];
        let track = [0.0; 2 * 3 * 4];
        let chunk = |i0, uav: &'static [f64]| Chunk {
            i0,
            m: 1,
            uav,
            attitude: None,
            track: &[],
            track_len: 0,
        };
        assert!(obs.frames(&chunk(0, &[0.0; 8])).is_err()); // the track is not filled
        let ok = Chunk {
            i0: 0,
            m: 1,
            uav: &uav,
            attitude: None,
            track: &track,
            track_len: 3,
        };
        assert!(obs
            .frames(&Chunk {
                uav: &uav[..4],
                ..ok
            })
            .is_err());
        assert!(obs.frames(&Chunk { i0: 3, ..ok }).is_err());
        obs.frames(&ok).unwrap();
        assert!(obs
            .estimate(0)
            .unwrap()
            .iter()
            .all(|e| e.iter().all(|v| v.is_finite())));
        assert!(obs.estimate(3).is_err());
    }
}
