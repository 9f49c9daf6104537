//! Answers policy queries from the command line or stdin.
//!
//! ```text
//! cargo run -p uavtrack-policy --example query -- FILE.bin [--stage K] [--deg] [Z1 Z2 Z3 Z4 Z5]
//! ```
//!
//! ζ = (ζ1, ζ2 m, ζ3 relative heading, ζ4 roll, ζ5 target speed m/s); the angles are in rad, or
//! in degrees with `--deg`. Without coordinates on the command line, every line of stdin with
//! five numbers is one query. Prints the grid index, the roll command in degrees (or the mixed
//! distribution over C) and the stored value if any.

use std::io::BufRead;
use std::process::ExitCode;

use uavtrack_policy::{Action, PolicyFile};

fn answer(
    f: &PolicyFile<'_>,
    slot: usize,
    zeta: [f32; 5],
) -> Result<String, uavtrack_policy::Error> {
    let idx = f.quantize(zeta)?;
    let flat = f.flat_index(idx)?;
    let deg = |i: usize| f.command_rad(i).map_or(f32::NAN, |r| r.to_degrees());
    let mut out = format!("index {idx:?} (flat {flat}): ");
    match f.lookup_flat(slot, flat)? {
        Action::Command(i) => out += &format!("roll command {:+.1} deg", deg(i as usize)),
        Action::Mixed(d) => {
            out += "mixed:";
            for (i, p) in d.units().iter().enumerate() {
                if *p > 0 {
                    out += &format!(" {:+.1} deg: {:.4}", deg(i), *p as f64 / 32768.0);
                }
            }
        }
    }
    if let Some(v) = f.value(slot, flat)? {
        out += &format!("; value {v:.4}");
    }
    Ok(out)
}

fn parse(words: &[&str], deg: bool) -> Option<[f32; 5]> {
    if words.len() != 5 {
        return None;
    }
    let mut z = [0f32; 5];
    for (d, w) in words.iter().enumerate() {
        z[d] = w.parse().ok()?;
        if deg && (d == 2 || d == 3) {
            z[d] = z[d].to_radians();
        }
    }
    Some(z)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut path = None;
    let mut stage = 0u32;
    let mut deg = false;
    let mut coords = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--deg" => deg = true,
            "--stage" => match it.next().and_then(|s| s.parse().ok()) {
                Some(k) => stage = k,
                None => {
                    eprintln!("query: --stage needs a stage number");
                    return ExitCode::from(2);
                }
            },
            _ if path.is_none() => path = Some(a.clone()),
            _ => coords.push(a.as_str()),
        }
    }
    let Some(path) = path else {
        eprintln!("usage: query FILE.bin [--stage K] [--deg] [Z1 Z2 Z3 Z4 Z5]");
        return ExitCode::from(2);
    };
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("query: {path}: {e}");
            return ExitCode::from(2);
        }
    };
    let f = match PolicyFile::open(&bytes) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("query: {path}: {e}");
            return ExitCode::from(2);
        }
    };
    let Some(slot) = f.find_stage(stage) else {
        eprintln!("query: {path}: stage {stage} is not stored");
        return ExitCode::from(2);
    };
    eprintln!(
        "{path}: {} states per stage, {} stage(s), {} commands{}",
        f.n_states(),
        f.n_stages(),
        f.n_commands(),
        if f.has_mixed() {
            ", mixed strategies"
        } else {
            ""
        }
    );
    let mut status = ExitCode::SUCCESS;
    let mut run = |words: &[&str]| match parse(words, deg) {
        None => {
            eprintln!("query: expected five numbers, got {words:?}");
            status = ExitCode::from(1);
        }
        Some(z) => match answer(&f, slot, z) {
            Ok(s) => println!("{s}"),
            Err(e) => {
                eprintln!("query: {z:?}: {e}");
                status = ExitCode::from(1);
            }
        },
    };
    if coords.is_empty() {
        for line in std::io::stdin().lock().lines() {
            let Ok(line) = line else { break };
            let words: Vec<&str> = line.split_whitespace().collect();
            if !words.is_empty() {
                run(&words);
            }
        }
    } else {
        run(&coords);
    }
    status
}
