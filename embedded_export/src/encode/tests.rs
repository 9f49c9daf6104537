//! Round trips through the reader, validation errors, and the committed fixtures of
//! `tests/fixtures/` (regenerated here and compared byte for byte).

use super::*;
use crate::{Action, PolicyFile, PROB_ONE};

const MIXED: u8 = MIXED_ACTION;

/// SplitMix64: a tiny, stable generator, so that the fixtures never depend on a crate version.
pub(crate) struct Mix(u64);

impl Mix {
    pub(crate) fn new(seed: u64) -> Self {
        Mix(seed)
    }

    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(crate) fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn axis(_name: &str, start: f64, step: f64, count: usize, periodic: bool) -> Axis {
    Axis {
        count: count as u32,
        start,
        step,
        periodic,
    }
}

/// A paper-like grid scaled down: positions, periodic heading, roll = C, speed.
fn grid(n1: usize, n2: usize, n3: usize, nc: usize, n5: usize) -> [Axis; 5] {
    let roll_step = 15f64.to_radians();
    [
        axis("x", -4.0 * (n1 as f64 - 1.0) / 2.0, 4.0, n1, false),
        axis("y", -4.0 * (n2 as f64 - 1.0) / 2.0, 4.0, n2, false),
        axis("psi", 0.0, std::f64::consts::TAU / n3 as f64, n3, true),
        axis(
            "phi",
            -roll_step * (nc as f64 - 1.0) / 2.0,
            roll_step,
            nc,
            false,
        ),
        axis("v", 0.0, 1.0, n5, false),
    ]
}

fn commands(nc: usize) -> Vec<f64> {
    let step = 15f64.to_radians();
    (0..nc)
        .map(|i| (i as f64 - (nc as f64 - 1.0) / 2.0) * step)
        .collect()
}

/// Per slice: a few random regions (nearest of some random centers, so boundaries are straight
/// segments), flipped states with probability `noise`, and for a game table states near a
/// region boundary marked mixed with probability `mixed`.
pub(crate) fn region_table(
    counts: [usize; 5],
    nc: usize,
    noise: f64,
    mixed: f64,
    rng: &mut Mix,
) -> (Vec<u8>, Vec<u32>, Vec<f32>) {
    let (n1, n2) = (counts[0], counts[1]);
    let n: usize = counts.iter().product();
    let mut actions = vec![0u8; n];
    let mut mixed_states = Vec::new();
    let mut probs = Vec::new();
    for (b, slice) in actions.chunks_exact_mut(n1 * n2).enumerate() {
        let k = 2 + rng.below(4) as usize;
        let centers: Vec<(f64, f64, u8)> = (0..k)
            .map(|_| (rng.unit(), rng.unit(), rng.below(nc as u64) as u8))
            .collect();
        for i2 in 0..n2 {
            for i1 in 0..n1 {
                let (x, y) = ((i1 as f64 + 0.5) / n1 as f64, (i2 as f64 + 0.5) / n2 as f64);
                let mut d: Vec<(f64, u8)> = centers
                    .iter()
                    .map(|&(cx, cy, c)| ((x - cx).powi(2) + (y - cy).powi(2), c))
                    .collect();
                d.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut a = d[0].1;
                let near_boundary = d.len() > 1 && d[1].0 - d[0].0 < 0.02 && d[1].1 != a;
                if rng.unit() < noise {
                    a = rng.below(nc as u64) as u8;
                }
                if near_boundary && rng.unit() < mixed {
                    a = MIXED;
                    let flat = (b * n2 + i2) * n1 + i1;
                    mixed_states.push(flat as u32);
                    let mut p: Vec<f64> = (0..nc).map(|_| rng.unit().powi(3)).collect();
                    p[rng.below(nc as u64) as usize] += 0.5;
                    let s: f64 = p.iter().sum();
                    probs.extend(p.iter().map(|&x| (x / s) as f32));
                }
                slice[i2 * n1 + i1] = a;
            }
        }
    }
    (actions, mixed_states, probs)
}

fn values_for(n: usize, rng: &mut Mix) -> Vec<f32> {
    let base = rng.unit() * 100.0;
    (0..n)
        .map(|i| (base + 40.0 * ((i as f64) * 0.001).sin() + 3.0 * rng.unit()) as f32)
        .collect()
}

struct OwnedStage {
    number: u32,
    actions: Vec<u8>,
    mixed: Vec<u32>,
    probs: Vec<f32>,
    values: Option<Vec<f32>>,
}

struct Owned {
    axes: [Axis; 5],
    commands: Vec<f64>,
    stages: Vec<OwnedStage>,
}

impl Owned {
    fn random(
        counts: [usize; 5],
        nc: usize,
        stage_numbers: &[u32],
        noise: f64,
        mixed: f64,
        values: bool,
        seed: u64,
    ) -> Self {
        let mut rng = Mix::new(seed);
        let axes = grid(counts[0], counts[1], counts[2], counts[3], counts[4]);
        let n: usize = counts.iter().product();
        let stages = stage_numbers
            .iter()
            .map(|&k| {
                let (actions, mixed, probs) = region_table(counts, nc, noise, mixed, &mut rng);
                let values = values.then(|| values_for(n, &mut rng));
                OwnedStage {
                    number: k,
                    actions,
                    mixed,
                    probs,
                    values,
                }
            })
            .collect();
        Owned {
            axes,
            commands: commands(nc),
            stages,
        }
    }

