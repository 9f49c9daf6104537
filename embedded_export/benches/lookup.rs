//! Lookup timing on a paper-scale policy (harness = false, plain `std::time`).
//!
//! `cargo bench -p uavtrack-policy --bench lookup` synthesizes a stochastic policy μ_0 on the
//! paper's grid (127 × 127 × 24 × 5 × 18 = 34,838,640 states): per (ζ1, ζ2) slice a few smooth
//! command boundaries that drift with ζ2, ragged by ±1 column here and there, with a few
//! isolated states near them, so that about half the rows repeat the previous one and a coded
//! row has about three runs (as in a solved paper-stochastic μ_0). It encodes the table with
//! the crate's encoder (`uavtrack_policy::encode`, feature `alloc`), checks lookups against the
//! table, then prints the file size, the bits per state and the lookup times.
//!
//! It also prints the time of `validate()` on that file (one decode of every row: what flight
//! code pays once at boot), and the **worst-case lookup time the format's limits allow**: a
//! lookup decodes at most R rows of at most n1 runs with R ≤ ⌊65535 / (9·n1 + 2)⌋, so the bench
//! encodes, for several n1 at their largest R, blocks whose every row has n1 runs (and, second
//! pattern, rows alternating between n1 runs and 32), and times the lookup of the last column
//! of the last row of a segment (the most decoding there is), best of 20 so that interrupts
//! do not count. The largest work is R·n1 = 7281 runs (n1 = 2427, R = 3).
//!
//! `-- FILE.bin` benchmarks an existing policy file instead (no correctness check);
//! `UAVTRACK_BENCH_R=32` picks another checkpoint spacing for the synthetic table.

use std::hint::black_box;
use std::time::Instant;

use uavtrack_policy::encode::{encode_with_report, EncodeInput, EncodeOptions, EncodeStage};
use uavtrack_policy::format::{max_checkpoint_rows, MAX_LOOKUP_RUNS};
use uavtrack_policy::{Action, Axis, PolicyFile};

/// SplitMix64.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

const COUNTS: [u32; 5] = [127, 127, 24, 5, 18];

/// One slice: boundaries x = b_j(y) (columns), smooth in y, with commands changing by ±1
/// (occasionally ±2) across each.
fn synth_slice(rng: &mut Mix, out: &mut [u8]) {
    let (n1, n2) = (COUNTS[0] as usize, COUNTS[1] as usize);
    let nb = 1 + rng.below(3) as usize;
    struct B {
        c: f64,
        slope: f64,
        amp: f64,
        freq: f64,
        phase: f64,
    }
    let bounds: Vec<B> = (0..nb)
        .map(|_| B {
            c: rng.unit() * n1 as f64,
            slope: (rng.unit() - 0.5) * 0.7,
            amp: rng.unit() * 12.0,
            freq: 0.01 + rng.unit() * 0.04,
            phase: rng.unit() * 6.3,
        })
        .collect();
    let mut cmds = vec![rng.below(5) as i64];
    for _ in 0..nb {
        let last = *cmds.last().unwrap();
        let step = if rng.unit() < 0.85 { 1 } else { 2 };
        let dir = if (last == 0) || (last < 4 && rng.unit() < 0.5) {
            1
        } else {
            -1
        };
        cmds.push((last + dir * step).clamp(0, 4));
    }
    let mut prev_edges: Vec<i64> = Vec::new();
    for y in 0..n2 {
        let yc = y as f64 - n2 as f64 / 2.0;
        let mut edges: Vec<i64> = bounds
            .iter()
            .map(|b| {
                (b.c + b.slope * yc + b.amp * (b.freq * y as f64 + b.phase).sin()).round() as i64
            })
            .collect();
        // Ragged boundaries: most rows keep the previous row's edge when it moved by one.
        for (j, e) in edges.iter_mut().enumerate() {
            if let Some(&p) = prev_edges.get(j) {
                if (*e - p).abs() == 1 && rng.unit() < 0.3 {
                    *e = p;
                } else if rng.unit() < 0.04 {
                    *e += if rng.unit() < 0.5 { 1 } else { -1 };
                }
            }
        }
        let row = &mut out[y * n1..(y + 1) * n1];
        for (x, a) in row.iter_mut().enumerate() {
            let region = edges.iter().filter(|&&e| (x as i64) >= e).count();
            *a = cmds[region] as u8;
        }
        // An isolated state or two next to a boundary, now and then.
        if rng.unit() < 0.06 {
            if let Some(&e) = edges.get(rng.below(nb as u64) as usize) {
                let x = (e + rng.below(3) as i64 - 1).clamp(0, n1 as i64 - 1) as usize;
                row[x] = (row[x] as i64 + if rng.unit() < 0.5 { 1 } else { -1 }).clamp(0, 4) as u8;
            }
        }
        prev_edges = edges;
    }
}

