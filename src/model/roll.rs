//! Roll-response library Φ(φ0, r) of the stochastic UAV model (Section 3.2, our reconstruction in
//! PAPER_NOTES.md): either measured responses loaded from CSV, or responses generated from a
//! randomized second-order roll autopilot with dead time and small coloured roll noise.

use crate::rng::rng_for;
use crate::{Error, Result};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Stream id of the roll library in [`crate::rng::rng_for`].
pub const STREAM_ROLL_LIBRARY: u64 = 0x524f_4c4c; // "ROLL"

/// The randomized second-order roll model that generates the default library.
///
/// Each trajectory solves φ̈ = ω_n²(r − φ) − 2ζω_n φ̇ from (φ0, 0) after a dead time τ, with
/// ω_n, ζ, τ drawn uniformly from their ranges, plus an Ornstein–Uhlenbeck roll perturbation
/// (standard deviation `noise_std`, correlation time `noise_tau`) that starts at zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollModel {
    /// Natural-frequency range ω_n (rad/s).
    pub natural_frequency: (f64, f64),
    /// Damping-ratio range ζ (dimensionless).
    pub damping: (f64, f64),
    /// Dead-time range τ (s).
    pub dead_time: (f64, f64),
    /// Stationary standard deviation of the roll noise (rad).
    pub noise_std: f64,
    /// Correlation time of the roll noise (s).
    pub noise_tau: f64,
    /// Trajectories per (φ0, r) pair.
    pub library_size: usize,
    /// Sampling step of the trajectories (s).
    pub dt: f64,
}

/// A library of roll trajectories on [0, T], one entry per (current roll φ0 ∈ C, command r ∈ C),
/// each entry a set of trajectories sampled every `dt` seconds (`steps + 1` samples).
#[derive(Debug, Clone, PartialEq)]
pub struct RollLibrary {
    commands: Vec<f64>,
    dt: f64,
    steps: usize,
    /// Indexed [roll_index * n + command_index][trajectory][sample]; empty where r ∉ U(φ0).
    entries: Vec<Vec<Vec<f64>>>,
}

fn check_axis(commands: &[f64]) -> Result<()> {
    if commands.is_empty()
        || commands
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(Error::invalid(
            "roll_commands",
            format!("{commands:?}"),
            "a non-empty, strictly increasing list of roll commands (rad)",
        ));
    }
    Ok(())
}

fn check_time(period: f64, dt: f64) -> Result<usize> {
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::invalid("period", period, "a finite number > 0 (s)"));
    }
    if !(dt.is_finite() && dt > 0.0 && dt <= period) {
        return Err(Error::invalid(
            "dt",
            dt,
            "a finite number in (0, period] (s)",
        ));
    }
    let steps = (period / dt).round() as usize;
    if ((steps as f64) * dt - period).abs() > 1e-9 * period {
        return Err(Error::invalid(
            "dt",
            dt,
            "a step that divides the hold period into a whole number of steps",
        ));
    }
    Ok(steps)
}

