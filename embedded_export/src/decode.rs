//! Decoding the bodies' bit streams (FORMAT.md, "Body: bit streams"): the mirror of the
//! encoder's `encode/codec.rs`. A lookup decodes a prefix of one segment
//! ([`segment_symbol`]); [`segment_visit`] decodes whole segments for `validate`, handing every
//! run to a [`RunSink`].

use crate::bits::BitReader;
use crate::format;
use crate::Error;

/// "No column": decode a whole row.
pub(crate) const WHOLE_ROW: u32 = u32::MAX;

/// The decoding parameters of a file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Code {
    pub(crate) n1: u32,
    pub(crate) n_symbols: u32,
    pub(crate) symbol_bits: u32,
    pub(crate) tb_t: u32,
    pub(crate) tb_u: u32,
    pub(crate) k: u32,
}

/// The runs of one decoded row, kept while it can serve as the reference of the next row.
#[derive(Debug, Clone, Copy)]
struct Runs {
    n: usize,
    overflow: bool,
    ends: [u16; format::MAX_REF_RUNS],
    syms: [u8; format::MAX_REF_RUNS],
}

impl Runs {
    const EMPTY: Runs = Runs {
        n: 0,
        overflow: false,
        ends: [0; format::MAX_REF_RUNS],
        syms: [0; format::MAX_REF_RUNS],
    };

    #[inline]
    fn clear(&mut self) {
        self.n = 0;
        self.overflow = false;
    }

    #[inline]
    fn push(&mut self, end: u32, sym: u32) {
        match (self.ends.get_mut(self.n), self.syms.get_mut(self.n)) {
            (Some(e), Some(s)) => {
                *e = end as u16;
                *s = sym as u8;
                self.n += 1;
            }
            _ => self.overflow = true,
        }
    }

    #[inline]
    fn end(&self, i: usize) -> Result<u32, Error> {
        self.ends.get(i).map(|&e| e as u32).ok_or(Error::Corrupt)
    }

    #[inline]
    fn sym(&self, i: usize) -> Result<u32, Error> {
        self.syms.get(i).map(|&s| s as u32).ok_or(Error::Corrupt)
    }

    /// The symbol at column `col` of a row held completely.
    #[inline]
    fn symbol_at(&self, col: u32) -> Result<u32, Error> {
        let ends = self.ends.get(..self.n).ok_or(Error::Corrupt)?;
        for (i, &e) in ends.iter().enumerate() {
            if col < e as u32 {
                return self.sym(i);
            }
        }
        Err(Error::Corrupt)
    }
}

/// Receives every run that a row decoder decodes: columns [a, e) hold symbol s. Lookups pass
/// [`NoSink`] (compiled away); `PolicyFile::validate` checks the mixed runs.
pub(crate) trait RunSink {
    /// Columns [a, e) of the current row hold symbol s.
    fn run(&mut self, a: u32, e: u32, s: u32) -> Result<(), Error>;
    /// The next runs are of the row that starts at flat index `first_flat`.
    fn row(&mut self, _first_flat: u64) {}
}

/// The sink of lookups: ignores the runs.
struct NoSink;

impl RunSink for NoSink {
    #[inline(always)]
    fn run(&mut self, _a: u32, _e: u32, _s: u32) -> Result<(), Error> {
        Ok(())
    }
}

/// The symbol at (row `rows` after the checkpoint, column `col`) of the segment that starts at
/// the reader's position. Decodes rows 0..=rows of the segment.
pub(crate) fn segment_symbol(
    rd: &mut BitReader<'_>,
    code: &Code,
    rows: u32,
    col: u32,
) -> Result<u32, Error> {
    let mut bufs = [Runs::EMPTY; 2];
    // bufs[cur] holds the newest coded row; bufs[1 - cur] its reference.
    let mut cur = 0usize;
    let mut last_pos = rd.pos();
    let mut last_predicted = false;
    {
        let [a, _] = &mut bufs;
        let c = if rows == 0 { col } else { WHOLE_ROW };
        if let Some(s) = literal_row(rd, code, a, c, &mut NoSink)? {
            return Ok(s);
        }
    }
    for r in 1..=rows {
        let target = r == rows;
        let c = if target { col } else { WHOLE_ROW };
        if rd.bit()? {
            // REPEAT: the row equals the newest coded row.
            if !target {
                continue;
            }
            let [a, b] = &mut bufs;
            let (newest, reference) = if cur == 0 { (a, &*b) } else { (b, &*a) };
            if !newest.overflow {
                return newest.symbol_at(col);
            }
            // Too many runs to have been kept: decode that row again.
            rd.seek(last_pos);
            let s = if last_predicted {
                predicted_row(rd, code, reference, newest, col, &mut NoSink)?
            } else {
                literal_row(rd, code, newest, col, &mut NoSink)?
            };
            return s.ok_or(Error::Corrupt);
        }
        let predicted = rd.bit()?;
        let pos = rd.pos();
        let [a, b] = &mut bufs;
        let (reference, out) = if cur == 0 { (&*a, b) } else { (&*b, a) };
        let s = if predicted {
            predicted_row(rd, code, reference, out, c, &mut NoSink)?
        } else {
            literal_row(rd, code, out, c, &mut NoSink)?
        };
        if target {
            return s.ok_or(Error::Corrupt);
        }
        cur = 1 - cur;
        last_pos = pos;
        last_predicted = predicted;
    }
    Err(Error::Corrupt)
}

