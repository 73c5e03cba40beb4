//! The CSV written while the run goes on: the stepping loop hands complete rows to a
//! writer thread in chunks, so formatting the numbers runs beside the stepping (on another
//! core) and a crash, a kill or a Ctrl-C loses at most the rows of the last second.
//!
//! The loop copies each recorded row into a chunk (numbers as f64 — exact for the
//! Integers and Booleans too — and Strings into reused buffers) and sends the chunk when
//! it is full or a quarter of a second has passed; the writer formats it (same text as
//! [`crate::output`]), writes it with one `write` of whole lines and flushes, then sends
//! the empty chunk back for reuse. The writer makes [`SPARE`] empty chunks when it starts
//! (while the FMUs initialize), so the loop finds one waiting and allocates nothing: the
//! writer falls a few chunks behind at first (it closes the previous run's CSV after its
//! first chunk) and stays about one behind, so without spares the loop made five or six
//! chunks in the hour, their page faults on its core; with three, two to four.
//!
//! Towards the end of the run the chunks get shorter (each at most as long as the rows
//! still to come, see [`hand_over`]), so the writer formats the tail while the loop still
//! steps, and what is left to format after the last step is at most [`MIN_ROWS`] rows.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

use crate::model::VarType;

/// Rows per chunk.
const CHUNK_ROWS: usize = 2048;
/// Shortest chunk handed over before the last row (the most rows formatted after it).
const MIN_ROWS: usize = 64;
/// Longest time rows wait in the loop before they are handed to the writer.
const MAX_DELAY: Duration = Duration::from_millis(250);
/// Chunks that may wait for the writer before the loop waits for it: 32 (65 536 rows,
/// ~6 MB for ten columns). The writer is not always ahead: closing the previous run's
/// CSV frees its pages (milliseconds), and the two threads share two cores with
/// everything else, so with room for only two chunks the hour's loop waited 0.7–3.6 ms
/// of its 35 ms. Bounded, so a stalled disk costs memory only up to this.
const BACKLOG: usize = 32;

/// Empty chunks the writer makes for the loop when it starts (1 MB for ten columns);
/// with six, the hour's loop makes no chunk of its own beyond the first in 9 runs of 10.
const SPARE: usize = 6;

/// How a column's cells are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Shortest round-trip f64.
    Real,
    /// An integer.
    Integer,
    /// 0 or 1.
    Boolean,
    /// Text (quoted where needed).
    String,
}

impl Kind {
    /// The kind of a variable of type `ty`.
    pub fn of(ty: VarType) -> Kind {
        match ty {
            VarType::Real => Kind::Real,
            VarType::Integer | VarType::Enumeration => Kind::Integer,
            VarType::Boolean => Kind::Boolean,
            VarType::String => Kind::String,
        }
    }
}

/// Rows on their way to the writer. The time and number buffers have the length of a
/// full chunk from the start: a cell is a store at a counter, not a push.
pub struct Chunk {
    rows: usize,
    time: Vec<f64>,
    nums: Vec<f64>,
    nnum: usize,
    strs: Vec<String>,
    nstr: usize,
}

impl Chunk {
    /// An empty chunk for rows of `columns` cells, its memory written once: a fresh
    /// allocation's pages are mapped only at their first write, so the spares the writer
    /// makes while the FMUs initialize cost the loop a page fault every 512 cells when it
    /// first fills them (~255 in the hour, 1–2 µs each here) unless they are written here.
    fn new(columns: usize) -> Chunk {
        Chunk {
            rows: 0,
            time: written(CHUNK_ROWS),
            nums: written(CHUNK_ROWS * columns),
            nnum: 0,
            strs: Vec::new(),
            nstr: 0,
        }
    }

    /// Start a row at time `t`.
    #[inline]
    pub fn begin_row(&mut self, t: f64) {
        self.time[self.rows] = t;
        self.rows += 1;
    }

    /// A numeric cell of the current row.
    #[inline]
    pub fn num(&mut self, x: f64) {
        self.nums[self.nnum] = x;
        self.nnum += 1;
    }

    /// A String cell of the current row (copied into a reused buffer).
    #[inline]
    pub fn text(&mut self, s: &str) {
        if self.nstr < self.strs.len() {
            let b = &mut self.strs[self.nstr];
            b.clear();
            b.push_str(s);
        } else {
            self.strs.push(s.to_owned());
        }
        self.nstr += 1;
    }

    fn clear(&mut self) {
        self.rows = 0;
        self.nnum = 0;
        self.nstr = 0;
    }
}