impl RollModel {
    /// Checks every field; the config layer reports the same conditions with key names.
    pub fn check(&self) -> Result<()> {
        let range = |name: &str, (lo, hi): (f64, f64), min: f64| {
            if lo.is_finite() && hi.is_finite() && lo >= min && hi >= lo {
                Ok(())
            } else {
                Err(Error::invalid(
                    name,
                    format!("[{lo}, {hi}]"),
                    &format!("a finite range [lo, hi] with {min} <= lo <= hi"),
                ))
            }
        };
        range("natural_frequency", self.natural_frequency, 1e-6)?;
        range("damping", self.damping, 1e-6)?;
        range("dead_time", self.dead_time, 0.0)?;
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return Err(Error::invalid(
                "noise_std",
                self.noise_std,
                "a finite number >= 0",
            ));
        }
        if !(self.noise_tau.is_finite() && self.noise_tau > 0.0) {
            return Err(Error::invalid(
                "noise_tau",
                self.noise_tau,
                "a finite number > 0",
            ));
        }
        if self.library_size == 0 {
            return Err(Error::invalid("library_size", 0, "an integer >= 1"));
        }
        Ok(())
    }

    /// One roll trajectory from φ0 towards command r over `steps` steps of `dt` (rad).
    pub fn trajectory<R: Rng + ?Sized>(
        &self,
        phi0: f64,
        r: f64,
        steps: usize,
        rng: &mut R,
    ) -> Vec<f64> {
        let draw = |(lo, hi): (f64, f64), rng: &mut R| {
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        };
        let wn = draw(self.natural_frequency, rng);
        let zeta = draw(self.damping, rng);
        let tau = draw(self.dead_time, rng);
        // Integrate the linear second-order response with RK4 on sub-steps of at most 2 ms, so
        // the trajectory is accurate whatever `dt` the user picks.
        let sub = ((self.dt / 0.002).ceil() as usize).max(1);
        let h = self.dt / sub as f64;
        let accel = |phi: f64, rate: f64| wn * wn * (r - phi) - 2.0 * zeta * wn * rate;
        let (mut phi, mut rate) = (phi0, 0.0);
        let mut noise = 0.0;
        // Exact discretisation of the Ornstein–Uhlenbeck noise on the sample step.
        let decay = (-self.dt / self.noise_tau).exp();
        let kick = self.noise_std * (1.0 - decay * decay).sqrt();
        let mut out = Vec::with_capacity(steps + 1);
        out.push(phi0);
        for i in 0..steps {
            for j in 0..sub {
                let t = (i * sub + j) as f64 * h;
                if t + 0.5 * h < tau {
                    continue; // the autopilot has not reacted yet
                }
                let (k1p, k1r) = (rate, accel(phi, rate));
                let (k2p, k2r) = (
                    rate + 0.5 * h * k1r,
                    accel(phi + 0.5 * h * k1p, rate + 0.5 * h * k1r),
                );
                let (k3p, k3r) = (
                    rate + 0.5 * h * k2r,
                    accel(phi + 0.5 * h * k2p, rate + 0.5 * h * k2r),
                );
                let (k4p, k4r) = (rate + h * k3r, accel(phi + h * k3p, rate + h * k3r));
                phi += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
                rate += h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
            }
            let z: f64 = StandardNormal.sample(rng);
            noise = decay * noise + kick * z;
            out.push(phi + noise);
        }
        out
    }
}

impl RollLibrary {
    /// Generates the default library from `model` for roll set `commands` (rad, increasing) and
    /// roll step Δ = `delta` (rad), over a hold of `period` seconds, seeded by `seed`.
    ///
    /// Entry (i, j) uses its own random stream, so the library is the same whatever the thread
    /// count or the order of generation.
    pub fn generate(
        model: &RollModel,
        commands: &[f64],
        delta: f64,
        period: f64,
        seed: u64,
    ) -> Result<Self> {
        model.check()?;
        check_axis(commands)?;
        let steps = check_time(period, model.dt)?;
        let n = commands.len();
        let mut entries = vec![Vec::new(); n * n];
        for (i, &phi0) in commands.iter().enumerate() {
            for (j, &r) in commands.iter().enumerate() {
                if (r - phi0).abs() > delta + 1e-9 {
                    continue;
                }
                let mut rng = rng_for(seed, &[STREAM_ROLL_LIBRARY, i as u64, j as u64]);
                entries[i * n + j] = (0..model.library_size)
                    .map(|_| model.trajectory(phi0, r, steps, &mut rng))
                    .collect();
            }
        }
        Ok(RollLibrary {
            commands: commands.to_vec(),
            dt: model.dt,
            steps,
            entries,
        })
    }

    /// Builds a library from measured trajectories: `(φ0 rad, r rad, time s, roll rad)` series,
    /// one per trial, already grouped. Each series is resampled every `dt` on [0, period] by
    /// linear interpolation; it must start at t = 0 and reach t = period.
    ///
    /// Every (φ0, r) pair with r ∈ U(φ0) must have at least one trial.
    pub fn from_series(
        commands: &[f64],
        delta: f64,
        period: f64,
        dt: f64,
        series: &[MeasuredSeries],
    ) -> Result<Self> {
        check_axis(commands)?;
        let steps = check_time(period, dt)?;
        let n = commands.len();
        let locate = |value: f64, what: &str, trial: &str| -> Result<usize> {
            commands
                .iter()
                .position(|c| (c - value).abs() < 1e-6)
                .ok_or_else(|| {
                    Error::invalid(
                        what,
                        format!("{:.6} deg (trial {trial})", value.to_degrees()),
                        "a value of the roll set C",
                    )
                })
        };
        let mut entries = vec![Vec::new(); n * n];
        for s in series {
            let i = locate(s.phi0, "phi0_deg", &s.trial)?;
            let j = locate(s.command, "r_deg", &s.trial)?;
            if (s.command - s.phi0).abs() > delta + 1e-9 {
                return Err(Error::invalid(
                    "r_deg",
                    format!("{} (trial {})", s.command.to_degrees(), s.trial),
                    "a command within the roll step Δ of phi0 (r ∈ U(φ0))",
                ));
            }
            entries[i * n + j].push(s.resample(dt, steps)?);
        }
        for (i, &phi0) in commands.iter().enumerate() {
            for (j, &r) in commands.iter().enumerate() {
                if (r - phi0).abs() <= delta + 1e-9 && entries[i * n + j].is_empty() {
                    return Err(Error::invalid(
                        "roll responses",
                        format!(
                            "none for phi0 = {:.1} deg, r = {:.1} deg",
                            phi0.to_degrees(),
                            r.to_degrees()
                        ),
                        "at least one trial for every (phi0, r) pair with r in U(phi0)",
                    ));
                }
            }
        }
        Ok(RollLibrary {
            commands: commands.to_vec(),
            dt,
            steps,
            entries,
        })
    }

