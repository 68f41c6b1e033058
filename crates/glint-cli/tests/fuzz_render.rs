//! End-to-end robustness: mutated pbrt scenes that use textures, alpha, bump maps,
//! instancing, bilinear patches, Loop subdivision and the spherical camera are parsed, built
//! and rendered (tiny image, 1 spp). Nothing may panic, and every parse or build error must
//! name file:line:col. (glint-io's pbrt_fuzz.rs only parses; this also runs `Scene::build`
//! and the integrator, where texture lookups and instance transforms happen.)

use glint::integrator::Integrator;
use glint::render::{render, Callbacks, RenderOptions};
use glint::scene::{BuildOptions, Scene};
use std::path::Path;
use std::sync::atomic::AtomicBool;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data/");

/// xorshift64 with a fixed seed.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn base_scene() -> String {
    format!(
        r#"LookAt 0 3 8  0 0.5 0  0 1 0
Camera "perspective" "float fov" 40
Film "rgb" "integer xresolution" 8 "integer yresolution" 6
Sampler "zsobol" "integer pixelsamples" 1
Integrator "volpath" "integer maxdepth" 4
WorldBegin
LightSource "infinite" "rgb L" [0.5 0.5 0.5]
MakeNamedMedium "fog" "string type" "homogeneous" "rgb sigma_a" [0.1 0.2 0.3]
  "rgb sigma_s" [0.5 0.5 0.5] "float g" 0.3 "rgb Le" [0.1 0 0]
AttributeBegin
  MediumInterface "fog" ""
  Material "interface"
  Translate 0 1 -1
  Shape "sphere" "float radius" 0.8
AttributeEnd
AttributeBegin
  MediumInterface "fog" ""
  Material "dielectric"
  Translate 2 1 -1
  Shape "sphere" "float radius" 0.5
AttributeEnd
AttributeBegin
  AreaLightSource "diffuse" "rgb L" [4 4 4]
  Translate 0 4 0
  Shape "sphere" "float radius" 0.5
AttributeEnd
Texture "checks" "spectrum" "checkerboard" "float uscale" 8 "float vscale" 8
  "rgb tex1" [0.1 0.1 0.1] "rgb tex2" [0.9 0.9 0.9]
Texture "img" "spectrum" "imagemap" "string filename" "{d}meshes/utah-teapot/teapot.png"
  "string filter" "ewa"
Texture "bumps" "float" "fbm" "integer octaves" 4
Texture "holes" "float" "dots" "float uscale" 4 "float vscale" 4
Texture "mixed" "spectrum" "mix" "texture tex1" "checks" "texture tex2" "img" "float amount" 0.5
Material "diffuse" "texture reflectance" "checks"
Shape "trianglemesh" "point3 P" [-5 0 -5  5 0 -5  5 0 5  -5 0 5] "point2 uv" [0 0 1 0 1 1 0 1]
  "integer indices" [0 1 2 0 2 3]
Material "coateddiffuse" "texture reflectance" "mixed" "float roughness" 0.2
  "texture displacement" "bumps"
ObjectBegin "thing"
  Shape "sphere" "float radius" 0.4 "texture alpha" "holes"
  Shape "bilinearmesh" "point3 P" [0 0 0  1 0 0  0 1 0  1 1 0.5] "integer indices" [0 1 2 3]
ObjectEnd
AttributeBegin
  Translate -1.5 0.5 0
  ObjectInstance "thing"
AttributeEnd
AttributeBegin
  Translate 1.5 0.5 0
  Rotate 40 0 1 0
  Scale 1 2 1
  ObjectInstance "thing"
AttributeEnd
Material "conductor" "spectrum eta" "metal-Cu-eta" "spectrum k" "metal-Cu-k"
  "float roughness" 0.1
AttributeBegin
  Translate 0 0.5 2
  Shape "loopsubdiv" "integer levels" 2 "point3 P" [0 0 1  0.94 0 -0.33  -0.47 0.82 -0.33  -0.47 -0.82 -0.33]
    "integer indices" [0 1 2  0 2 3  0 3 1  1 3 2]
AttributeEnd
"#,
        d = DATA
    )
}

const SNIPPETS: &[&str] = &[
    "0",
    "-1",
    "1e30",
    "nan",
    "[",
    "]",
    "\"texture reflectance\" \"checks\"",
    "\"texture alpha\" \"holes\"",
    "\"float amount\" 2",
    "\"string wrap\" \"clamp\"",
    "\"string mapping\" \"spherical\"",
    "ObjectInstance \"thing\"",
    "ObjectBegin \"thing2\"",
    "ObjectEnd",
    "AttributeEnd",
    "Scale 0 1 1",
    "Camera \"spherical\"",
    "\"integer levels\" 9",
    "\"float scale\" -3",
    "MediumInterface \"fog\" \"\"",
    "MediumInterface \"\" \"fog\"",
    "\"float g\" 0.999",
    "\"rgb sigma_s\" [1e30 0 0]",
];

