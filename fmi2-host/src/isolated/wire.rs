//! The wire format between the master and its worker process: length-prefixed frames of
//! little-endian fields, written and read into reused buffers.
//!
//! A frame is `u32 length` + `length` bytes; the first byte of a request is its opcode,
//! the first byte of a worker frame is [`TAG_LOG`] or [`TAG_RESULT`]. Strings are `u32
//! length` + UTF-8 bytes; slices are `u32 count` + the elements. A result is `u8 outcome`:
//! [`OUT_STATUS`] + `i32` raw FMI status (+ the values when the status is fmi2OK or
//! fmi2Warning), [`OUT_NOT_EXPORTED`], [`OUT_REFUSED`] + a reason, or [`OUT_FAILED`] + a
//! message (instantiation only).

use std::io::{self, Read, Write};

/// Largest frame either side accepts (a String get of many long strings stays far below).
pub const MAX_FRAME: u32 = 256 << 20;

/// Open the FMU and instantiate: path, preload list, archive limits, temp folder, name,
/// visible, loggingOn.
pub const OP_INSTANTIATE: u8 = 1;
/// `fmi2SetupExperiment`: u8 tolerance defined, f64 tolerance, f64 start, u8 stop
/// defined, f64 stop.
pub const OP_SETUP: u8 = 2;
/// `fmi2EnterInitializationMode`.
pub const OP_ENTER_INIT: u8 = 3;
/// `fmi2ExitInitializationMode`.
pub const OP_EXIT_INIT: u8 = 4;
/// `fmi2Terminate`.
pub const OP_TERMINATE: u8 = 5;
/// `fmi2Reset`.
pub const OP_RESET: u8 = 6;
/// `fmi2GetReal`: vr slice; result: f64 per vr.
pub const OP_GET_REAL: u8 = 10;
/// `fmi2GetInteger`: vr slice; result: i32 per vr.
pub const OP_GET_INTEGER: u8 = 11;
/// `fmi2GetBoolean`: vr slice; result: i32 per vr.
pub const OP_GET_BOOLEAN: u8 = 12;
/// `fmi2GetString`: vr slice; result: a string per vr.
pub const OP_GET_STRING: u8 = 13;
/// `fmi2SetReal`: vr slice + f64 per vr.
pub const OP_SET_REAL: u8 = 20;
/// `fmi2SetInteger`: vr slice + i32 per vr.
pub const OP_SET_INTEGER: u8 = 21;
/// `fmi2SetBoolean`: vr slice + i32 per vr.
pub const OP_SET_BOOLEAN: u8 = 22;
/// `fmi2SetString`: vr slice + a string per vr.
pub const OP_SET_STRING: u8 = 23;
/// `fmi2DoStep`: f64 t, f64 h, u8 noSetFMUStatePriorToCurrentPoint.
pub const OP_DO_STEP: u8 = 30;
/// `fmi2GetRealStatus`: u8 kind (0 DoStepStatus, 1 Pending, 2 LastSuccessfulTime, 3
/// Terminated); result: f64.
pub const OP_GET_REAL_STATUS: u8 = 31;

/// A message the FMU logged: i32 status, instance, category, message.
pub const TAG_LOG: u8 = 1;
/// The result of the request.
pub const TAG_RESULT: u8 = 2;

/// The call returned this raw FMI status.
pub const OUT_STATUS: u8 = 0;
/// The FMU does not export the function.
pub const OUT_NOT_EXPORTED: u8 = 1;
/// The host layer in the worker refused the call (a reason follows).
pub const OUT_REFUSED: u8 = 2;
/// Opening or instantiating failed (a message follows).
pub const OUT_FAILED: u8 = 3;

/// Builds one frame in a reused buffer.
#[derive(Default)]
pub struct Frame {
    buf: Vec<u8>,
}

impl Frame {
    /// Start a new frame whose first byte is `first` (an opcode or a tag).
    #[inline]
    pub fn begin(&mut self, first: u8) -> &mut Self {
        self.buf.clear();
        self.buf.extend_from_slice(&[0; 4]);
        self.buf.push(first);
        self
    }

    /// A byte.
    #[inline]
    pub fn u8(&mut self, x: u8) -> &mut Self {
        self.buf.push(x);
        self
    }