fn synthesize() -> Vec<u8> {
    let slice = (COUNTS[0] * COUNTS[1]) as usize;
    let n: usize = COUNTS.iter().map(|&c| c as usize).product();
    let mut t = vec![0u8; n];
    let mut rng = Mix(2024);
    for s in t.chunks_exact_mut(slice) {
        synth_slice(&mut rng, s);
    }
    t
}

/// The fastest of `reps` timed lookups of stage 0 at `flat` (ns).
fn best_lookup_ns(f: &PolicyFile<'_>, flat: u32, reps: usize) -> u64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            black_box(f.lookup_flat(0, black_box(flat)).ok());
            t.elapsed().as_nanos() as u64
        })
        .min()
        .unwrap_or(0)
}

fn percentile(sorted: &[u64], p: f64) -> u64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let (bytes, table) = match args.first() {
        Some(path) => (std::fs::read(path).expect("read policy file"), None),
        None => {
            let t0 = Instant::now();
            let table = synthesize();
            let synth = t0.elapsed();
            let r = std::env::var("UAVTRACK_BENCH_R")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(16);
            let starts = [-252.0, -252.0, 0.0, -30f64.to_radians(), 0.0];
            let steps = [4.0, 4.0, 15f64.to_radians(), 15f64.to_radians(), 1.0];
            let periodic = [false, false, true, false, false];
            let commands: Vec<f64> = [-30.0f64, -15.0, 0.0, 15.0, 30.0]
                .iter()
                .map(|d| d.to_radians())
                .collect();
            let stages = [EncodeStage::pure(0, &table)];
            let input = EncodeInput {
                axes: std::array::from_fn(|d| Axis {
                    count: COUNTS[d],
                    start: starts[d],
                    step: steps[d],
                    periodic: periodic[d],
                }),
                commands: &commands,
                stages: &stages,
                options: EncodeOptions {
                    checkpoint_rows: Some(r),
                    ..EncodeOptions::default()
                },
            };
            let t0 = Instant::now();
            let (bytes, enc) = encode_with_report(&input).expect("encode");
            println!(
                "synthetic paper-scale μ_0: {} states (synthesized in {:.2?}, encoded in {:.2?})",
                table.len(),
                synth,
                t0.elapsed()
            );
            let rows = enc.rows;
            let total = (rows.repeat + rows.predicted + rows.literal) as f64;
            println!(
                "  rows: {:.1}% repeat, {:.1}% predicted, {:.1}% literal; R = {}, k = {}",
                100.0 * rows.repeat as f64 / total,
                100.0 * rows.predicted as f64 / total,
                100.0 * rows.literal as f64 / total,
                enc.checkpoint_rows,
                enc.length_k
            );
            let s = enc.sections;
            println!(
                "  bytes: tables {}, block index {}, checkpoints {}, body {}",
                s.tables, s.block_index, s.checkpoints, s.body
            );
            (bytes, Some(table))
        }
    };
    let t0 = Instant::now();
    let f = PolicyFile::open(&bytes).expect("open");
    let open_time = t0.elapsed();
    let n = f.n_states() as u64 * f.n_stages() as u64;
    println!(
        "file: {} bytes ({:.1} KiB), {:.4} bits/state, {:.1}x smaller than one byte per state; \
         open (CRC + validation) {:.2?}",
        bytes.len(),
        bytes.len() as f64 / 1024.0,
        bytes.len() as f64 * 8.0 / n as f64,
        n as f64 / bytes.len() as f64,
        open_time
    );

    let validate_time = (0..3)
        .map(|_| {
            let t = Instant::now();
            f.validate().expect("validate");
            t.elapsed()
        })
        .min()
        .unwrap_or_default();
    println!(
        "validate (every row of every block decoded once, as at boot): {validate_time:.2?} \
         (best of 3)"
    );

    let mut rng = Mix(7);
    let n_states = f.n_states() as u64;
    if let Some(t) = &table {
        for _ in 0..300_000 {
            let s = rng.below(n_states) as u32;
            assert_eq!(
                f.lookup_flat(0, s).unwrap(),
                Action::Command(t[s as usize]),
                "state {s}"
            );
        }
        println!("  300000 random states checked against the table");
    }

    // Per-lookup timing, random flat indices.
    let clock = {
        let mut v: Vec<u64> = (0..100_000)
            .map(|_| {
                let t = Instant::now();
                black_box(());
                t.elapsed().as_nanos() as u64
            })
            .collect();
        v.sort_unstable();
        percentile(&v, 0.5)
    };
    let count = 1_000_000;
    let states: Vec<u32> = (0..count).map(|_| rng.below(n_states) as u32).collect();
    let mut times = Vec::with_capacity(count);
    for &s in &states {
        let t = Instant::now();
        black_box(f.lookup_flat(0, black_box(s)).ok());
        times.push(t.elapsed().as_nanos() as u64);
    }
    times.sort_unstable();
    println!(
        "lookup_flat, {count} random states (ns, clock overhead {clock} ns included): median {}, \
         p90 {}, p99 {}, p99.9 {}, max {}",
        percentile(&times, 0.5),
        percentile(&times, 0.9),
        percentile(&times, 0.99),
        percentile(&times, 0.999),
        times[times.len() - 1]
    );
    let t = Instant::now();
    for &s in &states {
        black_box(f.lookup_flat(0, black_box(s)).ok());
    }
    println!(
        "  back to back: {:.0} ns per lookup",
        t.elapsed().as_nanos() as f64 / count as f64
    );

    // Continuous states (quantization included).
    let axes = f.axes();
    let zetas: Vec<[f32; 5]> = (0..count / 4)
        .map(|_| {
            std::array::from_fn(|d| {
                let a = axes[d];
                let span = a.step * a.count as f64;
                (a.start - 0.1 * span + 1.2 * span * rng.unit()) as f32
            })
        })
        .collect();
    let t = Instant::now();
    for z in &zetas {
        black_box(f.lookup(0, black_box(*z)).ok());
    }
    println!(
        "lookup(ζ) with quantization, back to back: {:.0} ns per lookup",
        t.elapsed().as_nanos() as f64 / zetas.len() as f64
    );

    // Worst case by construction: in every block, the last row and column of every segment
    // (the most rows to decode), each timed 5 times, the fastest kept (filters interrupts).
    let [n1, n2, ..] = f.counts();
    let r = f.checkpoint_rows();
    let blocks = f.n_states() / (n1 * n2);
    let mut worst = (0u64, 0u32);
    let mut ends = Vec::new();
    for b in 0..blocks {
        let mut row = r - 1;
        loop {
            let row_c = row.min(n2 - 1);
            ends.push((b * n2 + row_c) * n1 + n1 - 1);
            if row_c == n2 - 1 {
                break;
            }
            row += r;
        }
    }
    let mut seg_times = Vec::with_capacity(ends.len());
    for &s in &ends {
        let best = best_lookup_ns(&f, s, 5);
        seg_times.push(best);
        if best > worst.0 {
            worst = (best, s);
        }
    }
    seg_times.sort_unstable();
    println!(
        "last state of each of the {} segments (best of 5, ns): median {}, p99 {}, worst {} \
         (state {})",
        ends.len(),
        percentile(&seg_times, 0.5),
        percentile(&seg_times, 0.99),
        worst.0,
        worst.1
    );
    worst_case_allowed();
}

