//! Byte format of serialized FMU states.
//!
//! ```text
//! magic      8 bytes  "PRCFMU2\0"
//! layout     u32      LAYER_LAYOUT_VERSION (this envelope and the layer's part of the
//!                     payload: FMI state, times, values, model flag)
//! model id   str      modelIdentifier
//! guid       str      the model's GUID (variable table)
//! version    u32      the model's STATE_VERSION (its payload layout)
//! length     u64      payload length
//! payload    bytes
//! checksum   u64      FNV-1a 64 of everything before it
//! ```
//! All integers little-endian, `str` = u32 length + UTF-8 bytes, f64 as IEEE bits. Every
//! read is bounds-checked: truncated, corrupted or foreign bytes give an error, never a
//! panic.

use std::fmt;

const MAGIC: &[u8; 8] = b"PRCFMU2\0";
/// Version of the envelope above and of the layer's part of the payload; bump when
/// either changes. 2: a flag says whether the model payload follows (see
/// `api::model_is_live`).
pub const LAYER_LAYOUT_VERSION: u32 = 2;

/// Why bytes could not be read back as an FMU state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateError(pub String);

impl fmt::Display for StateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StateError {}

/// FNV-1a, 64 bit.
pub fn fnv1a64(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Appends plain data to a byte buffer.
#[derive(Default)]
pub struct StateWriter {
    buf: Vec<u8>,
}

impl StateWriter {
    /// An empty writer.
    pub fn new() -> Self {
        Self::default()
    }
    /// Append a u8.
    pub fn u8(&mut self, x: u8) {
        self.buf.push(x);
    }
    /// Append a bool.
    pub fn bool(&mut self, x: bool) {
        self.buf.push(u8::from(x));
    }
    /// Append a u32.
    pub fn u32(&mut self, x: u32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    /// Append an i32.
    pub fn i32(&mut self, x: i32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    /// Append a u64.
    pub fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    /// Append an f64 (exact bits).
    pub fn f64(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    /// Append a length-prefixed slice of f64.
    pub fn f64s(&mut self, xs: &[f64]) {
        self.u64(xs.len() as u64);
        for &x in xs {
            self.f64(x);
        }
    }
    /// Append a length-prefixed string.
    pub fn str(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.buf.extend_from_slice(s.as_bytes());
    }
    /// Append raw bytes with a length prefix.
    pub fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.buf.extend_from_slice(b);
    }
    /// The bytes written so far.
    pub fn into_inner(self) -> Vec<u8> {
        self.buf
    }
}

/// Reads plain data back, bounds-checked.
pub struct StateReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> StateReader<'a> {
    /// A reader over `data`.
    pub fn new(data: &'a [u8]) -> Self {
        StateReader { data, pos: 0 }
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], StateError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len());
        match end {
            Some(end) => {
                let s = &self.data[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(StateError(format!(
                "FMU state is truncated: {what} needs {n} bytes at offset {}, only {} left",
                self.pos,
                self.data.len() - self.pos
            ))),
        }
    }
    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], StateError> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }
    /// Read a u8.
    pub fn u8(&mut self, what: &str) -> Result<u8, StateError> {
        Ok(self.array::<1>(what)?[0])
    }
    /// Read a bool (0 or 1; anything else is corruption).
    pub fn bool(&mut self, what: &str) -> Result<bool, StateError> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            x => Err(StateError(format!(
                "FMU state is corrupted: {what} = {x} is not a boolean"
            ))),
        }
    }
    /// Read a u32.
    pub fn u32(&mut self, what: &str) -> Result<u32, StateError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    /// Read an i32.
    pub fn i32(&mut self, what: &str) -> Result<i32, StateError> {
        Ok(i32::from_le_bytes(self.array(what)?))
    }
    /// Read a u64.
    pub fn u64(&mut self, what: &str) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    /// Read an f64.
    pub fn f64(&mut self, what: &str) -> Result<f64, StateError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    /// Read a length-prefixed f64 slice into `out`, whose length must match.
    pub fn f64s_into(&mut self, out: &mut [f64], what: &str) -> Result<(), StateError> {
        let n = self.u64(what)?;
        if n != out.len() as u64 {
            return Err(StateError(format!(
                "FMU state does not fit this instance: {what} has {n} values, expected {}",
                out.len()
            )));
        }
        for x in out.iter_mut() {
            *x = self.f64(what)?;
        }
        Ok(())
    }
    /// Read a length-prefixed f64 vector of any length up to `max`.
    pub fn f64_vec(&mut self, max: usize, what: &str) -> Result<Vec<f64>, StateError> {
        let n = self.u64(what)?;
        if n > max as u64 || n.saturating_mul(8) > (self.data.len() - self.pos) as u64 {
            return Err(StateError(format!(
                "FMU state is corrupted: {what} claims {n} values"
            )));
        }
        (0..n).map(|_| self.f64(what)).collect()
    }
    /// Read a length-prefixed string.
    pub fn str(&mut self, what: &str) -> Result<&'a str, StateError> {
        let n = self.u32(what)? as usize;
        let b = self.take(n, what)?;
        std::str::from_utf8(b)
            .map_err(|_| StateError(format!("FMU state is corrupted: {what} is not UTF-8")))
    }
    /// Read length-prefixed raw bytes.
    pub fn bytes(&mut self, what: &str) -> Result<&'a [u8], StateError> {
        let n = self.u64(what)?;
        let n = usize::try_from(n)
            .map_err(|_| StateError(format!("FMU state is corrupted: {what} length {n}")))?;
        self.take(n, what)
    }
    /// Whether everything was read.
    pub fn finish(&self, what: &str) -> Result<(), StateError> {
        if self.pos == self.data.len() {
            Ok(())
        } else {
            Err(StateError(format!(
                "FMU state is corrupted: {} unexpected bytes after {what}",
                self.data.len() - self.pos
            )))
        }
    }
}