/// `n` cells, every page written. NaN rather than 0: a zero fill may become a zeroed
/// allocation, whose pages are again mapped only when first written. Cells are written
/// before they are read.
fn written(n: usize) -> Vec<f64> {
    let mut v = Vec::with_capacity(n);
    v.resize(n, f64::NAN);
    v
}

/// The loop's end of the stream.
pub struct Streamer {
    chunk: Chunk,
    to_writer: Option<SyncSender<Chunk>>,
    back: Receiver<Chunk>,
    writer: Option<JoinHandle<std::io::Result<()>>>,
    last_send: Instant,
    path: PathBuf,
    /// Rows of the whole run.
    total_rows: usize,
    /// Cells per row.
    columns: usize,
}

/// Whether a chunk of `rows` rows is handed to the writer when `remaining` rows are still
/// to come: when it is full, or when it is at least [`MIN_ROWS`] long and as long as the
/// rest of the run (chunk lengths halve towards the end, so the last step leaves at most
/// [`MIN_ROWS`] rows to format).
#[inline]
fn hand_over(rows: usize, remaining: usize) -> bool {
    rows >= CHUNK_ROWS || (rows >= MIN_ROWS && rows >= remaining)
}

impl Streamer {
    /// Create `path` (and its folder), write the header and start the writer thread for a
    /// run of `total_rows` rows.
    pub fn start(
        path: &Path,
        names: &[String],
        kinds: Vec<Kind>,
        total_rows: usize,
    ) -> Result<Streamer> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
        }
        // The previous run's CSV is unlinked while still open here, and closed by the writer
        // thread after the first chunk: the kernel then frees its pages (milliseconds for
        // some megabytes) there, beside the stepping, instead of in a truncating create
        // here (or beside the FMUs' initialization).
        let previous = File::open(path).ok();
        if previous.is_some() {
            // Where it cannot be removed, the create below truncates it.
            let _ = std::fs::remove_file(path);
        }
        let file =
            File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        let mut header = String::from("time");
        for n in names {
            header.push(',');
            header.push_str(n);
        }
        header.push('\n');
        w.write_all(header.as_bytes())
            .and_then(|()| w.flush())
            .with_context(|| format!("cannot write {}", path.display()))?;
        let (to_writer, from_loop) = sync_channel::<Chunk>(BACKLOG);
        // Every chunk comes back for reuse: room for all but the loop's current one (those
        // waiting for the writer, the writer's own and its spares).
        let (to_loop, back) = sync_channel::<Chunk>(BACKLOG + 1 + SPARE);
        let writer = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || writer(w, previous, kinds, from_loop, to_loop))
            .context("cannot start the CSV writer thread")?;
        Ok(Streamer {
            chunk: Chunk::new(names.len()),
            columns: names.len(),
            to_writer: Some(to_writer),
            back,
            writer: Some(writer),
            last_send: Instant::now(),
            path: path.to_path_buf(),
            total_rows,
        })
    }

    /// The chunk the current row goes into.
    #[inline]
    pub fn chunk(&mut self) -> &mut Chunk {
        &mut self.chunk
    }

    /// After a row: hand the chunk over when it is full ([`hand_over`]) or old. `k` is
    /// the row index (the clock is read every 64 rows only).
    #[inline]
    pub fn row_done(&mut self, k: usize) {
        if hand_over(self.chunk.rows, self.total_rows.saturating_sub(k + 1))
            || (k.is_multiple_of(64)
                && self.chunk.rows > 0
                && self.last_send.elapsed() >= MAX_DELAY)
        {
            self.send();
        }
    }

    fn send(&mut self) {
        let next = self
            .back
            .try_recv()
            .unwrap_or_else(|_| Chunk::new(self.columns));
        let full = std::mem::replace(&mut self.chunk, next);
        if let Some(tx) = &self.to_writer {
            // A writer that stopped (I/O error) is reported by `finish`.
            let _ = tx.send(full);
        }
        self.last_send = Instant::now();
    }

    /// Send what is left, wait for the writer and report its I/O result.
    pub fn finish(mut self) -> Result<()> {
        if self.chunk.rows > 0 {
            self.send();
        }
        self.to_writer = None;
        match self.writer.take().map(JoinHandle::join) {
            Some(Ok(r)) => r.with_context(|| format!("cannot write {}", self.path.display())),
            Some(Err(_)) => anyhow::bail!("the CSV writer thread panicked"),
            None => Ok(()),
        }
    }
}

