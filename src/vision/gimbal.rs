//! The gimbal servo of one run (`sensor.GimbalServo`): each frame the pan and tilt turn towards
//! the aim point within the pan and tilt limits, each by at most its slew rate times the frame
//! period (docs/vision.md, "The camera", step 1). Angles in rad, rates in rad/s.

use super::camera::{CameraParams, Pose};

/// The gimbal's pan and tilt (rad) of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Servo {
    /// Pan, rad (about the body z axis).
    pub pan: f64,
    /// Tilt, rad (down from the body x-y plane).
    pub tilt: f64,
    /// Whether the gimbal has pointed once (the first frame points straight at the aim).
    pub initialized: bool,
}

impl Servo {
    /// The gimbal at the middle of its pan and tilt ranges, not yet pointed.
    pub fn new(camera: &CameraParams) -> Servo {
        Servo {
            pan: 0.5 * (camera.pan_limits[0] + camera.pan_limits[1]),
            tilt: 0.5 * (camera.tilt_limits[0] + camera.tilt_limits[1]),
            initialized: false,
        }
    }

    /// Turns towards the ground point `aim_xy` (m) for `dt` seconds (the first call points
    /// straight at it: the gimbal starts on its cue); returns (pan, tilt), rad.
    pub fn point(
        &mut self,
        camera: &CameraParams,
        pose: &Pose,
        aim_xy: [f64; 2],
        dt: f64,
    ) -> (f64, f64) {
        let (want_p, want_t) = camera.aim(pose, aim_xy);
        if self.initialized {
            let mp = camera.slew[0] * dt;
            let mt = camera.slew[1] * dt;
            self.pan += (want_p - self.pan).max(-mp).min(mp);
            self.tilt += (want_t - self.tilt).max(-mt).min(mt);
        } else {
            self.pan = want_p;
            self.tilt = want_t;
            self.initialized = true;
        }
        (self.pan, self.tilt)
    }
}