/// A file whose lookups do the most work the limits allow for rows of `n1`: R at its bound,
/// one block of R rows (+1) per ζ3 index, every row of `pattern` (0: n1 runs in every row;
/// 1: rows alternating between n1 runs and 32). Returns the file and R.
fn worst_file(n1: u32, pattern: u32) -> (Vec<u8>, u32) {
    let r = max_checkpoint_rows(n1);
    let n2 = r + 1;
    let n3 = 4u32;
    let nc = 15usize;
    let mut rng = Mix(99 + n1 as u64);
    let mut table = Vec::with_capacity((n1 * n2 * n3) as usize);
    for _ in 0..n3 {
        for row in 0..n2 {
            let runs = if pattern == 1 && row % 2 == 1 {
                32.min(n1)
            } else {
                n1
            };
            let mut s = rng.below(nc as u64) as u8;
            for col in 0..n1 {
                if col % n1.div_ceil(runs) == 0 && col > 0 {
                    // A different symbol, far from the last (longer delta codes).
                    s = ((s as u64 + 1 + rng.below(nc as u64 - 1)) % nc as u64) as u8;
                }
                table.push(s);
            }
        }
    }
    let stages = [EncodeStage::pure(0, &table)];
    let commands: Vec<f64> = (0..nc).map(|c| c as f64 * 0.05 - 0.35).collect();
    let counts = [n1, n2, n3, 1, 1];
    let input = EncodeInput {
        axes: std::array::from_fn(|d| Axis {
            count: counts[d],
            start: 0.0,
            step: 1.0,
            periodic: d == 2,
        }),
        commands: &commands,
        stages: &stages,
        options: EncodeOptions {
            checkpoint_rows: Some(r),
            ..EncodeOptions::default()
        },
    };
    let (bytes, _) = encode_with_report(&input).expect("encode worst case");
    (bytes, r)
}

