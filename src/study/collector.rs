//! The collector: the one writer of a result file.
//!
//! - [`check_ours`]: an `--out` that exists must be a result file (a study
//!   file, a meta, a lock or any other text is refused, untouched).
//! - [`OutputLock`]: OS advisory locks (`flock`, through std's
//!   `File::try_lock`) on the output file itself and on `<out>.lock`, held
//!   for the whole run, so two runs never append to the same file: deleting
//!   the lock file does not let a second writer in, since the output's own
//!   lock holds. The OS releases both when its process ends, however it
//!   ends: no stale locks. The lock file's text (pid, host) is for people.
//! - [`scan_existing`]: every line parsed and verified (streaming: memory is
//!   the set of ids), after cutting a truncated last line; [`move_aside`]
//!   moves the lines that are not records of the plan to `<out>.rejected`.
//! - [`Collector`]: a thread that receives records through a bounded channel,
//!   appends one line each (with the short plan hash), and writes whenever
//!   the channel is momentarily empty (so a kill -9 loses at most the jobs in
//!   flight), with an fsync about every second against power loss. A failed
//!   write (disk full, file-size limit) cuts the file after its last complete
//!   line and stops the run: what is on file stays resumable.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::study::error::StudyError;
use crate::study::line::LineFault;
use crate::study::plan::JobId;
use crate::study::record::Record;
use crate::study::side_file::{
    append_side_file, create_side_file, open_side_file, side_file_error,
};

/// `<out>.lock`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".lock");
    PathBuf::from(s)
}

/// Exclusive right to write one result file: OS locks on the output itself
/// (created empty if missing) and on `<out>.lock`, released on drop (and by
/// the OS when the process dies).
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    /// Holds the lock; closed (unlocked) after the file is removed.
    _file: File,
    /// Holds the lock on the output file itself.
    output: File,
}

impl OutputLock {
    /// Takes the locks, or fails at once with [`StudyError::Locked`] naming
    /// the lock file and what its holder wrote there.
    pub fn acquire(out: &Path) -> Result<OutputLock, StudyError> {
        let path = lock_path(out);
        let io = |what: &str, e| StudyError::io(format!("{what} {}", path.display()), e);
        // The lock file first, its text (pid, host) next, the output last:
        // a run refused at the lock file finds the holder's text there (or
        // within the moment it takes to write it), and a run refused at the
        // output holds a lock file of its own, so the holder's was deleted.
        // A holder removes its lock file before it unlocks: a run that opened
        // the old file just then locks an unlinked file, sees it, and retries.
        // Never through a link planted at the name (it would write the lock
        // text into the link's target).
        for _ in 0..100 {
            let mut file = match open_side_file(&path, true) {
                Ok(f) => f,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                    match create_side_file(&path) {
                        Ok(f) => f,
                        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                        Err(e) => return Err(side_file_error(&path, e)),
                    }
                }
                Err(e) => return Err(side_file_error(&path, e)),
            };
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    return Err(StudyError::Locked {
                        out: out.to_path_buf(),
                        holder: holder_line(&path),
                        lock: path.clone(),
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(io("locking", e)),
            }
            if !still_linked(&file, &path) {
                continue;
            }
            // For people only, so a failure to write it (disk full) is no error.
            let _ = file.set_len(0).and_then(|_| {
                writeln!(
                    file,
                    "pid {} on host {}, since {} (an OS lock, held while that process runs)",
                    std::process::id(),
                    hostname(),
                    crate::study::provenance::utc_now()
                )
            });
            let lock = OutputLock {
                path,
                _file: file,
                output: Self::lock_output(out)?,
            };
            return match lock.output.try_lock() {
                Ok(()) => Ok(lock),
                // Dropping `lock` removes the lock file this run made.
                Err(std::fs::TryLockError::WouldBlock) => Err(StudyError::Locked {
                    out: out.to_path_buf(),
                    holder: format!(
                        "{} was deleted: the lock on {} itself holds",
                        lock.path.display(),
                        out.display()
                    ),
                    lock: lock.path.clone(),
                }),
                Err(std::fs::TryLockError::Error(e)) => {
                    Err(StudyError::io(format!("locking {}", out.display()), e))
                }
            };
        }
        Err(io(
            "locking",
            std::io::Error::other("the lock file keeps being replaced"),
        ))
    }

