//! The compact embedded policy binary, seen from the core: solved tables go through the encoder
//! of the `uavtrack-policy` crate (`embedded_export/`, feature `alloc`; the format is specified
//! in `embedded_export/FORMAT.md`), and batches of lookups through its no_std reader. Both
//! live in that crate; this module only adapts the core's types (the grid, f64 states) and
//! collects batch results.

use uavtrack_policy::encode::{self, EncodeError, EncodeInput, EncodeOptions, SizeReport};
use uavtrack_policy::{PolicyFile, PolicyLibrary, MAX_COMMANDS};

use crate::grid::Grid;
use crate::Result;

pub use uavtrack_policy::encode::EncodeStage;

/// The grid's axes as the format stores them (counts as u32: a count the format cannot hold
/// is the encoder's [`EncodeError::AxisCount`]).
pub fn policy_axes(grid: &Grid) -> std::result::Result<[uavtrack_policy::Axis; 5], EncodeError> {
    let mut out = [uavtrack_policy::Axis {
        count: 1,
        start: 0.0,
        step: 1.0,
        periodic: false,
    }; 5];
    for (d, (a, o)) in grid.axes.iter().zip(out.iter_mut()).enumerate() {
        *o = uavtrack_policy::Axis {
            count: u32::try_from(a.count).map_err(|_| EncodeError::AxisCount {
                axis: d,
                count: a.count as u64,
            })?,
            start: a.start,
            step: a.step,
            periodic: a.periodic,
        };
    }
    Ok(out)
}

/// Encodes the stages `stages` of a policy on `grid` with the roll set `commands` (rad) into
/// the embedded format, and reports the sizes. Deterministic.
pub fn encode(
    grid: &Grid,
    commands: &[f64],
    stages: &[EncodeStage<'_>],
    options: EncodeOptions,
) -> Result<(Vec<u8>, SizeReport)> {
    let input = EncodeInput {
        axes: policy_axes(grid)?,
        commands,
        stages,
        options,
    };
    Ok(encode::encode_with_report(&input)?)
}

/// Decoded actions of a batch of states.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// Per state: the command index, or [`crate::solve::game::MIXED`] where the action is
    /// mixed.
    pub actions: Vec<u8>,
    /// (N, |C|) row-major: per state the distribution over C (one-hot where pure).
    pub probabilities: Vec<f32>,
    /// |C|.
    pub n_commands: usize,
}

self_cell::self_cell!(
    /// The file's bytes and the reader parsed over them, kept together.
    struct Opened {
        owner: Vec<u8>,
        #[covariant]
        dependent: PolicyFile,
    }
    impl {Debug}
);

/// Everything the header and the stage table of an opened binary say (FORMAT.md, "Header",
/// "Axis table", "Command table", "Stage table", "Config digest").
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    /// The format version.
    pub version: u16,
    /// The header flags (`MIXED` = 1, `VALUES` = 2).
    pub flags: u32,
    /// States per stage.
    pub n_states: u32,
    /// The five axes as stored (start and step in f64).
    pub axes: [uavtrack_policy::Axis; 5],
    /// The roll set C (rad, f32 as stored).
    pub commands: Vec<f32>,
    /// The checkpoint spacing R.
    pub checkpoint_rows: u32,
    /// The Exp-Golomb order κ of run lengths.
    pub length_k: u32,
    /// The stage records in slot order.
    pub stages: Vec<uavtrack_policy::StageInfo>,
    /// The trailer's config digest (all zeros: none recorded).
    pub config_digest: [u8; uavtrack_policy::format::DIGEST_SIZE],
}

/// A policy binary held in memory with its reader: opened once (magic, version, sizes, every
/// offset, the checksum: `PolicyFile::open` of the `uavtrack-policy` crate), so that a lookup
/// costs the lookup and nothing else.
#[derive(Debug)]
pub struct PolicyBinary {
    opened: Opened,
}

impl PolicyBinary {
    /// Opens and validates `data` (the file's bytes).
    pub fn open(data: Vec<u8>) -> Result<Self> {
        let opened = Opened::try_new(data, |d| PolicyFile::open(d))?;
        Ok(PolicyBinary { opened })
    }

