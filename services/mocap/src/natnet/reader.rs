//! A bounds-checked little-endian cursor: every read says what it was
//! reading, so a short packet names the field it ran out in.

use super::DecodeError;

/// Longest name NatNet sends (the SDK's MAX_NAMELENGTH is 256).
pub const MAX_NAME_LEN: usize = 256;

/// `pub fn i16(&mut self, field) -> Result<i16, _>` and so on: one
/// little-endian number of each type named.
macro_rules! little_endian {
    ($($t:ident),*) => {
        $(
            pub fn $t(&mut self, field: &'static str) -> Result<$t, DecodeError> {
                Ok($t::from_le_bytes(self.array(field)?))
            }
        )*
    };
}

pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    pub fn position(&self) -> usize {
        self.pos
    }

    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    pub fn bytes(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], DecodeError> {
        if self.remaining() < n {
            return Err(DecodeError::Truncated {
                field,
                offset: self.pos,
                needed: n,
                available: self.remaining(),
            });
        }
        let out = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    fn array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], DecodeError> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.bytes(N, field)?);
        Ok(out)
    }

    pub fn u8(&mut self, field: &'static str) -> Result<u8, DecodeError> {
        Ok(self.array::<1>(field)?[0])
    }

    little_endian! {
        i16, u16, i32, u32, u64, f32, f64
    }

    pub fn vec3(&mut self, field: &'static str) -> Result<[f32; 3], DecodeError> {
        Ok([self.f32(field)?, self.f32(field)?, self.f32(field)?])
    }

    pub fn quat(&mut self, field: &'static str) -> Result<[f32; 4], DecodeError> {
        Ok([
            self.f32(field)?,
            self.f32(field)?,
            self.f32(field)?,
            self.f32(field)?,
        ])
    }

    /// A count of entries that each take at least `min_entry` bytes: a
    /// negative count, or one the rest of the packet cannot hold, is refused
    /// before anything is allocated for it.
    pub fn count(&mut self, field: &'static str, min_entry: usize) -> Result<usize, DecodeError> {
        let offset = self.pos;
        let raw = self.i32(field)?;
        let count = usize::try_from(raw).map_err(|_| DecodeError::NegativeCount {
            field,
            count: raw,
            offset,
        })?;
        if count.saturating_mul(min_entry.max(1)) > self.remaining() {
            return Err(DecodeError::CountTooLarge {
                field,
                count: raw,
                offset,
                remaining: self.remaining(),
            });
        }
        Ok(count)
    }

    /// `n` entries, each read by `entry` (after [`Reader::count`] has
    /// checked that the packet can hold them).
    pub fn list<T>(
        &mut self,
        n: usize,
        mut entry: impl FnMut(&mut Self) -> Result<T, DecodeError>,
    ) -> Result<Vec<T>, DecodeError> {
        (0..n).map(|_| entry(self)).collect()
    }

    /// A NUL-terminated string (lossy UTF-8), at most `MAX_NAME_LEN` bytes.
    pub fn cstr(&mut self, field: &'static str) -> Result<String, DecodeError> {
        let rest = &self.buf[self.pos..];
        let window = &rest[..rest.len().min(MAX_NAME_LEN + 1)];
        let Some(end) = window.iter().position(|&b| b == 0) else {
            return Err(DecodeError::UnterminatedString {
                field,
                offset: self.pos,
            });
        };
        let s = String::from_utf8_lossy(&window[..end]).into_owned();
        self.pos += end + 1;
        Ok(s)
    }

    /// A fixed-size, NUL-padded name field (the sSender's 256 bytes).
    pub fn fixed_str(&mut self, n: usize, field: &'static str) -> Result<String, DecodeError> {
        let raw = self.bytes(n, field)?;
        let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
        Ok(String::from_utf8_lossy(&raw[..end]).into_owned())
    }

    pub fn skip(&mut self, n: usize, field: &'static str) -> Result<(), DecodeError> {
        self.bytes(n, field).map(|_| ())
    }

    /// A sub-reader over the next `n` bytes (NatNet 4.1's sized sections).
    pub fn sub(&mut self, n: usize, field: &'static str) -> Result<Reader<'a>, DecodeError> {
        Ok(Reader::new(self.bytes(n, field)?))
    }
}
