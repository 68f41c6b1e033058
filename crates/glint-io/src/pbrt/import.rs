//! `Import`: an imported file is parsed by its own parser, in parallel with the importing
//! file, and merged into it in file order when the importing file ends.
//!
//! pbrt-v4 semantics (`parser.cpp` `parse`, `scene.cpp` `BasicSceneBuilder::CopyForImport`
//! and `MergeImported`):
//! - `Import` is only allowed inside the world block (an error before `WorldBegin`).
//! - The imported file's parser starts from a copy of the importing file's graphics state at
//!   the `Import`: CTM (and active-transform bits), reverse orientation, current material
//!   (named or not), area light, `Attribute` defaults, media, colour space, and the object
//!   definition being written, if any (its shapes join that object; an imported file cannot
//!   end it).
//! - It does NOT inherit the pushed attribute stack (an `AttributeEnd` without its own
//!   `AttributeBegin` is unmatched) nor the named coordinate systems: pbrt-v4 creates a new
//!   `BasicSceneBuilder`, whose `namedCoordinateSystems` is empty, so `CoordSysTransform
//!   "camera"` inside an imported file finds nothing (a warning) and a `CoordinateSystem`
//!   defined there is not seen by the importing file.
//! - Nothing of its graphics state leaks back: a `Transform`, `Material`,
//!   `ReverseOrientation`, `AreaLightSource` or `Attribute` inside the imported file does not
//!   affect the importing file after the `Import`.
//! - What it defines is global, as if written in place: shapes, lights, object definitions
//!   and instance uses, named materials and textures. pbrt-v4 adds them to the shared
//!   `BasicScene` and resolves names when the scene is created, so the importing file may use
//!   a named material, texture or object that an imported file defines. A name defined both
//!   in an imported file and elsewhere is an error ("multiply defined").
//!
//! glint merges in file order, so the `SceneDesc` is the one a sequential reading gives:
//! the entities of the importing file before the `Import`, then the imported file's, then
//! the rest, with material, texture and object indices remapped (pbrt-v4 adds an import's
//! shapes when it merges it, before the importing file's own, and materials and lights as
//! they are parsed, so its order depends on thread timing). Names follow glint's sequential rules: a texture must be defined earlier
//! in file order than its use (pbrt-v4 allows later definitions), so a texture name unknown
//! at its use while an earlier import is still running is deferred here and checked in file
//! order; named materials and objects are resolved when the whole scene is read.
//! The first error in file order is reported, with the location inside the imported file.
//! Decisions: an unclosed `AttributeBegin` in an imported file is a warning (as in the main
//! file; pbrt-v4 stops); `Option "seed"` given in an imported file counts when the importing
//! file gives none; media an imported file uses must be defined before the `Import`, and
//! `MakeNamedMedium` inside an imported file is an error (`Include` it instead).

use super::{Parser, ShapeRef, R};
use crate::error::SceneError;
use glint::desc::*;
use std::collections::{HashMap, HashSet};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};

/// Texture references at or above this value are deferred names (`Parser::deferred_textures`).
pub(super) const DEFERRED: u32 = 0xF000_0000;

/// Where a parser's own entities start in the importing parser's index space.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Base {
    pub materials: u32,
    pub textures: u32,
    pub objects: u32,
}

/// The lengths of the importing parser's lists when an `Import` started: where the imported
/// file's entities go in file order.
#[derive(Clone, Copy, Debug)]
pub(super) struct Marker {
    materials: usize,
    textures: usize,
    shapes: usize,
    lights: usize,
    objects: usize,
    warnings: usize,
    shape_materials: usize,
    mix: usize,
    instances: usize,
    material_uses: usize,
    deferred: usize,
    plys: usize,
    /// Inside an object definition: how many shapes it had.
    object_shapes: Option<usize>,
}

/// The imports of one file: parsed by worker threads (while slots are free) and by the file's
/// own thread once it ends, in file order as far as threads allow.
pub(super) struct Queue {
    jobs: Mutex<Jobs>,
    finished: Condvar,
}

/// Jobs are taken in order: those before `next` are running or done, the rest waiting.
#[derive(Default)]
struct Jobs {
    list: Vec<Job>,
    next: usize,
    running: usize,
}

enum Job {
    Waiting(Box<Parser>),
    Running,
    Done(Box<Parser>, R<()>),
    Panicked(Box<dyn std::any::Any + Send>),
}