    fn stages(&self) -> Vec<EncodeStage<'_>> {
        self.stages
            .iter()
            .map(|s| EncodeStage {
                stage: s.number,
                actions: &s.actions,
                mixed_states: &s.mixed,
                mixed_probs: &s.probs,
                values: s.values.as_deref(),
            })
            .collect()
    }

    fn encode(&self, options: EncodeOptions) -> Result<(Vec<u8>, SizeReport), EncodeError> {
        let stages = self.stages();
        encode_with_report(&EncodeInput {
            axes: self.axes,
            commands: &self.commands,
            stages: &stages,
            options,
        })
    }
}

/// Every state of every stage decodes to its action; mixed rows within 2^-15 and summing to
/// 2^15; values within scale/2 (plus f32 rounding).
fn check_round_trip(p: &Owned, bytes: &[u8]) {
    let f = PolicyFile::open(bytes).unwrap();
    assert_eq!(f.n_stages(), p.stages.len());
    let nc = p.commands.len();
    for (slot, st) in p.stages.iter().enumerate() {
        let (k, actions, mixed, probs, values) =
            (&st.number, &st.actions, &st.mixed, &st.probs, &st.values);
        let info = f.stage(slot).unwrap();
        assert_eq!(info.number, *k);
        assert_eq!(info.n_mixed as usize, mixed.len());
        assert_eq!(f.find_stage(*k), Some(slot));
        let mut m = 0;
        for (s, &a) in actions.iter().enumerate() {
            let got = f.lookup_flat(slot, s as u32).unwrap();
            if a == MIXED {
                let Action::Mixed(d) = got else {
                    panic!("state {s}: {got:?}, expected mixed")
                };
                assert_eq!(mixed[m], s as u32);
                let units = d.units();
                assert_eq!(units.iter().map(|&u| u as u32).sum::<u32>(), PROB_ONE);
                let row = &probs[m * nc..(m + 1) * nc];
                let sum: f64 = row.iter().map(|&x| x as f64).sum();
                for (c, &u) in units.iter().enumerate() {
                    let exact = row[c] as f64 / sum;
                    let err = (u as f64 / PROB_ONE as f64 - exact).abs();
                    assert!(err < 1.0 / PROB_ONE as f64, "state {s} command {c}: {err}");
                }
                m += 1;
            } else {
                assert_eq!(got, Action::Command(a), "stage slot {slot}, state {s}");
            }
            let idx = f.multi_index(s as u32).unwrap();
            assert_eq!(f.flat_index(idx).unwrap(), s as u32);
        }
        match values {
            None => assert_eq!(f.value(slot, 0).unwrap(), None),
            Some(v) => {
                let scale = info.value_scale as f64;
                let max = v.iter().fold(0f64, |m, &x| m.max((x as f64).abs()));
                let tol = scale / 2.0 + 4.0 * max * f32::EPSILON as f64;
                for (s, &x) in v.iter().enumerate() {
                    let got = f.value(slot, s as u32).unwrap().unwrap() as f64;
                    assert!((got - x as f64).abs() <= tol, "state {s}: {got} vs {x}");
                }
            }
        }
    }
    for (i, &c) in p.commands.iter().enumerate() {
        assert_eq!(f.command_rad(i), Some(c as f32));
    }
    assert_eq!(f.command_rad(nc), None);
}

