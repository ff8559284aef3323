//! Output files: one policy for every file tprf writes, data and figures alike.
//!
//! `tprf` runs as root on shared machines, so an output path is never trusted to be a plain
//! file. What happens at a path depends on what is there:
//!
//! | at the path | what is written |
//! |---|---|
//! | `-` | standard output |
//! | nothing yet, or a regular file | a temporary file, created exclusively with an unpredictable name (`.NAME.XXXXXXXXXXXX.tmp`) in the destination's folder, then renamed over the destination: an atomic replacement. A replaced file keeps its permission bits; a new one gets 0666 less the umask. |
//! | a symbolic link | the link is followed. At a regular file, that file is replaced atomically in its own folder (the link stays a link); at a device or FIFO, it is written through; a dangling link is an error. |
//! | a character or block device, or a FIFO | opened for writing (never created, truncated or replaced) and written through as a stream |
//! | a directory | an error: "is a directory" |
//! | a socket | an error |
//!
//! Folders: **missing parent folders are created**, for every output of every command. An
//! [`Outputs`] set creates them when an output is added (before the work starts) and removes
//! the ones it created again if the command fails or is interrupted while they are still
//! empty.
//!
//! Nothing is half-written: an [`Outputs`] set holds a temporary file for each file output
//! from the moment it is added. On [`Outputs::commit`] it fills every temporary, then writes
//! the streams, and only then renames the temporaries into place, so a command that fails
//! before or during the commit (a full disk, a failing stream) leaves every file output as it
//! was. Temporaries are removed when the set is dropped, on error, and on SIGINT/SIGTERM
//! through [`remove_temporaries`], which the command line's signal handler calls.
//!
//! An output that is one of the command's input files (given to [`Outputs::input`]) is
//! refused, and so is one path named for two outputs.
//!
//! # Example
//! ```
//! use tprf::io::output::{Outputs, OutputError};
//! let dir = std::env::temp_dir().join(format!("tprf-doc-output-{}", std::process::id()));
//! let world = dir.join("world.json");
//! std::fs::create_dir_all(&dir).unwrap();
//! std::fs::write(&world, "{}").unwrap();
//!
//! let mut outputs = Outputs::new();
//! outputs.input(&world);
//! let report = outputs.add(&dir.join("sub/report.json"))?; // creates sub/ now
//! // Writing over the input is refused before any work is done.
//! assert!(matches!(outputs.add(&world), Err(OutputError::IsInput { .. })));
//! outputs.set(report, b"{\"ok\": true}".to_vec());
//! outputs.commit()?;
//! assert_eq!(std::fs::read_to_string(dir.join("sub/report.json")).unwrap(), "{\"ok\": true}");
//! # std::fs::remove_dir_all(&dir).unwrap();
//! # Ok::<(), OutputError>(())
//! ```