impl Queue {
    pub(super) fn new() -> Queue {
        Queue {
            jobs: Mutex::new(Jobs::default()),
            finished: Condvar::new(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Jobs> {
        self.jobs.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn waiting(&self) -> usize {
        let jobs = self.lock();
        jobs.list.len() - jobs.next
    }

    /// Parses waiting imports until none is left.
    fn work(&self) {
        loop {
            let (i, mut kid) = {
                let mut jobs = self.lock();
                let i = jobs.next;
                let Some(job) = jobs.list.get_mut(i) else {
                    return;
                };
                let Job::Waiting(kid) = std::mem::replace(job, Job::Running) else {
                    unreachable!("jobs from `next` on are waiting")
                };
                jobs.next += 1;
                jobs.running += 1;
                (i, kid)
            };
            let done = match catch_unwind(AssertUnwindSafe(|| kid.parse_import())) {
                Ok(r) => Job::Done(kid, r),
                Err(panic) => Job::Panicked(panic),
            };
            let mut jobs = self.lock();
            jobs.list[i] = done;
            jobs.running -= 1;
            drop(jobs);
            self.finished.notify_all();
        }
    }

    /// Starts a worker thread on a free slot; false when there is none.
    fn spawn_worker(self: &Arc<Self>, free: &Arc<AtomicUsize>) -> bool {
        let Some(slot) = take_slot(free) else {
            return false;
        };
        let queue = self.clone();
        // If the thread cannot start, the slot is given back and the jobs stay queued.
        std::thread::Builder::new()
            .name("glint-import".into())
            .stack_size(STACK_BYTES)
            .spawn(move || {
                let _slot = slot;
                queue.work();
            })
            .is_ok()
    }

    /// Helps until every import is parsed, then hands them out in file order.
    fn finish(self: &Arc<Self>, free: &Arc<AtomicUsize>) -> Vec<(Box<Parser>, R<()>)> {
        while self.waiting() > 1 && self.spawn_worker(free) {}
        self.work();
        let mut jobs = self.lock();
        while jobs.running > 0 {
            jobs = self.finished.wait(jobs).unwrap_or_else(|e| e.into_inner());
        }
        std::mem::take(&mut *jobs)
            .list
            .into_iter()
            .map(|j| match j {
                Job::Done(kid, r) => (kid, r),
                Job::Panicked(panic) => resume_unwind(panic),
                Job::Waiting(_) | Job::Running => unreachable!("every import is parsed"),
            })
            .collect()
    }
}

/// Where an import's entities go.
pub(super) struct Started {
    marker: Marker,
}

/// Stack of an import thread: enough for imports nested `MAX_INCLUDE_DEPTH` deep.
const STACK_BYTES: usize = 64 << 20;

/// Threads import parsers may use besides the one that started the parse.
pub(super) fn thread_slots() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .saturating_sub(1)
}

/// A thread slot, given back when dropped.
pub(super) struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::SeqCst);
    }
}

pub(super) fn take_slot(free: &Arc<AtomicUsize>) -> Option<Slot> {
    free.fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| n.checked_sub(1))
        .ok()
        .map(|_| Slot(free.clone()))
}

/// Which parser an entity came from during a merge.
#[derive(Clone, Copy)]
enum Frag {
    Own,
    Kid(usize),
}

/// Old index (in the fragment's index space) → index in the merged parser's space.
struct IndexMap {
    base: u32,
    own: Vec<u32>,
    /// (the import's base, its map).
    kids: Vec<(u32, Vec<u32>)>,
    /// Deferred texture references: resolved index or a new deferred reference.
    own_deferred: Vec<u32>,
    kid_deferred: Vec<Vec<u32>>,
}

impl IndexMap {
    fn new(base: u32) -> IndexMap {
        IndexMap {
            base,
            own: Vec::new(),
            kids: Vec::new(),
            own_deferred: Vec::new(),
            kid_deferred: Vec::new(),
        }
    }

    fn own(&self, x: u32) -> u32 {
        if x >= DEFERRED {
            self.own_deferred[(x - DEFERRED) as usize]
        } else if x < self.base {
            x
        } else {
            self.own[(x - self.base) as usize]
        }
    }

    fn map(&self, f: Frag, x: u32) -> u32 {
        match f {
            Frag::Own => self.own(x),
            Frag::Kid(k) => {
                let (kb, m) = &self.kids[k];
                if x >= DEFERRED {
                    self.kid_deferred[k][(x - DEFERRED) as usize]
                } else if x < *kb {
                    // Defined by the importing file before the Import.
                    self.own(x)
                } else {
                    m[(x - kb) as usize]
                }
            }
        }
    }
}

