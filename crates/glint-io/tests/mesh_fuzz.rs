//! Random and mutated PLY (plain and gzip-compressed), OBJ and glTF files (bit flips, truncations, deleted and
//! duplicated spans, swapped numbers, extreme binary values) never panic, never hang, and
//! every failure is an error that names the file.
//!
//! Inputs are the real meshes under ../shared/data. Panics are counted by a panic hook, so a
//! panic that a reader catches internally is seen too: panics in glint's own code fail the
//! test; panics inside a dependency that the reader catches are only counted.

mod common;

use common::XorShift;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex, Once};
use std::time::Duration;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

static OWN_PANICS: AtomicUsize = AtomicUsize::new(0);
static DEP_PANICS: AtomicUsize = AtomicUsize::new(0);
static HOOK: Once = Once::new();
/// The panic hook is process-wide: run the fuzz loops one at a time.
static SERIAL: Mutex<()> = Mutex::new(());

fn install_hook() {
    HOOK.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let file = info
                .location()
                .map(|l| l.file().to_string())
                .unwrap_or_default();
            if file.contains("crates/glint") || !file.contains(".cargo") {
                OWN_PANICS.fetch_add(1, Ordering::SeqCst);
                eprintln!("panic in glint: {info}");
            } else {
                DEP_PANICS.fetch_add(1, Ordering::SeqCst);
            }
        }));
    });
}

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1",
    "3",
    "4",
    "255",
    "65536",
    "2147483647",
    "4294967295",
    "-2147483648",
    "99999999999",
    "1e38",
    "1e400",
    "-0",
    "nan",
    "inf",
    "0.5",
    "",
    "x",
];

const BINARY: &[u32] = &[
    0,
    1,
    0xFF,
    0xFFFF_FFFF,
    0x7FFF_FFFF,
    0x8000_0000,
    0x7F80_0000,
    0x7FC0_0000,
];

fn is_num_byte(c: u8) -> bool {
    c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.' | b'e' | b'E')
}

fn mutate(src: &[u8], rng: &mut XorShift) -> Vec<u8> {
    let mut s = src.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(s.len() + 1).min(s.len());
        match rng.below(7) {
            0 => {
                // Bit flip.
                if at < s.len() {
                    s[at] ^= 1 << rng.below(8);
                }
            }
            1 => s.truncate(at),
            2 => {
                let n = (1 + rng.below(16)).min(s.len() - at);
                s.drain(at..at + n);
            }
            3 => {
                let n = (1 + rng.below(64)).min(s.len() - at);
                let piece: Vec<u8> = s[at..at + n].to_vec();
                let to = rng.below(s.len() + 1).min(s.len());
                s.splice(to..to, piece);
            }
            4 | 5 => {
                // Swap the number around `at` for another one.
                let start = s[..at]
                    .iter()
                    .rposition(|&c| !is_num_byte(c))
                    .map_or(0, |i| i + 1);
                let end = s[at..]
                    .iter()
                    .position(|&c| !is_num_byte(c))
                    .map_or(s.len(), |i| at + i);
                let n = NUMBERS[rng.below(NUMBERS.len())].as_bytes();
                s.splice(start..end, n.iter().copied());
            }
            _ => {
                // An extreme 32-bit value (binary counts, indices, floats).
                let v = BINARY[rng.below(BINARY.len())].to_le_bytes();
                let end = (at + 4).min(s.len());
                s.splice(at..end, v);
            }
        }
    }
    s
}