use std::fs::{File, OpenOptions};
use std::io::{ErrorKind, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::{Mutex, MutexGuard};
use tempfile::NamedTempFile;

/// Why an output cannot be written. Every variant names the path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The path is a directory.
    #[error("{path}: is a directory; give a file name")]
    IsDirectory {
        /// The path as given.
        path: PathBuf,
    },
    /// The path names no file (`""`, `..`, a path ending in `/`).
    #[error("{path}: names no file; give a file name")]
    NoFileName {
        /// The path as given.
        path: PathBuf,
    },
    /// A symbolic link whose target does not exist.
    #[error("{path}: is a symbolic link to {target}, which does not exist; tprf does not create files through links")]
    DanglingLink {
        /// The path as given.
        path: PathBuf,
        /// Where the link points.
        target: PathBuf,
    },
    /// A socket or other file that can be neither replaced nor written as a stream.
    #[error("{path}: is a {kind}; an output must be a regular file, a new path, a device, a FIFO or `-`")]
    Unsupported {
        /// The path as given.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// The output is one of the command's inputs.
    #[error("{path}: is the input file {input}; writing there would destroy it; choose another output path")]
    IsInput {
        /// The output path as given.
        path: PathBuf,
        /// The input path as given.
        input: PathBuf,
    },
    /// Two outputs of one command name the same file.
    #[error("{path}: is named for two outputs (also as {other}); give each output its own path")]
    Duplicate {
        /// The later path as given.
        path: PathBuf,
        /// The earlier path as given.
        other: PathBuf,
    },
    /// A parent of the path exists but is not a folder.
    #[error("{path}: {parent} is not a folder")]
    NotAFolder {
        /// The path as given.
        path: PathBuf,
        /// The parent that is not a folder.
        parent: PathBuf,
    },
    /// The thing at a stream path changed into something that is not a stream.
    #[error("{path}: is no longer a device or FIFO; not writing there")]
    Changed {
        /// The path as given.
        path: PathBuf,
    },
    /// No file can be created in the destination's folder.
    #[error("{path}: cannot create a file in the folder {folder}: {source}")]
    Folder {
        /// The path as given.
        path: PathBuf,
        /// The folder.
        folder: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The operating system refused.
    #[error("{path}: cannot write: {source}")]
    Io {
        /// The path as given (`-` for standard output).
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
}

impl OutputError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Where an output goes, once the path has been looked at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// `-`: standard output.
    Stdout,
    /// A device or FIFO (possibly behind a symbolic link): written through, never replaced.
    Stream,
    /// A regular file or a new path: replaced atomically. `target` is the file renamed onto
    /// (a symbolic link's target for a link); `mode` the permission bits of the file there.
    File {
        /// The path the temporary is renamed onto.
        target: PathBuf,
        /// The permission bits of the existing file, if there is one.
        mode: Option<u32>,
    },
}

/// Looks at what is at `path` and says how it would be written (see the module notes).
///
/// # Example
/// ```
/// use tprf::io::output::{destination, Destination, OutputError};
/// use std::path::Path;
/// assert_eq!(destination(Path::new("-"))?, Destination::Stdout);
/// assert_eq!(destination(Path::new("/dev/null"))?, Destination::Stream);
/// let err = destination(&std::env::temp_dir()).unwrap_err();
/// assert!(err.to_string().contains("is a directory"), "{err}");
/// # Ok::<(), OutputError>(())
/// ```
pub fn destination(path: &Path) -> Result<Destination, OutputError> {
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    let os = path.as_os_str().to_string_lossy();
    let names_no_file = path.as_os_str().is_empty()
        || os.ends_with('/')
        || matches!(
            path.components().next_back(),
            None | Some(Component::ParentDir | Component::RootDir | Component::CurDir)
        );
    if names_no_file {
        if path.is_dir() {
            return Err(OutputError::IsDirectory {
                path: path.to_path_buf(),
            });
        }
        return Err(OutputError::NoFileName {
            path: path.to_path_buf(),
        });
    }
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => match std::fs::metadata(path) {
            Ok(t) => match classify(path, &t)? {
                Destination::File { mode, .. } => {
                    let target =
                        std::fs::canonicalize(path).map_err(|e| OutputError::io(path, e))?;
                    Ok(Destination::File { target, mode })
                }
                other => Ok(other),
            },
            Err(e) if e.kind() == ErrorKind::NotFound => Err(OutputError::DanglingLink {
                path: path.to_path_buf(),
                target: std::fs::read_link(path).unwrap_or_default(),
            }),
            Err(e) => Err(OutputError::io(path, e)),
        },
        Ok(m) => classify(path, &m),
        Err(e) if e.kind() == ErrorKind::NotFound => Ok(Destination::File {
            target: path.to_path_buf(),
            mode: None,
        }),
        Err(e) => Err(not_a_folder(path).unwrap_or_else(|| OutputError::io(path, e))),
    }
}

/// The destination of an existing (non-link) file.
fn classify(path: &Path, m: &std::fs::Metadata) -> Result<Destination, OutputError> {
    let t = m.file_type();
    if t.is_dir() {
        return Err(OutputError::IsDirectory {
            path: path.to_path_buf(),
        });
    }
    if t.is_file() {
        return Ok(Destination::File {
            target: path.to_path_buf(),
            mode: Some(mode_of(m)),
        });
    }
    if is_stream(&t) {
        return Ok(Destination::Stream);
    }
    Err(OutputError::Unsupported {
        path: path.to_path_buf(),
        kind: kind_name(&t),
    })
}

#[cfg(unix)]
fn mode_of(m: &std::fs::Metadata) -> u32 {
    use std::os::unix::fs::PermissionsExt;
    m.permissions().mode() & 0o777
}

#[cfg(not(unix))]
fn mode_of(_: &std::fs::Metadata) -> u32 {
    0o666
}

#[cfg(unix)]
fn is_stream(t: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    t.is_char_device() || t.is_block_device() || t.is_fifo()
}

#[cfg(not(unix))]
fn is_stream(_: &std::fs::FileType) -> bool {
    false
}

#[cfg(unix)]
fn kind_name(t: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_socket() {
        "socket"
    } else {
        "special file"
    }
}

#[cfg(not(unix))]
fn kind_name(_: &std::fs::FileType) -> &'static str {
    "special file"
}