    /// Loads measured roll responses from the CSV file `path` ([`parse_roll_csv`]) and builds
    /// the library from them ([`RollLibrary::from_series`]); every error names the file. A file
    /// that cannot be read is [`Error::Read`].
    pub fn from_csv(
        path: &std::path::Path,
        commands: &[f64],
        delta: f64,
        period: f64,
        dt: f64,
    ) -> Result<Self> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::Read {
            path: label.clone(),
            message: format!("cannot read roll responses: {e}"),
        })?;
        let series = parse_roll_csv(&text, &label)?;
        RollLibrary::from_series(commands, delta, period, dt, &series).map_err(|e| Error::File {
            path: label,
            message: e.to_string(),
        })
    }

    /// The roll set C (rad).
    pub fn commands(&self) -> &[f64] {
        &self.commands
    }

    /// Sampling step of the trajectories (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps per trajectory (the trajectory has `steps + 1` samples).
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The trajectories of entry Φ(C[roll_index], C[command_index]).
    pub fn entry(&self, roll_index: usize, command_index: usize) -> Result<&[Vec<f64>]> {
        let n = self.commands.len();
        if roll_index >= n || command_index >= n {
            return Err(Error::invalid(
                "roll/command index",
                format!("({roll_index}, {command_index})"),
                &format!("indices below {n}, the size of the roll set"),
            ));
        }
        let e = &self.entries[roll_index * n + command_index];
        if e.is_empty() {
            return Err(Error::invalid(
                "command",
                format!(
                    "{:.1} deg from roll {:.1} deg",
                    self.commands[command_index].to_degrees(),
                    self.commands[roll_index].to_degrees()
                ),
                "a command in U(φ0), within the roll step of the current roll",
            ));
        }
        Ok(e)
    }
}

/// One measured roll response: the current roll and the command (rad), and (t s, φ rad) samples.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasuredSeries {
    /// Trial label (for error messages).
    pub trial: String,
    /// Roll at the start of the hold (rad).
    pub phi0: f64,
    /// Roll command held over the hold (rad).
    pub command: f64,
    /// Sample times (s), strictly increasing, starting at 0.
    pub time: Vec<f64>,
    /// Roll at each sample time (rad).
    pub roll: Vec<f64>,
}