/// Loads `bytes` as a file named `name` in `dir`; fails the test on a panic, a hang or an
/// error that does not name the file.
fn check(dir: &Path, name: &str, bytes: &[u8], what: &str) -> bool {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let (tx, rx) = mpsc::channel();
    let p: PathBuf = path.clone();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| glint_io::load_scene(&p));
        let _ = tx.send(r.map(|r| r.map(|_| ()).map_err(|e| e.to_string())));
    });
    // Generous: a reader that takes this long on a file of a few kB is stuck.
    match rx.recv_timeout(Duration::from_secs(60)) {
        Err(_) => {
            let keep = std::env::temp_dir().join(format!("glint-fuzz-hang-{name}"));
            std::fs::write(&keep, bytes).ok();
            panic!(
                "{what}: the reader hangs (input kept as {})",
                keep.display()
            );
        }
        Ok(Err(_)) => {
            let keep = std::env::temp_dir().join(format!("glint-fuzz-panic-{name}"));
            std::fs::write(&keep, bytes).ok();
            panic!(
                "{what}: the reader panicked (input kept as {})",
                keep.display()
            );
        }
        Ok(Ok(Ok(()))) => true,
        Ok(Ok(Err(e))) => {
            assert!(
                e.contains(name),
                "{what}: the error does not name the file {name}: {e}"
            );
            false
        }
    }
}

fn fuzz(files: &[&str], ext: &str, iterations: usize, seed: u64) {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    install_hook();
    let before = OWN_PANICS.load(Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("glint-mesh-fuzz-{ext}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = XorShift(seed);
    let (mut ok, mut errs) = (0, 0);
    for rel in files {
        let path = Path::new(DATA).join(rel);
        let mut src = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("test data {} is missing: {e}", path.display()));
        if ext == "ply.gz" {
            // Mutate the compressed stream.
            let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
            std::io::Write::write_all(&mut e, &src).unwrap();
            src = e.finish().unwrap();
        }
        // The unmodified file loads.
        assert!(
            check(&dir, &format!("orig.{ext}"), &src, rel),
            "{rel} does not load"
        );
        for i in 0..iterations {
            let m = mutate(&src, &mut rng);
            let name = format!("m{i}.{ext}");
            if check(&dir, &name, &m, &format!("{rel} mutation {i}")) {
                ok += 1;
            } else {
                errs += 1;
            }
        }
        // Random bytes with the format's magic in front.
        for i in 0..iterations / 4 {
            let n = rng.below(300);
            let mut m: Vec<u8> = src[..src.len().min(rng.below(64))].to_vec();
            m.extend((0..n).map(|_| rng.next() as u8));
            if check(
                &dir,
                &format!("r{i}.{ext}"),
                &m,
                &format!("{rel} random {i}"),
            ) {
                ok += 1;
            } else {
                errs += 1;
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    let own = OWN_PANICS.load(Ordering::SeqCst) - before;
    assert_eq!(own, 0, "{own} panics in glint's readers (see stderr)");
    eprintln!(
        "{ext}: {ok} mutated inputs loaded, {errs} rejected with an error; {} panics inside dependencies were caught",
        DEP_PANICS.load(Ordering::SeqCst)
    );
    assert!(
        ok > 0 && errs > 0,
        "ok {ok}, errors {errs}: the mutations must exercise both paths"
    );
}

#[test]
fn mutated_ply_files() {
    fuzz(
        &[
            "pbrt-v4/bitterli-veach-bidir/models/Mesh000.ply",
            "pbrt-v4/bitterli-veach-bidir/models/Mesh010.ply",
            "pbrt-v4/bitterli-veach-bidir/models/Mesh003.ply",
            "meshes/stanford-bunny/bun_zipper_res4.ply",
        ],
        "ply",
        400,
        0x1234_5678_9ABC_DEF1,
    );
}

#[test]
fn mutated_gzip_compressed_ply_files() {
    fuzz(
        &["pbrt-v4/bitterli-veach-bidir/models/Mesh003.ply"],
        "ply.gz",
        400,
        0x5555_AAAA_1234_4321,
    );
}

#[test]
fn mutated_obj_files() {
    fuzz(
        &["meshes/utah-teapot/teapot.obj"],
        "obj",
        300,
        0xDEAD_BEEF_0BAD_F00D,
    );
}

#[test]
fn mutated_gltf_files() {
    fuzz(
        &[
            "gltf/Box/glTF-Embedded/Box.gltf",
            "gltf/BoxTextured/glTF-Embedded/BoxTextured.gltf",
        ],
        "gltf",
        400,
        0x0F0F_1234_ABCD_9876,
    );
}