#[test]
fn round_trip_stochastic_tables() {
    for (seed, noise) in [(1u64, 0.0), (2, 0.01), (3, 0.2)] {
        let p = Owned::random([23, 19, 6, 5, 3], 5, &[0], noise, 0.0, seed == 2, seed);
        let (bytes, report) = p.encode(EncodeOptions::default()).unwrap();
        check_round_trip(&p, &bytes);
        assert_eq!(report.bytes, bytes.len());
        assert!(report.rows.literal > 0);
        if noise == 0.0 {
            assert!(
                report.rows.repeat > 0 && report.rows.predicted > 0,
                "{report}"
            );
        }
    }
}

#[test]
fn round_trip_game_tables_with_every_stage() {
    let p = Owned::random([17, 15, 4, 5, 2], 5, &[0, 1, 2, 7], 0.02, 0.3, true, 11);
    assert!(p.stages.iter().all(|s| !s.mixed.is_empty()));
    let (bytes, _) = p.encode(EncodeOptions::default()).unwrap();
    check_round_trip(&p, &bytes);
    let f = PolicyFile::open(&bytes).unwrap();
    assert!(f.has_mixed());
    assert_eq!(f.find_stage(3), None);
}

#[test]
fn round_trip_every_option_and_edge_shape() {
    // Rows of one state, single-point axes, one command, R = 1 and R > n2, every k, noisy rows
    // with more runs than a reference row may have (and repeats of them).
    let shapes: [([usize; 5], usize); 6] = [
        ([1, 7, 3, 2, 2], 2),
        ([9, 1, 1, 1, 1], 1),
        ([5, 4, 1, 1, 1], 1),
        ([80, 12, 2, 3, 1], 3),
        ([127, 20, 1, 5, 1], 5),
        ([64, 17, 1, 15, 1], 15),
    ];
    let options = [
        (None, None),
        (Some(1), Some(0)),
        (Some(5), Some(4)),
        (Some(50), Some(2)),
    ];
    for (i, (counts, nc)) in shapes.into_iter().enumerate() {
        for noise in [0.0, 0.5] {
            let p = Owned::random(counts, nc, &[0, 3], noise, 0.5, true, 100 + i as u64);
            // Noisy rows are slow to look up one by one in a debug build: short segments only.
            let chosen = if noise > 0.0 && counts[0] > 16 {
                &options[1..3]
            } else {
                &options[..]
            };
            for &(r, k) in chosen {
                let r_max = crate::format::max_checkpoint_rows(counts[0] as u32);
                let opts = EncodeOptions {
                    checkpoint_rows: r.map(|r: u32| r.min(r_max)),
                    length_k: k,
                    ..EncodeOptions::default()
                };
                let (bytes, rep) = p.encode(opts).unwrap();
                if let Some(k) = k {
                    assert_eq!(rep.length_k, k);
                }
                check_round_trip(&p, &bytes);
            }
        }
    }
}