/// Decodes rows 0..`rows` of the segment that starts at the reader's position, whole, giving
/// every run to `sink` (row r of the segment starts at flat index `first_flat` + r·n1); leaves
/// the reader after the segment's last row. The same decoding as [`segment_symbol`], which
/// reads a prefix of what this reads.
pub(crate) fn segment_visit<S: RunSink>(
    rd: &mut BitReader<'_>,
    code: &Code,
    rows: u32,
    first_flat: u64,
    sink: &mut S,
) -> Result<(), Error> {
    let mut bufs = [Runs::EMPTY; 2];
    let mut cur = 0usize;
    let mut last_pos = rd.pos();
    let mut last_predicted = false;
    sink.row(first_flat);
    {
        let [a, _] = &mut bufs;
        literal_row(rd, code, a, WHOLE_ROW, sink)?;
    }
    for r in 1..rows {
        sink.row(first_flat + r as u64 * code.n1 as u64);
        if rd.bit()? {
            // REPEAT: the newest coded row again, at this row's states.
            let [a, b] = &mut bufs;
            let (newest, reference) = if cur == 0 { (a, &*b) } else { (b, &*a) };
            if !newest.overflow {
                let mut start = 0u32;
                for i in 0..newest.n {
                    let e = newest.end(i)?;
                    sink.run(start, e, newest.sym(i)?)?;
                    start = e;
                }
            } else {
                let pos = rd.pos();
                rd.seek(last_pos);
                if last_predicted {
                    predicted_row(rd, code, reference, newest, WHOLE_ROW, sink)?;
                } else {
                    literal_row(rd, code, newest, WHOLE_ROW, sink)?;
                }
                rd.seek(pos);
            }
            continue;
        }
        let predicted = rd.bit()?;
        let pos = rd.pos();
        let [a, b] = &mut bufs;
        let (reference, out) = if cur == 0 { (&*a, b) } else { (&*b, a) };
        if predicted {
            predicted_row(rd, code, reference, out, WHOLE_ROW, sink)?;
        } else {
            literal_row(rd, code, out, WHOLE_ROW, sink)?;
        }
        cur = 1 - cur;
        last_pos = pos;
        last_predicted = predicted;
    }
    Ok(())
}

/// A LITERAL row: the first symbol as a W-bit field, then per run its length (Exp-Golomb,
/// 0 = to the end of the row) and, unless the row ends, the next symbol's delta code.
/// Returns the symbol at `col` (None when `col` is [`WHOLE_ROW`]); records the runs in `out`.
#[inline]
fn literal_row<S: RunSink>(
    rd: &mut BitReader<'_>,
    code: &Code,
    out: &mut Runs,
    col: u32,
    sink: &mut S,
) -> Result<Option<u32>, Error> {
    out.clear();
    let mut s = rd.bits(code.symbol_bits)?;
    if s >= code.n_symbols {
        return Err(Error::Corrupt);
    }
    let mut a = 0u32;
    for _ in 0..code.n1 {
        let n = rd.exp_golomb(code.k)?;
        let e = if n == 0 {
            code.n1
        } else {
            let e = a + n;
            if e >= code.n1 {
                return Err(Error::Corrupt);
            }
            e
        };
        sink.run(a, e, s)?;
        if col < e {
            return Ok(Some(s));
        }
        out.push(e, s);
        if e == code.n1 {
            return Ok(None);
        }
        s = next_symbol(rd, code, s)?;
        a = e;
    }
    Err(Error::Corrupt)
}

/// The delta code of the symbol after a run of `s`.
#[inline]
fn next_symbol(rd: &mut BitReader<'_>, code: &Code, s: u32) -> Result<u32, Error> {
    if code.n_symbols < 2 {
        return Err(Error::Corrupt);
    }
    let j = rd.truncated_binary(code.tb_t, code.tb_u)?;
    Ok(format::delta_symbol(s, j, code.n_symbols))
}

/// A PREDICTED row (FORMAT.md, "Predicted rows"): run ends relative to the reference row's
/// run ends, symbols relative to the reference row's symbols.
#[inline]
fn predicted_row<S: RunSink>(
    rd: &mut BitReader<'_>,
    code: &Code,
    reference: &Runs,
    out: &mut Runs,
    col: u32,
    sink: &mut S,
) -> Result<Option<u32>, Error> {
    out.clear();
    if reference.overflow || reference.n == 0 {
        return Err(Error::Corrupt);
    }
    let m = reference.n;
    let r0 = reference.sym(0)?;
    let mut s = if rd.bit()? {
        r0
    } else {
        next_symbol(rd, code, r0)?
    };
    let mut i = 0usize;
    let mut a = 0u32;
    for _ in 0..code.n1 {
        let b = reference.end(i)?;
        let (matched, e) = match rd.delta()? {
            Some(delta) => {
                let e = b as i64 + delta as i64;
                if e <= a as i64 || e > code.n1 as i64 {
                    return Err(Error::Corrupt);
                }
                (true, e as u32)
            }
            None => {
                let n = rd.exp_golomb(code.k)?;
                if n == 0 {
                    (false, code.n1)
                } else {
                    let e = a + n;
                    if e >= code.n1 {
                        return Err(Error::Corrupt);
                    }
                    (false, e)
                }
            }
        };
        sink.run(a, e, s)?;
        if col < e {
            return Ok(Some(s));
        }
        out.push(e, s);
        if e == code.n1 {
            return Ok(None);
        }
        if matched && i + 1 < m {
            i += 1;
        }
        while i + 1 < m && reference.end(i)? <= e {
            i += 1;
        }
        let p = reference.sym(i)?;
        s = if p != s && rd.bit()? {
            p
        } else {
            next_symbol(rd, code, s)?
        };
        a = e;
    }
    Err(Error::Corrupt)
}