    /// The output itself, opened (created if missing) for its lock, never
    /// through a link at its name.
    fn lock_output(out: &Path) -> Result<File, StudyError> {
        use std::os::unix::fs::OpenOptionsExt;
        OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(out)
            .map_err(|e| match e.raw_os_error() {
                Some(libc::ELOOP) => StudyError::NotResults {
                    out: out.to_path_buf(),
                    reason: "it is a symbolic link: give the file itself as --out".to_string(),
                },
                _ => StudyError::io(format!("opening {}", out.display()), e),
            })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether `out` is still the file this lock holds (not deleted or
    /// replaced since).
    pub fn holds(&self, out: &Path) -> bool {
        still_linked(&self.output, out)
    }
}

/// Bytes of an existing output read to tell whether it is a result file.
const SNIFF_BYTES: usize = 1 << 16;

/// Refuses an output whose name ends in one of `suffixes` (`(suffix, what
/// a file of that name is)`): the names of other files this program keeps.
pub fn refuse_suffixes(out: &Path, suffixes: &[(&str, &str)]) -> Result<(), StudyError> {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    match suffixes.iter().find(|(suffix, _)| name.ends_with(suffix)) {
        Some((suffix, what)) => Err(StudyError::NotResults {
            out: out.to_path_buf(),
            reason: format!("its name ends in {suffix}: {what}"),
        }),
        None => Ok(()),
    }
}

/// Refuses an `--out` that is not a result file, before anything touches
/// it: the names of this program's side files (`.meta.json`, `.lock`,
/// `.rejected`) and of study files (`.toml`), and an existing non-empty
/// file that has no meta beside it and whose first 64 KiB hold no record
/// line (a study file, a meta, a log). A file with its meta beside it is
/// ours, however damaged its lines (resume repairs them).
pub fn check_ours(out: &Path) -> Result<(), StudyError> {
    let refuse = |reason: String| StudyError::NotResults {
        out: out.to_path_buf(),
        reason,
    };
    refuse_suffixes(
        out,
        &[
            (".meta.json", "the meta file of another output"),
            (".lock", "the lock file of another output"),
            (".rejected", "the rejected lines of another output"),
            (".toml", "a study file's name"),
        ],
    )?;
    // An alias of a file (a link, a second hard link) would have its own
    // meta, lock and rejected lines beside it, not those of the file.
    if let Ok(m) = std::fs::symlink_metadata(out) {
        if m.file_type().is_symlink() {
            let target = std::fs::read_link(out)
                .map(|t| t.display().to_string())
                .unwrap_or_else(|_| "?".to_string());
            return Err(refuse(format!(
                "it is a symbolic link (to {target}): give the file itself as --out, so that \
                 its meta, lock and rejected lines are the ones beside it"
            )));
        }
        use std::os::unix::fs::MetadataExt;
        if m.is_file() && m.nlink() > 1 {
            return Err(refuse(format!(
                "it has {} names (hard links): its meta, lock and rejected lines would be \
                 those beside this name only; write to one name (remove the other links)",
                m.nlink()
            )));
        }
    }
    let mut file = match File::open(out) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        // A directory or an unreadable file: the caller's checks say why.
        Err(_) => return Ok(()),
    };
    if let crate::study::provenance::MetaFile::Found(_) = crate::study::provenance::read_meta(out)?
    {
        return Ok(());
    }
    let mut head = Vec::with_capacity(SNIFF_BYTES);
    use std::io::Read;
    (&mut file)
        .take(SNIFF_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|e| StudyError::io(format!("reading {}", out.display()), e))?;
    if head.trim_ascii().is_empty() {
        return Ok(());
    }
    let is_record = |l: &[u8]| crate::study::line::JobFields::parse(l.trim_ascii(), false).is_ok();
    if head.split(|&b| b == b'\n').any(is_record) {
        return Ok(());
    }
    Err(refuse(
        "it exists, has no meta beside it, and holds no result line (not a file `run` wrote)"
            .to_string(),
    ))
}

/// What the holder of the lock at `path` wrote there. A run that has just
/// taken the lock writes its line a moment later, so an empty file is read
/// again for up to a second before it is reported as such.
fn holder_line(path: &Path) -> String {
    for _ in 0..100 {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        if !text.trim().is_empty() {
            return text.trim().to_string();
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    "its holder has not written its pid".to_string()
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still locked (the lock goes with the descriptor),
        // and only if the name is still this file.
        if still_linked(&self._file, &self.path) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Whether the locked file is still the one at `path`.
#[cfg(unix)]
fn still_linked(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn still_linked(_file: &File, path: &Path) -> bool {
    path.exists()
}

fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".to_string())
}

/// What [`scan_existing`] found in a result file.
#[derive(Debug, Default, Clone)]
pub struct Existing {
    /// The jobs whose records were read and verified.
    pub ids: HashSet<JobId>,
    /// The plan index of each of them (what `classify` gave), in file order.
    pub indices: Vec<u64>,
    /// Complete lines read.
    pub lines: u64,
    /// Bytes of a truncated last line that were cut off.
    pub truncated_bytes: u64,
    /// Complete lines that are not records of the plan, in file order.
    pub rejected: Vec<RejectedLine>,
}

/// A line that is not a record of the plan: where it was and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RejectedLine {
    /// 1-based line number in the file as scanned.
    pub line: u64,
    pub offset: u64,
    /// Bytes, with the newline.
    pub len: u64,
    pub fault: LineFault,
}

/// `<out>.rejected`: where lines that are not records go (appended).
pub fn rejected_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".rejected");
    PathBuf::from(s)
}

/// Reads a result file line by line, classifying each complete line with
/// `classify` (the job it is a record of and its plan index, or why it is
/// none; a second
/// record of a job is a [`LineFault::Duplicate`]), and cuts a truncated
/// last line (an interrupted write) so that appending starts on a fresh
/// line. A missing file is an empty one. Nothing else is changed: see
/// [`move_aside`].
pub fn scan_existing(
    out: &Path,
    mut classify: impl FnMut(&[u8]) -> Result<(JobId, u64), LineFault>,
) -> Result<Existing, StudyError> {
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
        found.lines += 1;
        let body = line.trim_ascii();
        if !body.is_empty() {
            let verdict = classify(body).and_then(|(id, index)| {
                if found.ids.insert(id) {
                    found.indices.push(index);
                    Ok(())
                } else {
                    Err(LineFault::Duplicate(id))
                }
            });
            if let Err(fault) = verdict {
                found.rejected.push(RejectedLine {
                    line: found.lines,
                    offset,
                    len: read as u64,
                    fault,
                });
            }
        }
        offset += read as u64;
    }
    drop(reader);
    if found.truncated_bytes > 0 {
        file.set_len(offset)
            .map_err(|e| StudyError::io(ctx("truncating"), e))?;
    }
    Ok(found)
}

