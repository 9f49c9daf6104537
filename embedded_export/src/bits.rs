//! The bit reader of block bodies: bit j of a block is bit (j mod 8) of its byte ⌊j/8⌋
//! (least significant bit first), and a w-bit field holds its value least significant bit
//! first. Reads past the block's end are errors, never panics.

use crate::Error;

pub(crate) struct BitReader<'a> {
    data: &'a [u8],
    pos: usize,
    end: usize,
}

impl<'a> BitReader<'a> {
    /// A reader over `data` (one block) starting at bit `pos`.
    #[inline]
    pub(crate) fn new(data: &'a [u8], pos: usize) -> Self {
        BitReader {
            data,
            pos,
            end: data.len().saturating_mul(8),
        }
    }

    #[inline]
    pub(crate) fn pos(&self) -> usize {
        self.pos
    }

    #[inline]
    pub(crate) fn seek(&mut self, pos: usize) {
        self.pos = pos;
    }

    /// At least the next 57 bits (zeros past the end of the block).
    #[inline]
    fn peek(&self) -> u64 {
        let byte = self.pos >> 3;
        let raw = match self.data.get(byte..).and_then(|s| s.first_chunk::<8>()) {
            Some(c) => u64::from_le_bytes(*c),
            None => {
                let mut v = 0u64;
                let tail = self.data.get(byte..).unwrap_or(&[]);
                for (i, &b) in tail.iter().take(8).enumerate() {
                    v |= (b as u64) << (8 * i);
                }
                v
            }
        };
        raw >> (self.pos & 7)
    }

    #[inline]
    fn consume(&mut self, n: u32) -> Result<(), Error> {
        self.pos = self.pos.saturating_add(n as usize);
        if self.pos > self.end {
            Err(Error::Corrupt)
        } else {
            Ok(())
        }
    }

    /// A field of `n` ≤ 32 bits.
    #[inline]
    pub(crate) fn bits(&mut self, n: u32) -> Result<u32, Error> {
        let n = n.min(32);
        let v = (self.peek() & ((1u64 << n) - 1)) as u32;
        self.consume(n)?;
        Ok(v)
    }

    /// One bit.
    #[inline]
    pub(crate) fn bit(&mut self) -> Result<bool, Error> {
        let v = self.peek() & 1 != 0;
        self.consume(1)?;
        Ok(v)
    }

    /// The Exp-Golomb code of order `k` ≤ 4: z zero bits, a one bit, then a (z + k)-bit field
    /// x; the value is 2^(z+k) + x − 2^k. z is at most 24.
    #[inline]
    pub(crate) fn exp_golomb(&mut self, k: u32) -> Result<u32, Error> {
        let w = self.peek();
        let z = w.trailing_zeros();
        if z > 24 {
            return Err(Error::Corrupt);
        }
        let nb = z + k;
        let x = (w >> (z + 1)) & ((1u64 << nb) - 1);
        self.consume(2 * z + 1 + k)?;
        Ok((((1u64 << nb) | x) - (1u64 << k)) as u32)
    }

    /// The truncated binary code with parameters (t, u) of [`crate::format::truncated_binary`].
    #[inline]
    pub(crate) fn truncated_binary(&mut self, t: u32, u: u32) -> Result<u32, Error> {
        let w = self.peek();
        let x = (w & ((1u64 << t) - 1)) as u32;
        if x < u {
            self.consume(t)?;
            Ok(x)
        } else {
            let b = ((w >> t) & 1) as u32;
            self.consume(t + 1)?;
            Ok(u + 2 * (x - u) + b)
        }
    }
}

impl BitReader<'_> {
    /// The boundary code of a PREDICTED row: `1` is δ = 0; z zero bits (1 ≤ z ≤ 3), a one bit
    /// and a sign bit g are δ = +z (g = 0) or −z (g = 1); four zero bits are the escape (None).
    #[inline]
    pub(crate) fn delta(&mut self) -> Result<Option<i32>, Error> {
        let w = self.peek();
        let z = w.trailing_zeros();
        if z > crate::format::MAX_DELTA {
            self.consume(crate::format::MAX_DELTA + 1)?;
            return Ok(None);
        }
        if z == 0 {
            self.consume(1)?;
            return Ok(Some(0));
        }
        let negative = (w >> (z + 1)) & 1 != 0;
        self.consume(z + 2)?;
        Ok(Some(if negative { -(z as i32) } else { z as i32 }))
    }
}

#[cfg(test)]
mod tests {
    use super::BitReader;
    use crate::Error;

    /// FORMAT.md, "Codes": an Exp-Golomb code has at most 24 zero bits; a 25th is invalid.
    #[test]
    fn exp_golomb_allows_24_zero_bits_and_not_25() {
        // 24 zero bits, the one bit (bit 24), then a 24-bit field of zeros.
        let ok = [0u8, 0, 0, 0x01, 0, 0, 0, 0];
        assert_eq!(BitReader::new(&ok, 0).exp_golomb(0), Ok((1 << 24) - 1));
        let mut rd = BitReader::new(&ok, 0);
        assert_eq!(rd.exp_golomb(0).map(|_| rd.pos()), Ok(49));
        // 25 zero bits, with bits enough after them: Corrupt, not a read past the end.
        let bad = [0u8, 0, 0, 0x02, 0xff, 0xff, 0xff, 0xff];
        assert_eq!(BitReader::new(&bad, 0).exp_golomb(0), Err(Error::Corrupt));
        assert_eq!(BitReader::new(&bad, 0).exp_golomb(4), Err(Error::Corrupt));
    }
}
