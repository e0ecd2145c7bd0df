//! The collector: the one writer of a result file.
//!
//! - [`OutputLock`]: `<out>.lock` holds the writer's pid, so two runs never
//!   append to the same file; a lock left by a dead process is taken over.
//! - [`scan_existing`]: the ids already in a file (streaming: memory is the
//!   set of ids), after cutting a truncated last line.
//! - [`Collector`]: a thread that receives records through a bounded channel,
//!   appends one line each, and flushes whenever the channel is momentarily
//!   empty (so a kill -9 loses at most the jobs in flight), with an fsync
//!   about every second against power loss.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde::Deserialize;

use crate::study::error::StudyError;
use crate::study::plan::JobId;
use crate::study::record::Record;

/// `<out>.lock`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".lock");
    PathBuf::from(s)
}

/// Exclusive right to write one result file; released on drop.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
}

impl OutputLock {
    pub fn acquire(out: &Path) -> Result<OutputLock, StudyError> {
        let path = lock_path(out);
        let me = std::process::id();
        // A few rounds: a stale lock is removed and the creation retried; a
        // lock being written right now (empty) is given a moment.
        for _ in 0..50 {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    writeln!(f, "{me}")
                        .and_then(|_| f.sync_all())
                        .map_err(|e| StudyError::io(format!("writing {}", path.display()), e))?;
                    return Ok(OutputLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let content = std::fs::read_to_string(&path).unwrap_or_default();
                    match content.trim().parse::<u32>() {
                        Ok(pid) if pid == me || process_alive(pid) => {
                            return Err(StudyError::Locked {
                                out: out.to_path_buf(),
                                lock: path,
                                pid,
                            });
                        }
                        Ok(_) => {
                            // Stale: its writer died (kill -9, power loss).
                            let _ = std::fs::remove_file(&path);
                        }
                        Err(_) => {
                            let age = std::fs::metadata(&path)
                                .and_then(|m| m.modified())
                                .ok()
                                .and_then(|t| t.elapsed().ok())
                                .unwrap_or_default();
                            if age > Duration::from_secs(2) {
                                let _ = std::fs::remove_file(&path);
                            } else {
                                std::thread::sleep(Duration::from_millis(50));
                            }
                        }
                    }
                }
                Err(e) => {
                    return Err(StudyError::io(format!("creating {}", path.display()), e));
                }
            }
        }
        Err(StudyError::io(
            format!("acquiring {}", path.display()),
            std::io::Error::other("lock file keeps changing"),
        ))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether a process with this pid runs (a zombie does not count).
#[cfg(target_os = "linux")]
fn process_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // Field 3, after the parenthesised command name, is the state.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_none_or(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

/// Without /proc, a lock is assumed live: delete it by hand if it is not.
#[cfg(not(target_os = "linux"))]
fn process_alive(_pid: u32) -> bool {
    true
}

/// What [`scan_existing`] found in a result file.
#[derive(Debug, Default, Clone)]
pub struct Existing {
    pub ids: HashSet<JobId>,
    /// Complete lines read.
    pub lines: u64,
    /// Bytes of a truncated last line that were cut off.
    pub truncated_bytes: u64,
    /// Complete lines that are not a record (they stay; their job reruns).
    pub unreadable: u64,
}

#[derive(Deserialize)]
struct IdOnly<'a> {
    #[serde(borrow)]
    id: &'a str,
}

/// The id of a line as this crate writes it (`{"id":"<16 hex>",…}`),
/// without parsing the rest; `None` sends the line to the full parser.
fn fast_id(line: &[u8]) -> Option<JobId> {
    const PREFIX: &[u8] = br#"{"id":""#;
    let rest = line.strip_prefix(PREFIX)?;
    if rest.len() < 17 || rest[16] != b'"' || line.last() != Some(&b'}') {
        return None;
    }
    let hex = std::str::from_utf8(&rest[..16]).ok()?;
    hex.parse::<JobId>().ok()
}