#[test]
fn repeats_of_rows_with_too_many_runs() {
    // Alternating rows of 40 runs (more than MAX_REF_RUNS), each repeated: the reader must
    // decode the repeated row again instead of using its run buffer.
    let counts = [80usize, 16, 1, 3, 1];
    let n: usize = counts.iter().product();
    let mut actions = vec![0u8; n];
    for (i, a) in actions.iter_mut().enumerate() {
        let (col, row) = (i % 80, (i / 80) % 16);
        *a = (((col / 2) + row / 2) % 3) as u8;
    }
    let axes = grid(80, 16, 1, 3, 1);
    let cmds = commands(3);
    let stages = [EncodeStage::pure(0, &actions)];
    let input = EncodeInput {
        axes,
        commands: &cmds,
        stages: &stages,
        options: EncodeOptions::default(),
    };
    let (bytes, rep) = encode_with_report(&input).unwrap();
    assert!(rep.rows.repeat > 0);
    let f = PolicyFile::open(&bytes).unwrap();
    for (s, &a) in actions.iter().enumerate() {
        assert_eq!(f.lookup_flat(0, s as u32).unwrap(), Action::Command(a));
    }
}

#[test]
fn deterministic_output() {
    let p = Owned::random([31, 27, 4, 5, 2], 5, &[0], 0.05, 0.2, true, 5);
    let a = p.encode(EncodeOptions::default()).unwrap().0;
    let b = p.encode(EncodeOptions::default()).unwrap().0;
    assert_eq!(a, b);
}

#[test]
fn validation_errors_name_the_argument() {
    let p = Owned::random([9, 8, 2, 3, 1], 3, &[0], 0.0, 0.5, true, 3);
    let good = p.stages();
    let run = |axes: [Axis; 5], cmds: &[f64], stages: &[EncodeStage<'_>], options| {
        encode(&EncodeInput {
            axes,
            commands: cmds,
            stages,
            options,
        })
    };
    let msg = |r: Result<Vec<u8>, EncodeError>| r.unwrap_err().to_string();
    let cmds = p.commands.clone();
    let o = EncodeOptions::default();
    assert!(run(p.axes, &cmds, &good, o).is_ok());

    let mut big = p.axes;
    big[0].count = 5000;
    assert_eq!(
        run(big, &cmds, &good, o),
        Err(EncodeError::AxisCount {
            axis: 0,
            count: 5000
        })
    );
    assert!(msg(run(big, &cmds, &good, o)).contains("zeta1"));
    assert!(msg(run(p.axes, &[], &good, o)).starts_with("commands"));
    assert!(msg(run(p.axes, &[0.0; 16], &good, o)).starts_with("commands"));
    assert!(msg(run(p.axes, &[0.0, f64::NAN, 1.0], &good, o)).starts_with("commands[1]"));
    assert!(msg(run(p.axes, &cmds, &[], o)).starts_with("stages"));

    let mut s = good.clone();
    s[0].actions = &good[0].actions[1..];
    assert!(msg(run(p.axes, &cmds, &s, o)).starts_with("stages[0].actions"));
    let mut bad_actions = good[0].actions.to_vec();
    let first_pure = bad_actions.iter().position(|&a| a != MIXED).unwrap();
    bad_actions[first_pure] = 3;
    let mut s = good.clone();
    s[0].actions = &bad_actions;
    assert!(msg(run(p.axes, &cmds, &s, o)).contains(&format!("actions[{first_pure}]")));

    let mut s = good.clone();
    s[0].mixed_states = &good[0].mixed_states[1..];
    s[0].mixed_probs = &good[0].mixed_probs[3..];
    assert!(msg(run(p.axes, &cmds, &s, o)).starts_with("stages[0].mixed_states"));
    let mut s = good.clone();
    s[0].mixed_probs = &good[0].mixed_probs[1..];
    assert!(msg(run(p.axes, &cmds, &s, o)).starts_with("stages[0].mixed_probs"));
    let mut probs = good[0].mixed_probs.to_vec();
    probs[0] += 0.5;
    let mut s = good.clone();
    s[0].mixed_probs = &probs;
    assert!(msg(run(p.axes, &cmds, &s, o)).starts_with("stages[0].mixed_probs[0]"));

    let mut vals = good[0].values.unwrap().to_vec();
    vals[5] = f32::INFINITY;
    let mut s = good.clone();
    s[0].values = Some(&vals);
    assert!(msg(run(p.axes, &cmds, &s, o)).starts_with("stages[0].values[5]"));

    let two = [good[0], good[0]];
    assert!(msg(run(p.axes, &cmds, &two, o)).starts_with("stages[1].stage"));

    let r = EncodeOptions {
        checkpoint_rows: Some(0),
        ..EncodeOptions::default()
    };
    assert!(msg(run(p.axes, &cmds, &good, r)).starts_with("options.checkpoint_rows"));
    let k = EncodeOptions {
        length_k: Some(5),
        ..EncodeOptions::default()
    };
    assert!(msg(run(p.axes, &cmds, &good, k)).starts_with("options.length_k"));
}

