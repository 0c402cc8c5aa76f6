//! Classic CDR (XCDR1), little endian, as ROS 2 serialises its messages
//! over every RMW (rmw_zenoh through Fast-CDR) and in MCAP/rosbag2 files:
//!
//! * a 4-byte encapsulation header `00 01 00 00` (CDR_LE, options 0);
//! * every primitive aligned to its size (at most 8), **counted from the
//!   end of the header**, padding bytes zero;
//! * a string: `u32` length including the terminating NUL, the UTF-8
//!   bytes, the NUL;
//! * a sequence: `u32` element count, then the elements (a `float64[]`
//!   aligned to 8 after its count).
//!
//! [`Writer`] appends to a caller's `Vec<u8>`: after the first message of
//! a size nothing is allocated. [`Reader`] checks every length against the
//! bytes that remain *before* using it, so a lying count is a
//! [`CdrError::Truncated`], never an allocation or a panic.

use thiserror::Error;

/// The encapsulation header of little-endian classic CDR.
pub const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The largest message this crate encodes or decodes (bytes): 1 MiB.
pub const MAX_MESSAGE: usize = 1 << 20;

/// Why bytes are not the message they should be.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CdrError {
    /// Shorter than the encapsulation header.
    #[error("CDR: {len} bytes, shorter than the 4-byte encapsulation header")]
    NoHeader {
        /// The length.
        len: usize,
    },
    /// Not little-endian classic CDR.
    #[error("CDR: encapsulation {found:02x?} is not little-endian CDR (00 01 00 00)")]
    Encapsulation {
        /// The first four bytes.
        found: [u8; 4],
    },
    /// The message ends inside a field.
    #[error("CDR: truncated in {what} at byte {at}: {need} bytes needed, {left} left")]
    Truncated {
        /// The field.
        what: &'static str,
        /// Its offset in the message (header included).
        at: usize,
        /// The bytes it needs.
        need: usize,
        /// The bytes that remain.
        left: usize,
    },
    /// A sequence or string longer than its limit.
    #[error("CDR: {what} has {len} elements, more than the limit {max}")]
    TooLong {
        /// The field.
        what: &'static str,
        /// The count it declares.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// The whole message is larger than [`MAX_MESSAGE`].
    #[error("CDR: a {len}-byte message is larger than the limit {max}")]
    Oversized {
        /// Its length.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// A string without its NUL or not UTF-8.
    #[error("CDR: {what} at byte {at} is not a NUL-terminated UTF-8 string")]
    BadString {
        /// The field.
        what: &'static str,
        /// Its offset.
        at: usize,
    },
    /// A sequence of the wrong length for its receiver.
    #[error("CDR: {what} has {found} elements, {expected} expected")]
    Length {
        /// The field.
        what: &'static str,
        /// The length wanted.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// Two sequences that must have the same length do not (e.g. names
    /// and positions of a `JointState`).
    #[error("CDR: {what} has {found} elements for {expected} names")]
    Mismatch {
        /// The field.
        what: &'static str,
        /// The names.
        expected: usize,
        /// Its length.
        found: usize,
    },
}

/// Appends one CDR message to a buffer.
#[derive(Debug)]
pub struct Writer<'a> {
    buf: &'a mut Vec<u8>,
}

impl<'a> Writer<'a> {
    /// Clears `buf` and writes the encapsulation header.
    pub fn new(buf: &'a mut Vec<u8>) -> Self {
        buf.clear();
        buf.extend_from_slice(&CDR_LE);
        Self { buf }
    }

    /// Pads with zeros to a multiple of `n` bytes after the header.
    fn align(&mut self, n: usize) {
        let off = self.buf.len() - CDR_LE.len();
        let pad = (n - off % n) % n;
        self.buf.extend(std::iter::repeat_n(0u8, pad));
    }

    /// A `uint32`.
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// An `int32`.
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// A sequence or string length (`uint32`). A length above `u32::MAX`
    /// cannot be written: callers bound their inputs far below it.
    fn len(&mut self, n: usize) {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }

    /// A `string` (`s` must not contain NUL: ROS strings cannot).
    pub fn string(&mut self, s: &str) {
        self.len(s.len() + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// A `float64[]`.
    pub fn f64_seq(&mut self, v: &[f64]) {
        self.len(v.len());
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }

    /// A `string[]`.
    pub fn string_seq<S: AsRef<str>>(&mut self, v: &[S]) {
        self.len(v.len());
        for s in v {
            self.string(s.as_ref());
        }
    }

    /// The bytes written so far (header included).
    pub fn bytes(&self) -> &[u8] {
        self.buf
    }
}

/// Reads one CDR message.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Checks the header and the size.
    ///
    /// # Errors
    /// [`CdrError::NoHeader`], [`CdrError::Encapsulation`] or
    /// [`CdrError::Oversized`].
    pub fn new(b: &'a [u8]) -> Result<Self, CdrError> {
        if b.len() > MAX_MESSAGE {
            return Err(CdrError::Oversized {
                len: b.len(),
                max: MAX_MESSAGE,
            });
        }
        let Some(h) = b.first_chunk::<4>() else {
            return Err(CdrError::NoHeader { len: b.len() });
        };
        if *h != CDR_LE {
            return Err(CdrError::Encapsulation { found: *h });
        }
        Ok(Self { b, pos: 4 })
    }

    /// The offset of the next field (header included).
    pub fn position(&self) -> usize {
        self.pos
    }

    fn align(&mut self, n: usize) {
        let off = self.pos - CDR_LE.len();
        self.pos += (n - off % n) % n;
    }

    fn take(&mut self, what: &'static str, n: usize) -> Result<&'a [u8], CdrError> {
        let left = self.b.len().saturating_sub(self.pos);
        if n > left {
            return Err(CdrError::Truncated {
                what,
                at: self.pos,
                need: n,
                left,
            });
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// A `uint32`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn u32(&mut self, what: &'static str) -> Result<u32, CdrError> {
        self.align(4);
        let s = self.take(what, 4)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }

    /// An `int32`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn i32(&mut self, what: &'static str) -> Result<i32, CdrError> {
        self.align(4);
        let s = self.take(what, 4)?;
        Ok(i32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }

    /// A `float64`.
    ///
    /// # Errors
    /// [`CdrError::Truncated`].
    pub fn f64(&mut self, what: &'static str) -> Result<f64, CdrError> {
        self.align(8);
        let s = self.take(what, 8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(f64::from_le_bytes(a))
    }

    /// A sequence count, at most `max` and at least `min_size` bytes per
    /// element available.
    ///
    /// # Errors
    /// [`CdrError::TooLong`], [`CdrError::Truncated`].
    pub fn count(
        &mut self,
        what: &'static str,
        max: usize,
        min_size: usize,
    ) -> Result<usize, CdrError> {
        let n = self.u32(what)? as usize;
        if n > max {
            return Err(CdrError::TooLong { what, len: n, max });
        }
        let left = self.b.len().saturating_sub(self.pos);
        if n.saturating_mul(min_size) > left {
            return Err(CdrError::Truncated {
                what,
                at: self.pos,
                need: n.saturating_mul(min_size),
                left,
            });
        }
        Ok(n)
    }

    /// A `string` of at most `max` bytes (NUL excluded), borrowed.
    ///
    /// # Errors
    /// [`CdrError::TooLong`], [`CdrError::Truncated`],
    /// [`CdrError::BadString`].
    pub fn string(&mut self, what: &'static str, max: usize) -> Result<&'a str, CdrError> {
        let n = self.u32(what)? as usize;
        let at = self.pos;
        if n > max + 1 {
            return Err(CdrError::TooLong {
                what,
                len: n.saturating_sub(1),
                max,
            });
        }
        let s = self.take(what, n)?;
        // a ROS string ends in its NUL (length 0 is tolerated as "")
        let body = match s.split_last() {
            None => s,
            Some((0, body)) => body,
            Some(_) => return Err(CdrError::BadString { what, at }),
        };
        std::str::from_utf8(body).map_err(|_| CdrError::BadString { what, at })
    }

    /// A `float64[]` into `out` (its length must match).
    ///
    /// # Errors
    /// [`CdrError::Length`], [`CdrError::TooLong`], [`CdrError::Truncated`].
    pub fn f64_seq_into(&mut self, what: &'static str, out: &mut [f64]) -> Result<(), CdrError> {
        let n = self.count(what, out.len().max(MAX_SEQUENCE), 8)?;
        if n != out.len() {
            return Err(CdrError::Length {
                what,
                expected: out.len(),
                found: n,
            });
        }
        self.f64_seq_body(what, n, |i, v| out[i] = v)
    }

    /// A `float64[]` of at most `max` elements, each handed to `f` with
    /// its index; the count.
    ///
    /// # Errors
    /// [`CdrError::TooLong`], [`CdrError::Truncated`].
    pub fn f64_seq(
        &mut self,
        what: &'static str,
        max: usize,
        f: impl FnMut(usize, f64),
    ) -> Result<usize, CdrError> {
        let n = self.count(what, max, 8)?;
        self.f64_seq_body(what, n, f)?;
        Ok(n)
    }

    fn f64_seq_body(
        &mut self,
        what: &'static str,
        n: usize,
        mut f: impl FnMut(usize, f64),
    ) -> Result<(), CdrError> {
        if n > 0 {
            self.align(8);
        }
        let s = self.take(what, 8 * n)?;
        for (i, c) in s.chunks_exact(8).enumerate() {
            let mut a = [0u8; 8];
            a.copy_from_slice(c);
            f(i, f64::from_le_bytes(a));
        }
        Ok(())
    }
}

/// The longest sequence a ROS message of this crate may carry (joints,
/// names, array entries): 4096.
pub const MAX_SEQUENCE: usize = 4096;

/// The longest string (bytes): 1024.
pub const MAX_STRING: usize = 1024;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_counts_from_after_the_header() {
        let mut buf = Vec::new();
        let mut w = Writer::new(&mut buf);
        w.u32(7);
        w.f64(1.5);
        // header 4, u32 4, pad 4 (offset 4 → 8 after the header), f64 8
        assert_eq!(w.bytes().len(), 4 + 4 + 4 + 8);
        let mut r = Reader::new(&buf).unwrap();
        assert_eq!(r.u32("a").unwrap(), 7);
        assert_eq!(r.f64("b").unwrap(), 1.5);
    }

    #[test]
    fn lying_counts_and_bad_headers_are_typed_errors() {
        assert_eq!(
            Reader::new(&[0, 1]).unwrap_err(),
            CdrError::NoHeader { len: 2 }
        );
        assert!(matches!(
            Reader::new(&[0, 0, 0, 0]).unwrap_err(),
            CdrError::Encapsulation { .. }
        ));
        // a float64[] claiming 4000 elements in 8 bytes
        let mut b = CDR_LE.to_vec();
        b.extend_from_slice(&4000u32.to_le_bytes());
        b.extend_from_slice(&[0; 8]);
        let mut r = Reader::new(&b).unwrap();
        assert!(matches!(
            r.f64_seq("data", MAX_SEQUENCE, |_, _| {}),
            Err(CdrError::Truncated { what: "data", .. })
        ));
        // more than the limit
        let mut b = CDR_LE.to_vec();
        b.extend_from_slice(&u32::MAX.to_le_bytes());
        let mut r = Reader::new(&b).unwrap();
        assert!(matches!(
            r.f64_seq("data", MAX_SEQUENCE, |_, _| {}),
            Err(CdrError::TooLong { .. })
        ));
        // a string without its NUL
        let mut b = CDR_LE.to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(b"ab");
        let mut r = Reader::new(&b).unwrap();
        assert!(matches!(
            r.string("name", MAX_STRING),
            Err(CdrError::BadString { .. })
        ));
        let big = vec![0u8; MAX_MESSAGE + 1];
        assert!(matches!(
            Reader::new(&big).unwrap_err(),
            CdrError::Oversized { .. }
        ));
    }

    #[test]
    fn strings_round_trip() {
        let mut buf = Vec::new();
        let mut w = Writer::new(&mut buf);
        w.string("joint1");
        w.string("");
        w.string_seq(&["a", "bc"]);
        let mut r = Reader::new(&buf).unwrap();
        assert_eq!(r.string("s", MAX_STRING).unwrap(), "joint1");
        assert_eq!(r.string("s", MAX_STRING).unwrap(), "");
        assert_eq!(r.count("names", 10, 5).unwrap(), 2);
        assert_eq!(r.string("s", MAX_STRING).unwrap(), "a");
        assert_eq!(r.string("s", MAX_STRING).unwrap(), "bc");
    }
}