/// Whether any line of `out` ends in a seal (a missing file has none):
/// the file was written, at least in part, by a version that seals.
pub fn any_sealed_line(out: &Path) -> Result<bool, StudyError> {
    let file = match File::open(out) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(false),
        Err(e) => return Err(StudyError::io(format!("opening {}", out.display()), e)),
    };
    let mut reader = BufReader::with_capacity(1 << 20, file);
    let mut line = Vec::with_capacity(1024);
    loop {
        line.clear();
        let read = reader
            .read_until(b'\n', &mut line)
            .map_err(|e| StudyError::io(format!("reading {}", out.display()), e))?;
        if read == 0 {
            return Ok(false);
        }
        if crate::study::line::carries_seal(line.trim_ascii()) {
            return Ok(true);
        }
    }
}

/// Moves the rejected lines of `out` aside: appends them, as they were, to
/// `<out>.rejected` (synced before anything else changes), then removes
/// them from `out` in place, copying the kept bytes forward (the file keeps
/// its inode, and with it the writer's lock). A crash part-way leaves every
/// record in `out` at least once (the copies are moved aside as duplicates
/// by the next scan), and never deletes a line.
pub fn move_aside(out: &Path, rejected: &[RejectedLine]) -> Result<(), StudyError> {
    use std::os::unix::fs::FileExt;
    if rejected.is_empty() {
        return Ok(());
    }
    let aside = rejected_path(out);
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .open(out)
        .map_err(|e| StudyError::io(format!("opening {}", out.display()), e))?;
    let read_at = |offset: u64, len: u64| -> Result<Vec<u8>, StudyError> {
        let mut buf = vec![0u8; len as usize];
        file.read_exact_at(&mut buf, offset)
            .map_err(|e| StudyError::io(format!("reading {}", out.display()), e))?;
        Ok(buf)
    };
    let mut text = Vec::new();
    for r in rejected {
        text.extend(read_at(r.offset, r.len)?);
    }
    let io = |what: &str, e| StudyError::io(format!("{what} {}", aside.display()), e);
    let mut side = append_side_file(&aside).map_err(|e| side_file_error(&aside, e))?;
    side.write_all(&text).map_err(|e| io("writing", e))?;
    side.sync_all().map_err(|e| io("syncing", e))?;

    let total = file
        .metadata()
        .map_err(|e| StudyError::io(format!("reading {}", out.display()), e))?
        .len();
    let werr = |e| StudyError::io(format!("rewriting {}", out.display()), e);
    let mut write = rejected[0].offset;
    let mut gaps = rejected.iter().peekable();
    while let Some(gap) = gaps.next() {
        let keep_from = gap.offset + gap.len;
        let keep_to = gaps.peek().map_or(total, |g| g.offset);
        let mut at = keep_from;
        while at < keep_to {
            let chunk = read_at(at, (keep_to - at).min(1 << 20))?;
            file.write_all_at(&chunk, write).map_err(werr)?;
            write += chunk.len() as u64;
            at += chunk.len() as u64;
        }
    }
    file.set_len(write).map_err(werr)?;
    file.sync_all().map_err(werr)?;
    Ok(())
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
    stop: Arc<AtomicBool>,
}