/// The messages reach users verbatim: each variant's text, pinned.
#[test]
fn error_messages_are_stable() {
    use EncodeError as E;
    let cases: [(E, &str); 22] = [
        (
            E::AxisCount {
                axis: 0,
                count: 5000,
            },
            "axes[0] (zeta1).count = 5000: 1..=4096",
        ),
        (
            E::AxisCount { axis: 2, count: 0 },
            "axes[2] (zeta3).count = 0: 1..=4294967295",
        ),
        (
            E::AxisNotFinite {
                axis: 1,
                start: f64::INFINITY,
                step: 1.0,
            },
            "axes[1] (zeta2) = start inf, step 1: finite values within the f32 range",
        ),
        (
            E::AxisStep { axis: 2, step: 0.0 },
            "axes[2] (zeta3).step = 0: > 0 (and not below the f32 range) when count > 1 or the \
             axis is periodic",
        ),
        (
            E::TooManyStates { at_least: 1 << 32 },
            "axes = at least 4294967296 states: at most 2^32 - 1 states (flat indices are u32)",
        ),
        (
            E::CommandCount { count: 16 },
            "commands = 16 commands: 1..=15 roll commands",
        ),
        (
            E::CommandNotFinite {
                index: 1,
                value: f64::NAN,
            },
            "commands[1] = NaN: a finite angle in rad",
        ),
        (
            E::StageCount { count: 0 },
            "stages = 0 stages: 1..=65535 stages",
        ),
        (
            E::StageOrder {
                stage: 1,
                number: 0,
                previous: 0,
            },
            "stages[1].stage = 0: stage numbers strictly increasing (after 0)",
        ),
        (
            E::ActionsLength {
                stage: 0,
                len: 143,
                n_states: 144,
            },
            "stages[0].actions = 143 entries: one per state (144)",
        ),
        (
            E::BadAction {
                stage: 0,
                state: 7,
                action: 3,
                n_commands: 3,
            },
            "stages[0].actions[7] = 3: a command index 0..3 or 255 (mixed)",
        ),
        (
            E::MixedOrder {
                stage: 0,
                index: 2,
                state: 5,
            },
            "stages[0].mixed_states[2] = 5: strictly increasing flat indices",
        ),
        (
            E::MixedNotMixed {
                stage: 0,
                index: 1,
                state: 9,
            },
            "stages[0].mixed_states[1] = 9: exactly the states whose action is 255 (mixed), in \
             increasing order",
        ),
        (
            E::MixedMissing {
                stage: 0,
                n_mixed: 4,
                state: 12,
            },
            "stages[0].mixed_states = 4 states, without state 12: every state whose action is \
             255 (mixed)",
        ),
        (
            E::MixedProbsLength {
                stage: 0,
                len: 11,
                n_mixed: 4,
                n_commands: 3,
            },
            "stages[0].mixed_probs = 11 entries: (M, |C|) = (4, 3) probabilities",
        ),
        (
            E::BadDistribution {
                stage: 0,
                index: 0,
                row: vec![0.5, 0.25, 0.75],
            },
            "stages[0].mixed_probs[0] = [0.5, 0.25, 0.75]: a distribution over C: entries >= 0 \
             summing to 1 (within 1e-3)",
        ),
        (
            E::ValuesLength {
                stage: 0,
                len: 10,
                n_states: 144,
            },
            "stages[0].values = 10 entries: one per state (144)",
        ),
        (
            E::ValueNotFinite {
                stage: 0,
                state: 5,
                value: f32::INFINITY,
            },
            "stages[0].values[5] = inf: finite values",
        ),
        (
            E::CheckpointRows {
                value: 0,
                max: 255,
                row_len: 9,
            },
            "options.checkpoint_rows = 0: 1..=255 for rows of 9 states (a segment of R rows must \
             fit in 65535 bits)",
        ),
        (E::LengthK { value: 5 }, "options.length_k = 5: 0..=4"),
        (
            E::FileTooLarge { bytes: 4294967300 },
            "policy = 4294967300 bytes: the format's offsets are u32, so a file is at most 4 GiB: \
             < 4 GiB",
        ),
        (
            E::AxisCount {
                axis: 4,
                count: 1 << 33,
            },
            "axes[4] (zeta5).count = 8589934592: 1..=4294967295",
        ),
    ];
    for (e, text) in cases {
        assert_eq!(e.to_string(), text);
    }
}