/// Position of the importing file's element `i` once the imports' elements are placed at
/// `cuts` (`lens[k]` elements at `cuts[k]`).
fn own_pos(i: usize, cuts: &[usize], lens: &[usize]) -> usize {
    i + cuts
        .iter()
        .zip(lens)
        .filter(|(&c, _)| c <= i)
        .map(|(_, &l)| l)
        .sum::<usize>()
}

/// Position of import `k`'s element `j`.
fn kid_pos(k: usize, j: usize, cuts: &[usize], lens: &[usize]) -> usize {
    cuts[k] + lens[..k].iter().sum::<usize>() + j
}

/// `own[..cuts[0]]`, `kids[0]`, `own[cuts[0]..cuts[1]]`, `kids[1]`, …, the rest of `own`.
fn interleave<T>(own: Vec<T>, cuts: &[usize], kids: Vec<Vec<T>>) -> Vec<T> {
    let total = own.len() + kids.iter().map(Vec::len).sum::<usize>();
    let mut out = Vec::with_capacity(total);
    let mut own = own.into_iter();
    let mut taken = 0;
    for (&cut, kid) in cuts.iter().zip(kids) {
        out.extend(own.by_ref().take(cut - taken));
        taken = cut;
        out.extend(kid);
    }
    out.extend(own);
    out
}

fn remap_input(t: &mut TexInput, tex: &impl Fn(u32) -> u32) {
    if let TexInput::Texture(i) = t {
        *i = tex(*i);
    }
}

fn remap_shape(s: &mut ShapeDesc, mat: &impl Fn(u32) -> u32, tex: &impl Fn(u32) -> u32) {
    s.material = mat(s.material);
    if let Some(a) = &mut s.alpha {
        remap_input(a, tex);
    }
}

fn remap_texture(t: &mut TextureDesc, tex: &impl Fn(u32) -> u32) {
    match &mut t.kind {
        TextureKind::Scale { tex: a, scale: b } => {
            remap_input(a, tex);
            remap_input(b, tex);
        }
        TextureKind::Mix { tex1, tex2, amount } => {
            remap_input(tex1, tex);
            remap_input(tex2, tex);
            remap_input(amount, tex);
        }
        TextureKind::DirectionMix { tex1, tex2, .. }
        | TextureKind::Checkerboard { tex1, tex2, .. } => {
            remap_input(tex1, tex);
            remap_input(tex2, tex);
        }
        TextureKind::Dots {
            inside, outside, ..
        } => {
            remap_input(inside, tex);
            remap_input(outside, tex);
        }
        TextureKind::Constant { .. }
        | TextureKind::Bilerp { .. }
        | TextureKind::ImageMap { .. }
        | TextureKind::ImageAlpha { .. }
        | TextureKind::Marble { .. }
        | TextureKind::Fbm { .. }
        | TextureKind::Wrinkled { .. }
        | TextureKind::Windy => {}
    }
}

/// Rewrites every material and texture reference a parser's entities hold. (Mix materials
/// are still `[0, 0]`: the main file's `finish` sets them by name.)
fn remap_refs(p: &mut Parser, mat: impl Fn(u32) -> u32, tex: impl Fn(u32) -> u32) {
    for s in &mut p.desc.shapes {
        remap_shape(s, &mat, &tex);
    }
    for o in &mut p.desc.objects {
        for s in &mut o.shapes {
            remap_shape(s, &mat, &tex);
        }
    }
    if let Some((_, shapes, _)) = &mut p.current_object {
        for s in shapes {
            remap_shape(s, &mat, &tex);
        }
    }
    for m in &mut p.desc.materials {
        for (_, i) in &mut m.textures.params {
            *i = tex(*i);
        }
        if let Some(d) = &mut m.textures.displacement {
            *d = tex(*d);
        }
    }
    for t in &mut p.desc.textures {
        remap_texture(t, &tex);
    }
}

/// Imports inside one object definition: their shapes (`lens[i]` of import `kids[i]`) go
/// into it after its first `cuts[i]` shapes.
#[derive(Default)]
struct Splice {
    kids: Vec<usize>,
    cuts: Vec<usize>,
    lens: Vec<usize>,
}