/// Records waiting in the channel at most: memory stays flat whatever the
/// plan size, and workers wait if the disk is slow.
const CHANNEL_CAPACITY: usize = 4096;

/// Bytes gathered before a write even while records keep coming.
const BATCH_BYTES: usize = 1 << 16;

impl Collector {
    /// Opens `out` for appending (creating it; `truncate` empties it) and
    /// starts the writer; `lines_on_file`: the lines `out` holds (for the
    /// count of those lost if it is cut under the run). Each line gets `plan` (the short plan hash) after
    /// its id. `on_record` runs on the writer thread after each line
    /// (progress).
    pub fn start(
        out: &Path,
        truncate: bool,
        lines_on_file: u64,
        plan: Option<String>,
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
        let len = file
            .seek(SeekFrom::End(0))
            .map_err(|e| StudyError::io(format!("seeking {}", out.display()), e))?;
        let (sender, receiver) = sync_channel::<Record>(CHANNEL_CAPACITY);
        let stop = Arc::new(AtomicBool::new(false));
        let writer = LineWriter {
            file,
            buf: Vec::with_capacity(BATCH_BYTES * 2),
            len,
            lines: 0,
            lines_before: if truncate { 0 } else { lines_on_file },
            shrunk: None,
        };
        let path = out.to_path_buf();
        let stop_in_writer = stop.clone();
        let handle = std::thread::Builder::new()
            .name("shellflutter-collector".into())
            .spawn(move || {
                write_loop(
                    writer,
                    &path,
                    plan.as_deref(),
                    receiver,
                    &stop_in_writer,
                    on_record,
                )
            })
            .map_err(|e| StudyError::io("starting the collector thread", e))?;
        Ok(Collector {
            sender: Some(sender),
            handle: Some(handle),
            stop,
        })
    }

    /// A sender for the workers (clone it freely).
    pub fn sender(&self) -> SyncSender<Record> {
        self.sender.clone().expect("collector not finished")
    }

    /// Makes the writer stop after the line it is writing, dropping the
    /// records still in the channel ([`Collector::finish`] then writes out
    /// and syncs what it took).
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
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

/// Appends complete lines, gathered in a batch; knows exactly how many
/// bytes reached the file, so that a failed write can be cut back to the
/// last complete line.
struct LineWriter {
    file: File,
    buf: Vec<u8>,
    /// Bytes on file: whole lines only.
    len: u64,
    /// Lines this writer put on file.
    lines: u64,
    /// Lines on file when it started.
    lines_before: u64,
    /// Set when the file was found shorter than what was written to it
    /// (bytes written, bytes found): cut under the run.
    shrunk: Option<(u64, u64)>,
}

impl LineWriter {
    fn push(&mut self, line: &[u8]) -> std::io::Result<()> {
        self.buf.extend_from_slice(line);
        if self.buf.len() >= BATCH_BYTES {
            self.write_out()?;
        }
        Ok(())
    }