/// The first ancestor of `path` that exists but is not a folder, as an error.
fn not_a_folder(path: &Path) -> Option<OutputError> {
    path.ancestors().skip(1).find_map(|a| {
        let m = std::fs::metadata(a).ok()?;
        (!m.is_dir()).then(|| OutputError::NotAFolder {
            path: path.to_path_buf(),
            parent: a.to_path_buf(),
        })
    })
}

/// The identity of an existing file: (device, inode) on Unix, the canonical path elsewhere.
#[derive(Debug, Clone, PartialEq, Eq)]
enum FileId {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

fn file_id(path: &Path) -> Option<FileId> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path)
            .ok()
            .map(|m| FileId::Inode(m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        std::fs::canonicalize(path).ok().map(FileId::Path)
    }
}

// ---------------------------------------------------------------------------------------
// Live temporaries and created folders, for the signal handler.

#[derive(Default)]
struct Live {
    temporaries: Vec<PathBuf>,
    folders: Vec<PathBuf>,
}

static LIVE: Mutex<Live> = Mutex::new(Live {
    temporaries: Vec::new(),
    folders: Vec::new(),
});

fn live() -> MutexGuard<'static, Live> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file that an unfinished [`Outputs`] set holds, and the folders it
/// created that are still empty. For signal handlers: call it, then exit. Any output set
/// still in use afterwards can no longer commit.
pub fn remove_temporaries() {
    remove_temporaries_where(|_| true);
}

/// [`remove_temporaries`] restricted to the temporaries and folders that `selected` accepts
/// (all of them for the signal handler; one test's folder in the tests, which run in
/// parallel in one process and must not remove each other's temporaries).
fn remove_temporaries_where(selected: impl Fn(&Path) -> bool) {
    let mut live = live();
    let (gone, kept): (Vec<_>, Vec<_>) = live.temporaries.drain(..).partition(|t| selected(t));
    live.temporaries = kept;
    for t in gone {
        let _ = std::fs::remove_file(t);
    }
    let (gone, kept): (Vec<_>, Vec<_>) = live.folders.drain(..).partition(|d| selected(d));
    live.folders = kept;
    for d in gone.into_iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
}

/// A registered temporary file; removed (and unregistered) on drop.
struct Temporary {
    file: Option<NamedTempFile>,
}

impl Temporary {
    fn create(dir: &Path, name: &str, mode: Option<u32>) -> std::io::Result<Self> {
        let mut b = tempfile::Builder::new();
        let prefix = format!(".{name}.");
        b.prefix(&prefix).suffix(".tmp").rand_bytes(12);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            b.permissions(std::fs::Permissions::from_mode(mode.unwrap_or(0o666)));
        }
        let mut live = live();
        let file = b.tempfile_in(dir)?;
        #[cfg(unix)]
        if let Some(mode) = mode {
            // Created under the umask; give a replaced file exactly its old bits back.
            use std::os::unix::fs::PermissionsExt;
            file.as_file()
                .set_permissions(std::fs::Permissions::from_mode(mode))?;
        }
        #[cfg(not(unix))]
        let _ = mode;
        live.temporaries.push(file.path().to_path_buf());
        Ok(Temporary { file: Some(file) })
    }

    fn file(&mut self) -> std::io::Result<&mut File> {
        self.file
            .as_mut()
            .map(|f| f.as_file_mut())
            .ok_or_else(|| std::io::Error::other("the temporary file is gone"))
    }

    /// Renames the temporary onto `target`.
    fn persist(mut self, target: &Path) -> std::io::Result<()> {
        let mut live = live();
        let Some(file) = self.file.take() else {
            return Err(std::io::Error::other("the temporary file is gone"));
        };
        let path = file.path().to_path_buf();
        let Some(i) = live.temporaries.iter().position(|p| *p == path) else {
            // Removed by remove_temporaries (the process is being interrupted): the file is
            // gone already, so drop the handle and do not rename anything.
            drop(file);
            return Err(std::io::Error::new(
                ErrorKind::Interrupted,
                "interrupted: the temporary file was removed",
            ));
        };
        live.temporaries.swap_remove(i);
        file.persist(target).map(drop).map_err(|e| {
            drop(e.file); // removes the temporary
            e.error
        })
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let mut live = live();
            let path = file.path().to_path_buf();
            drop(file);
            live.temporaries.retain(|p| *p != path);
        }
    }
}