impl MeasuredSeries {
    fn resample(&self, dt: f64, steps: usize) -> Result<Vec<f64>> {
        let t = &self.time;
        let bad = |what: &str| Error::invalid("t", format!("trial {}", self.trial), what);
        if t.len() < 2 || t.len() != self.roll.len() {
            return Err(bad("at least two samples per trial"));
        }
        if t.windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(bad("strictly increasing times within a trial"));
        }
        if t[0].abs() > 1e-9 {
            return Err(bad("a trial starting at t = 0"));
        }
        let period = dt * steps as f64;
        if t[t.len() - 1] < period - 1e-9 {
            return Err(bad("a trial that covers the whole hold period [0, T]"));
        }
        let mut out = Vec::with_capacity(steps + 1);
        let mut k = 0;
        for s in 0..=steps {
            let ts = s as f64 * dt;
            while k + 2 < t.len() && t[k + 1] < ts {
                k += 1;
            }
            let w = ((ts - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
            out.push(self.roll[k] + w * (self.roll[k + 1] - self.roll[k]));
        }
        Ok(out)
    }
}

/// Parses measured roll responses from CSV text with the header
/// `trial,phi0_deg,r_deg,t_s,roll_deg` (any column order; extra columns are refused).
/// `path` only labels error messages.
pub fn parse_roll_csv(text: &str, path: &str) -> Result<Vec<MeasuredSeries>> {
    const COLUMNS: [&str; 5] = ["trial", "phi0_deg", "r_deg", "t_s", "roll_deg"];
    let ferr = |line: usize, message: String| Error::File {
        path: path.to_string(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hline, header) = lines
        .next()
        .ok_or_else(|| ferr(1, "empty file: expected a header row".into()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut col = [usize::MAX; 5];
    for (k, want) in COLUMNS.iter().enumerate() {
        col[k] = names.iter().position(|n| n == want).ok_or_else(|| {
            ferr(
                hline + 1,
                format!(
                    "missing column '{want}'; expected columns {}",
                    COLUMNS.join(",")
                ),
            )
        })?;
    }
    if names.len() != COLUMNS.len() {
        return Err(ferr(
            hline + 1,
            format!("columns {names:?}; expected exactly {}", COLUMNS.join(",")),
        ));
    }
    let mut series: Vec<MeasuredSeries> = Vec::new();
    for (ln, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(ferr(
                ln + 1,
                format!("{} cells; expected {}", cells.len(), names.len()),
            ));
        }
        let num = |k: usize| -> Result<f64> {
            let cell = cells[col[k]];
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(ferr(
                    ln + 1,
                    format!("{} = '{cell}': expected a finite number", COLUMNS[k]),
                )),
            }
        };
        let trial = cells[col[0]].to_string();
        let (phi0, r, t, roll) = (
            num(1)?.to_radians(),
            num(2)?.to_radians(),
            num(3)?,
            num(4)?.to_radians(),
        );
        match series.last_mut() {
            Some(s) if s.trial == trial => {
                if (s.phi0 - phi0).abs() > 1e-12 || (s.command - r).abs() > 1e-12 {
                    return Err(ferr(
                        ln + 1,
                        format!("trial '{trial}' changes phi0_deg or r_deg within the trial"),
                    ));
                }
                s.time.push(t);
                s.roll.push(roll);
            }
            _ => {
                if series.iter().any(|s| s.trial == trial) {
                    return Err(ferr(
                        ln + 1,
                        format!("trial '{trial}' appears in two separate blocks of rows"),
                    ));
                }
                series.push(MeasuredSeries {
                    trial,
                    phi0,
                    command: r,
                    time: vec![t],
                    roll: vec![roll],
                });
            }
        }
    }
    if series.is_empty() {
        return Err(ferr(hline + 1, "no data rows after the header".into()));
    }
    Ok(series)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> RollModel {
        RollModel {
            natural_frequency: (2.5, 4.0),
            damping: (0.55, 1.0),
            dead_time: (0.0, 0.15),
            noise_std: 0.0,
            noise_tau: 0.3,
            library_size: 8,
            dt: 0.01,
        }
    }

    #[test]
    fn generated_responses_settle_towards_the_command() {
        let c: Vec<f64> = [-30.0f64, -15.0, 0.0, 15.0, 30.0]
            .iter()
            .map(|d| d.to_radians())
            .collect();
        let lib = RollLibrary::generate(&model(), &c, 15f64.to_radians(), 2.0, 7).unwrap();
        let e = lib.entry(2, 3).unwrap();
        assert_eq!(e.len(), 8);
        for tr in e {
            assert_eq!(tr.len(), 201);
            assert_eq!(tr[0], 0.0);
            assert!((tr[200] - c[3]).abs() < 0.25 * c[3], "end {}", tr[200]);
        }
        assert!(lib.entry(0, 4).is_err());
    }

    #[test]
    fn csv_round_trip_and_errors() {
        let text = "trial,phi0_deg,r_deg,t_s,roll_deg\na,0,15,0,0\na,0,15,1,10\na,0,15,2,15\n";
        let s = parse_roll_csv(text, "x.csv").unwrap();
        assert_eq!(s.len(), 1);
        let r = s[0].resample(0.5, 4).unwrap();
        assert!((r[1] - 5f64.to_radians()).abs() < 1e-12);
        let bad = "trial,phi0_deg,r_deg,t_s\n";
        assert!(parse_roll_csv(bad, "x.csv")
            .unwrap_err()
            .to_string()
            .contains("roll_deg"));
        let nan = "trial,phi0_deg,r_deg,t_s,roll_deg\na,0,15,0,nan\n";
        assert!(parse_roll_csv(nan, "x.csv")
            .unwrap_err()
            .to_string()
            .contains("line 2"));
    }
}