    /// Writes the batch. On an error (ENOSPC, EFBIG, EIO) part of it may be
    /// on file: the file is cut after the last complete line of that part.
    fn write_out(&mut self) -> std::io::Result<()> {
        // A file cut under the run (logrotate's copytruncate, `: > out`)
        // would get this batch past its new end, after a hole of NUL bytes,
        // and the lost lines would go unnoticed: stop instead.
        let on_file = self.file.metadata()?.len();
        if on_file < self.len {
            self.shrunk = Some((self.len, on_file));
            return Err(std::io::Error::other("the file was cut under the run"));
        }
        let mut done = 0;
        while done < self.buf.len() {
            match self.file.write(&self.buf[done..]) {
                Ok(0) => return Err(self.cut(done, std::io::ErrorKind::WriteZero.into())),
                Ok(k) => done += k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(self.cut(done, e)),
            }
        }
        self.lines += self.buf.iter().filter(|&&b| b == b'\n').count() as u64;
        self.len += done as u64;
        self.buf.clear();
        Ok(())
    }

    fn cut(&mut self, done: usize, e: std::io::Error) -> std::io::Error {
        let part = &self.buf[..done];
        let keep = part.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        self.lines += part[..keep].iter().filter(|&&b| b == b'\n').count() as u64;
        self.len += keep as u64;
        self.buf.clear();
        match self.file.set_len(self.len) {
            Ok(()) => e,
            Err(t) => std::io::Error::new(
                e.kind(),
                format!("{e}; cutting the torn line also failed ({t}): the next run cuts it"),
            ),
        }
    }

    fn sync(&mut self) -> std::io::Result<()> {
        self.file.sync_data()
    }