/// Reads the ids of a result file line by line and cuts a truncated last
/// line (an interrupted write) so that appending starts on a fresh line.
/// A missing file is an empty one.
pub fn scan_existing(out: &Path) -> Result<Existing, StudyError> {
    let ctx = |what: &str| format!("{what} {}", out.display());
    let file = match OpenOptions::new().read(true).write(true).open(out) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Existing::default()),
        Err(e) => return Err(StudyError::io(ctx("opening"), e)),
    };
    let mut found = Existing::default();
    let mut reader = BufReader::with_capacity(1 << 20, &file);
    let mut line = Vec::with_capacity(1024);
    let mut offset = 0u64;
    loop {
        line.clear();
        let read = reader
            .read_until(b'\n', &mut line)
            .map_err(|e| StudyError::io(ctx("reading"), e))?;
        if read == 0 {
            break;
        }
        if line.last() != Some(&b'\n') {
            found.truncated_bytes = read as u64;
            break;
        }
        offset += read as u64;
        found.lines += 1;
        let body = line.trim_ascii();
        if body.is_empty() {
            continue;
        }
        match fast_id(body).or_else(|| {
            serde_json::from_slice::<IdOnly>(body)
                .ok()
                .and_then(|r| r.id.parse::<JobId>().ok())
        }) {
            Some(id) => {
                found.ids.insert(id);
            }
            None => found.unreadable += 1,
        }
    }
    drop(reader);
    if found.truncated_bytes > 0 {
        file.set_len(offset)
            .map_err(|e| StudyError::io(ctx("truncating"), e))?;
    }
    Ok(found)
}

/// Counts of what the collector wrote.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Written {
    pub ok: u64,
    pub errors: u64,
}

/// The writer thread and the sending end of its channel.
pub struct Collector {
    sender: Option<SyncSender<Record>>,
    handle: Option<JoinHandle<Result<Written, StudyError>>>,
}

/// Records waiting in the channel at most: memory stays flat whatever the
/// plan size, and workers wait if the disk is slow.
const CHANNEL_CAPACITY: usize = 4096;

impl Collector {
    /// Opens `out` for appending (creating it; `truncate` empties it) and
    /// starts the writer. `on_record` runs on the writer thread after each
    /// line (progress).
    pub fn start(
        out: &Path,
        truncate: bool,
        on_record: impl Fn(&Record) + Send + 'static,
    ) -> Result<Collector, StudyError> {
        let mut file = OpenOptions::new()
            .create(true)
            .write(true)
            .truncate(false)
            .open(out)
            .map_err(|e| StudyError::io(format!("opening {}", out.display()), e))?;
        if truncate {
            file.set_len(0)
                .map_err(|e| StudyError::io(format!("truncating {}", out.display()), e))?;
        }
        file.seek(SeekFrom::End(0))
            .map_err(|e| StudyError::io(format!("seeking {}", out.display()), e))?;
        let (sender, receiver) = sync_channel::<Record>(CHANNEL_CAPACITY);
        let name = out.display().to_string();
        let handle = std::thread::Builder::new()
            .name("shellflutter-collector".into())
            .spawn(move || write_loop(file, &name, receiver, on_record))
            .map_err(|e| StudyError::io("starting the collector thread", e))?;
        Ok(Collector {
            sender: Some(sender),
            handle: Some(handle),
        })
    }

    /// A sender for the workers (clone it freely).
    pub fn sender(&self) -> SyncSender<Record> {
        self.sender.clone().expect("collector not finished")
    }

    /// Closes the channel, waits for the last line to be written and synced.
    pub fn finish(mut self) -> Result<Written, StudyError> {
        self.sender.take();
        let handle = self.handle.take().expect("collector finished once");
        handle.join().unwrap_or_else(|_| {
            Err(StudyError::io(
                "collector",
                std::io::Error::other("panicked"),
            ))
        })
    }
}