/// Mostly grammar-preserving mutations (numbers replaced by extreme values, snippets inserted
/// between tokens), so most mutants get past the parser and exercise building and rendering;
/// a few raw byte edits keep the error paths busy.
fn mutate(src: &[u8], rng: &mut Rng) -> Vec<u8> {
    const NUMBERS: &[&str] = &[
        "0", "-1", "1e30", "-1e30", "nan", "inf", "1e-30", "0.5", "7",
    ];
    let mut s = src.to_vec();
    for _ in 0..1 + rng.below(3) {
        let at = rng.below(s.len() + 1).min(s.len());
        let start = s[..at]
            .iter()
            .rposition(|c| c.is_ascii_whitespace())
            .map_or(0, |i| i + 1);
        let end = s[at..]
            .iter()
            .position(|c| c.is_ascii_whitespace())
            .map_or(s.len(), |i| at + i);
        match rng.below(10) {
            0 => {
                let n = (1 + rng.below(6)).min(s.len() - at);
                s.drain(at..at + n);
            }
            1 => s.insert(at, b" 0123456789.-e[]\"".as_slice()[rng.below(17)]),
            2 | 3 => {
                let snip = format!(" {} ", SNIPPETS[rng.below(SNIPPETS.len())]);
                s.splice(start..start, snip.bytes());
            }
            _ => {
                // Replace a number with an extreme one (else try again elsewhere next round).
                let tok = String::from_utf8_lossy(&s[start..end]).into_owned();
                if tok.parse::<f64>().is_ok() {
                    let n = NUMBERS[rng.below(NUMBERS.len())];
                    s.splice(start..end, n.bytes());
                }
            }
        }
    }
    s
}

fn located(e: &str) -> bool {
    // "<file>:<line>:<col>: ..." somewhere at the start.
    let head = e.split(": ").next().unwrap_or("");
    let parts: Vec<&str> = head.rsplitn(3, ':').collect();
    parts.len() == 3 && parts[0].parse::<u32>().is_ok() && parts[1].parse::<u32>().is_ok()
}

/// Parse, build and render one scene text; `Err` carries a parse or build error message.
fn run(text: &str) -> Result<(), String> {
    run_with(text, None)
}

/// `integrator` overrides the scene's (the mutants also run through SPPM).
fn run_with(text: &str, integrator: Option<&str>) -> Result<(), String> {
    let loaded =
        glint_io::parse_pbrt_str(text, "fuzz.pbrt", Path::new("/")).map_err(|e| e.to_string())?;
    let opts = BuildOptions {
        spp: Some(1),
        integrator: integrator.map(str::to_string),
        ..Default::default()
    };
    let (scene, _) = Scene::build(&loaded.desc, &opts).map_err(|e| e.to_string())?;
    let (integrator, _) = Integrator::from_desc(&scene.integrator, None)
        .map_err(|e| format!("fuzz.pbrt:1:1: {e}"))?;
    let cancel = AtomicBool::new(false);
    let ropts = RenderOptions {
        tile_size: 8,
        collect_stats: false,
        first_sample: 0,
        path_loop: Default::default(),
    };
    let _ = render(
        &scene,
        &integrator,
        &ropts,
        &cancel,
        Callbacks {
            on_progress: &|_, _, _| {},
            on_pass: &mut |_, _| {},
        },
    );
    Ok(())
}

#[test]
fn the_base_scene_renders() {
    run(&base_scene()).unwrap_or_else(|e| panic!("{e}"));
    run_with(&base_scene(), Some("sppm")).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn mutated_feature_scenes_never_panic_and_errors_are_located() {
    let src = base_scene();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut rng = Rng(0x5DEE_CE66_D1CE_4E5B);
    let (mut ok, mut errs) = (0, 0);
    for i in 0..1000 {
        let m = mutate(src.as_bytes(), &mut rng);
        let text = String::from_utf8_lossy(&m).into_owned();
        let integrator = (i % 4 == 3).then_some("sppm");
        match pool.install(|| std::panic::catch_unwind(|| run_with(&text, integrator))) {
            Err(_) => {
                std::fs::write(std::env::temp_dir().join("glint-fuzz-render.pbrt"), &text).ok();
                panic!("mutation {i} panicked (saved as glint-fuzz-render.pbrt in the temp dir)");
            }
            Ok(Ok(())) => ok += 1,
            Ok(Err(e)) => {
                errs += 1;
                assert!(
                    located(&e),
                    "mutation {i}: error without file:line:col: {e}"
                );
            }
        }
    }
    eprintln!("rendered {ok}, rejected with a located error {errs}");
    // Both paths must be exercised for the test to mean anything.
    assert!(ok > 100 && errs > 100, "ok {ok}, errors {errs}");
}