    /// A u32.
    #[inline]
    pub fn u32(&mut self, x: u32) -> &mut Self {
        self.buf.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// An i32.
    #[inline]
    pub fn i32(&mut self, x: i32) -> &mut Self {
        self.buf.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// A u64.
    #[inline]
    pub fn u64(&mut self, x: u64) -> &mut Self {
        self.buf.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// An f64 (bit for bit).
    #[inline]
    pub fn f64(&mut self, x: f64) -> &mut Self {
        self.buf.extend_from_slice(&x.to_le_bytes());
        self
    }

    /// A string.
    #[inline]
    pub fn str(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32);
        self.buf.extend_from_slice(s.as_bytes());
        self
    }

    /// A value-reference slice (count + elements).
    #[inline]
    pub fn vrs(&mut self, vr: &[u32]) -> &mut Self {
        self.u32(vr.len() as u32);
        for &v in vr {
            self.u32(v);
        }
        self
    }

    /// Fill in the length and write the frame with one `write_all`.
    #[inline]
    pub fn send(&mut self, w: &mut impl Write) -> io::Result<()> {
        let len = (self.buf.len() - 4) as u32;
        self.buf[..4].copy_from_slice(&len.to_le_bytes());
        w.write_all(&self.buf)?;
        w.flush()
    }

    /// The frame's bytes after the length, as built so far.
    pub fn body(&self) -> &[u8] {
        &self.buf[4..]
    }
}

/// Read one frame into `buf` (resized, reused). `Ok(false)` at a clean end of input.
pub fn recv(r: &mut impl Read, buf: &mut Vec<u8>) -> io::Result<bool> {
    let mut len = [0u8; 4];
    match r.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(false),
        Err(e) => return Err(e),
    }
    let len = u32::from_le_bytes(len);
    if len == 0 || len > MAX_FRAME {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("frame of {len} bytes (allowed 1 … {MAX_FRAME})"),
        ));
    }
    buf.resize(len as usize, 0);
    r.read_exact(buf)?;
    Ok(true)
}

/// A malformed frame.
#[derive(Debug)]
pub struct Malformed;

/// Reads the fields of one frame.
pub struct Fields<'a> {
    b: &'a [u8],
    p: usize,
}

impl<'a> Fields<'a> {
    /// The fields of `b`.
    #[inline]
    pub fn new(b: &'a [u8]) -> Self {
        Fields { b, p: 0 }
    }

    #[inline]
    fn take(&mut self, n: usize) -> Result<&'a [u8], Malformed> {
        let end = self.p.checked_add(n).ok_or(Malformed)?;
        let s = self.b.get(self.p..end).ok_or(Malformed)?;
        self.p = end;
        Ok(s)
    }

    /// A byte.
    #[inline]
    pub fn u8(&mut self) -> Result<u8, Malformed> {
        Ok(self.take(1)?[0])
    }

    /// A u32.
    #[inline]
    pub fn u32(&mut self) -> Result<u32, Malformed> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().map_err(|_| Malformed)?,
        ))
    }

    /// An i32.
    #[inline]
    pub fn i32(&mut self) -> Result<i32, Malformed> {
        Ok(i32::from_le_bytes(
            self.take(4)?.try_into().map_err(|_| Malformed)?,
        ))
    }

    /// A u64.
    #[inline]
    pub fn u64(&mut self) -> Result<u64, Malformed> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().map_err(|_| Malformed)?,
        ))
    }

    /// An f64.
    #[inline]
    pub fn f64(&mut self) -> Result<f64, Malformed> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().map_err(|_| Malformed)?,
        ))
    }

    /// A string (invalid UTF-8 is refused).
    #[inline]
    pub fn str(&mut self) -> Result<&'a str, Malformed> {
        let n = self.u32()? as usize;
        std::str::from_utf8(self.take(n)?).map_err(|_| Malformed)
    }

    /// A count, checked against the bytes left (each element at least `elem` bytes).
    #[inline]
    pub fn count(&mut self, elem: usize) -> Result<usize, Malformed> {
        let n = self.u32()? as usize;
        if n.saturating_mul(elem) > self.b.len() - self.p {
            return Err(Malformed);
        }
        Ok(n)
    }

    /// A value-reference slice into `out` (cleared, reused).
    #[inline]
    pub fn vrs(&mut self, out: &mut Vec<u32>) -> Result<(), Malformed> {
        let n = self.count(4)?;
        out.clear();
        for _ in 0..n {
            out.push(self.u32()?);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_reads_back() {
        let mut f = Frame::default();
        f.begin(OP_SET_REAL)
            .vrs(&[3, 7])
            .f64(-0.0)
            .f64(f64::NAN)
            .str("ü")
            .i32(-5)
            .u64(u64::MAX);
        let mut bytes = Vec::new();
        f.send(&mut bytes).unwrap();
        let mut buf = Vec::new();
        assert!(recv(&mut bytes.as_slice(), &mut buf).unwrap());
        let mut r = Fields::new(&buf);
        assert_eq!(r.u8().unwrap(), OP_SET_REAL);
        let mut vrs = Vec::new();
        r.vrs(&mut vrs).unwrap();
        assert_eq!(vrs, [3, 7]);
        assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
        assert!(r.f64().unwrap().is_nan());
        assert_eq!(r.str().unwrap(), "ü");
        assert_eq!(r.i32().unwrap(), -5);
        assert_eq!(r.u64().unwrap(), u64::MAX);
        assert!(r.u8().is_err());
    }

    #[test]
    fn bad_lengths_are_refused() {
        let mut buf = Vec::new();
        assert!(!recv(&mut [].as_slice(), &mut buf).unwrap());
        let huge = (MAX_FRAME + 1).to_le_bytes();
        assert!(recv(&mut huge.as_slice(), &mut buf).is_err());
        // A count larger than the bytes that follow.
        let b = [0xff, 0xff, 0xff, 0x0f, 1, 2];
        assert!(Fields::new(&b).count(4).is_err());
        assert!(Fields::new(&[5, 0, 0, 0, b'a']).str().is_err());
    }
}
