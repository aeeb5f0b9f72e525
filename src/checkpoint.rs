//! Checkpoints: the whole state of a run between two steps, in one file that
//! `sieveflow --resume FILE.ckpt` continues from, bit for bit.
//!
//! The state is the [`Simulation`] itself, every field of it: the fluid's fields and
//! solver buffers, the store of particles, the contact model (rapier's whole
//! `PhysicsWorld` with its contact cache, or the DEM's tangential history), the coupling's
//! footprints, the feeds' PCG streams, the filter's records, t, the step count and the
//! frame schedule. Nothing is rebuilt from the case, so nothing can come out different.
//!
//! File layout, little-endian:
//!
//! | bytes | what |
//! |---|---|
//! | 8 | [`MAGIC`] |
//! | 4 | format version ([`FORMAT`]) |
//! | 8 | length of the state |
//! | 4 | CRC-32 of the state |
//! | … | the state, [`Checkpoint`] in postcard's serde format |
//!
//! The file is written under a temporary name, synced and renamed over the previous one,
//! so a reader finds the old checkpoint or the new one, never half of one.

use crate::sim::Simulation;
use serde::{Deserialize, Serialize};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The first bytes of every checkpoint.
pub const MAGIC: [u8; 8] = *b"SFCKPT\r\n";
/// The layout of [`Checkpoint`] and of everything in it. Any change to a serialized type
/// (a field added, removed or reordered, in this crate or in rapier) needs a new number.
pub const FORMAT: u32 = 7;
const HEADER: usize = 8 + 4 + 8 + 4;

/// What a checkpoint holds: `S` is `&Simulation` when written and `Simulation` when read.
#[derive(Serialize, Deserialize)]
pub struct Checkpoint<S> {
    /// The program that wrote it (e.g. "sieveflow 0.1.0"): only the same one resumes it.
    pub program: String,
    /// The case file the run started from and its effective TOML (for the recording).
    pub case_path: String,
    pub case_toml: String,
    /// The summary's frames so far as JSON, which reads back bit for bit
    /// (serde_json's `float_roundtrip`).
    pub frames_json: String,
    /// Wall time of the run before this checkpoint [s].
    pub wall_seconds: f64,
    /// `--checkpoint-every` of the run [s of simulated time].
    pub every: Option<f64>,
    pub simulation: S,
}

/// The program name written into each checkpoint.
pub fn program() -> String {
    format!("sieveflow {}", env!("CARGO_PKG_VERSION"))
}

/// The checkpoint beside a recording: `out/fig3.mcap` → `out/fig3.ckpt`.
pub fn beside(recording: &Path) -> PathBuf {
    recording.with_extension("ckpt")
}

/// A [`Write`] that counts and checksums what passes through it.
struct Summed<W> {
    inner: W,
    crc: crc32fast::Hasher,
    len: u64,
}

impl<W: Write> Write for Summed<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.crc.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `checkpoint` to `path`, replacing any file there atomically. Streams the state
/// (no copy of it in memory), then fills in the header's length and checksum.
pub fn write(path: &Path, checkpoint: &Checkpoint<&Simulation>) -> Result<(), String> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let tmp = crate::temp_sibling(path);
    let fail = |e: String| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write the checkpoint {}: {e}", path.display())
    };
    let mut file = std::fs::File::create(&tmp).map_err(|e| fail(e.to_string()))?;
    file.write_all(&[0; HEADER])
        .map_err(|e| fail(e.to_string()))?;
    // The buffer outside the checksum: postcard writes field by field, the CRC sees MiBs.
    let summed = Summed {
        inner: file,
        crc: crc32fast::Hasher::new(),
        len: 0,
    };
    let out = std::io::BufWriter::with_capacity(1 << 20, summed);
    let out = postcard::to_io(checkpoint, out).map_err(|e| fail(e.to_string()))?;
    let summed = out.into_inner().map_err(|e| fail(e.error().to_string()))?;
    let (crc, len, mut file) = (summed.crc.finalize(), summed.len, summed.inner);
    let mut header = Vec::with_capacity(HEADER);
    header.extend_from_slice(&MAGIC);
    header.extend_from_slice(&FORMAT.to_le_bytes());
    header.extend_from_slice(&len.to_le_bytes());
    header.extend_from_slice(&crc.to_le_bytes());
    file.seek(SeekFrom::Start(0))
        .and_then(|_| file.write_all(&header))
        .and_then(|_| file.sync_all())
        .map_err(|e| fail(e.to_string()))?;
    drop(file);
    std::fs::rename(&tmp, path).map_err(|e| fail(e.to_string()))
}

/// Reads the checkpoint at `path`. Every refusal names the file and what is wrong with it:
/// not a checkpoint, another format, truncated, corrupt, or a state that does not decode.
pub fn read(path: &Path) -> Result<Checkpoint<Simulation>, String> {
    let name = path.display();
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .map_err(|e| format!("--resume {name}: cannot read it: {e}"))?;
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(format!(
            "--resume {name}: not a sieveflow checkpoint (a checkpoint starts with {:?}; \
             it is the .ckpt file a run writes with --checkpoint-every or when stopped)",
            String::from_utf8_lossy(&MAGIC).trim_end()
        ));
    }
    if bytes.len() < HEADER {
        return Err(format!(
            "--resume {name}: truncated: {} bytes, shorter than the {HEADER}-byte header",
            bytes.len()
        ));
    }
    let word = |at: usize, n: usize| {
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(&bytes[at..at + n]);
        u64::from_le_bytes(b)
    };
    let format = word(8, 4) as u32;
    if format != FORMAT {
        return Err(format!(
            "--resume {name}: checkpoint format {format}, but this {} reads format {FORMAT} \
             only: resume it with the sieveflow that wrote it",
            program()
        ));
    }
    let (len, crc) = (word(12, 8), word(20, 4) as u32);
    let state = &bytes[HEADER..];
    if state.len() as u64 != len {
        return Err(format!(
            "--resume {name}: truncated or padded: the header says {len} bytes of state, \
             the file holds {}",
            state.len()
        ));
    }
    let actual = crc32fast::hash(state);
    if actual != crc {
        return Err(format!(
            "--resume {name}: corrupt: the state's CRC-32 is {actual:08x}, the header says {crc:08x}"
        ));
    }
    let (checkpoint, rest): (Checkpoint<Simulation>, _) = postcard::take_from_bytes(state)
        .map_err(|e| format!("--resume {name}: the state does not decode ({e})"))?;
    if !rest.is_empty() {
        return Err(format!(
            "--resume {name}: the state decodes with {} bytes left over",
            rest.len()
        ));
    }
    // The state's layout is that of the build that wrote it (postcard does not describe
    // itself): another version of sieveflow may decode it into a wrong state.
    if checkpoint.program != program() {
        return Err(format!(
            "--resume {name}: written by {}, but this is {}: a checkpoint resumes only in \
             the version that wrote it",
            checkpoint.program,
            program()
        ));
    }
    Ok(checkpoint)
}