/// Errors found while merging, ordered by where they are in file order: (chunk, line, col)
/// where the importing file's chunk k is 2k and import k is 2k + 1.
type Found = Vec<((usize, u32, u32), SceneError)>;

fn found(errors: &mut Found, chunk: usize, loc: &SourceLoc, message: String) {
    errors.push((
        (chunk, loc.line, loc.col),
        SceneError::parse(loc.clone(), message),
    ));
}

impl Parser {
    /// The `Import` directive: starts a parser for `file` from a copy of the graphics state,
    /// on a thread when one is free (else when this file ends, on this thread); its result
    /// is merged when this file ends.
    pub(super) fn import(&mut self, file: &str, loc: SourceLoc) -> R<()> {
        let depth = self.import_depth + self.stack.len();
        if depth >= super::MAX_INCLUDE_DEPTH {
            return Err(SceneError::parse(
                loc,
                format!(
                    "Import \"{file}\": files are nested more than {} deep (does a file import itself?)",
                    super::MAX_INCLUDE_DEPTH
                ),
            ));
        }
        let path = self.resolve_path(file);
        let text = std::fs::read(&path).map_err(|e| {
            SceneError::parse(
                loc.clone(),
                format!("Import: cannot read \"{}\": {e}", path.display()),
            )
        })?;
        let mut kid = Box::new(Parser::with_threads(&self.base_dir, self.threads.clone()));
        kid.import_depth = depth;
        kid.in_world = true;
        kid.gs = self.gs.clone();
        kid.base = Base {
            materials: self.base.materials + self.desc.materials.len() as u32,
            textures: self.base.textures + self.desc.textures.len() as u32,
            objects: self.base.objects + self.desc.objects.len() as u32,
        };
        kid.named_materials = self.named_materials.clone();
        kid.named_media = self.named_media.clone();
        kid.default_material = self.default_material;
        kid.float_textures = self.float_textures.clone();
        kid.spectrum_textures = self.spectrum_textures.clone();
        kid.objects = self.objects.clone();
        kid.image_cache = self.image_cache.clone();
        kid.warned_transform_begin = self.warned_transform_begin;
        if let Some((n, _, oloc)) = &self.current_object {
            kid.current_object = Some((n.clone(), Vec::new(), oloc.clone()));
            kid.inherited_object = true;
        }
        kid.push_source(&path.display().to_string(), text);
        let marker = Marker {
            materials: self.desc.materials.len(),
            textures: self.desc.textures.len(),
            shapes: self.desc.shapes.len(),
            lights: self.desc.lights.len(),
            objects: self.desc.objects.len(),
            warnings: self.warnings.len(),
            shape_materials: self.pending_shape_materials.len(),
            mix: self.pending_mix.len(),
            instances: self.pending_instances.len(),
            material_uses: self.named_material_uses.len(),
            deferred: self.deferred_textures.len(),
            plys: self.ply_loads.len(),
            object_shapes: self.current_object.as_ref().map(|(_, s, _)| s.len()),
        };
        self.imports.push(Started { marker });
        self.queue.lock().list.push(Job::Waiting(kid));
        // This thread goes on with the importing file; a worker takes the import if it can.
        self.queue.spawn_worker(&self.threads);
        Ok(())
    }

    /// Parses an imported file and merges its own imports (pbrt-v4 `parse` on the copy).
    fn parse_import(&mut self) -> R<()> {
        let parsed = self.run();
        self.merge_imports(parsed)?;
        if let Some((_, kind, loc)) = self.pushed.last() {
            let what = match kind {
                super::PushKind::Attribute => "AttributeBegin",
                super::PushKind::Object => "ObjectBegin",
            };
            let loc = loc.clone();
            self.warn(loc, format!("{what} is never closed in this imported file"));
        }
        Ok(())
    }

    /// Waits for this file's imports and merges them in file order; `parsed` is how this
    /// file's own parse ended. Returns the first error in file order.
    /// Also reads this file's PLY meshes (`plyload.rs`) while the imports run.
    pub(super) fn merge_imports(&mut self, parsed: R<()>) -> R<()> {
        // This file's first error, with the chunk of the file it is in (the chunk after
        // import k - 1 is k): a PLY file that cannot be read comes before the parse error.
        let own = match (self.load_plys(), parsed) {
            (Err((i, e)), _) => {
                let chunk = self.imports.iter().filter(|s| s.marker.plys <= i).count();
                Err((chunk, e))
            }
            (Ok(()), Err(e)) => Err((self.imports.len(), e)),
            (Ok(()), Ok(())) => Ok(()),
        };
        if self.imports.is_empty() {
            return own.map_err(|(_, e)| e);
        }
        let markers: Vec<Marker> = std::mem::take(&mut self.imports)
            .into_iter()
            .map(|s| s.marker)
            .collect();
        let (kids, results): (Vec<Parser>, Vec<R<()>>) = self
            .queue
            .finish(&self.threads)
            .into_iter()
            .map(|(kid, r)| (*kid, r))
            .unzip();
        self.merge(&markers, kids, results, own)
    }