impl Drop for Collector {
    fn drop(&mut self) {
        self.sender.take();
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn write_loop(
    file: File,
    name: &str,
    receiver: Receiver<Record>,
    on_record: impl Fn(&Record),
) -> Result<Written, StudyError> {
    let io = |e| StudyError::io(format!("writing {name}"), e);
    let mut out = BufWriter::with_capacity(1 << 16, file);
    let mut written = Written::default();
    let mut last_sync = Instant::now();
    let mut dirty = false;
    loop {
        // Flush as soon as nothing more is waiting: one line per write under
        // light load, batches under heavy load.
        let next = if dirty {
            match receiver.try_recv() {
                Ok(r) => Some(r),
                Err(std::sync::mpsc::TryRecvError::Empty) => {
                    out.flush().map_err(io)?;
                    dirty = false;
                    if last_sync.elapsed() > Duration::from_secs(1) {
                        out.get_ref().sync_data().map_err(io)?;
                        last_sync = Instant::now();
                    }
                    continue;
                }
                Err(std::sync::mpsc::TryRecvError::Disconnected) => None,
            }
        } else {
            match receiver.recv_timeout(Duration::from_millis(500)) {
                Ok(r) => Some(r),
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => None,
            }
        };
        let Some(record) = next else { break };
        let mut line = record.to_json();
        line.push(b'\n');
        out.write_all(&line).map_err(io)?;
        dirty = true;
        if record.is_ok() {
            written.ok += 1;
        } else {
            written.errors += 1;
        }
        on_record(&record);
    }
    out.flush().map_err(io)?;
    out.get_ref().sync_data().map_err(io)?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::plan::Job;
    use crate::study::record::Outcome;
    use crate::study::spec::Analysis;

    fn tmp(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("shellflutter-collector-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        let _ = std::fs::remove_file(&p);
        let _ = std::fs::remove_file(lock_path(&p));
        p
    }

    fn record(id: u64) -> Record {
        Record {
            job: Job {
                index: id,
                id: JobId(id),
                n: id as usize,
                pm: 0.0,
                px: 0.0,
                mach: None,
                p_inf: None,
                amplitude: None,
            },
            analysis: Analysis::Modes,
            model: None,
            structure: None,
            outcome: if id.is_multiple_of(2) {
                Outcome::Modes {
                    freqs_hz: vec![1.0, 2.0],
                }
            } else {
                Outcome::Error("boom".into())
            },
        }
    }

    #[test]
    fn lock_excludes_and_stale_lock_is_taken_over() {
        let out = tmp("lock.jsonl");
        let lock = OutputLock::acquire(&out).unwrap();
        assert!(matches!(
            OutputLock::acquire(&out),
            Err(StudyError::Locked { .. })
        ));
        drop(lock);
        assert!(!lock_path(&out).exists());
        // pid 0x7fff_fff0 does not exist.
        std::fs::write(lock_path(&out), "2147483632\n").unwrap();
        let lock = OutputLock::acquire(&out).unwrap();
        let content = std::fs::read_to_string(lock.path()).unwrap();
        assert_eq!(content.trim(), std::process::id().to_string());
    }

    #[test]
    fn writes_lines_and_resume_cuts_truncated_tail() {
        let out = tmp("resume.jsonl");
        let c = Collector::start(&out, true, |_| {}).unwrap();
        let tx = c.sender();
        for id in 0..10 {
            tx.send(record(id)).unwrap();
        }
        drop(tx);
        assert_eq!(c.finish().unwrap(), Written { ok: 5, errors: 5 });
        let full = std::fs::read(&out).unwrap();
        // Simulate a write interrupted mid-line.
        let mut damaged = full.clone();
        damaged.extend_from_slice(br#"{"id":"000000000000000a","analy"#);
        std::fs::write(&out, &damaged).unwrap();
        let e = scan_existing(&out).unwrap();
        assert_eq!(e.lines, 10);
        assert_eq!(e.ids.len(), 10);
        assert!(e.truncated_bytes > 0);
        assert_eq!(std::fs::read(&out).unwrap(), full);
        assert!(scan_existing(&tmp("missing.jsonl")).unwrap().ids.is_empty());
    }

    #[test]
    fn scanning_100k_lines_is_fast() {
        let out = tmp("big.jsonl");
        let mut text = Vec::new();
        for id in 0..100_000u64 {
            let mut r = record(id * 2);
            r.outcome = Outcome::Modes {
                freqs_hz: (1..=10).map(|k| k as f64 * 123.456789).collect(),
            };
            text.extend(r.to_json());
            text.push(b'\n');
        }
        std::fs::write(&out, &text).unwrap();
        let t = Instant::now();
        let e = scan_existing(&out).unwrap();
        let dt = t.elapsed();
        assert_eq!(e.ids.len(), 100_000);
        assert!(dt < Duration::from_secs(1), "{dt:?}");
    }
}
