//! The CSV stream's chunks arrive in the stepping loop with their memory mapped: filling
//! them takes no page fault on the loop's thread (the first chunk is made when the stream
//! starts, the spares by the writer while the FMUs would initialize). A test binary of its
//! own, so that no other test's freed memory is handed out again (which would hide the
//! faults of fresh allocations).

#![forbid(unsafe_code)]

use cosim::stream::{Kind, Streamer};

/// This thread's minor page faults so far (`/proc/thread-self/stat`, field 10).
#[cfg(target_os = "linux")]
fn minor_faults() -> u64 {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
    // The fields after the command name (which may hold spaces) start at field 3.
    let after = stat.rsplit_once(')').unwrap().1;
    after.split_whitespace().nth(7).unwrap().parse().unwrap()
}

/// Two full chunks of rows of ten Real columns (44 pages each) in a run of three: the first
/// chunk is the stream's own, the second one of the writer's spares. With chunks made as
/// zeroed allocations, whose pages are mapped at their first write, this thread took 88
/// faults here; now it takes none beyond the odd one of the channel's bookkeeping.
#[cfg(target_os = "linux")]
#[test]
fn filling_the_chunks_maps_no_page_in_the_loop() {
    let dir = tempfile::tempdir().unwrap();
    let columns = 10;
    let names: Vec<String> = (0..columns).map(|j| format!("c{j}")).collect();
    let (rows, filled) = (3 * 2048, 2 * 2048);
    let mut st = Streamer::start(
        &dir.path().join("out.csv"),
        &names,
        vec![Kind::Real; columns],
        rows,
    )
    .unwrap();
    // The writer makes its spare chunks when it starts; give it the time the FMUs'
    // initialization gives it in a run.
    std::thread::sleep(std::time::Duration::from_millis(100));
    let before = minor_faults();
    // Two hand-overs, each taking a spare (the run's last third would taper into more
    // hand-overs than there are spares).
    for k in 0..filled {
        let c = st.chunk();
        c.begin_row(k as f64 * 0.05);
        for j in 0..columns {
            c.num((k * columns + j) as f64);
        }
        st.row_done(k);
    }
    let faults = minor_faults() - before;
    st.finish().unwrap();
    assert!(faults <= 8, "{faults} page faults while filling the chunks");
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    assert_eq!(text.lines().count(), filled + 1);
}