#[test]
fn quantized_distributions_sum_to_one_unit_exactly() {
    let mut rng = Mix::new(4);
    for _ in 0..2000 {
        let n = 1 + rng.below(15) as usize;
        let p: Vec<f32> = (0..n).map(|_| rng.unit().powi(4) as f32).collect();
        let sum: f64 = p.iter().map(|&x| x as f64).sum();
        if sum == 0.0 {
            continue;
        }
        let q = quantize_distribution(&p);
        assert_eq!(q.iter().map(|&u| u as u32).sum::<u32>(), PROB_ONE);
        for (u, x) in q.iter().zip(&p) {
            let err = (*u as f64 - *x as f64 / sum * PROB_ONE as f64).abs();
            assert!(err < 1.0);
        }
    }
    assert_eq!(
        quantize_distribution(&[0.1, 0.2, 0.7]),
        vec![3277, 6554, 22937]
    );
}

// -- fixtures ------------------------------------------------------------------------------

/// The worked example of FORMAT.md: 6 × 3 × 2 × 1 × 1 states, C = {−15°, 0°, 15°}, one stage
/// with two mixed states and values, R = 2.
pub(crate) fn tiny_fixture() -> Vec<u8> {
    let axes = [
        axis("x", -10.0, 4.0, 6, false),
        axis("y", -4.0, 4.0, 3, false),
        axis("psi", 0.0, std::f64::consts::PI, 2, true),
        axis("phi", 0.0, 15f64.to_radians(), 1, false),
        axis("v", 0.0, 1.0, 1, false),
    ];
    const M: u8 = MIXED;
    #[rustfmt::skip]
    let actions: [u8; 36] = [
        0, 0, 0, 1, 1, 2, //  block 0, row 0
        0, 0, 0, 1, 1, 2, //  row 1: repeat
        2, 2, 2, 2, 2, 2, //  row 2: checkpoint
        1, 1, 1, M, 2, 2, //  block 1, row 0
        1, 1, M, 2, 2, 2, //  row 1: predicted
        0, 0, 0, 0, 0, 0, //  row 2: checkpoint
    ];
    let values: Vec<f32> = (0..36).map(|i| 2.5 * i as f32).collect();
    let stages = [EncodeStage {
        stage: 0,
        actions: &actions,
        mixed_states: &[21, 26],
        mixed_probs: &[0.5, 0.25, 0.25, 0.1, 0.2, 0.7],
        values: Some(&values),
    }];
    let cmds = [-15f64.to_radians(), 0.0, 15f64.to_radians()];
    encode(&EncodeInput {
        axes,
        commands: &cmds,
        stages: &stages,
        options: EncodeOptions {
            checkpoint_rows: Some(2),
            length_k: Some(0),
            config_digest: TINY_DIGEST,
        },
    })
    .unwrap()
}

