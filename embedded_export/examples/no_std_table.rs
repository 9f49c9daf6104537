//! The reader as firmware uses it: the policy is a table linked into the program (here with
//! `include_bytes!`, on a microcontroller typically a flash region), opened once and queried
//! without any allocation.
//!
//! Everything in `controller` uses only `core` and `uavtrack_policy`, as `no_std` code would;
//! `main` (std, only to print) plays the flight loop.

mod controller {
    use uavtrack_policy::{Action, Error, PolicyFile};

    /// The receding-horizon controller: stage 0 of the policy.
    pub struct Controller<'a> {
        policy: PolicyFile<'a>,
        stage: usize,
    }

    impl<'a> Controller<'a> {
        /// Validates the table once (magic, version, sizes, offsets, CRC-32).
        pub fn new(table: &'a [u8]) -> Result<Self, Error> {
            let policy = PolicyFile::open(table)?;
            let stage = policy.find_stage(0).ok_or(Error::StageOutOfRange)?;
            Ok(Controller { policy, stage })
        }

        /// The roll command (rad) at the relative state ζ = (m, m, rad, rad, m/s).
        /// `random15` supplies 15 random bits for a mixed strategy (game policies).
        pub fn roll_command(&self, zeta: [f32; 5], random15: u16) -> Result<f32, Error> {
            let index = match self.policy.lookup(self.stage, zeta)? {
                Action::Command(i) => i,
                Action::Mixed(d) => d.pick(random15),
            };
            self.policy
                .command_rad(index as usize)
                .ok_or(Error::Corrupt)
        }
    }
}

/// A committed fixture: a stochastic policy on a 40 × 37 × 6 × 5 × 3 grid.
static TABLE: &[u8] = include_bytes!("../tests/fixtures/stochastic.bin");

fn main() {
    let ctl = match controller::Controller::new(TABLE) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("policy table rejected: {e}");
            std::process::exit(1);
        }
    };
    // A UAV circling a slow target: the relative position turns, the heading follows.
    let mut lcg = 12345u32;
    for step in 0..8 {
        let t = step as f32 * 0.6;
        let zeta = [40.0 * t.cos(), 40.0 * t.sin(), t + 1.2, 0.0, 3.0];
        lcg = lcg.wrapping_mul(1_103_515_245).wrapping_add(12345);
        match ctl.roll_command(zeta, (lcg >> 16) as u16) {
            Ok(r) => println!(
                "t = {:4.1} s: ζ = {zeta:6.1?} → roll command {:+5.1}°",
                2.0 * step as f32,
                r.to_degrees()
            ),
            Err(e) => println!("ζ = {zeta:?}: {e}"),
        }
    }
}