/// Wrap a model payload in the envelope.
pub fn seal(model_identifier: &str, guid: &str, model_version: u32, payload: &[u8]) -> Vec<u8> {
    let mut w = StateWriter::new();
    w.buf.extend_from_slice(MAGIC);
    w.u32(LAYER_LAYOUT_VERSION);
    w.str(model_identifier);
    w.str(guid);
    w.u32(model_version);
    w.bytes(payload);
    let sum = fnv1a64(&w.buf);
    w.u64(sum);
    w.into_inner()
}

/// Check the envelope and return the payload.
pub fn open<'a>(
    data: &'a [u8],
    model_identifier: &str,
    guid: &str,
    model_version: u32,
) -> Result<&'a [u8], StateError> {
    if data.len() < MAGIC.len() || &data[..MAGIC.len()] != MAGIC {
        return Err(StateError(
            "these bytes are not a serialized prc-fmu FMU state (bad magic number)".into(),
        ));
    }
    if data.len() < MAGIC.len() + 8 {
        return Err(StateError(
            "FMU state is truncated (no room for a checksum)".into(),
        ));
    }
    let mut r = StateReader::new(&data[MAGIC.len()..]);
    let layout = r.u32("layout version")?;
    if layout != LAYER_LAYOUT_VERSION {
        return Err(StateError(format!(
            "FMU state envelope has layout version {layout}; this build reads version {LAYER_LAYOUT_VERSION}"
        )));
    }
    let id = r.str("model identifier")?;
    if id != model_identifier {
        return Err(StateError(format!(
            "FMU state was saved by model '{id}', this is '{model_identifier}'"
        )));
    }
    let g = r.str("GUID")?;
    if g != guid {
        return Err(StateError(format!(
            "FMU state was saved by an FMU with GUID {g}; this FMU has GUID {guid} (different variables)"
        )));
    }
    let v = r.u32("state version")?;
    if v != model_version {
        return Err(StateError(format!(
            "FMU state has {model_identifier} state layout version {v}; this build reads version {model_version}"
        )));
    }
    let payload = r.bytes("payload")?;
    let body_len = MAGIC.len() + r.pos;
    let stored = r.u64("checksum")?;
    r.finish("the checksum")?;
    if fnv1a64(&data[..body_len]) != stored {
        return Err(StateError(
            "FMU state is corrupted (checksum mismatch)".into(),
        ));
    }
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<u8> {
        let mut w = StateWriter::new();
        w.f64(1.5);
        w.f64s(&[1.0, -2.0, f64::MIN_POSITIVE]);
        w.str("héllo");
        w.bool(true);
        seal("M", "{g}", 3, &w.into_inner())
    }

    #[test]
    fn round_trip() {
        let data = sample();
        let p = open(&data, "M", "{g}", 3).unwrap();
        let mut r = StateReader::new(p);
        assert_eq!(r.f64("a").unwrap(), 1.5);
        let mut v = [0.0; 3];
        r.f64s_into(&mut v, "v").unwrap();
        assert_eq!(v, [1.0, -2.0, f64::MIN_POSITIVE]);
        assert_eq!(r.str("s").unwrap(), "héllo");
        assert!(r.bool("b").unwrap());
        r.finish("all").unwrap();
    }

    #[test]
    fn every_truncation_and_bit_flip_is_an_error() {
        let data = sample();
        for n in 0..data.len() {
            assert!(open(&data[..n], "M", "{g}", 3).is_err(), "truncated at {n}");
        }
        for i in 0..data.len() {
            let mut d = data.clone();
            d[i] ^= 0x10;
            assert!(open(&d, "M", "{g}", 3).is_err(), "flip at {i}");
        }
    }

    #[test]
    fn foreign_states_are_named() {
        let data = sample();
        assert!(
            open(&data, "Other", "{g}", 3)
                .unwrap_err()
                .0
                .contains("saved by model 'M'")
        );
        assert!(open(&data, "M", "{h}", 3).unwrap_err().0.contains("GUID"));
        assert!(
            open(&data, "M", "{g}", 4)
                .unwrap_err()
                .0
                .contains("layout version 3")
        );
        assert!(
            open(b"garbage!garbage!", "M", "{g}", 3)
                .unwrap_err()
                .0
                .contains("magic")
        );
    }
}