/// The config digest of tiny.bin: the bytes 0, 1, …, 31 (FORMAT.md's dump shows them).
pub(crate) const TINY_DIGEST: [u8; 32] = {
    let mut d = [0u8; 32];
    let mut i = 0;
    while i < 32 {
        d[i] = i as u8;
        i += 1;
    }
    d
};

/// The config digest of stochastic.bin (game.bin records none: all zeros).
pub(crate) const STOCHASTIC_DIGEST: [u8; 32] = [0xa5; 32];

/// A stochastic-policy fixture: 40 × 37 × 6 × 5 × 3 states, stage 0, no values.
pub(crate) fn stochastic_fixture() -> Vec<u8> {
    let p = Owned::random([40, 37, 6, 5, 3], 5, &[0], 0.003, 0.0, false, 2024);
    let options = EncodeOptions {
        config_digest: STOCHASTIC_DIGEST,
        ..EncodeOptions::default()
    };
    p.encode(options).unwrap().0
}

/// The policy of [`game_fixture`].
fn game_policy() -> Owned {
    let mut p = Owned::random([13, 11, 4, 5, 2], 5, &[0, 1], 0.01, 0.4, true, 2025);
    p.stages[1].values = None;
    p
}

/// A game-policy fixture: 13 × 11 × 4 × 5 × 2 states, stages 0 (with values) and 1 (without),
/// both with mixed states; R = 4.
pub(crate) fn game_fixture() -> Vec<u8> {
    let options = EncodeOptions {
        checkpoint_rows: Some(4),
        ..EncodeOptions::default()
    };
    game_policy().encode(options).unwrap().0
}

#[test]
fn fixtures_round_trip() {
    let p = Owned::random([40, 37, 6, 5, 3], 5, &[0], 0.003, 0.0, false, 2024);
    check_round_trip(&p, &stochastic_fixture());
    check_round_trip(&game_policy(), &game_fixture());
    let digest = |b: &[u8]| PolicyFile::open(b).unwrap().config_digest();
    assert_eq!(digest(&tiny_fixture()), TINY_DIGEST);
    assert_eq!(digest(&stochastic_fixture()), STOCHASTIC_DIGEST);
    assert_eq!(digest(&game_fixture()), [0; 32]);
    assert!(!PolicyFile::open(&game_fixture())
        .unwrap()
        .has_config_digest());
}

/// The committed fixtures are exactly what the encoder writes today (set
/// `UAVTRACK_REGEN_FIXTURES=1` to rewrite them after a deliberate format or fixture change).
#[test]
fn committed_fixtures_are_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let regen = std::env::var_os("UAVTRACK_REGEN_FIXTURES").is_some();
    for (name, bytes) in [
        ("tiny.bin", tiny_fixture()),
        ("stochastic.bin", stochastic_fixture()),
        ("game.bin", game_fixture()),
    ] {
        let path = dir.join(name);
        if regen {
            std::fs::write(&path, &bytes).unwrap();
        }
        let committed = std::fs::read(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e} (UAVTRACK_REGEN_FIXTURES=1 writes it)",
                path.display()
            )
        });
        assert!(
            committed == bytes,
            "{} is stale: the encoder now writes {} bytes (it has {}); rerun with \
             UAVTRACK_REGEN_FIXTURES=1 if the change is deliberate",
            path.display(),
            bytes.len(),
            committed.len()
        );
    }
}