    /// Fails if `path` is no longer this file (deleted or replaced under
    /// the run): its lines would be lost with the unlinked file.
    fn check_linked(&self, path: &Path) -> Result<(), StudyError> {
        if still_linked(&self.file, path) {
            Ok(())
        } else {
            Err(StudyError::OutputReplaced {
                out: path.to_path_buf(),
                lines: self.lines,
            })
        }
    }
}

/// Newlines in the file at `path` (0 if it cannot be read).
fn newlines_in(path: &Path) -> u64 {
    use std::io::Read;
    let Ok(mut f) = File::open(path) else {
        return 0;
    };
    let mut buf = vec![0u8; 1 << 16];
    let mut count = 0;
    while let Ok(k) = f.read(&mut buf) {
        if k == 0 {
            break;
        }
        count += buf[..k].iter().filter(|&&b| b == b'\n').count() as u64;
    }
    count
}

fn write_loop(
    mut out: LineWriter,
    path: &Path,
    plan: Option<&str>,
    receiver: Receiver<Record>,
    stop: &AtomicBool,
    on_record: impl Fn(&Record),
) -> Result<Written, StudyError> {
    let mut written = Written::default();
    let io = |out: &LineWriter, e| match out.shrunk {
        Some((was, now)) => StudyError::OutputTruncated {
            out: path.to_path_buf(),
            was,
            now,
            lost: (out.lines_before + out.lines).saturating_sub(newlines_in(path)),
        },
        None => StudyError::Write {
            out: path.to_path_buf(),
            lines: out.lines,
            source: e,
        },
    };
    let mut last_sync = Instant::now();
    let mut dirty = false;
    loop {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        // Write as soon as nothing more is waiting: one line per write under
        // light load, batches under heavy load.
        let next = if dirty {
            match receiver.try_recv() {
                Ok(r) => Some(r),
                Err(std::sync::mpsc::TryRecvError::Empty) => {
                    out.write_out().map_err(|e| io(&out, e))?;
                    dirty = false;
                    if last_sync.elapsed() > Duration::from_secs(1) {
                        out.sync().map_err(|e| io(&out, e))?;
                        out.check_linked(path)?;
                        last_sync = Instant::now();
                    }
                    continue;
                }
                Err(std::sync::mpsc::TryRecvError::Disconnected) => None,
            }
        } else {
            match receiver.recv_timeout(Duration::from_millis(100)) {
                Ok(r) => Some(r),
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => None,
            }
        };
        let Some(record) = next else { break };
        let mut line = crate::study::line::seal(match plan {
            Some(p) => record.to_json_in_plan(p),
            None => record.to_json(),
        });
        line.push(b'\n');
        out.push(&line).map_err(|e| io(&out, e))?;
        dirty = true;
        if record.is_ok() {
            written.ok += 1;
        } else {
            written.errors += 1;
        }
        on_record(&record);
    }
    out.write_out().map_err(|e| io(&out, e))?;
    out.sync().map_err(|e| io(&out, e))?;
    out.check_linked(path)?;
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

    /// A line's id, for any record (no plan to verify against).
    fn any_record(body: &[u8]) -> Result<(JobId, u64), LineFault> {
        let f = crate::study::line::JobFields::parse(body, false)?;
        f.job_id()
            .map(|id| (id, 0))
            .ok_or_else(|| LineFault::NotARecord("bad id".into()))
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
                imperfection: None,
            },
            analysis: Analysis::Modes,
            model: None,
            mesh: None,
            structure: None,
            outcome: if id.is_multiple_of(2) {
                Outcome::Modes(crate::study::record::Modes {
                    freqs_hz: vec![1.0, 2.0],
                    unconverged: vec![],
                })
            } else {
                Outcome::Error("boom".into())
            },
        }
    }

    #[test]
    fn lock_excludes_and_a_left_lock_file_is_no_lock() {
        let out = tmp("lock.jsonl");
        let lock = OutputLock::acquire(&out).unwrap();
        // flock locks belong to the open file: a second open in this
        // process is refused like another process.
        match OutputLock::acquire(&out) {
            Err(StudyError::Locked { holder, .. }) => {
                assert!(
                    holder.contains(&format!("pid {}", std::process::id())),
                    "{holder}"
                )
            }
            other => panic!("{other:?}"),
        }
        drop(lock);
        assert!(!lock_path(&out).exists());
        // A lock file left by a killed run (any content) holds no lock.
        std::fs::write(lock_path(&out), "pid 1 on host elsewhere\n").unwrap();
        let lock = OutputLock::acquire(&out).unwrap();
        let content = std::fs::read_to_string(lock.path()).unwrap();
        assert!(
            content.starts_with(&format!("pid {} on host ", std::process::id())),
            "{content}"
        );
    }

    #[test]
    fn a_failed_write_is_cut_after_the_last_complete_line() {
        let out = tmp("cut.jsonl");
        std::fs::write(&out, "a\n").unwrap();
        let file = OpenOptions::new().write(true).open(&out).unwrap();
        let mut w = LineWriter {
            file,
            buf: Vec::new(),
            len: 2,
            lines: 0,
            lines_before: 1,
            shrunk: None,
        };
        w.file.seek(SeekFrom::End(0)).unwrap();
        w.buf.extend_from_slice(b"bb\ncc\ndd\n");
        // As if the disk filled after 7 of the 9 bytes: "bb\ncc\nd".
        w.file.write_all(&w.buf[..7]).unwrap();
        let e = w.cut(7, std::io::Error::from_raw_os_error(28));
        assert_eq!(e.raw_os_error(), Some(28));
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "a\nbb\ncc\n");
        assert_eq!((w.len, w.lines), (8, 2));
    }

    #[test]
    fn writes_lines_and_resume_cuts_truncated_tail() {
        let out = tmp("resume.jsonl");
        let c = Collector::start(&out, true, 0, None, |_| {}).unwrap();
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
        let e = scan_existing(&out, any_record).unwrap();
        assert_eq!(e.lines, 10);
        assert_eq!(e.ids.len(), 10);
        assert!(e.truncated_bytes > 0);
        assert_eq!(std::fs::read(&out).unwrap(), full);
        assert!(
            scan_existing(&tmp("missing.jsonl"), any_record)
                .unwrap()
                .ids
                .is_empty()
        );
    }

    #[test]
    fn scanning_100k_lines_finds_every_record() {
        let out = tmp("big.jsonl");
        let mut text = Vec::new();
        for id in 0..100_000u64 {
            let mut r = record(id * 2);
            r.outcome = Outcome::Modes(crate::study::record::Modes {
                freqs_hz: (1..=10).map(|k| k as f64 * 123.456789).collect(),
                unconverged: vec![],
            });
            text.extend(r.to_json());
            text.push(b'\n');
        }
        std::fs::write(&out, &text).unwrap();
        // Its speed is the bench `resume_scan_100k_lines` (benches/study.rs).
        let e = scan_existing(&out, any_record).unwrap();
        assert_eq!(e.lines, 100_000);
        assert_eq!(e.ids.len(), 100_000);
        assert_eq!(e.truncated_bytes, 0);
    }
}