    fn merge(
        &mut self,
        markers: &[Marker],
        mut kids: Vec<Parser>,
        results: Vec<R<()>>,
        own: Result<(), (usize, SceneError)>,
    ) -> R<()> {
        let n = kids.len();
        let top = self.import_depth == 0;
        let mut errors: Found = Vec::new();
        for (k, r) in results.into_iter().enumerate() {
            if let Err(e) = r {
                errors.push(((2 * k + 1, u32::MAX, u32::MAX), e));
            }
        }
        if let Err((chunk, e)) = own {
            errors.push(((2 * chunk, u32::MAX, u32::MAX), e));
        }

        // Materials: file order, one default material (the first one used), unique names.
        let mut mats = IndexMap::new(self.base.materials);
        let mut mat_keep: (Vec<bool>, Vec<Vec<bool>>) = (Vec::new(), Vec::new());
        {
            let base = self.base.materials;
            let mut next = base;
            let mut default = self.default_material.filter(|&d| d < base);
            let own_default = self.default_material.filter(|&d| d >= base);
            let mut names: HashSet<String> = self
                .named_materials
                .iter()
                .filter(|(_, &i)| i < base)
                .map(|(n, _)| n.clone())
                .collect();
            let mut add = |m: &MaterialDesc, is_default: bool, chunk: usize, errors: &mut Found| {
                if is_default {
                    if let Some(d) = default {
                        return (d, false);
                    }
                    default = Some(next);
                }
                if let Some(name) = &m.name {
                    if !names.insert(name.clone()) {
                        found(
                            errors,
                            chunk,
                            &m.loc,
                            format!(
                                "MakeNamedMaterial: named material \"{name}\" is already defined"
                            ),
                        );
                    }
                }
                next += 1;
                (next - 1, true)
            };
            let own = &self.desc.materials;
            mats.own = vec![0; own.len()];
            mat_keep.0 = vec![true; own.len()];
            let mut i = 0;
            for k in 0..=n {
                let end = if k < n {
                    markers[k].materials
                } else {
                    own.len()
                };
                while i < end {
                    let is_def = own_default == Some(base + i as u32);
                    (mats.own[i], mat_keep.0[i]) = add(&own[i], is_def, 2 * k, &mut errors);
                    i += 1;
                }
                if k < n {
                    let kid = &kids[k];
                    let kb = kid.base.materials;
                    let kd = kid.default_material.filter(|&d| d >= kb);
                    let (map, keep) = kid
                        .desc
                        .materials
                        .iter()
                        .enumerate()
                        .map(|(j, m)| add(m, kd == Some(kb + j as u32), 2 * k + 1, &mut errors))
                        .unzip();
                    mats.kids.push((kb, map));
                    mat_keep.1.push(keep);
                }
            }
            self.default_material = default;
        }

        // Textures: file order, unique names; deferred names resolved against the textures
        // of the imports before the reference.
        let mut texs = IndexMap::new(self.base.textures);
        let mut deferred = Vec::new();
        {
            let base = self.base.textures;
            let mut next = base;
            let mut names: HashSet<(String, bool)> = HashSet::new();
            for (map, spectrum) in [
                (&self.float_textures, false),
                (&self.spectrum_textures, true),
            ] {
                names.extend(
                    map.iter()
                        .filter(|(_, &i)| i < base)
                        .map(|(n, _)| (n.clone(), spectrum)),
                );
            }
            let mut from_imports: HashMap<(String, bool), u32> = HashMap::new();
            let mut add = |t: &TextureDesc, chunk: usize, errors: &mut Found| {
                let spectrum = t.ty == TexType::Spectrum;
                if !names.insert((t.name.clone(), spectrum)) {
                    let ty = if spectrum { "spectrum" } else { "float" };
                    found(
                        errors,
                        chunk,
                        &t.loc,
                        format!("Texture \"{0}\": redefining {ty} texture \"{0}\"", t.name),
                    );
                }
                next += 1;
                next - 1
            };
            let own_tables = (&self.float_textures, &self.spectrum_textures);
            let mut resolve = |entry: &(String, bool, SourceLoc),
                               from_imports: &HashMap<(String, bool), u32>,
                               chunk: usize,
                               errors: &mut Found| {
                let (name, spectrum, loc) = entry;
                if let Some(&i) = from_imports.get(&(name.clone(), *spectrum)) {
                    return i;
                }
                if top {
                    let other = (name.clone(), !spectrum);
                    let other_known = from_imports.contains_key(&other)
                        || if *spectrum {
                            own_tables.0.contains_key(name)
                        } else {
                            own_tables.1.contains_key(name)
                        };
                    let (kind, other_kind) = if *spectrum {
                        ("spectrum", "float")
                    } else {
                        ("float", "spectrum")
                    };
                    found(
                        errors,
                        chunk,
                        loc,
                        if other_known {
                            format!("\"{name}\" is a {other_kind} texture, but a {kind} texture is needed here")
                        } else {
                            format!("{kind} texture \"{name}\" is not defined")
                        },
                    );
                    return 0;
                }
                deferred.push(entry.clone());
                DEFERRED + deferred.len() as u32 - 1
            };
            let own = &self.desc.textures;
            let own_def = &self.deferred_textures;
            texs.own = vec![0; own.len()];
            texs.own_deferred = vec![0; own_def.len()];
            let (mut i, mut d) = (0, 0);
            for k in 0..=n {
                let (end, dend) = if k < n {
                    (markers[k].textures, markers[k].deferred)
                } else {
                    (own.len(), own_def.len())
                };
                while d < dend {
                    texs.own_deferred[d] = resolve(&own_def[d], &from_imports, 2 * k, &mut errors);
                    d += 1;
                }
                while i < end {
                    texs.own[i] = add(&own[i], 2 * k, &mut errors);
                    i += 1;
                }
                if k < n {
                    let kid = &kids[k];
                    let kd: Vec<u32> = kid
                        .deferred_textures
                        .iter()
                        .map(|e| resolve(e, &from_imports, 2 * k + 1, &mut errors))
                        .collect();
                    texs.kid_deferred.push(kd);
                    let map: Vec<u32> = kid
                        .desc
                        .textures
                        .iter()
                        .map(|t| add(t, 2 * k + 1, &mut errors))
                        .collect();
                    for (t, &m) in kid.desc.textures.iter().zip(&map) {
                        from_imports.insert((t.name.clone(), t.ty == TexType::Spectrum), m);
                    }
                    texs.kids.push((kid.base.textures, map));
                }
            }
        }

        // Objects: unique names.
        {
            let base = self.base.objects;
            let mut names: HashSet<String> = self
                .objects
                .iter()
                .filter(|(_, &i)| i < base)
                .map(|(n, _)| n.clone())
                .collect();
            let own = &self.desc.objects;
            let mut i = 0;
            for k in 0..=n {
                let end = markers.get(k).map_or(own.len(), |m| m.objects);
                let part = own[i..end].iter().map(|o| (o, 2 * k));
                let kid = kids
                    .get(k)
                    .into_iter()
                    .flat_map(|p| p.desc.objects.iter().map(move |o| (o, 2 * k + 1)));
                for (o, chunk) in part.chain(kid) {
                    if !names.insert(o.name.clone()) {
                        found(
                            &mut errors,
                            chunk,
                            &o.loc,
                            format!("ObjectBegin: object \"{}\" is already defined", o.name),
                        );
                    }
                }
                i = end;
            }
        }

        if let Some((_, e)) = errors.into_iter().min_by_key(|(key, _)| *key) {
            return Err(e);
        }

        // Every reference into the merged index space.
        remap_refs(self, |x| mats.map(Frag::Own, x), |x| texs.map(Frag::Own, x));
        for (k, kid) in kids.iter_mut().enumerate() {
            remap_refs(
                kid,
                |x| mats.map(Frag::Kid(k), x),
                |x| texs.map(Frag::Kid(k), x),
            );
        }

        // Shapes of imports inside an object definition join that object.
        // (object index in `self.desc.objects`, or its length for the open one) →
        // (imports, cuts, lens) of the shapes placed into it.
        let mut splices: HashMap<usize, Splice> = HashMap::new();
        for (k, m) in markers.iter().enumerate() {
            if let Some(c) = m.object_shapes {
                let len = kids[k]
                    .current_object
                    .as_ref()
                    .map_or(0, |(_, s, _)| s.len());
                let e = splices.entry(m.objects).or_default();
                e.kids.push(k);
                e.cuts.push(c);
                e.lens.push(len);
            }
        }
        for (&o, Splice { kids: ks, cuts, .. }) in &splices {
            let parts: Vec<Vec<ShapeDesc>> = ks
                .iter()
                .map(|&k| {
                    kids[k]
                        .current_object
                        .as_mut()
                        .map(|(_, s, _)| std::mem::take(s))
                        .unwrap_or_default()
                })
                .collect();
            let target = if o < self.desc.objects.len() {
                Some(&mut self.desc.objects[o].shapes)
            } else {
                self.current_object.as_mut().map(|(_, s, _)| s)
            };
            if let Some(t) = target {
                *t = interleave(std::mem::take(t), cuts, parts);
            }
        }

        // Positions in the merged lists, for references by position.
        let cuts = |f: fn(&Marker) -> usize| markers.iter().map(f).collect::<Vec<_>>();
        let (shape_cuts, object_cuts) = (cuts(|m| m.shapes), cuts(|m| m.objects));
        let shape_lens: Vec<usize> = kids.iter().map(|k| k.desc.shapes.len()).collect();
        let object_lens: Vec<usize> = kids.iter().map(|k| k.desc.objects.len()).collect();
        let objects_after = self.desc.objects.len() + object_lens.iter().sum::<usize>();
        let own_objects = self.desc.objects.len();
        let open_object = self.current_object.is_some();
        let in_object = |o: usize, s: usize, k: Option<usize>| match splices.get(&o) {
            None => s,
            Some(Splice {
                kids: ks,
                cuts,
                lens,
            }) => match k {
                None => own_pos(s, cuts, lens),
                Some(k) => {
                    let i = ks.iter().position(|&x| x == k).unwrap_or(0);
                    kid_pos(i, s, cuts, lens)
                }
            },
        };
        let own_object_pos = |o: usize| {
            if o < own_objects {
                own_pos(o, &object_cuts, &object_lens)
            } else {
                objects_after
            }
        };
        let own_ref = |r: ShapeRef| match r {
            ShapeRef::World(i) => Some(ShapeRef::World(own_pos(i, &shape_cuts, &shape_lens))),
            ShapeRef::Object(o, s) if o < own_objects || (o == own_objects && open_object) => {
                Some(ShapeRef::Object(own_object_pos(o), in_object(o, s, None)))
            }
            // An object that is never closed: its shapes are dropped.
            ShapeRef::Object(..) => None,
        };
        let kid_ref = |k: usize, kid_objects: usize, inherited: bool, r: ShapeRef| match r {
            ShapeRef::World(j) => Some(ShapeRef::World(kid_pos(k, j, &shape_cuts, &shape_lens))),
            ShapeRef::Object(o, s) if o < kid_objects => Some(ShapeRef::Object(
                kid_pos(k, o, &object_cuts, &object_lens),
                s,
            )),
            ShapeRef::Object(o, s) if inherited && o == kid_objects => {
                let t = markers[k].objects;
                Some(ShapeRef::Object(
                    own_object_pos(t),
                    in_object(t, s, Some(k)),
                ))
            }
            ShapeRef::Object(..) => None,
        };
        let own_unused = std::mem::take(&mut self.unused_shapes);
        let mut kid_refs = Vec::new();
        for (k, kid) in kids.iter_mut().enumerate() {
            let (objects, inherited) = (kid.desc.objects.len(), kid.inherited_object);
            kid_refs.push(
                std::mem::take(&mut kid.pending_shape_materials)
                    .into_iter()
                    .filter_map(|(r, name, loc)| {
                        kid_ref(k, objects, inherited, r).map(|r| (r, name, loc))
                    })
                    .collect::<Vec<_>>(),
            );
            // Unused PLY slots: an unordered list.
            for r in std::mem::take(&mut kid.unused_shapes) {
                if let Some(r) = kid_ref(k, objects, inherited, r) {
                    self.unused_shapes.push(r);
                }
            }
        }
        // (A reference dropped before an import's marker moves that import's cut.)
        let mut ref_cuts = cuts(|m| m.shape_materials);
        let mut own_refs = Vec::new();
        for (i, (r, name, loc)) in std::mem::take(&mut self.pending_shape_materials)
            .into_iter()
            .enumerate()
        {
            match own_ref(r) {
                Some(r) => own_refs.push((r, name, loc)),
                None => ref_cuts
                    .iter_mut()
                    .filter(|c| **c > i)
                    .for_each(|c| *c -= 1),
            }
        }
        self.pending_shape_materials = interleave(own_refs, &ref_cuts, kid_refs);
        for r in own_unused {
            if let Some(r) = own_ref(r) {
                self.unused_shapes.push(r);
            }
        }

        // Mix materials by their (own-list) position.
        let base_m = self.base.materials;
        let own_mix: Vec<_> = std::mem::take(&mut self.pending_mix)
            .into_iter()
            .map(|(m, names, loc)| {
                let to = mats.map(Frag::Own, base_m + m as u32);
                ((to - base_m) as usize, names, loc)
            })
            .collect();
        let kid_mix: Vec<Vec<_>> = kids
            .iter_mut()
            .enumerate()
            .map(|(k, kid)| {
                let kb = kid.base.materials;
                std::mem::take(&mut kid.pending_mix)
                    .into_iter()
                    .map(|(m, names, loc)| {
                        let to = mats.map(Frag::Kid(k), kb + m as u32);
                        ((to - base_m) as usize, names, loc)
                    })
                    .collect()
            })
            .collect();
        self.pending_mix = interleave(own_mix, &cuts(|m| m.mix), kid_mix);

        // The lists themselves, in file order.
        let mat_cuts: Vec<usize> = markers
            .iter()
            .map(|m| mat_keep.0[..m.materials].iter().filter(|&&k| k).count())
            .collect();
        let own_mats: Vec<_> = std::mem::take(&mut self.desc.materials)
            .into_iter()
            .zip(std::mem::take(&mut mat_keep.0))
            .filter_map(|(m, keep)| keep.then_some(m))
            .collect();
        let kid_mats: Vec<Vec<_>> = kids
            .iter_mut()
            .zip(std::mem::take(&mut mat_keep.1))
            .map(|(kid, keep)| {
                std::mem::take(&mut kid.desc.materials)
                    .into_iter()
                    .zip(keep)
                    .filter_map(|(m, keep)| keep.then_some(m))
                    .collect()
            })
            .collect();
        self.desc.materials = interleave(own_mats, &mat_cuts, kid_mats);
        macro_rules! merge_list {
            ($($field:ident).+, $cut:ident) => {{
                let parts: Vec<Vec<_>> = kids
                    .iter_mut()
                    .map(|kid| std::mem::take(&mut kid.$($field).+))
                    .collect();
                let own = std::mem::take(&mut self.$($field).+);
                self.$($field).+ = interleave(own, &cuts(|m| m.$cut), parts);
            }};
        }
        merge_list!(desc.textures, textures);
        merge_list!(desc.shapes, shapes);
        merge_list!(desc.lights, lights);
        merge_list!(desc.objects, objects);
        merge_list!(warnings, warnings);
        merge_list!(pending_instances, instances);
        merge_list!(named_material_uses, material_uses);
        self.deferred_textures = deferred;

        // Name tables in the merged index space (entries from the importing parser's own
        // importer, below the bases, stay).
        let (bm, bt, bo) = (self.base.materials, self.base.textures, self.base.objects);
        self.named_materials.retain(|_, i| *i < bm);
        for (j, m) in self.desc.materials.iter().enumerate() {
            if let Some(name) = &m.name {
                self.named_materials.insert(name.clone(), bm + j as u32);
            }
        }
        self.float_textures.retain(|_, i| *i < bt);
        self.spectrum_textures.retain(|_, i| *i < bt);
        for (j, t) in self.desc.textures.iter().enumerate() {
            let table = match t.ty {
                TexType::Float => &mut self.float_textures,
                TexType::Spectrum => &mut self.spectrum_textures,
            };
            table.insert(t.name.clone(), bt + j as u32);
        }
        self.objects.retain(|_, i| *i < bo);
        for (j, o) in self.desc.objects.iter().enumerate() {
            self.objects.insert(o.name.clone(), bo + j as u32);
        }
        for kid in kids {
            self.image_cache.extend(kid.image_cache);
            self.warned_transform_begin |= kid.warned_transform_begin;
            if self.option_seed.is_none() {
                self.option_seed = kid.option_seed;
            }
        }
        Ok(())
    }
}