    /// The reader over the bytes.
    pub fn file(&self) -> &PolicyFile<'_> {
        self.opened.borrow_dependent()
    }

    /// What the header and the stage table say.
    pub fn header(&self) -> Result<Header> {
        let f = self.file();
        Ok(Header {
            version: f.version(),
            flags: f.flags(),
            n_states: f.n_states(),
            axes: f.axes(),
            commands: self.commands(),
            checkpoint_rows: f.checkpoint_rows(),
            length_k: f.length_k(),
            stages: (0..f.n_stages())
                .map(|k| f.stage(k))
                .collect::<std::result::Result<_, _>>()?,
            config_digest: f.config_digest(),
        })
    }

    /// The stored stage numbers, in file order (slot order).
    pub fn stage_numbers(&self) -> Result<Vec<u32>> {
        let f = self.file();
        Ok((0..f.n_stages())
            .map(|k| f.stage(k).map(|s| s.number))
            .collect::<std::result::Result<_, _>>()?)
    }

    /// The roll set C (rad, as stored: f32).
    pub fn commands(&self) -> Vec<f32> {
        let f = self.file();
        (0..f.n_commands())
            .filter_map(|i| f.command_rad(i))
            .collect()
    }

    /// The actions of the flat states `flat` at stage slot `slot`.
    pub fn lookup_flat(&self, slot: usize, flat: &[u32]) -> Result<Decoded> {
        let f = self.file();
        decode(f, flat.iter().map(|&s| f.lookup_flat(slot, s)))
    }

    /// The actions at the continuous states `zeta` (quantized as the reader does, in f32) at
    /// stage slot `slot`.
    pub fn lookup(&self, slot: usize, zeta: &[[f64; 5]]) -> Result<Decoded> {
        let f = self.file();
        decode(f, zeta.iter().map(|z| f.lookup(slot, z.map(|x| x as f32))))
    }

    /// The flat indices of the grid states nearest `zeta` (quantized as the reader does, in
    /// f32: FORMAT.md, "Quantization").
    pub fn flat_index(&self, zeta: &[[f64; 5]]) -> Result<Vec<u32>> {
        let f = self.file();
        Ok(zeta
            .iter()
            .map(|z| {
                f.quantize(z.map(|x| x as f32))
                    .and_then(|i| f.flat_index(i))
            })
            .collect::<std::result::Result<_, _>>()?)
    }

    /// The decoded values V_k at the flat states `flat` (NaN where the stage stores none).
    pub fn values(&self, slot: usize, flat: &[u32]) -> Result<Vec<f32>> {
        let f = self.file();
        Ok(flat
            .iter()
            .map(|&s| f.value(slot, s).map(|v| v.unwrap_or(f32::NAN)))
            .collect::<std::result::Result<_, _>>()?)
    }

    /// Decodes every body once (`PolicyFile::validate`).
    pub fn validate(&self) -> Result<()> {
        Ok(self.file().validate()?)
    }
}

self_cell::self_cell!(
    /// A wind library's bytes and the reader parsed over them, kept together.
    struct OpenedLibrary {
        owner: Vec<u8>,
        #[covariant]
        dependent: PolicyLibrary,
    }
    impl {Debug}
);

/// One member of a wind library to encode: its speed (m/s), its wind-direction axis ζ6 and one
/// policy binary per direction (FORMAT.md, "Wind libraries").
#[derive(Debug, Clone)]
pub struct LibraryMemberInput {
    /// The wind speed W (m/s).
    pub speed: f32,
    /// The ζ6 axis (rad, periodic).
    pub directions: uavtrack_policy::Axis,
    /// One encoded policy file per point of `directions`.
    pub slices: Vec<Vec<u8>>,
}

/// The wind library of `members` with `digest` in its trailer (the encoder of the
/// `uavtrack-policy` crate). Deterministic.
pub fn encode_library(members: &[LibraryMemberInput], digest: [u8; 32]) -> Result<Vec<u8>> {
    let refs: Vec<Vec<&[u8]>> = members
        .iter()
        .map(|m| m.slices.iter().map(Vec::as_slice).collect())
        .collect();
    let input: Vec<encode::LibraryMember<'_>> = members
        .iter()
        .zip(refs.iter())
        .map(|(m, r)| encode::LibraryMember {
            speed: m.speed,
            directions: m.directions,
            slices: r,
        })
        .collect();
    Ok(encode::encode_library(&input, digest)?)
}

/// A wind library held in memory with its reader (`PolicyLibrary::open`: header, CRC-32,
/// tables, every slice opened with its own CRC-32).
#[derive(Debug)]
pub struct LibraryBinary {
    opened: OpenedLibrary,
}

impl LibraryBinary {
    /// Opens and validates `data` (the library's bytes).
    pub fn open(data: Vec<u8>) -> Result<Self> {
        let opened = OpenedLibrary::try_new(data, |d| PolicyLibrary::open(d))?;
        Ok(LibraryBinary { opened })
    }