/// The writer thread: formats and writes each chunk as it comes; closes `previous` (the
/// unlinked CSV of the previous run) after the first.
fn writer(
    mut w: BufWriter<File>,
    mut previous: Option<File>,
    kinds: Vec<Kind>,
    rx: Receiver<Chunk>,
    back: SyncSender<Chunk>,
) -> std::io::Result<()> {
    for _ in 0..SPARE {
        let _ = back.try_send(Chunk::new(kinds.len()));
    }
    let mut f = crate::output::RealText::new();
    let mut i = itoa::Buffer::new();
    let mut line = Vec::with_capacity(1 << 16);
    for mut c in rx {
        let (mut n, mut s) = (0, 0);
        for r in 0..c.rows {
            f.push(&mut line, c.time[r]);
            for k in &kinds {
                line.push(b',');
                match k {
                    Kind::String => {
                        crate::output::text_cell(&mut line, &c.strs[s]);
                        s += 1;
                    }
                    Kind::Real => {
                        f.push(&mut line, c.nums[n]);
                        n += 1;
                    }
                    Kind::Integer => {
                        line.extend_from_slice(i.format(c.nums[n] as i64).as_bytes());
                        n += 1;
                    }
                    Kind::Boolean => {
                        line.push(if c.nums[n] != 0.0 { b'1' } else { b'0' });
                        n += 1;
                    }
                }
            }
            line.push(b'\n');
        }
        // Whole lines only: a kill leaves every written line complete but possibly the
        // last one cut by the kernel mid-write (rare), never a half-formatted number.
        w.write_all(&line)?;
        w.flush()?;
        line.clear();
        c.clear();
        let _ = back.try_send(c);
        drop(previous.take());
    }
    drop(previous);
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row by row over runs of many lengths: every chunk is at most CHUNK_ROWS long, the
    /// rows left for `finish` are at most MIN_ROWS (or the whole run when it is shorter),
    /// and the tapering costs at most one hand-over per halving from CHUNK_ROWS to MIN_ROWS
    /// (plus one) over the full chunks.
    #[test]
    fn the_tail_left_after_the_last_row_is_short() {
        let halvings = (CHUNK_ROWS / MIN_ROWS).ilog2() as usize;
        for total in [1, 63, 64, 65, 1000, 2047, 2048, 2049, 4096, 5000, 72_001] {
            let (mut rows, mut sends, mut longest) = (0, 0, 0);
            for k in 0..total {
                rows += 1;
                if hand_over(rows, total - (k + 1)) {
                    longest = longest.max(rows);
                    sends += 1;
                    rows = 0;
                }
            }
            assert!(longest <= CHUNK_ROWS, "{total}");
            assert!(rows <= MIN_ROWS.min(total), "{total} rows: {rows} left");
            assert!(
                sends <= total / CHUNK_ROWS + halvings + 2,
                "{total}: {sends} sends"
            );
        }
    }

    /// The streamed CSV of a run of 5000 rows (header, Reals, an Integer, a Boolean, a
    /// String) is the text the one-shot writer (`output`) makes of the same rows, also
    /// where a longer CSV of a previous run was in its place.
    #[test]
    fn the_streamed_csv_is_the_written_csv() {
        use crate::recording::{Column, Recording};
        let n = 5000;
        let time: Vec<f64> = (0..n).map(|k| k as f64 * 0.05).collect();
        let mut text = Column::with_rows(VarType::String, n);
        for k in 0..n {
            text.set_string(k, if k % 700 < 350 { "a" } else { "b, c" });
        }
        let rec = Recording {
            names: vec!["x".into(), "i".into(), "b".into(), "s".into()],
            time: time.clone(),
            columns: vec![
                Column::Real(time.iter().map(|t| (t * 1.3).sin() / 3.0).collect()),
                Column::Integer((0..n).map(|k| k as i32 - 2500).collect()),
                Column::Boolean((0..n).map(|k| k % 3 == 0).collect()),
                text,
            ],
            first: 0,
        };
        let dir = tempfile::tempdir().unwrap();
        let streamed = dir.path().join("streamed.csv");
        std::fs::write(&streamed, "time,old\n0,1\n".repeat(100_000)).unwrap();
        let kinds = vec![Kind::Real, Kind::Integer, Kind::Boolean, Kind::String];
        let mut st = Streamer::start(&streamed, &rec.names, kinds, n).unwrap();
        for k in 0..n {
            let c = st.chunk();
            c.begin_row(rec.time[k]);
            for col in &rec.columns {
                match col {
                    Column::String { .. } => c.text(col.get_str(k).unwrap()),
                    _ => c.num(col.get(k)),
                }
            }
            st.row_done(k);
        }
        st.finish().unwrap();
        let written = dir.path().join("written.csv");
        crate::output::write_csv(&rec, &written).unwrap();
        assert_eq!(
            std::fs::read_to_string(&streamed).unwrap(),
            std::fs::read_to_string(&written).unwrap()
        );
    }
}