/// Creates the missing folders above `dir`, recording each one created.
fn create_folders(path: &Path, dir: &Path, created: &mut Vec<PathBuf>) -> Result<(), OutputError> {
    let mut missing = Vec::new();
    let mut at = dir;
    loop {
        match std::fs::metadata(at) {
            Ok(m) if m.is_dir() => break,
            Ok(_) => {
                return Err(OutputError::NotAFolder {
                    path: path.to_path_buf(),
                    parent: at.to_path_buf(),
                })
            }
            Err(e) if e.kind() == ErrorKind::NotFound => {
                missing.push(at.to_path_buf());
                match at.parent() {
                    Some(p) if !p.as_os_str().is_empty() => at = p,
                    _ => break,
                }
            }
            Err(e) => {
                return Err(not_a_folder(path).unwrap_or_else(|| OutputError::io(path, e)));
            }
        }
    }
    for d in missing.into_iter().rev() {
        let mut live = live();
        match std::fs::create_dir(&d) {
            Ok(()) => {
                live.folders.push(d.clone());
                created.push(d);
            }
            Err(e) if e.kind() == ErrorKind::AlreadyExists && d.is_dir() => {}
            Err(e) => return Err(OutputError::io(path, e)),
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// A command's set of outputs.

/// A handle to one output of an [`Outputs`] set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputId(usize);

enum Kind {
    Stdout,
    Stream,
    File {
        target: PathBuf,
        temporary: Temporary,
    },
}

struct Item {
    given: PathBuf,
    /// The identity of what is at the path (existing files), or its normalised path.
    id: Option<FileId>,
    kind: Kind,
    data: Option<Vec<u8>>,
}

/// All the outputs of one command, written together or not at all (see the module notes).
#[derive(Default)]
pub struct Outputs {
    inputs: Vec<(PathBuf, FileId)>,
    items: Vec<Item>,
    folders: Vec<PathBuf>,
    committed: bool,
}

impl std::fmt::Debug for Outputs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Outputs")
            .field(
                "outputs",
                &self.items.iter().map(|i| &i.given).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Outputs {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records an input file of the command: no output may be written over it. Inputs that
    /// do not exist (yet) are ignored; reading them will fail with its own error.
    pub fn input(&mut self, path: &Path) {
        if let Some(id) = file_id(path) {
            self.inputs.push((path.to_path_buf(), id));
        }
    }

    /// Adds an output at `path`: checks what is there, creates missing parent folders and,
    /// for a file, its temporary. Nothing at `path` changes until [`Outputs::commit`].
    pub fn add(&mut self, path: &Path) -> Result<OutputId, OutputError> {
        let dest = destination(path)?;
        let existing = file_id(path).filter(|_| dest != Destination::Stdout);
        if let Some(id) = &existing {
            if let Some((input, _)) = self.inputs.iter().find(|(_, i)| i == id) {
                return Err(OutputError::IsInput {
                    path: path.to_path_buf(),
                    input: input.clone(),
                });
            }
        }
        let (kind, id) = match dest {
            Destination::Stdout => (Kind::Stdout, None),
            Destination::Stream => (Kind::Stream, existing),
            Destination::File { target, mode } => {
                let name = target
                    .file_name()
                    .map(|n| n.to_string_lossy().to_string())
                    .ok_or_else(|| OutputError::NoFileName {
                        path: path.to_path_buf(),
                    })?;
                let dir = match target.parent() {
                    Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                    _ => PathBuf::from("."),
                };
                create_folders(path, &dir, &mut self.folders)?;
                let id = existing.or_else(|| {
                    std::fs::canonicalize(&dir)
                        .ok()
                        .map(|d| FileId::Path(d.join(&name)))
                });
                if let Some(other) = self.items.iter().find(|i| id.is_some() && i.id == id) {
                    return Err(OutputError::Duplicate {
                        path: path.to_path_buf(),
                        other: other.given.clone(),
                    });
                }
                let temporary = Temporary::create(&dir, &name, mode).map_err(|e| {
                    // The temporary's own name means nothing to the user: keep the reason only.
                    let text = e.to_string();
                    let reason = text.split(" at path ").next().unwrap_or(&text);
                    let source = std::io::Error::new(e.kind(), reason.to_string());
                    OutputError::Folder {
                        path: path.to_path_buf(),
                        folder: dir.clone(),
                        source,
                    }
                })?;
                (Kind::File { target, temporary }, id)
            }
        };
        if let Some(other) = self.items.iter().find(|i| match (&kind, &i.kind) {
            (Kind::Stdout, Kind::Stdout) => true,
            (Kind::Stream, Kind::Stream) => id.is_some() && i.id == id,
            _ => false,
        }) {
            return Err(OutputError::Duplicate {
                path: path.to_path_buf(),
                other: other.given.clone(),
            });
        }
        self.items.push(Item {
            given: path.to_path_buf(),
            id,
            kind,
            data: None,
        });
        Ok(OutputId(self.items.len() - 1))
    }

    /// Adds standard output as an output.
    pub fn stdout(&mut self) -> Result<OutputId, OutputError> {
        self.add(Path::new("-"))
    }

    /// Gives an output its contents (replacing any given before).
    pub fn set(&mut self, id: OutputId, bytes: impl Into<Vec<u8>>) {
        if let Some(item) = self.items.get_mut(id.0) {
            item.data = Some(bytes.into());
        }
    }

    /// The path an output was added with.
    pub fn path(&self, id: OutputId) -> Option<&Path> {
        self.items.get(id.0).map(|i| i.given.as_path())
    }

    /// Writes every output: fills the temporaries, writes the streams, then renames the
    /// temporaries into place. An output that was never [`set`](Outputs::set) is an error
    /// (and then nothing is written). A broken pipe on standard output ends that stream
    /// quietly and is not an error.
    pub fn commit(mut self) -> Result<(), OutputError> {
        if let Some(item) = self.items.iter().find(|i| i.data.is_none()) {
            return Err(OutputError::io(
                &item.given,
                std::io::Error::other("no contents were produced for this output"),
            ));
        }
        let mut items = std::mem::take(&mut self.items);
        for item in &mut items {
            if let (Kind::File { temporary, .. }, Some(data)) = (&mut item.kind, &item.data) {
                let file = temporary
                    .file()
                    .map_err(|e| OutputError::io(&item.given, e))?;
                file.write_all(data)
                    .and_then(|_| file.flush())
                    .and_then(|_| file.sync_all())
                    .map_err(|e| OutputError::io(&item.given, e))?;
            }
        }
        for item in &items {
            match (&item.kind, &item.data) {
                (Kind::Stdout, Some(data)) => write_stdout(data)?,
                (Kind::Stream, Some(data)) => write_stream(&item.given, &item.id, data)?,
                _ => {}
            }
        }
        for item in items {
            if let Kind::File { target, temporary } = item.kind {
                // Refuse if a device, FIFO or folder appeared at the target meanwhile.
                if let Ok(m) = std::fs::symlink_metadata(&target) {
                    if !m.file_type().is_file() {
                        return Err(OutputError::Changed { path: item.given });
                    }
                }
                temporary
                    .persist(&target)
                    .map_err(|e| OutputError::io(&item.given, e))?;
            }
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        // Temporaries go with their items; then the folders created for them, if empty.
        self.items.clear();
        let mut live = live();
        for d in self.folders.drain(..).rev() {
            if !self.committed {
                let _ = std::fs::remove_dir(&d);
            }
            live.folders.retain(|f| *f != d);
        }
    }
}

fn write_stdout(data: &[u8]) -> Result<(), OutputError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(data).and_then(|_| out.flush()) {
        Err(e) if e.kind() != ErrorKind::BrokenPipe => {
            Err(OutputError::io(Path::new("standard output"), e))
        }
        _ => Ok(()),
    }
}

fn write_stream(path: &Path, id: &Option<FileId>, data: &[u8]) -> Result<(), OutputError> {
    // Never create or truncate: a device or FIFO is written through as it is.
    let mut file = OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| OutputError::io(path, e))?;
    let m = file.metadata().map_err(|e| OutputError::io(path, e))?;
    if !is_stream(&m.file_type()) || (id.is_some() && file_id(path) != *id) {
        return Err(OutputError::Changed {
            path: path.to_path_buf(),
        });
    }
    match file.write_all(data).and_then(|_| file.flush()) {
        Err(e) if e.kind() == ErrorKind::BrokenPipe => Ok(()),
        other => other.map_err(|e| OutputError::io(path, e)),
    }
}

/// Writes one output at `path` under the policy of this module (atomic replacement, streams
/// written through, folders created). For several outputs that must succeed or fail
/// together, use [`Outputs`].
///
/// # Example
/// ```
/// let path = std::env::temp_dir().join(format!("tprf-doc-write-{}.txt", std::process::id()));
/// tprf::io::output::write(&path, b"hello")?;
/// assert_eq!(std::fs::read(&path).unwrap(), b"hello");
/// tprf::io::output::write(std::path::Path::new("/dev/null"), b"into the void")?; // a device
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), tprf::io::output::OutputError>(())
/// ```
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut outputs = Outputs::new();
    let id = outputs.add(path)?;
    outputs.set(id, bytes.to_vec());
    outputs.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(test: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tprf-output-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failed_set_writes_nothing_and_leaves_no_temporary() {
        let d = dir("failed");
        std::fs::write(d.join("keep.json"), "old").unwrap();
        let mut o = Outputs::new();
        let a = o.add(&d.join("keep.json")).unwrap();
        let b = o.add(&d.join("new/deeper/b.json")).unwrap();
        assert!(
            d.join("new/deeper").is_dir(),
            "folders are created up front"
        );
        o.set(a, b"new".to_vec());
        let _ = b; // never set: the commit fails
        assert!(o.commit().is_err());
        assert_eq!(std::fs::read_to_string(d.join("keep.json")).unwrap(), "old");
        assert_eq!(
            entries(&d),
            ["keep.json"],
            "no temporary, no created folder"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_dropped_set_removes_its_temporaries() {
        let d = dir("dropped");
        let mut o = Outputs::new();
        o.add(&d.join("x.svg")).unwrap();
        assert_eq!(
            entries(&d).len(),
            1,
            "the temporary exists while the set lives"
        );
        assert!(entries(&d)[0].starts_with(".x.svg.") && entries(&d)[0].ends_with(".tmp"));
        drop(o);
        assert!(entries(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn remove_temporaries_clears_live_sets() {
        let d = dir("signal");
        let mut o = Outputs::new();
        let id = o.add(&d.join("sub/x.json")).unwrap();
        // Only this test's folder: the other tests' live temporaries are in the same process.
        remove_temporaries_where(|p| p.starts_with(&d));
        assert!(
            entries(&d).is_empty(),
            "temporary and created folder removed"
        );
        o.set(id, b"x".to_vec());
        assert!(o.commit().is_err(), "an interrupted set cannot commit");
        assert!(entries(&d).is_empty());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn symlinks_are_followed_and_kept() {
        let d = dir("link");
        std::fs::write(d.join("target.json"), "old").unwrap();
        std::os::unix::fs::symlink(d.join("target.json"), d.join("link.json")).unwrap();
        write(&d.join("link.json"), b"new").unwrap();
        assert!(std::fs::symlink_metadata(d.join("link.json"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(
            std::fs::read_to_string(d.join("target.json")).unwrap(),
            "new"
        );
        std::os::unix::fs::symlink(d.join("nowhere"), d.join("dangling")).unwrap();
        let e = write(&d.join("dangling"), b"x").unwrap_err();
        assert!(matches!(e, OutputError::DanglingLink { .. }), "{e}");
        assert!(!d.join("nowhere").exists());
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn replaced_files_keep_their_mode() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("mode");
        let p = d.join("m.json");
        std::fs::write(&p, "old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
        write(&p, b"new").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn duplicates_inputs_and_folders_are_refused() {
        let d = dir("refused");
        std::fs::write(d.join("in.json"), "{}").unwrap();
        let mut o = Outputs::new();
        o.input(&d.join("in.json"));
        assert!(matches!(
            o.add(&d.join("./in.json")),
            Err(OutputError::IsInput { .. })
        ));
        o.add(&d.join("a.json")).unwrap();
        assert!(matches!(
            o.add(&d.join("sub/../a.json")),
            Err(OutputError::Duplicate { .. })
        ));
        o.stdout().unwrap();
        assert!(matches!(o.stdout(), Err(OutputError::Duplicate { .. })));
        assert!(matches!(o.add(&d), Err(OutputError::IsDirectory { .. })));
        let e = o.add(&d.join("in.json/x.json")).unwrap_err();
        assert!(e.to_string().contains("is not a folder"), "{e}");
        drop(o);
        std::fs::remove_dir_all(&d).unwrap();
    }
}