    /// The reader over the bytes.
    pub fn library(&self) -> &PolicyLibrary<'_> {
        self.opened.borrow_dependent()
    }

    /// The members: (speed m/s, ζ6 axis).
    pub fn members(&self) -> Vec<(f32, uavtrack_policy::Axis)> {
        let l = self.library();
        (0..l.n_members())
            .filter_map(|m| l.member(m))
            .map(|m| (m.speed, m.directions))
            .collect()
    }

    /// Per estimate: the member nearest `wind_speed[i]` and its ζ6 index for `zeta6[i]`
    /// (quantized as the reader does, in f32).
    pub fn select(&self, wind_speed: &[f64], zeta6: &[f64]) -> Result<Vec<(u32, u32)>> {
        let l = self.library();
        Ok(wind_speed
            .iter()
            .zip(zeta6.iter())
            .map(|(&w, &z)| {
                let m = l.select(w as f32)?;
                Ok((m as u32, l.direction_index(m, z as f32)?))
            })
            .collect::<std::result::Result<_, uavtrack_policy::Error>>()?)
    }

    /// Slice `direction` of member `member` as its own policy binary (a copy of its bytes,
    /// opened again with its CRC-32).
    pub fn slice(&self, member: usize, direction: u32) -> Result<PolicyBinary> {
        let f = self.library().slice(member, direction)?;
        PolicyBinary::open(f.bytes().to_vec())
    }

    /// The actions at stage slot `slot` for the wind estimates `wind_speed` and the states
    /// `zeta` (N, 6), each looked up in the slice its estimate and ζ6 pick.
    pub fn lookup(&self, slot: usize, wind_speed: &[f64], zeta: &[[f64; 6]]) -> Result<Decoded> {
        let l = self.library();
        let first = l.slice(0, 0)?;
        decode(
            &first,
            wind_speed
                .iter()
                .zip(zeta.iter())
                .map(|(&w, z)| l.lookup(slot, w as f32, z.map(|x| x as f32))),
        )
    }

    /// The trailer's digest (all zeros: none recorded).
    pub fn config_digest(&self) -> [u8; uavtrack_policy::format::DIGEST_SIZE] {
        self.library().config_digest()
    }

    /// Decodes every body of every slice once (`PolicyLibrary::validate`).
    pub fn validate(&self) -> Result<()> {
        Ok(self.library().validate()?)
    }
}

