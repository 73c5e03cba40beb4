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
//! payload    bytes    postcard of the layer's part and the model's `Model::State`
//! checksum   u64      FNV-1a 64 of everything before it
//! ```
//! All envelope integers little-endian, `str` = u32 length + UTF-8 bytes. Every read is
//! bounds-checked: truncated, corrupted or foreign bytes give an error, never a panic.

use std::fmt;

use serde::Serialize;
use serde::de::DeserializeOwned;

const MAGIC: &[u8; 8] = b"PRCFMU2\0";
/// Version of the envelope above and of the layer's part of the payload; bump when
/// either changes. 2: a flag says whether the model payload follows (see
/// `api::state`); 3: the payload is postcard (layer part and model state).
pub const LAYER_LAYOUT_VERSION: u32 = 3;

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

/// Appends the envelope's plain data to a byte buffer.
#[derive(Default)]
struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    fn u32(&mut self, x: u32) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }
    fn str(&mut self, s: &str) {
        self.u32(s.len() as u32);
        self.buf.extend_from_slice(s.as_bytes());
    }
    fn bytes(&mut self, b: &[u8]) {
        self.u64(b.len() as u64);
        self.buf.extend_from_slice(b);
    }
}

/// Reads the envelope back, bounds-checked.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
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
    fn u32(&mut self, what: &str) -> Result<u32, StateError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }
    fn u64(&mut self, what: &str) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }
    fn str(&mut self, what: &str) -> Result<&'a str, StateError> {
        let n = self.u32(what)? as usize;
        let b = self.take(n, what)?;
        std::str::from_utf8(b)
            .map_err(|_| StateError(format!("FMU state is corrupted: {what} is not UTF-8")))
    }
    fn bytes(&mut self, what: &str) -> Result<&'a [u8], StateError> {
        let n = self.u64(what)?;
        // A corrupt length is caught here, before anything is allocated.
        let n = usize::try_from(n)
            .map_err(|_| StateError(format!("FMU state is corrupted: {what} length {n}")))?;
        self.take(n, what)
    }
    fn finish(&self, what: &str) -> Result<(), StateError> {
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

/// Encode a payload (postcard: deterministic, f64 as exact IEEE bits, lengths as
/// varints).
pub fn encode<T: Serialize>(payload: &T) -> Vec<u8> {
    // Serializing plain data into a Vec cannot fail: postcard errors only on a full
    // fixed buffer or on types it cannot represent (none in a state).
    postcard::to_allocvec(payload).expect("postcard encodes plain data into a Vec")
}

/// Decode a payload written by [`encode`]; every byte must be used. Memory stays bounded
/// by the payload size: a sequence whose claimed length exceeds the bytes left is not
/// preallocated (postcard gives serde no size hint then), so a corrupt length fails at
/// the end of the data instead of allocating.
pub fn decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, StateError> {
    let (value, rest) = postcard::take_from_bytes(payload).map_err(|e| {
        StateError(format!(
            "FMU state is corrupted: the payload does not decode ({e})"
        ))
    })?;
    if !rest.is_empty() {
        return Err(StateError(format!(
            "FMU state is corrupted: {} unexpected bytes after the payload",
            rest.len()
        )));
    }
    Ok(value)
}

/// Wrap a model payload in the envelope.
pub fn seal(model_identifier: &str, guid: &str, model_version: u32, payload: &[u8]) -> Vec<u8> {
    let mut w = Writer::default();
    w.buf.extend_from_slice(MAGIC);
    w.u32(LAYER_LAYOUT_VERSION);
    w.str(model_identifier);
    w.str(guid);
    w.u32(model_version);
    w.bytes(payload);
    let sum = fnv1a64(&w.buf);
    w.u64(sum);
    w.buf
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
    let mut r = Reader {
        data: &data[MAGIC.len()..],
        pos: 0,
    };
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

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Sample {
        a: f64,
        v: Vec<f64>,
        s: String,
        b: bool,
    }

    fn sample_value() -> Sample {
        Sample {
            a: 1.5,
            v: vec![1.0, -2.0, f64::MIN_POSITIVE],
            s: "héllo".into(),
            b: true,
        }
    }

    fn sample() -> Vec<u8> {
        seal("M", "{g}", 3, &encode(&sample_value()))
    }

    #[test]
    fn round_trip() {
        let data = sample();
        let p = open(&data, "M", "{g}", 3).unwrap();
        assert_eq!(decode::<Sample>(p).unwrap(), sample_value());
    }

    #[test]
    fn payloads_with_extra_or_missing_bytes_or_huge_lengths_are_errors() {
        let p = encode(&sample_value());
        let mut longer = p.clone();
        longer.push(0);
        assert!(
            decode::<Sample>(&longer)
                .unwrap_err()
                .0
                .contains("unexpected bytes")
        );
        for n in 0..p.len() {
            assert!(decode::<Sample>(&p[..n]).is_err(), "truncated at {n}");
        }
        // A claimed length of u64::MAX / 2 values: refused without allocating.
        let mut huge = vec![0u8; 8];
        huge.extend_from_slice(&[0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x3f]);
        assert!(decode::<Sample>(&huge).is_err());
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