/// Prints the slowest lookup of the files of [`worst_file`] (FORMAT.md, "Limits").
fn worst_case_allowed() {
    let mut overall = (0u64, 0u32, 0u32, 0u32, 0usize);
    println!(
        "worst case the limits allow (R = max for n1, rows of n1 runs; last column of a \
         segment's last row; best of 20, ns):"
    );
    for n1 in [1u32, 16, 127, 809, 2427, 4096] {
        for pattern in [0u32, 1] {
            let (bytes, r) = worst_file(n1, pattern);
            let f = PolicyFile::open(&bytes).expect("open worst case");
            f.validate().expect("validate worst case");
            let n2 = f.counts()[1];
            let mut slowest = 0u64;
            for b in 0..f.counts()[2] {
                let flat = (b * n2 + (r - 1)) * n1 + (n1 - 1);
                let best = best_lookup_ns(&f, flat, 20);
                slowest = slowest.max(best);
            }
            println!(
                "  n1 = {n1:4}, R = {r:3}, R·n1 = {:4} runs, pattern {pattern}: {slowest} ns \
                 ({} bytes)",
                r * n1,
                bytes.len()
            );
            if slowest > overall.0 {
                overall = (slowest, n1, r, pattern, bytes.len());
            }
        }
    }
    println!(
        "worst-case lookup the limits allow: {:.1} µs (n1 = {}, R = {}, pattern {}; the bound \
         R·n1 ≤ {MAX_LOOKUP_RUNS} runs)",
        overall.0 as f64 / 1e3,
        overall.1,
        overall.2,
        overall.3
    );
}