/// Collects lookups (stopping at the first error) into a [`Decoded`].
fn decode(
    f: &PolicyFile<'_>,
    lookups: impl ExactSizeIterator<
        Item = std::result::Result<uavtrack_policy::Action, uavtrack_policy::Error>,
    >,
) -> Result<Decoded> {
    let nc = f.n_commands();
    let mut out = Decoded {
        actions: Vec::with_capacity(lookups.len()),
        probabilities: Vec::with_capacity(lookups.len() * nc),
        n_commands: nc,
    };
    let mut row = [0.0f32; MAX_COMMANDS];
    for action in lookups {
        out.actions.push(action?.fill_distribution(&mut row));
        out.probabilities.extend_from_slice(&row[..nc]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Axis;
    use crate::solve::game::MIXED;
    use uavtrack_policy::Action;

    /// Uniform draws in [0, 1) from the crate's seeded streams.
    struct Mix(crate::rng::StreamRng);

    impl Mix {
        fn new(seed: u64) -> Self {
            Mix(crate::rng::rng_for(seed, &[]))
        }

        fn unit(&mut self) -> f64 {
            rand::Rng::random::<f64>(&mut self.0)
        }
    }

    /// A paper-like grid: positions, a periodic heading, roll = C, speed.
    fn grid(counts: [usize; 5]) -> Grid {
        let roll = 15f64.to_radians();
        let nc = counts[3];
        Grid {
            axes: [
                Axis::new("x", -252.0, 4.0, counts[0], false).unwrap(),
                Axis::new("y", -64.0, 4.0, counts[1], false).unwrap(),
                Axis::new(
                    "psi",
                    0.0,
                    std::f64::consts::TAU / counts[2] as f64,
                    counts[2],
                    true,
                )
                .unwrap(),
                Axis::new("phi", -roll * (nc as f64 - 1.0) / 2.0, roll, nc, false).unwrap(),
                Axis::new("v", 0.0, 1.0, counts[4], false).unwrap(),
            ],
        }
    }

    fn commands(g: &Grid) -> Vec<f64> {
        (0..g.axes[3].count).map(|k| g.axes[3].value(k)).collect()
    }

    /// Rows of a few runs: a boundary or two per row that drift from row to row.
    fn table(g: &Grid, nc: usize, rng: &mut Mix) -> Vec<u8> {
        let n1 = g.axes[0].count;
        let mut t = vec![0u8; g.len()];
        for (r, row) in t.chunks_exact_mut(n1).enumerate() {
            let cut = (n1 as f64 * (0.3 + 0.2 * ((r as f64) * 0.1).sin())) as usize;
            let cut2 = cut + (rng.unit() * (n1 - cut) as f64) as usize;
            for (i, a) in row.iter_mut().enumerate() {
                *a = ((r / 7 + usize::from(i >= cut) + usize::from(i >= cut2)) % nc) as u8;
            }
        }
        t
    }

    #[test]
    fn continuous_states_quantize_like_the_grid() {
        // Paper-size position and heading axes (fewer rows: a debug build looks up slowly).
        let g = grid([127, 33, 24, 5, 3]);
        let mut rng = Mix::new(9);
        let actions = table(&g, 5, &mut rng);
        let stages = [EncodeStage::pure(0, &actions)];
        let (bytes, _) = encode(&g, &commands(&g), &stages, EncodeOptions::default()).unwrap();
        let f = PolicyFile::open(&bytes).unwrap();
        let mut checked = 0;
        for _ in 0..100_000 {
            let z: [f32; 5] = std::array::from_fn(|d| {
                let a = g.axes[d];
                let (lo, hi) = if a.periodic {
                    (-4.0 * std::f64::consts::PI, 4.0 * std::f64::consts::PI)
                } else {
                    let span = a.step * a.count as f64;
                    (a.start - 0.2 * span, a.start + 1.2 * span)
                };
                (lo + (hi - lo) * rng.unit()) as f32
            });
            let z64 = z.map(|x| x as f64);
            let near = (0..5).any(|d| {
                let a = g.axes[d];
                let u = (z64[d] - a.start) / a.step + 0.5;
                (u - u.round()).abs() < 1e-4
            });
            if near {
                continue;
            }
            let want = g.quantize(&z64).map(|i| i as u32);
            assert_eq!(f.quantize(z).unwrap(), want, "zeta {z:?}");
            let flat = g.flat(g.quantize(&z64));
            assert_eq!(f.lookup(0, z).unwrap(), Action::Command(actions[flat]));
            checked += 1;
        }
        assert!(checked > 95_000);
        // Exact grid points and ties round like the reference.
        for idx in [[0usize, 0, 0, 0, 0], [126, 32, 23, 4, 2], [63, 1, 12, 2, 1]] {
            let pt = g.point(idx).map(|x| x as f32);
            assert_eq!(f.quantize(pt).unwrap(), idx.map(|i| i as u32));
        }
        assert_eq!(
            f.lookup(0, [f32::NAN, 0.0, 0.0, 0.0, 0.0]),
            Err(uavtrack_policy::Error::NonFiniteState)
        );
    }

    #[test]
    fn binaries_decode_in_batches() {
        let g = grid([6, 3, 2, 3, 1]);
        let mut actions = table(&g, 3, &mut Mix::new(1));
        actions[4] = MIXED;
        let values: Vec<f32> = (0..g.len()).map(|i| i as f32).collect();
        let stages = [EncodeStage {
            stage: 2,
            actions: &actions,
            mixed_states: &[4],
            mixed_probs: &[0.5, 0.25, 0.25],
            values: Some(&values),
        }];
        let (bytes, report) = encode(&g, &commands(&g), &stages, EncodeOptions::default()).unwrap();
        assert_eq!(report.bytes, bytes.len());
        let b = PolicyBinary::open(bytes.clone()).unwrap();
        assert_eq!(b.stage_numbers().unwrap(), vec![2]);
        assert_eq!(b.commands().len(), 3);
        let h = b.header().unwrap();
        assert_eq!((h.n_states, h.commands.len(), h.flags), (108, 3, 3));
        assert_eq!(h.axes[0].start, -252.0);
        assert_eq!(h.stages.len(), 1);
        assert!(h.stages[0].has_values && h.stages[0].n_mixed == 1);
        let d = b.lookup_flat(0, &[3, 4, 5]).unwrap();
        assert_eq!(d.actions, vec![actions[3], MIXED, actions[5]]);
        assert_eq!(d.n_commands, 3);
        assert_eq!(&d.probabilities[3..6], &[0.5, 0.25, 0.25]);
        assert_eq!(d.probabilities[actions[3] as usize], 1.0);
        let v = b.values(0, &[7]).unwrap();
        assert!((v[0] - 7.0).abs() <= 53.0 / 65535.0, "{v:?}"); // within half a step

        let at = b.lookup(0, &[g.point(g.unflat(5))]).unwrap();
        assert_eq!(at.actions, vec![actions[5]]);
        assert_eq!(
            b.lookup_flat(1, &[0]),
            Err(crate::Error::PolicyFormat(
                uavtrack_policy::Error::StageOutOfRange
            ))
        );
        let err = PolicyBinary::open(bytes[..40].to_vec()).unwrap_err();
        assert_eq!(err.to_string(), "policy binary: file truncated");
        // The encoder's errors keep their messages.
        let short = [EncodeStage {
            actions: &actions[1..],
            ..stages[0]
        }];
        let err = encode(&g, &commands(&g), &short, EncodeOptions::default()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "stages[0].actions = 107 entries: one per state (108)"
        );
    }
}
