//! Mutated scenes never panic, and every error names a location.

mod common;

use common::XorShift;
use std::path::Path;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data");

const SNIPPETS: &[&str] = &[
    "[",
    "]",
    "\"",
    "#",
    "\n",
    " ",
    "-",
    ".",
    "e",
    "1e40",
    "AttributeEnd",
    "AttributeBegin",
    "WorldBegin",
    "Shape",
    "\"float radius\"",
    "\"rgb L\"",
    "\"integer indices\"",
    "NamedMaterial",
    "Include",
    "\"\\",
    "ObjectBegin \"x\"",
    "ObjectInstance \"x\"",
    "Transform",
    "\"bool twosided\"",
    "true",
    "\"string type\"",
    "Material \"mix\"",
    "Texture",
    "MakeNamedMedium \"m\"",
    "MediumInterface \"m\"",
    "\"homogeneous\"",
];

fn mutate(src: &[u8], rng: &mut XorShift) -> Vec<u8> {
    let mut s = src.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(s.len() + 1).min(s.len());
        match rng.below(5) {
            0 => {
                let n = (1 + rng.below(8)).min(s.len() - at);
                s.drain(at..at + n);
            }
            1 => s.insert(at, rng.next() as u8),
            2 => {
                let n = (1 + rng.below(40)).min(s.len() - at);
                let piece: Vec<u8> = s[at..at + n].to_vec();
                let to = rng.below(s.len() + 1).min(s.len());
                s.splice(to..to, piece);
            }
            3 => {
                let snip = SNIPPETS[rng.below(SNIPPETS.len())].as_bytes();
                s.splice(at..at, snip.iter().copied());
            }
            _ => {
                // Replace a whitespace-separated token with a snippet.
                let start = s[..at]
                    .iter()
                    .rposition(|c| c.is_ascii_whitespace())
                    .map_or(0, |i| i + 1);
                let end = s[at..]
                    .iter()
                    .position(|c| c.is_ascii_whitespace())
                    .map_or(s.len(), |i| at + i);
                let snip = SNIPPETS[rng.below(SNIPPETS.len())].as_bytes();
                s.splice(start..end, snip.iter().copied());
            }
        }
    }
    s
}

fn has_line_col(e: &str) -> bool {
    // "<file>:<line>:<col>: " somewhere.
    e.split(": ").next().is_some_and(|head| {
        let parts: Vec<&str> = head.rsplitn(3, ':').collect();
        parts.len() == 3
            && parts[0].parse::<u32>().is_ok_and(|c| c >= 1)
            && parts[1].parse::<u32>().is_ok_and(|l| l >= 1)
    })
}

#[test]
fn mutated_cornell_box_never_panics_and_errors_are_located() {
    let path = Path::new(DATA).join("cornell-box/bitterli-cornell-box/pbrt-v4/scene-v4.pbrt");
    let src = std::fs::read(&path)
        .unwrap_or_else(|e| panic!("test data {} is missing: {e}", path.display()));
    let base = path.parent().unwrap();
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let (mut ok, mut errs) = (0, 0);
    for i in 0..3000 {
        let m = mutate(&src, &mut rng);
        let text = String::from_utf8_lossy(&m).into_owned();
        let r = std::panic::catch_unwind(|| glint_io::parse_pbrt_str(&text, "fuzz.pbrt", base));
        match r {
            Err(_) => {
                std::fs::write(std::env::temp_dir().join("glint-fuzz-panic.pbrt"), &text).ok();
                panic!(
                    "mutation {i} panicked (input saved to the temp dir as glint-fuzz-panic.pbrt)"
                );
            }
            Ok(Ok(_)) => ok += 1,
            Ok(Err(e)) => {
                errs += 1;
                let s = e.to_string();
                assert!(
                    has_line_col(&s),
                    "mutation {i}: error without file:line:col: {s}"
                );
            }
        }
    }
    // The mutations must exercise both paths.
    assert!(ok > 100 && errs > 100, "ok {ok}, errors {errs}");
}

#[test]
fn arbitrary_bytes_never_panic() {
    let mut rng = XorShift(12345);
    for _ in 0..2000 {
        let n = rng.below(200);
        let bytes: Vec<u8> = (0..n)
            .map(|_| {
                let r = rng.next();
                if r % 3 < 1 {
                    b"[]\" #\n\\.-e0123456789tfWorldBeginShape"[(r >> 8) as usize % 36]
                } else {
                    (r >> 16) as u8
                }
            })
            .collect();
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let r =
            std::panic::catch_unwind(|| glint_io::parse_pbrt_str(&text, "b.pbrt", Path::new(".")));
        match r {
            Err(_) => panic!("panicked on {text:?}"),
            Ok(Err(e)) => assert!(has_line_col(&e.to_string()), "{e}"),
            Ok(Ok(_)) => {}
        }
    }
}
