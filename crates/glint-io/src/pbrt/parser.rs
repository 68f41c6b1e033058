//! The pbrt-v4 scene-language parser: tokens → directives → graphics state → `SceneDesc`.

use super::lexer::{decode_string, parse_int, parse_number, Lexer, TokKind, Token};
use super::params::{PType, Param, ParamList, SpecKind, Values};
use crate::error::{SceneError, Warning};
use glam::{Mat4, Vec2, Vec3};
use glint::desc::*;
use glint::math::{Rgb, Transform};
use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[path = "import.rs"]
mod import;
#[path = "plyload.rs"]
mod plyload;

type R<T> = Result<T, SceneError>;

/// Deepest `Include` nesting accepted (catches include cycles).
pub const MAX_INCLUDE_DEPTH: usize = 64;

struct Source {
    name: Arc<str>,
    text: Vec<u8>,
}

/// What the current material is.
#[derive(Clone, Debug)]
enum MatRef {
    Default,
    Index(u32),
    Named(String, SourceLoc),
}

const ATTR_TARGETS: [&str; 5] = ["shape", "light", "material", "medium", "texture"];

#[derive(Clone)]
struct GraphicsState {
    ctm: Transform,
    active_start: bool,
    active_end: bool,
    material: MatRef,
    area_light: Option<AreaLightDesc>,
    reverse_orientation: bool,
    /// `MediumInterface` names (inside, outside; "" is vacuum) and where it was given.
    media: (String, String, SourceLoc),
    /// `Attribute` defaults per target (shape, light, material, medium, texture).
    attributes: [Vec<Param>; 5],
}

impl Default for GraphicsState {
    fn default() -> Self {
        GraphicsState {
            ctm: Transform::IDENTITY,
            active_start: true,
            active_end: true,
            material: MatRef::Default,
            area_light: None,
            reverse_orientation: false,
            media: Default::default(),
            attributes: Default::default(),
        }
    }
}

/// Where a shape lives: the world's shape list or an object definition (object index,
/// shape index within it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ShapeRef {
    World(usize),
    Object(usize, usize),
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum PushKind {
    Attribute,
    Object,
}

pub struct Parser {
    sources: Vec<Source>,
    stack: Vec<Lexer>,
    peeked: Option<Token>,
    /// Where the last file that ended ended (for "the file ended" errors).
    eof_loc: SourceLoc,
    /// pbrt-v4's search directory: relative paths resolve against it.
    base_dir: PathBuf,
    pub warnings: Vec<Warning>,
    pub desc: SceneDesc,

    gs: GraphicsState,
    pushed: Vec<(GraphicsState, PushKind, SourceLoc)>,
    in_world: bool,
    named_coord_sys: HashMap<String, Transform>,
    named_materials: HashMap<String, u32>,
    /// `MakeNamedMedium` names: the medium's index, or `None` for a medium type glint
    /// renders as vacuum (warned where it was defined).
    named_media: HashMap<String, Option<u32>>,
    /// The camera's medium name and the `MediumInterface` that gave it.
    camera_medium: (String, SourceLoc),
    default_material: Option<u32>,
    /// NamedMaterial directives, checked once the whole scene is read.
    named_material_uses: Vec<(String, SourceLoc)>,
    /// Shapes whose named material was not defined yet when they appeared.
    pending_shape_materials: Vec<(ShapeRef, String, SourceLoc)>,
    /// Mix materials: (material index, names, location of "materials").
    pending_mix: Vec<(usize, [String; 2], SourceLoc)>,
    /// Object name → index into `desc.objects`.
    objects: HashMap<String, u32>,
    current_object: Option<(String, Vec<ShapeDesc>, SourceLoc)>,
    /// `ObjectInstance` uses, resolved at the end: pbrt-v4 allows an instance to name an
    /// object defined later in the file.
    pending_instances: Vec<(String, Transform, SourceLoc)>,
    option_seed: Option<i64>,
    sampler_seed: Option<i32>,
    /// sppm's own "seed", which pbrt-v4 defaults to the global seed.
    integrator_seed: Option<i64>,
    warned_transform_begin: bool,
    /// Named textures (pbrt-v4 keeps float and spectrum names apart): index into
    /// `desc.textures`.
    float_textures: HashMap<String, u32>,
    spectrum_textures: HashMap<String, u32>,
    /// Decoded texture images by (resolved path, encoding), shared between textures.
    image_cache: HashMap<(PathBuf, String), Arc<TexImage>>,
    /// Where this parser's own materials, textures and objects start in the importing
    /// file's index space (all zero for the main file; see `import.rs`).
    base: import::Base,
    /// `Import`s started by this file, in file order, merged when the file ends.
    imports: Vec<import::Started>,
    /// Their parsers, waiting or being parsed.
    queue: Arc<import::Queue>,
    /// Texture names not defined when referenced while an earlier `Import` (or, inside an
    /// imported file, an earlier sibling) may still define them: (name, spectrum, where).
    /// References hold `import::DEFERRED + position` until the merge resolves them.
    deferred_textures: Vec<(String, bool, SourceLoc)>,
    /// How many `Import`s deep this parser is (0: the main file).
    import_depth: usize,
    /// The current object definition was begun by the importing file (pbrt-v4 lets an
    /// imported file add shapes to it, but not end it).
    inherited_object: bool,
    /// Free slots for import threads, shared by every parser of the scene.
    threads: Arc<std::sync::atomic::AtomicUsize>,
    /// `plymesh` files to read when this file ends (`plyload.rs`).
    ply_loads: Vec<plyload::PlyLoad>,
    /// Shape slots a PLY mesh did not need, removed by `finish`.
    unused_shapes: Vec<ShapeRef>,
}

fn describe(kind: TokKind, text: &[u8]) -> String {
    let s = String::from_utf8_lossy(text);
    let s: String = if s.chars().count() > 40 {
        s.chars().take(40).collect::<String>() + "…"
    } else {
        s.into_owned()
    };
    match kind {
        TokKind::Str { .. } => format!("the string \"{s}\""),
        TokKind::LBracket => "'['".into(),
        TokKind::RBracket => "']'".into(),
        TokKind::Word => format!("'{s}'"),
    }
}

impl Parser {
    pub fn new(base_dir: &Path) -> Parser {
        let free = std::sync::atomic::AtomicUsize::new(import::thread_slots());
        Parser::with_threads(base_dir, Arc::new(free))
    }

    /// A parser sharing `threads` (the free import-thread slots) with others.
    fn with_threads(base_dir: &Path, threads: Arc<std::sync::atomic::AtomicUsize>) -> Parser {
        Parser {
            sources: Vec::new(),
            stack: Vec::new(),
            peeked: None,
            eof_loc: SourceLoc::default(),
            base_dir: base_dir.to_path_buf(),
            warnings: Vec::new(),
            desc: SceneDesc::default(),
            gs: GraphicsState::default(),
            pushed: Vec::new(),
            in_world: false,
            named_coord_sys: HashMap::new(),
            named_materials: HashMap::new(),
            named_media: HashMap::new(),
            camera_medium: Default::default(),
            default_material: None,
            named_material_uses: Vec::new(),
            pending_shape_materials: Vec::new(),
            pending_mix: Vec::new(),
            objects: HashMap::new(),
            current_object: None,
            pending_instances: Vec::new(),
            option_seed: None,
            sampler_seed: None,
            integrator_seed: None,
            warned_transform_begin: false,
            float_textures: HashMap::new(),
            spectrum_textures: HashMap::new(),
            image_cache: HashMap::new(),
            base: import::Base::default(),
            imports: Vec::new(),
            queue: Arc::new(import::Queue::new()),
            deferred_textures: Vec::new(),
            import_depth: 0,
            inherited_object: false,
            threads,
            ply_loads: Vec::new(),
            unused_shapes: Vec::new(),
        }
    }

    /// Parses a whole source (and what it includes), then finishes the scene.
    pub fn parse_source(&mut self, name: &str, text: Vec<u8>) -> R<()> {
        self.push_source(name, text);
        let parsed = self.run();
        // Imported files are merged in file order; the first error in file order wins.
        self.merge_imports(parsed)?;
        self.finish()
    }

    fn push_source(&mut self, name: &str, text: Vec<u8>) {
        let id = self.sources.len() as u32;
        self.sources.push(Source {
            name: name.into(),
            text,
        });
        self.stack.push(Lexer::new(id));
    }

    // -----------------------------------------------------------------------------------
    // Tokens

    fn loc(&self, t: &Token) -> SourceLoc {
        SourceLoc {
            file: self.sources[t.src as usize].name.clone(),
            line: t.line,
            col: t.col,
        }
    }

    fn text(&self, t: &Token) -> &[u8] {
        &self.sources[t.src as usize].text[t.start..t.end]
    }

    fn next_token(&mut self) -> R<Option<Token>> {
        if let Some(t) = self.peeked.take() {
            return Ok(Some(t));
        }
        loop {
            let Some(lx) = self.stack.last_mut() else {
                return Ok(None);
            };
            let src = &self.sources[lx.src as usize];
            match lx.next(&src.text) {
                Ok(Some(t)) => return Ok(Some(t)),
                Ok(None) => {
                    let (line, col) = lx.position();
                    self.eof_loc = SourceLoc {
                        file: src.name.clone(),
                        line,
                        col,
                    };
                    self.stack.pop();
                }
                Err(e) => {
                    return Err(SceneError::parse(
                        SourceLoc {
                            file: src.name.clone(),
                            line: e.line,
                            col: e.col,
                        },
                        e.message,
                    ))
                }
            }
        }
    }

    fn peek_token(&mut self) -> R<Option<Token>> {
        if self.peeked.is_none() {
            self.peeked = self.next_token()?;
        }
        Ok(self.peeked)
    }

    /// The next token, or an error "expected `what`" at the end of the file.
    fn require(&mut self, what: &str, ctx: &str) -> R<Token> {
        match self.next_token()? {
            Some(t) => Ok(t),
            None => Err(SceneError::parse(
                self.eof_loc.clone(),
                format!("{ctx}: expected {what}, but the file ended"),
            )),
        }
    }

    fn unexpected(&self, t: &Token, what: &str, ctx: &str) -> SceneError {
        SceneError::parse(
            self.loc(t),
            format!(
                "{ctx}: expected {what}, found {}",
                describe(t.kind, self.text(t))
            ),
        )
    }

    fn expect_string(&mut self, what: &str, ctx: &str) -> R<(String, SourceLoc)> {
        let t = self.require(what, ctx)?;
        match t.kind {
            TokKind::Str { escaped } => Ok((decode_string(self.text(&t), escaped), self.loc(&t))),
            _ => Err(self.unexpected(&t, what, ctx)),
        }
    }

    fn expect_number(&mut self, ctx: &str) -> R<f32> {
        let t = self.require("a number", ctx)?;
        if t.kind == TokKind::Word {
            if let Some(v) = parse_number(self.text(&t)) {
                return Ok(v as f32);
            }
        }
        Err(self.unexpected(&t, "a number", ctx))
    }

    fn numbers<const N: usize>(&mut self, ctx: &str) -> R<[f32; N]> {
        let mut v = [0.0; N];
        for x in v.iter_mut() {
            *x = self.expect_number(ctx)?;
        }
        Ok(v)
    }

    /// `[ 16 numbers ]` (the brackets are optional).
    fn matrix(&mut self, ctx: &str) -> R<[f32; 16]> {
        let bracket = matches!(self.peek_token()?, Some(t) if t.kind == TokKind::LBracket);
        if bracket {
            self.next_token()?;
        }
        let m = self.numbers::<16>(ctx)?;
        if bracket {
            let t = self.require("']' after the 16 matrix values", ctx)?;
            if t.kind != TokKind::RBracket {
                return Err(self.unexpected(&t, "']' after the 16 matrix values", ctx));
            }
        }
        Ok(m)
    }

    // -----------------------------------------------------------------------------------
    // Parameter lists

    fn param_list(&mut self, ctx: &str) -> R<ParamList> {
        let mut params = Vec::new();
        while let Some(t) = self.peek_token()? {
            let TokKind::Str { escaped } = t.kind else {
                break;
            };
            self.next_token()?;
            params.push(self.param(&t, escaped, ctx)?);
        }
        let mut list = ParamList::new(params);
        list.base_dir = self.base_dir.clone();
        Ok(list)
    }

    fn param(&mut self, decl_tok: &Token, escaped: bool, ctx: &str) -> R<Param> {
        let loc = self.loc(decl_tok);
        let decl = decode_string(self.text(decl_tok), escaped);
        let words: Vec<&str> = decl.split_whitespace().collect();
        if words.len() != 2 {
            return Err(SceneError::parse(
                loc,
                format!("{ctx}: expected a parameter declaration \"type name\", found \"{decl}\""),
            ));
        }
        let Some(ty) = PType::from_decl(words[0]) else {
            return Err(SceneError::parse(
                loc,
                format!(
                    "{ctx}: unknown parameter type \"{}\" in \"{decl}\" (expected integer, float, \
                     point2, vector2, point3, vector3, normal, rgb, spectrum, blackbody, bool, \
                     string or texture)",
                    words[0]
                ),
            ));
        };
        let name = words[1].to_string();
        let pctx = format!("{ctx}: parameter \"{decl}\"");

        let first = self.require("a value or '['", &pctx)?;
        let bracket_loc = self.loc(&first);
        let mut values: Option<Values> = None;
        let mut push = |this: &mut Parser, t: &Token| -> R<()> {
            let text = this.text(t);
            let is_str = matches!(t.kind, TokKind::Str { .. });
            let what: &str = match ty {
                PType::Integer => "an integer",
                PType::Bool => "true or false",
                PType::String | PType::Texture => "a quoted string",
                PType::Spectrum => "a number or a quoted spectrum name",
                _ => "a number",
            };
            let bad = |this: &Parser| this.unexpected(t, what, &pctx);
            match ty {
                PType::Integer => {
                    let v = match (t.kind, parse_int(text)) {
                        (TokKind::Word, Some(v))
                            if (i32::MIN as i64..=i32::MAX as i64).contains(&v) =>
                        {
                            v as i32
                        }
                        (TokKind::Word, Some(_)) => {
                            return Err(SceneError::parse(
                                this.loc(t),
                                format!("{pctx}: integer value out of the 32-bit range"),
                            ))
                        }
                        _ => return Err(bad(this)),
                    };
                    match values.get_or_insert_with(|| Values::Ints(Vec::new())) {
                        Values::Ints(a) => a.push(v),
                        _ => return Err(bad(this)),
                    }
                }
                PType::Bool => {
                    let v = match text {
                        b"true" => true,
                        b"false" => false,
                        _ => return Err(bad(this)),
                    };
                    match values.get_or_insert_with(|| Values::Bools(Vec::new())) {
                        Values::Bools(a) => a.push(v),
                        _ => return Err(bad(this)),
                    }
                }
                PType::String | PType::Texture => {
                    let TokKind::Str { escaped } = t.kind else {
                        return Err(bad(this));
                    };
                    let s = decode_string(text, escaped);
                    match values.get_or_insert_with(|| Values::Strs(Vec::new())) {
                        Values::Strs(a) => a.push(s),
                        _ => return Err(bad(this)),
                    }
                }
                _ => {
                    if is_str {
                        if ty != PType::Spectrum {
                            return Err(bad(this));
                        }
                        let TokKind::Str { escaped } = t.kind else {
                            unreachable!()
                        };
                        let s = decode_string(text, escaped);
                        match values.get_or_insert_with(|| Values::Strs(Vec::new())) {
                            Values::Strs(a) => a.push(s),
                            _ => return Err(bad(this)),
                        }
                    } else {
                        let Some(v) = parse_number(text) else {
                            return Err(bad(this));
                        };
                        match values.get_or_insert_with(|| Values::Nums(Vec::new())) {
                            Values::Nums(a) => a.push(v),
                            _ => return Err(bad(this)),
                        }
                    }
                }
            }
            Ok(())
        };

        match first.kind {
            TokKind::LBracket => loop {
                let Some(t) = self.next_token()? else {
                    return Err(SceneError::parse(
                        self.eof_loc.clone(),
                        format!(
                            "{pctx}: expected ']' to close the '[' at {}:{}, but the file ended",
                            bracket_loc.line, bracket_loc.col
                        ),
                    ));
                };
                if t.kind == TokKind::RBracket {
                    break;
                }
                if t.kind == TokKind::LBracket {
                    return Err(self.unexpected(&t, "a value or ']'", &pctx));
                }
                push(self, &t)?;
            },
            TokKind::RBracket => return Err(self.unexpected(&first, "a value or '['", &pctx)),
            _ => push(self, &first)?,
        }

        let Some(values) = values else {
            return Err(SceneError::parse(loc, format!("{pctx}: no values given")));
        };
        let n = values.len();
        let per = match (&values, ty) {
            (Values::Nums(_), t) => t.per_item(),
            _ => 1,
        };
        if n % per != 0 {
            return Err(SceneError::parse(
                loc,
                format!("{pctx}: expected a multiple of {per} values, but {n} were given"),
            ));
        }
        if ty == PType::Blackbody && n != 1 {
            return Err(SceneError::parse(
                loc,
                format!("{pctx}: expected 1 value (the temperature in kelvin), but {n} were given"),
            ));
        }
        Ok(Param {
            ty,
            name,
            loc,
            values,
            used: Cell::new(false),
            may_be_unused: false,
        })
    }

    // -----------------------------------------------------------------------------------
    // Helpers for directives

    fn warn(&mut self, loc: SourceLoc, msg: impl Into<String>) {
        self.warnings.push(Warning::new(loc, msg));
    }

    fn verify_options(&self, name: &str, loc: &SourceLoc) -> R<()> {
        if self.in_world {
            return Err(SceneError::parse(
                loc.clone(),
                format!(
                    "{name} is not allowed after WorldBegin (rendering options must come before it)"
                ),
            ));
        }
        Ok(())
    }

    fn verify_world(&self, name: &str, loc: &SourceLoc) -> R<()> {
        if !self.in_world {
            return Err(SceneError::parse(
                loc.clone(),
                format!(
                    "{name} is not allowed before WorldBegin (the scene description must come after it)"
                ),
            ));
        }
        Ok(())
    }

    fn apply(&mut self, t: Transform) {
        if self.gs.active_start {
            self.gs.ctm = self.gs.ctm * t;
        }
    }

    fn set_ctm(&mut self, t: Transform) {
        if self.gs.active_start {
            self.gs.ctm = t;
        }
    }

    fn resolve_path(&self, name: &str) -> PathBuf {
        let p = Path::new(name);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }

    fn attrs(&self, target: usize) -> &[Param] {
        &self.gs.attributes[target]
    }

    // -----------------------------------------------------------------------------------
    // The directive loop

    fn run(&mut self) -> R<()> {
        while let Some(t) = self.next_token()? {
            if t.kind != TokKind::Word {
                return Err(self.unexpected(&t, "a directive", "syntax error"));
            }
            let loc = self.loc(&t);
            let name = String::from_utf8_lossy(self.text(&t)).into_owned();
            self.directive(&name, &t, loc)?;
        }
        Ok(())
    }

    fn directive(&mut self, name: &str, tok: &Token, loc: SourceLoc) -> R<()> {
        match name {
            "Translate" => {
                let v = self.numbers::<3>(name)?;
                self.apply(Transform::translate(Vec3::from_array(v)));
            }
            "Scale" => {
                let v = self.numbers::<3>(name)?;
                self.apply(Transform::scale(Vec3::from_array(v)));
            }
            "Rotate" => {
                let v = self.numbers::<4>(name)?;
                let axis = Vec3::new(v[1], v[2], v[3]);
                if axis.length_squared().is_nan()
                    || axis.length_squared() <= 0.0
                    || !axis.is_finite()
                {
                    return Err(SceneError::parse(
                        loc,
                        "Rotate: the rotation axis must be a non-zero vector",
                    ));
                }
                self.apply(Transform::rotate(v[0], axis));
            }
            "LookAt" => {
                let v = self.numbers::<9>(name)?;
                let (eye, look, up) = (
                    Vec3::new(v[0], v[1], v[2]),
                    Vec3::new(v[3], v[4], v[5]),
                    Vec3::new(v[6], v[7], v[8]),
                );
                match Transform::look_at(eye, look, up) {
                    Some(t) => self.apply(t),
                    None => {
                        return Err(SceneError::parse(
                            loc,
                            "LookAt: the eye and look-at points must differ and the up vector \
                             must not be parallel to the viewing direction",
                        ))
                    }
                }
            }
            "Transform" | "ConcatTransform" => {
                let m = self.matrix(name)?;
                let m = Mat4::from_cols_array(&m);
                let t = match Transform::from_matrix(m) {
                    Some(t) => t,
                    None => {
                        self.warn(loc.clone(), format!("{name}: the matrix is singular"));
                        Transform::new(m, m.inverse())
                    }
                };
                if name == "Transform" {
                    self.set_ctm(t);
                } else {
                    self.apply(t);
                }
            }
            "Identity" => self.set_ctm(Transform::IDENTITY),
            "CoordinateSystem" => {
                let (n, _) = self.expect_string("a coordinate system name", name)?;
                self.named_coord_sys.insert(n, self.gs.ctm);
            }
            "CoordSysTransform" => {
                let (n, _) = self.expect_string("a coordinate system name", name)?;
                match self.named_coord_sys.get(&n) {
                    Some(&t) => self.set_ctm(t),
                    None => self.warn(
                        loc,
                        format!("CoordSysTransform: no coordinate system named \"{n}\"; ignored"),
                    ),
                }
            }
            "ActiveTransform" => {
                let t = self.require("All, StartTime or EndTime", name)?;
                match self.text(&t) {
                    b"All" => {
                        self.gs.active_start = true;
                        self.gs.active_end = true;
                    }
                    b"StartTime" => {
                        self.gs.active_start = true;
                        self.gs.active_end = false;
                    }
                    b"EndTime" => {
                        self.gs.active_start = false;
                        self.gs.active_end = true;
                        self.warn(
                            loc,
                            "ActiveTransform EndTime: motion blur is not supported yet; \
                             transforms for the end time are ignored",
                        );
                    }
                    _ => return Err(self.unexpected(&t, "All, StartTime or EndTime", name)),
                }
            }
            "TransformTimes" => {
                self.numbers::<2>(name)?;
                self.warn(
                    loc,
                    "TransformTimes: motion blur is not supported yet; ignored",
                );
            }
            "Option" => self.option(loc)?,
            "ColorSpace" => {
                let (n, _) = self.expect_string("a color space name", name)?;
                if n != "srgb" {
                    self.warn(
                        loc,
                        format!("ColorSpace \"{n}\": only \"srgb\" is supported; using srgb"),
                    );
                }
            }
            "Camera" => self.camera(loc)?,
            "Film" => self.film(loc)?,
            "Sampler" => self.sampler(loc)?,
            "PixelFilter" => self.filter(loc)?,
            "Integrator" => self.integrator(loc)?,
            "Accelerator" => {
                self.verify_options(name, &loc)?;
                let (n, _) = self.expect_string("an accelerator type", name)?;
                self.param_list(name)?;
                self.warn(
                    loc,
                    format!("Accelerator \"{n}\": ignored (glint always builds its own BVH)"),
                );
            }
            "MakeNamedMedium" => self.make_named_medium(loc)?,
            "MediumInterface" => {
                let (inside, _) = self.expect_string("a medium name", name)?;
                let mut outside = inside.clone();
                if let Some(t) = self.peek_token()? {
                    if let TokKind::Str { escaped } = t.kind {
                        self.next_token()?;
                        outside = decode_string(self.text(&t), escaped);
                    }
                }
                self.gs.media = (inside, outside, loc);
            }
            "WorldBegin" => {
                self.verify_options(name, &loc)?;
                self.in_world = true;
                self.gs.ctm = Transform::IDENTITY;
                self.gs.active_start = true;
                self.gs.active_end = true;
                self.named_coord_sys
                    .insert("world".into(), Transform::IDENTITY);
            }
            "WorldEnd" => self.warn(loc, "WorldEnd is pbrt-v3 syntax; ignored"),
            "AttributeBegin" => {
                self.verify_world(name, &loc)?;
                self.pushed
                    .push((self.gs.clone(), PushKind::Attribute, loc));
            }
            "AttributeEnd" => {
                self.verify_world(name, &loc)?;
                self.pop_state(PushKind::Attribute, name, loc)?;
            }
            "TransformBegin" => {
                // pbrt-v4 treats these as AttributeBegin / AttributeEnd.
                self.verify_world(name, &loc)?;
                if !self.warned_transform_begin {
                    self.warned_transform_begin = true;
                    self.warn(
                        loc.clone(),
                        "TransformBegin/TransformEnd are deprecated; they act as \
                         AttributeBegin/AttributeEnd (as in pbrt-v4)",
                    );
                }
                self.pushed
                    .push((self.gs.clone(), PushKind::Attribute, loc));
            }
            "TransformEnd" => {
                self.verify_world(name, &loc)?;
                self.pop_state(PushKind::Attribute, name, loc)?;
            }
            "Attribute" => {
                self.verify_world(name, &loc)?;
                let (target, tloc) = self.expect_string("an attribute target", name)?;
                let params = self.param_list(name)?;
                let Some(i) = ATTR_TARGETS.iter().position(|&t| t == target) else {
                    return Err(SceneError::parse(
                        tloc,
                        format!(
                            "Attribute: unknown target \"{target}\" (expected shape, light, \
                             material, medium or texture)"
                        ),
                    ));
                };
                for mut p in params.params {
                    p.may_be_unused = true;
                    self.gs.attributes[i].push(p);
                }
            }
            "ReverseOrientation" => {
                self.verify_world(name, &loc)?;
                self.gs.reverse_orientation = !self.gs.reverse_orientation;
            }
            "Material" => {
                self.verify_world(name, &loc)?;
                let (ty, _) = self.expect_string("a material type", name)?;
                let params = self.param_list(name)?.with_defaults(self.attrs(2));
                let idx = self.make_material(None, &ty, &params, loc)?;
                self.gs.material = MatRef::Index(idx);
            }
            "MakeNamedMaterial" => {
                self.verify_world(name, &loc)?;
                let (n, _) = self.expect_string("a material name", name)?;
                let params = self.param_list(name)?.with_defaults(self.attrs(2));
                let Some(ty) = params.string("type")? else {
                    return Err(SceneError::parse(
                        loc,
                        format!("MakeNamedMaterial \"{n}\": no \"string type\" parameter given"),
                    ));
                };
                if self.named_materials.contains_key(&n) {
                    return Err(SceneError::parse(
                        loc,
                        format!("MakeNamedMaterial: named material \"{n}\" is already defined"),
                    ));
                }
                let idx = self.make_material(Some(n.clone()), &ty, &params, loc)?;
                self.named_materials.insert(n, idx);
            }
            "NamedMaterial" => {
                self.verify_world(name, &loc)?;
                let (n, _) = self.expect_string("a material name", name)?;
                self.named_material_uses.push((n.clone(), loc.clone()));
                self.gs.material = match self.named_materials.get(&n) {
                    Some(&i) => MatRef::Index(i),
                    None => MatRef::Named(n, loc),
                };
            }
            "Texture" => self.texture(loc)?,
            "LightSource" => self.light(loc)?,
            "AreaLightSource" => self.area_light(loc)?,
            "Shape" => self.shape(loc)?,
            "ObjectBegin" => {
                self.verify_world(name, &loc)?;
                let (n, _) = self.expect_string("an object name", name)?;
                if self.current_object.is_some() {
                    return Err(SceneError::parse(
                        loc,
                        "ObjectBegin: nested object definitions are not allowed",
                    ));
                }
                if self.objects.contains_key(&n) {
                    return Err(SceneError::parse(
                        loc,
                        format!("ObjectBegin: object \"{n}\" is already defined"),
                    ));
                }
                self.pushed
                    .push((self.gs.clone(), PushKind::Object, loc.clone()));
                self.current_object = Some((n, Vec::new(), loc));
            }
            "ObjectEnd" => {
                self.verify_world(name, &loc)?;
                self.pop_state(PushKind::Object, name, loc)?;
                if let Some((n, shapes, oloc)) = self.current_object.take() {
                    self.objects.insert(
                        n.clone(),
                        self.base.objects + self.desc.objects.len() as u32,
                    );
                    self.desc.objects.push(ObjectDesc {
                        name: n,
                        shapes,
                        loc: oloc,
                    });
                }
            }
            "ObjectInstance" => {
                self.verify_world(name, &loc)?;
                let (n, _) = self.expect_string("an object name", name)?;
                if self.current_object.is_some() {
                    return Err(SceneError::parse(
                        loc,
                        "ObjectInstance is not allowed inside an object definition",
                    ));
                }
                // Real instancing: the object is built once; each instance is a transform.
                self.pending_instances.push((n, self.gs.ctm, loc));
            }
            "Import" => {
                let (file, _) = self.expect_string("a file name", name)?;
                self.verify_world(name, &loc)?;
                self.import(&file, loc)?;
            }
            "Include" => {
                let (file, _) = self.expect_string("a file name", name)?;
                if self.import_depth + self.stack.len() >= MAX_INCLUDE_DEPTH {
                    return Err(SceneError::parse(
                        loc,
                        format!(
                            "{name} \"{file}\": files are nested more than {MAX_INCLUDE_DEPTH} deep \
                             (does a file include itself?)"
                        ),
                    ));
                }
                let path = self.resolve_path(&file);
                let text = std::fs::read(&path).map_err(|e| {
                    SceneError::parse(
                        loc.clone(),
                        format!("{name}: cannot read \"{}\": {e}", path.display()),
                    )
                })?;
                // Whatever was peeked belongs to the including file, so nothing can be.
                debug_assert!(self.peeked.is_none());
                self.push_source(&path.display().to_string(), text);
            }
            _ => {
                return Err(SceneError::parse(
                    loc,
                    format!("unknown directive {}", describe(tok.kind, self.text(tok))),
                ))
            }
        }
        Ok(())
    }

    fn pop_state(&mut self, kind: PushKind, name: &str, loc: SourceLoc) -> R<()> {
        match self.pushed.last() {
            None => Err(SceneError::parse(
                loc,
                match kind {
                    PushKind::Attribute => {
                        format!("{name} without a matching AttributeBegin")
                    }
                    PushKind::Object => format!("{name} without a matching ObjectBegin"),
                },
            )),
            Some((_, k, open)) if *k != kind => Err(SceneError::parse(
                loc,
                format!(
                    "{name} does not match the {} at {open}",
                    match k {
                        PushKind::Attribute => "AttributeBegin",
                        PushKind::Object => "ObjectBegin",
                    }
                ),
            )),
            Some(_) => {
                let (gs, _, _) = self.pushed.pop().unwrap();
                self.gs = gs;
                Ok(())
            }
        }
    }

    fn option(&mut self, loc: SourceLoc) -> R<()> {
        let (name, _) = self.expect_string("an option name", "Option")?;
        let t = self.require("an option value", "Option")?;
        let value = String::from_utf8_lossy(self.text(&t)).into_owned();
        match name.as_str() {
            "seed" => match parse_int(value.as_bytes()) {
                Some(v) if t.kind == TokKind::Word => self.option_seed = Some(v),
                _ => return Err(self.unexpected(&t, "an integer seed", "Option \"seed\"")),
            },
            _ => self.warn(
                loc,
                format!("Option \"{name}\" is not supported yet; ignored"),
            ),
        }
        Ok(())
    }

    // -----------------------------------------------------------------------------------
    // Rendering options

    fn camera(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_options("Camera", &loc)?;
        let (ty, _) = self.expect_string("a camera type", "Camera")?;
        let p = self.param_list("Camera")?;
        // Resolved when the scene ends: the camera usually comes before the media, which
        // pbrt-v4 files define in the world block.
        self.camera_medium = (self.gs.media.1.clone(), self.gs.media.2.clone());
        let w = &mut self.warnings;
        let mut cam = CameraDesc {
            camera_from_world: self.gs.ctm,
            loc: loc.clone(),
            ..CameraDesc::default()
        };
        self.named_coord_sys
            .insert("camera".into(), self.gs.ctm.inverse());
        let what = format!("Camera \"{ty}\"");
        match ty.as_str() {
            "perspective" | "orthographic" | "spherical" | "realistic" => {
                cam.shutter_open = p.float("shutteropen", 0.0)?;
                cam.shutter_close = p.float("shutterclose", 1.0)?;
                if cam.shutter_close < cam.shutter_open {
                    w.push(Warning::new(
                        loc.clone(),
                        "Camera: shutterclose < shutteropen; swapping them",
                    ));
                    std::mem::swap(&mut cam.shutter_open, &mut cam.shutter_close);
                }
                cam.lens_radius = p.float("lensradius", 0.0)?;
                cam.focal_distance = p.float("focaldistance", 1e6)?;
                cam.frame_aspect_ratio = p.float_opt("frameaspectratio")?;
                if let Some((sw, sloc)) = p.floats("screenwindow") {
                    if sw.len() != 4 {
                        return Err(SceneError::parse(
                            sloc.clone(),
                            format!("\"screenwindow\" needs 4 values, {} were given", sw.len()),
                        ));
                    }
                    cam.screen_window =
                        Some([sw[0] as f32, sw[1] as f32, sw[2] as f32, sw[3] as f32]);
                }
                if ty == "perspective" {
                    let mut fov = p.float("fov", 90.0)?;
                    if let Some(h) = p.float_opt("halffov")? {
                        fov = 2.0 * h;
                    }
                    cam.kind = CameraKind::Perspective { fov };
                } else if ty == "spherical" {
                    // pbrt-v4 reads lensradius, focaldistance and screenwindow here and
                    // ignores them.
                    let mapping = match p.string("mapping")?.as_deref() {
                        None | Some("equalarea") => SphericalMapping::EqualArea,
                        Some("equirectangular") => SphericalMapping::EquiRectangular,
                        Some(other) => {
                            return Err(SceneError::parse(
                                p.take("mapping").unwrap_or(loc),
                                format!(
                                    "Camera \"spherical\": unknown \"mapping\" \"{other}\" (expected \"equalarea\" or \"equirectangular\")"
                                ),
                            ))
                        }
                    };
                    cam.kind = CameraKind::Spherical { mapping };
                } else if ty == "realistic" {
                    for n in ["lensfile", "aperturediameter", "focusdistance", "aperture"] {
                        p.take(n);
                    }
                    w.push(Warning::new(
                        loc.clone(),
                        "Camera \"realistic\" (lens system) is not supported yet; rendering with a perspective camera with fov 90",
                    ));
                    cam.kind = CameraKind::Perspective { fov: 90.0 };
                } else {
                    cam.kind = CameraKind::Orthographic;
                }
                p.report_unused(&what, w)?;
            }
            _ => {
                p.take_all();
                w.push(Warning::new(
                    loc,
                    format!(
                        "Camera \"{ty}\" is not supported yet; using a perspective camera with fov 90"
                    ),
                ));
            }
        }
        self.desc.camera = cam;
        Ok(())
    }

    fn film(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_options("Film", &loc)?;
        let (ty, _) = self.expect_string("a film type", "Film")?;
        let p = self.param_list("Film")?;
        let w = &mut self.warnings;
        match ty.as_str() {
            "rgb" => {}
            "gbuffer" => w.push(Warning::new(
                loc.clone(),
                "Film \"gbuffer\": rendered as an \"rgb\" film; its extra channels (albedo, normals, depth, variance) are not written",
            )),
            "spectral" => w.push(Warning::new(
                loc.clone(),
                "Film \"spectral\": rendered as an \"rgb\" film; its spectral channels are not written",
            )),
            _ => w.push(Warning::new(
                loc.clone(),
                format!("Film \"{ty}\" is not supported; using an \"rgb\" film"),
            )),
        }
        let mut f = FilmDesc {
            loc: loc.clone(),
            ..FilmDesc::default()
        };
        let xres = p.int("xresolution", 1280)?;
        let yres = p.int("yresolution", 720)?;
        for (n, v) in [("xresolution", xres), ("yresolution", yres)] {
            if v <= 0 {
                return Err(SceneError::parse(
                    p.take(n).unwrap_or(loc.clone()),
                    format!("Film: \"{n}\" must be positive, got {v}"),
                ));
            }
        }
        f.x_resolution = xres as u32;
        f.y_resolution = yres as u32;
        if let Some(name) = p.string("filename")? {
            f.filename = name;
        }
        if let Some((c, cloc)) = p.floats("cropwindow") {
            if c.len() != 4 {
                return Err(SceneError::parse(
                    cloc.clone(),
                    format!("\"cropwindow\" needs 4 values, {} were given", c.len()),
                ));
            }
            let c: Vec<f32> = c.iter().map(|&v| v as f32).collect();
            f.crop_window = [
                c[0].min(c[1]).clamp(0.0, 1.0),
                c[0].max(c[1]).clamp(0.0, 1.0),
                c[2].min(c[3]).clamp(0.0, 1.0),
                c[2].max(c[3]).clamp(0.0, 1.0),
            ];
        }
        if let Some((b, bloc)) = p.ints("pixelbounds") {
            if b.len() != 4 {
                return Err(SceneError::parse(
                    bloc.clone(),
                    format!("\"pixelbounds\" needs 4 values, {} were given", b.len()),
                ));
            }
            f.pixel_bounds = Some([b[0], b[1], b[2], b[3]]);
        }
        f.max_component_value = p.float("maxcomponentvalue", f32::INFINITY)?;
        // pbrt-v4 film parameters that do not change an RGB image here.
        for n in [
            "savefp16",
            "diagonal",
            "writefp16",
            "nbuckets",
            "lambdamin",
            "lambdamax",
            "coordinatesystem",
        ] {
            p.take(n);
        }
        // pbrt-v4 PixelSensor: imaging ratio = exposure time · ISO / 100, applied in
        // `finish` once the camera's shutter interval is known.
        f.iso = p.float("iso", 100.0)?;
        if !(f.iso.is_finite() && f.iso > 0.0) {
            return Err(SceneError::parse(
                p.take("iso").unwrap_or(loc.clone()),
                format!("Film: \"iso\" must be positive, got {}", f.iso),
            ));
        }
        if let Some(sensor) = p.string("sensor")? {
            if sensor != "cie1931" {
                w.push(Warning::new(
                    p.take("sensor").unwrap_or(loc.clone()),
                    format!("Film: \"sensor\" \"{sensor}\" (measured camera response) is not supported; using \"cie1931\""),
                ));
            }
        }
        // pbrt-v4: "whitebalance" 0 = none for the cie1931 sensor (6500 for others).
        let wb = p.float("whitebalance", 0.0)?;
        if wb != 0.0 {
            if !(wb.is_finite() && wb > 0.0) {
                return Err(SceneError::parse(
                    p.take("whitebalance").unwrap_or(loc.clone()),
                    format!(
                        "Film: \"whitebalance\" must be a positive temperature in kelvin, got {wb}"
                    ),
                ));
            }
            f.white_balance = Some(super::sensor::white_balance_matrix(wb));
        }
        if let Some(l) = p.take("exposuretime") {
            w.push(Warning::new(
                l,
                "Film: \"exposuretime\" is not a pbrt-v4 film parameter (the exposure time is the camera's shutterclose − shutteropen); ignored",
            ));
        }
        p.report_unused(&format!("Film \"{ty}\""), w)?;
        self.desc.film = f;
        Ok(())
    }

    fn sampler(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_options("Sampler", &loc)?;
        let (ty, _) = self.expect_string("a sampler type", "Sampler")?;
        let p = self.param_list("Sampler")?;
        let w = &mut self.warnings;
        let mut spp = None;
        let kind = match ty.as_str() {
            "independent" => SamplerKind::Independent,
            "stratified" => {
                let x = p.int("xsamples", 4)?;
                let y = p.int("ysamples", 4)?;
                if x <= 0 || y <= 0 {
                    return Err(SceneError::parse(
                        loc,
                        "Sampler \"stratified\": \"xsamples\" and \"ysamples\" must be positive",
                    ));
                }
                let Some(n) = x.checked_mul(y) else {
                    return Err(SceneError::parse(
                        loc,
                        "Sampler \"stratified\": xsamples × ysamples is too large",
                    ));
                };
                spp = Some(n as u32);
                SamplerKind::Stratified {
                    x_samples: x as u32,
                    y_samples: y as u32,
                    jitter: p.bool("jitter", true)?,
                }
            }
            "halton" => SamplerKind::Halton,
            "sobol" => SamplerKind::Sobol,
            "paddedsobol" => SamplerKind::PaddedSobol,
            "zsobol" => SamplerKind::ZSobol,
            _ => {
                w.push(Warning::new(
                    loc.clone(),
                    format!("Sampler \"{ty}\" is not supported yet; using \"zsobol\""),
                ));
                SamplerKind::ZSobol
            }
        };
        let spp = match spp {
            Some(s) => s,
            None => {
                let s = p.int("pixelsamples", 16)?;
                if s <= 0 {
                    return Err(SceneError::parse(
                        p.take("pixelsamples").unwrap_or(loc.clone()),
                        format!("Sampler: \"pixelsamples\" must be positive, got {s}"),
                    ));
                }
                s as u32
            }
        };
        if p.has("seed") {
            self.sampler_seed = Some(p.int("seed", 0)?);
        }
        let mut randomization = Randomization::Default;
        let low_discrepancy = matches!(
            kind,
            SamplerKind::Halton
                | SamplerKind::Sobol
                | SamplerKind::PaddedSobol
                | SamplerKind::ZSobol
        );
        if let Some((v, l)) = p.strings("randomization").filter(|_| low_discrepancy) {
            randomization = match v.first().map(String::as_str).unwrap_or("") {
                "none" => Randomization::None,
                "permutedigits" => Randomization::PermuteDigits,
                "fastowen" if kind == SamplerKind::Halton => {
                    return Err(SceneError::parse(
                        l.clone(),
                        "Sampler \"halton\": \"fastowen\" randomization is not supported \
                         (expected \"permutedigits\", \"owen\" or \"none\")",
                    ))
                }
                "fastowen" => Randomization::FastOwen,
                "owen" => Randomization::Owen,
                other => {
                    return Err(SceneError::parse(
                        l.clone(),
                        format!(
                            "Sampler \"{ty}\": unknown randomization \"{other}\" (expected \
                             \"none\", \"permutedigits\", \"fastowen\" or \"owen\")"
                        ),
                    ))
                }
            };
        }
        p.report_unused(&format!("Sampler \"{ty}\""), w)?;
        self.desc.sampler = SamplerDesc {
            kind,
            spp,
            seed: 0,
            randomization,
            loc,
        };
        Ok(())
    }

    fn filter(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_options("PixelFilter", &loc)?;
        let (ty, _) = self.expect_string("a filter type", "PixelFilter")?;
        let p = self.param_list("PixelFilter")?;
        let w = &mut self.warnings;
        let kind = match ty.as_str() {
            "box" => FilterKind::Box,
            "triangle" => FilterKind::Triangle,
            "gaussian" => FilterKind::Gaussian {
                sigma: p.float("sigma", 0.5)?,
            },
            "mitchell" => FilterKind::Mitchell {
                b: p.float("B", 1.0 / 3.0)?,
                c: p.float("C", 1.0 / 3.0)?,
            },
            "sinc" => FilterKind::LanczosSinc {
                tau: p.float("tau", 3.0)?,
            },
            _ => {
                w.push(Warning::new(
                    loc.clone(),
                    format!("PixelFilter \"{ty}\" is not supported; using \"gaussian\""),
                ));
                FilterKind::Gaussian { sigma: 0.5 }
            }
        };
        let r = kind.default_radius();
        let radius = Vec2::new(p.float("xradius", r)?, p.float("yradius", r)?);
        p.report_unused(&format!("PixelFilter \"{ty}\""), w)?;
        self.desc.filter = FilterDesc { kind, radius, loc };
        Ok(())
    }

    /// pbrt-v4 `MakeNamedMedium`: homogeneous media are built; grid, cloud and NanoVDB
    /// media are warned about and rendered as vacuum.
    fn make_named_medium(&mut self, loc: SourceLoc) -> R<()> {
        let (name, _) = self.expect_string("a medium name", "MakeNamedMedium")?;
        let p = self.param_list("MakeNamedMedium")?;
        if self.import_depth > 0 {
            // Imported files are parsed in parallel and merged by index; media defined in
            // one would need renumbering that glint does not do.
            return Err(SceneError::parse(
                loc,
                format!(
                    "MakeNamedMedium \"{name}\" inside an Import'ed file is not supported; \
                     define it before the Import or Include the file"
                ),
            ));
        }
        let ty = p.string("type")?.unwrap_or_default();
        let w = &mut self.warnings;
        let index = match ty.as_str() {
            "homogeneous" => {
                // pbrt-v4: a known preset replaces sigma_a and sigma_s, an unknown one is
                // warned about and they are used.
                let preset = match p.string("preset")? {
                    Some(n) => {
                        let found = super::media_presets::medium_preset(&n);
                        if found.is_none() {
                            w.push(Warning::new(
                                p.take("preset").unwrap_or(loc.clone()),
                                format!(
                                    "MakeNamedMedium \"{name}\": unknown \"preset\" \"{n}\"; \
                                     using sigma_a and sigma_s"
                                ),
                            ));
                        }
                        found
                    }
                    None => None,
                };
                let mut sigma_a = p.spectrum("sigma_a", SpecKind::Unbounded, false, w)?;
                let mut sigma_s = p.spectrum("sigma_s", SpecKind::Unbounded, false, w)?;
                if let Some((a, s)) = preset {
                    (sigma_a, sigma_s) = (Some(a), Some(s));
                }
                let scale = p.float("scale", 1.0)?;
                let g = p.float("g", 0.0)?;
                let le = p.spectrum("Le", SpecKind::Illuminant, false, w)?;
                let le_scale = p.float("Lescale", 1.0)?;
                if !(scale >= 0.0 && scale.is_finite()) {
                    return Err(SceneError::parse(
                        p.take("scale").unwrap_or(loc),
                        format!("MakeNamedMedium \"{name}\": \"scale\" must be ≥ 0, got {scale}"),
                    ));
                }
                if !(g > -1.0 && g < 1.0) {
                    return Err(SceneError::parse(
                        p.take("g").unwrap_or(loc),
                        format!("MakeNamedMedium \"{name}\": \"g\" must be in (-1, 1), got {g}"),
                    ));
                }
                let one = Rgb::splat(1.0);
                self.desc.media.push(MediumDesc {
                    name: name.clone(),
                    kind: MediumKind::Homogeneous {
                        sigma_a: sigma_a.unwrap_or(one) * scale,
                        sigma_s: sigma_s.unwrap_or(one) * scale,
                        g,
                        le: le.unwrap_or(Rgb::BLACK) * le_scale,
                    },
                    loc: loc.clone(),
                });
                Some((self.desc.media.len() - 1) as u32)
            }
            "uniformgrid" | "rgbgrid" | "cloud" | "nanovdb" => {
                w.push(Warning::new(
                    loc.clone(),
                    format!(
                        "MakeNamedMedium \"{name}\": \"{ty}\" media are not supported yet; \
                         rendered as vacuum"
                    ),
                ));
                None
            }
            "" => {
                return Err(SceneError::parse(
                    loc,
                    format!("MakeNamedMedium \"{name}\": no \"string type\" given"),
                ))
            }
            other => {
                return Err(SceneError::parse(
                    p.take("type").unwrap_or(loc),
                    format!(
                        "MakeNamedMedium \"{name}\": unknown medium type \"{other}\" \
                         (expected homogeneous, uniformgrid, rgbgrid, cloud or nanovdb)"
                    ),
                ))
            }
        };
        if self.named_media.insert(name.clone(), index).is_some() {
            self.warn(
                loc,
                format!("MakeNamedMedium \"{name}\" redefined; the new one is used from here on"),
            );
        }
        p.report_unused(&format!("MakeNamedMedium \"{name}\""), &mut self.warnings)
    }

    /// The medium a `MediumInterface` name stands for ("" is vacuum).
    fn medium_index(&self, name: &str) -> R<Option<u32>> {
        if name.is_empty() {
            return Ok(None);
        }
        match self.named_media.get(name) {
            Some(&i) => Ok(i),
            None => Err(SceneError::parse(
                self.gs.media.2.clone(),
                format!(
                    "MediumInterface: medium \"{name}\" is not defined (MakeNamedMedium must \
                     come before the shapes and camera that use it)"
                ),
            )),
        }
    }

    fn integrator(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_options("Integrator", &loc)?;
        let (ty, _) = self.expect_string("an integrator type", "Integrator")?;
        let p = self.param_list("Integrator")?;
        let d = IntegratorDesc::default();
        let light_samples = p.int("lightsamples", d.light_samples as i32)?;
        if light_samples < 1 {
            return Err(SceneError::parse(
                p.take("lightsamples").unwrap_or(loc),
                format!("Integrator: \"lightsamples\" must be at least 1, got {light_samples}"),
            ));
        }
        let sppm = ty == "sppm";
        // `..d` keeps this compiling when IntegratorDesc gains fields.
        #[allow(clippy::needless_update)]
        let integrator = IntegratorDesc {
            name: ty.clone(),
            max_depth: p.int("maxdepth", d.max_depth)?,
            regularize: p.bool("regularize", d.regularize)?,
            light_sampler: p.string("lightsampler")?.unwrap_or(d.light_sampler.clone()),
            cos_sample: p.bool("cossample", d.cos_sample)?,
            max_distance: p.float("maxdistance", d.max_distance)?,
            light_samples: light_samples as u32,
            sample_lights: p.bool("samplelights", d.sample_lights)?,
            // sppm's parameters; for the others pbrt-v4 reports them unused.
            radius: if sppm {
                p.float("radius", d.radius)?
            } else {
                d.radius
            },
            photons_per_iteration: if sppm {
                p.int("photonsperiteration", -1)? as i64
            } else {
                -1
            },
            loc,
            ..d
        };
        // simplepath's "samplebsdf" false (light sampling only) is not offered: glint's
        // simplepath always samples the BSDF, so say so rather than ignore it.
        if !p.bool("samplebsdf", true)? {
            self.warnings.push(Warning::new(
                integrator.loc.clone(),
                "Integrator: \"samplebsdf\" false is not supported; the BSDF is sampled"
                    .to_string(),
            ));
        }
        if integrator.radius <= 0.0 || !integrator.radius.is_finite() {
            return Err(SceneError::parse(
                p.take("radius").unwrap_or(integrator.loc.clone()),
                format!(
                    "Integrator: \"radius\" must be a positive number, got {}",
                    integrator.radius
                ),
            ));
        }
        self.integrator_seed = if sppm && p.has("seed") {
            Some(p.int("seed", 0)? as i64)
        } else {
            None
        };
        self.desc.integrator = integrator;
        p.report_unused(&format!("Integrator \"{ty}\""), &mut self.warnings)
    }

    // -----------------------------------------------------------------------------------
    // Materials

    fn roughness(&mut self, p: &ParamList, prefix: &str) -> R<Roughness> {
        let w = &mut self.warnings;
        // Parameter names must be 'static for the look-up bookkeeping.
        let (r, u, v) = match prefix {
            "interface." => (
                "interface.roughness",
                "interface.uroughness",
                "interface.vroughness",
            ),
            "conductor." => (
                "conductor.roughness",
                "conductor.uroughness",
                "conductor.vroughness",
            ),
            _ => ("roughness", "uroughness", "vroughness"),
        };
        let rough = p.float_tex(r, 0.0, w)?;
        Ok(Roughness {
            u: p.float_tex(u, rough, w)?,
            v: p.float_tex(v, rough, w)?,
            remap: p.bool("remaproughness", true)?,
        })
    }

    fn make_material(
        &mut self,
        name: Option<String>,
        ty: &str,
        p: &ParamList,
        loc: SourceLoc,
    ) -> R<u32> {
        let idx = self.desc.materials.len();
        let what = match &name {
            Some(n) => format!("material \"{n}\" (\"{ty}\")"),
            None => format!("Material \"{ty}\""),
        };
        let kind = self.material_kind(ty, p, idx, &what, &loc)?;
        let textures = self.material_textures(&kind, p, &what)?;
        p.report_unused(&what, &mut self.warnings)?;
        self.desc.materials.push(MaterialDesc {
            name,
            kind,
            loc,
            textures,
        });
        Ok(self.base.materials + idx as u32)
    }

    fn material_kind(
        &mut self,
        ty: &str,
        p: &ParamList,
        idx: usize,
        what: &str,
        loc: &SourceLoc,
    ) -> R<MaterialKind> {
        let cu_eta = super::spectra::named_rgb("metal-Cu-eta").unwrap();
        let cu_k = super::spectra::named_rgb("metal-Cu-k").unwrap();
        Ok(match ty {
            "diffuse" => {
                let w = &mut self.warnings;
                MaterialKind::Diffuse {
                    reflectance: p
                        .spectrum("reflectance", SpecKind::Albedo, true, w)?
                        .unwrap_or(Rgb::splat(0.5)),
                }
            }
            "conductor" => {
                let roughness = self.roughness(p, "")?;
                let w = &mut self.warnings;
                let eta = p.spectrum("eta", SpecKind::Unbounded, true, w)?;
                let k = p.spectrum("k", SpecKind::Unbounded, true, w)?;
                let reflectance = p.spectrum("reflectance", SpecKind::Albedo, true, w)?;
                if reflectance.is_some() && (eta.is_some() || k.is_some()) {
                    w.push(Warning::new(
                        loc.clone(),
                        format!("{what}: both \"reflectance\" and \"eta\"/\"k\" given; \"reflectance\" is used"),
                    ));
                }
                MaterialKind::Conductor {
                    eta: eta.unwrap_or(cu_eta),
                    k: k.unwrap_or(cu_k),
                    reflectance,
                    roughness,
                }
            }
            "dielectric" => {
                let roughness = self.roughness(p, "")?;
                MaterialKind::Dielectric {
                    eta: p.ior("eta", 1.5, &mut self.warnings)?,
                    roughness,
                }
            }
            "thindielectric" => MaterialKind::ThinDielectric {
                eta: p.ior("eta", 1.5, &mut self.warnings)?,
            },
            "diffusetransmission" => {
                let w = &mut self.warnings;
                MaterialKind::DiffuseTransmission {
                    reflectance: p
                        .spectrum("reflectance", SpecKind::Albedo, true, w)?
                        .unwrap_or(Rgb::splat(0.25)),
                    transmittance: p
                        .spectrum("transmittance", SpecKind::Albedo, true, w)?
                        .unwrap_or(Rgb::splat(0.25)),
                    scale: p.float("scale", 1.0)?,
                }
            }
            "coateddiffuse" => {
                let roughness = self.roughness(p, "")?;
                let w = &mut self.warnings;
                MaterialKind::CoatedDiffuse {
                    reflectance: p
                        .spectrum("reflectance", SpecKind::Albedo, true, w)?
                        .unwrap_or(Rgb::splat(0.5)),
                    albedo: p
                        .spectrum("albedo", SpecKind::Albedo, true, w)?
                        .unwrap_or(Rgb::splat(0.0)),
                    g: p.float_tex("g", 0.0, w)?,
                    thickness: p.float_tex("thickness", 0.01, w)?,
                    eta: p.ior("eta", 1.5, w)?,
                    roughness,
                    max_depth: p.int("maxdepth", 10)?.max(0) as u32,
                    n_samples: p.int("nsamples", 1)?.max(1) as u32,
                }
            }
            "coatedconductor" => {
                let interface_roughness = self.roughness(p, "interface.")?;
                let conductor_roughness = self.roughness(p, "conductor.")?;
                let w = &mut self.warnings;
                let reflectance = p.spectrum("reflectance", SpecKind::Albedo, true, w)?;
                MaterialKind::CoatedConductor {
                    interface_eta: p.ior("interface.eta", 1.5, w)?,
                    interface_roughness,
                    conductor_eta: p
                        .spectrum("conductor.eta", SpecKind::Unbounded, true, w)?
                        .unwrap_or(cu_eta),
                    conductor_k: p
                        .spectrum("conductor.k", SpecKind::Unbounded, true, w)?
                        .unwrap_or(cu_k),
                    reflectance,
                    conductor_roughness,
                    albedo: p
                        .spectrum("albedo", SpecKind::Albedo, true, w)?
                        .unwrap_or(Rgb::splat(0.0)),
                    g: p.float_tex("g", 0.0, w)?,
                    thickness: p.float_tex("thickness", 0.01, w)?,
                    max_depth: p.int("maxdepth", 10)?.max(0) as u32,
                    n_samples: p.int("nsamples", 1)?.max(1) as u32,
                }
            }
            "mix" => {
                let amount = p.float_tex("amount", 0.5, &mut self.warnings)?;
                let Some((names, mloc)) = p.strings("materials") else {
                    return Err(SceneError::parse(
                        loc.clone(),
                        format!("{what}: no \"string materials\" parameter given"),
                    ));
                };
                if names.len() != 2 {
                    return Err(SceneError::parse(
                        mloc.clone(),
                        format!(
                            "{what}: \"materials\" needs exactly 2 material names, {} were given",
                            names.len()
                        ),
                    ));
                }
                self.pending_mix
                    .push((idx, [names[0].clone(), names[1].clone()], mloc.clone()));
                MaterialKind::Mix {
                    materials: [0, 0],
                    amount,
                }
            }
            "interface" | "" | "none" => MaterialKind::Interface,
            // pbrt-v4 material types glint does not implement yet: warn and keep rendering.
            "hair" | "measured" | "subsurface" => {
                p.take_all();
                self.warn(
                    loc.clone(),
                    format!(
                        "{what}: material type \"{ty}\" is not supported yet; using a diffuse material with reflectance 0.5"
                    ),
                );
                MaterialKind::default()
            }
            // Anything else is not a pbrt-v4 material (pbrt-v4: "material type unknown").
            _ => {
                return Err(SceneError::parse(
                    loc.clone(),
                    format!(
                        "{what}: unknown material type \"{ty}\" (pbrt-v4 has coatedconductor, \
                         coateddiffuse, conductor, dielectric, diffuse, diffusetransmission, hair, \
                         interface, measured, mix, subsurface, thindielectric)"
                    ),
                ))
            }
        })
    }

    fn current_material(&mut self, shape_index: Option<ShapeRef>) -> u32 {
        match self.gs.material.clone() {
            MatRef::Index(i) => i,
            MatRef::Named(n, nloc) => match self.named_materials.get(&n) {
                Some(&i) => i,
                None => {
                    if let Some(s) = shape_index {
                        self.pending_shape_materials.push((s, n, nloc));
                    }
                    0
                }
            },
            MatRef::Default => match self.default_material {
                Some(i) => i,
                None => {
                    let i = self.base.materials + self.desc.materials.len() as u32;
                    self.desc.materials.push(MaterialDesc {
                        name: None,
                        kind: MaterialKind::default(),
                        loc: SourceLoc::default(),
                        textures: Default::default(),
                    });
                    self.default_material = Some(i);
                    i
                }
            },
        }
    }

    // -----------------------------------------------------------------------------------
    // Textures

    /// The index of a named texture of the given kind; an error names the reference.
    /// While an `Import` that comes earlier in file order is still being parsed, a name
    /// not known yet is deferred to the merge (`import.rs`), which checks it in file order.
    fn find_texture(&mut self, name: &str, spectrum: bool, loc: &SourceLoc) -> R<u32> {
        let known = if spectrum {
            &self.spectrum_textures
        } else {
            &self.float_textures
        };
        if !known.contains_key(name) && (self.import_depth > 0 || !self.imports.is_empty()) {
            self.deferred_textures
                .push((name.to_string(), spectrum, loc.clone()));
            return Ok(import::DEFERRED + self.deferred_textures.len() as u32 - 1);
        }
        Self::texture_lookup(
            &self.float_textures,
            &self.spectrum_textures,
            name,
            spectrum,
            loc,
        )
    }

    /// A named texture of the given kind in the tables; the error names the reference.
    fn texture_lookup(
        float_textures: &HashMap<String, u32>,
        spectrum_textures: &HashMap<String, u32>,
        name: &str,
        spectrum: bool,
        loc: &SourceLoc,
    ) -> R<u32> {
        let (map, kind, other, other_kind) = if spectrum {
            (spectrum_textures, "spectrum", float_textures, "float")
        } else {
            (float_textures, "float", spectrum_textures, "spectrum")
        };
        match map.get(name) {
            Some(&i) => Ok(i),
            None => Err(SceneError::parse(
                loc.clone(),
                if other.contains_key(name) {
                    format!(
                        "\"{name}\" is a {other_kind} texture, but a {kind} texture is needed here"
                    )
                } else {
                    format!("{kind} texture \"{name}\" is not defined")
                },
            )),
        }
    }

    /// A texture parameter: `"texture name"` (a texture of the same kind) or a constant.
    fn tex_input(
        &mut self,
        p: &ParamList,
        name: &'static str,
        spectrum: bool,
        default: f32,
    ) -> R<TexInput> {
        if let Some((tex, tloc)) = p.texture(name)? {
            return Ok(TexInput::Texture(self.find_texture(&tex, spectrum, &tloc)?));
        }
        if spectrum {
            let w = &mut self.warnings;
            Ok(TexInput::Value(
                p.spectrum(name, SpecKind::Unbounded, false, w)?
                    .unwrap_or(Rgb::splat(default)),
            ))
        } else {
            Ok(TexInput::float(p.float(name, default)?))
        }
    }

    /// A constant value of the texture's kind (bilerp corners).
    fn tex_value(
        &mut self,
        p: &ParamList,
        name: &'static str,
        spectrum: bool,
        default: f32,
    ) -> R<Rgb> {
        if spectrum {
            let w = &mut self.warnings;
            Ok(p.spectrum(name, SpecKind::Unbounded, false, w)?
                .unwrap_or(Rgb::splat(default)))
        } else {
            Ok(Rgb::splat(p.float(name, default)?))
        }
    }

    /// pbrt-v4 `TextureMapping2D::Create`.
    fn mapping(&mut self, p: &ParamList, what: &str) -> R<MappingDesc> {
        let ty = p.string("mapping")?.unwrap_or_else(|| "uv".into());
        Ok(match ty.as_str() {
            "uv" => MappingDesc::Uv {
                su: p.float("uscale", 1.0)?,
                sv: p.float("vscale", 1.0)?,
                du: p.float("udelta", 0.0)?,
                dv: p.float("vdelta", 0.0)?,
            },
            "spherical" => MappingDesc::Spherical,
            "cylindrical" => MappingDesc::Cylindrical,
            "planar" => MappingDesc::Planar {
                v1: p.vector3("v1", Vec3::X)?,
                v2: p.vector3("v2", Vec3::Y)?,
                du: p.float("udelta", 0.0)?,
                dv: p.float("vdelta", 0.0)?,
            },
            other => {
                let l = p.take("mapping").unwrap_or_default();
                return Err(SceneError::parse(
                    l,
                    format!(
                        "{what}: unknown 2D texture mapping \"{other}\" (expected \"uv\", \"spherical\", \"cylindrical\" or \"planar\")"
                    ),
                ));
            }
        })
    }

    /// Reads (once per path and encoding) an image for a texture or normal map.
    fn texture_image(
        &mut self,
        file: &str,
        encoding: &str,
        loc: &SourceLoc,
        what: &str,
    ) -> R<Arc<TexImage>> {
        let path = self.resolve_path(file);
        let key = (path.clone(), encoding.to_string());
        if let Some(img) = self.image_cache.get(&key) {
            return Ok(img.clone());
        }
        let Some(enc) = crate::image::ColorEncoding::parse(encoding) else {
            return Err(SceneError::parse(
                loc.clone(),
                format!(
                    "{what}: unknown encoding \"{encoding}\" (expected \"sRGB\", \"linear\" or \"gamma <value>\")"
                ),
            ));
        };
        let img = crate::image::read_texture_image(&path, enc).map_err(|e| {
            let full = e.to_string();
            let prefix = format!("{}: ", path.display());
            let msg = full.strip_prefix(&prefix).unwrap_or(&full).to_string();
            SceneError::parse(
                loc.clone(),
                format!("{what}: cannot read \"{}\": {msg}", path.display()),
            )
        })?;
        let n = img.width as usize * img.height as usize;
        if n == 0 || img.data.len() != 3 * n {
            return Err(SceneError::parse(
                loc.clone(),
                format!("{what}: \"{}\" has no pixels", path.display()),
            ));
        }
        let img = Arc::new(TexImage {
            width: img.width,
            height: img.height,
            rgb: img.data,
            // pbrt-v4's "imagemap" never reads alpha (MIPMap::Texel<Float> is channel 0).
            alpha: None,
        });
        self.image_cache.insert(key, img.clone());
        Ok(img)
    }

    /// The `Texture` directive (pbrt-v4 textures.cpp `Create` functions: parameter names
    /// and defaults).
    fn texture(&mut self, loc: SourceLoc) -> R<()> {
        let name = "Texture";
        self.verify_world(name, &loc)?;
        let (n, _) = self.expect_string("a texture name", name)?;
        let (ty, ty_loc) =
            self.expect_string("a texture type (\"float\" or \"spectrum\")", name)?;
        let (class, _) = self.expect_string("a texture class", name)?;
        let p = self.param_list(name)?.with_defaults(self.attrs(4));
        let what = format!("Texture \"{n}\" (\"{class}\")");
        let (tt, spectrum) = match ty.as_str() {
            "float" => (TexType::Float, false),
            "spectrum" => (TexType::Spectrum, true),
            "color" | "rgb" => {
                self.warn(
                    ty_loc.clone(),
                    format!(
                        "{what}: texture type \"{ty}\" is pbrt-v3 syntax; read as \"spectrum\""
                    ),
                );
                (TexType::Spectrum, true)
            }
            _ => {
                return Err(SceneError::parse(
                    ty_loc,
                    format!(
                        "{what}: texture type \"{ty}\" unknown; must be \"float\" or \"spectrum\""
                    ),
                ))
            }
        };
        let names = if spectrum {
            &self.spectrum_textures
        } else {
            &self.float_textures
        };
        if names.contains_key(&n) {
            return Err(SceneError::parse(
                loc,
                format!("{what}: redefining {ty} texture \"{n}\""),
            ));
        }
        let kind = match class.as_str() {
            "constant" => TextureKind::Constant {
                value: self.tex_value(&p, "value", spectrum, 1.0)?,
            },
            "scale" => TextureKind::Scale {
                tex: self.tex_input(&p, "tex", spectrum, 1.0)?,
                scale: self.tex_input(&p, "scale", false, 1.0)?,
            },
            "mix" => TextureKind::Mix {
                tex1: self.tex_input(&p, "tex1", spectrum, 0.0)?,
                tex2: self.tex_input(&p, "tex2", spectrum, 1.0)?,
                amount: self.tex_input(&p, "amount", false, 0.5)?,
            },
            "directionmix" => TextureKind::DirectionMix {
                tex1: self.tex_input(&p, "tex1", spectrum, 0.0)?,
                tex2: self.tex_input(&p, "tex2", spectrum, 1.0)?,
                dir: p.vector3("dir", Vec3::Y)?,
            },
            "checkerboard" => {
                let dimension = p.int("dimension", 2)?;
                if dimension != 2 && dimension != 3 {
                    let l = p.take("dimension").unwrap_or(loc.clone());
                    return Err(SceneError::parse(
                        l,
                        format!("{what}: {dimension}-dimensional checkerboard texture not supported (2 or 3)"),
                    ));
                }
                let mapping = if dimension == 2 {
                    self.mapping(&p, &what)?
                } else {
                    MappingDesc::default()
                };
                TextureKind::Checkerboard {
                    mapping,
                    dimension: dimension as u8,
                    tex1: self.tex_input(&p, "tex1", spectrum, 1.0)?,
                    tex2: self.tex_input(&p, "tex2", spectrum, 0.0)?,
                }
            }
            "dots" => TextureKind::Dots {
                mapping: self.mapping(&p, &what)?,
                inside: self.tex_input(&p, "inside", spectrum, 1.0)?,
                outside: self.tex_input(&p, "outside", spectrum, 0.0)?,
            },
            "bilerp" => TextureKind::Bilerp {
                mapping: self.mapping(&p, &what)?,
                v00: self.tex_value(&p, "v00", spectrum, 0.0)?,
                v01: self.tex_value(&p, "v01", spectrum, 1.0)?,
                v10: self.tex_value(&p, "v10", spectrum, 0.0)?,
                v11: self.tex_value(&p, "v11", spectrum, 1.0)?,
            },
            "imagemap" => {
                let mapping = self.mapping(&p, &what)?;
                let max_anisotropy = p.float("maxanisotropy", 8.0)?;
                let filter_s = p.string("filter")?.unwrap_or_else(|| "bilinear".into());
                let Some(filter) = FilterFunction::parse(&filter_s) else {
                    let l = p.take("filter").unwrap_or(loc.clone());
                    return Err(SceneError::parse(
                        l,
                        format!("{what}: filter function \"{filter_s}\" unknown (expected \"point\", \"bilinear\", \"trilinear\" or \"ewa\")"),
                    ));
                };
                let wrap_s = p.string("wrap")?.unwrap_or_else(|| "repeat".into());
                let Some(wrap) = WrapMode::parse(&wrap_s) else {
                    let l = p.take("wrap").unwrap_or(loc.clone());
                    return Err(SceneError::parse(
                        l,
                        format!("{what}: wrap mode \"{wrap_s}\" unknown (expected \"repeat\", \"black\", \"clamp\" or \"octahedralsphere\")"),
                    ));
                };
                let scale = p.float("scale", 1.0)?;
                let invert = p.bool("invert", false)?;
                let Some(filename) = p.string("filename")? else {
                    return Err(SceneError::parse(
                        loc,
                        format!("{what}: no \"string filename\" parameter given"),
                    ));
                };
                let default_enc = if filename.to_ascii_lowercase().ends_with(".png") {
                    "sRGB"
                } else {
                    "linear"
                };
                let encoding = p.string("encoding")?.unwrap_or_else(|| default_enc.into());
                let eloc = p.take("encoding").unwrap_or(loc.clone());
                let image = self.texture_image(&filename, &encoding, &eloc, &what)?;
                TextureKind::ImageMap {
                    mapping,
                    filename,
                    image,
                    filter,
                    max_anisotropy,
                    wrap,
                    scale,
                    invert,
                }
            }
            "marble" | "fbm" | "wrinkled" | "windy" => {
                if class == "marble" && !spectrum {
                    return Err(SceneError::parse(
                        ty_loc,
                        format!("{what}: \"marble\" is a spectrum texture"),
                    ));
                }
                if class != "marble" && spectrum {
                    return Err(SceneError::parse(
                        ty_loc,
                        format!("{what}: \"{class}\" is a float texture"),
                    ));
                }
                let octaves = p.int("octaves", 8)?;
                let roughness = p.float("roughness", 0.5)?;
                match class.as_str() {
                    "marble" => TextureKind::Marble {
                        octaves,
                        roughness,
                        scale: p.float("scale", 1.0)?,
                        variation: p.float("variation", 0.2)?,
                    },
                    "fbm" => TextureKind::Fbm { octaves, roughness },
                    "wrinkled" => TextureKind::Wrinkled { octaves, roughness },
                    _ => {
                        // windy takes no parameters besides the mapping.
                        p.take("octaves");
                        p.take("roughness");
                        TextureKind::Windy
                    }
                }
            }
            "ptex" => {
                p.take_all();
                self.warn(
                    loc.clone(),
                    format!("{what}: ptex textures are not supported; using the constant 0.5"),
                );
                TextureKind::Constant {
                    value: Rgb::splat(0.5),
                }
            }
            _ => {
                p.take_all();
                self.warn(
                    loc.clone(),
                    format!("{what}: unknown texture class \"{class}\"; using the constant 1"),
                );
                TextureKind::Constant {
                    value: Rgb::splat(1.0),
                }
            }
        };
        p.report_unused(&what, &mut self.warnings)?;
        let idx = self.base.textures + self.desc.textures.len() as u32;
        self.desc.textures.push(TextureDesc {
            name: n.clone(),
            ty: tt,
            kind,
            world_from_texture: self.gs.ctm,
            loc,
        });
        if spectrum {
            self.spectrum_textures.insert(n, idx);
        } else {
            self.float_textures.insert(n, idx);
        }
        Ok(())
    }

    /// The textured parameters of a material, its "displacement" and "normalmap".
    fn material_textures(
        &mut self,
        kind: &MaterialKind,
        p: &ParamList,
        what: &str,
    ) -> R<MaterialTextures> {
        let mut t = MaterialTextures::default();
        const NAMES: [&str; 15] = [
            "reflectance",
            "transmittance",
            "albedo",
            "eta",
            "k",
            "uroughness",
            "vroughness",
            "g",
            "thickness",
            "interface.eta",
            "interface.uroughness",
            "interface.vroughness",
            "conductor.eta",
            "conductor.k",
            "conductor.uroughness",
        ];
        let mut names: Vec<&'static str> = NAMES.to_vec();
        names.push("conductor.vroughness");
        for name in names {
            let Some((tex, tloc)) = p.texture(name)? else {
                continue;
            };
            let Some((_, spectrum)) = glint::material::textured::Param::of(name, kind) else {
                self.warn(
                    tloc,
                    format!("{what}: \"{name}\" cannot be a texture here; ignored"),
                );
                continue;
            };
            let i = self.find_texture(&tex, spectrum, &tloc)?;
            t.params.push((name.to_string(), i));
        }
        // "roughness" sets u and v where they are not given themselves (pbrt-v4).
        for (r, u, v) in [
            ("roughness", "uroughness", "vroughness"),
            (
                "interface.roughness",
                "interface.uroughness",
                "interface.vroughness",
            ),
            (
                "conductor.roughness",
                "conductor.uroughness",
                "conductor.vroughness",
            ),
        ] {
            let Some((tex, tloc)) = p.texture(r)? else {
                continue;
            };
            let i = self.find_texture(&tex, false, &tloc)?;
            for n in [u, v] {
                if !p.has(n) {
                    t.params.push((n.to_string(), i));
                }
            }
        }
        if let MaterialKind::Mix { .. } = kind {
            if let Some((tex, tloc)) = p.texture("amount")? {
                let i = self.find_texture(&tex, false, &tloc)?;
                t.params.push(("amount".into(), i));
            }
        }
        if let Some((tex, tloc)) = p.texture("displacement")? {
            t.displacement = Some(self.find_texture(&tex, false, &tloc)?);
        } else if p.float_opt("displacement")?.is_some() {
            // A constant displacement does not tilt the normal.
        }
        if let Some(file) = p.string("normalmap")? {
            let l = p.take("normalmap").unwrap_or_default();
            t.normal_map = Some(self.texture_image(&file, "linear", &l, what)?);
        }
        Ok(t)
    }

    // -----------------------------------------------------------------------------------
    // Lights

    fn light(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_world("LightSource", &loc)?;
        let (ty, _) = self.expect_string("a light type", "LightSource")?;
        let p = self.param_list("LightSource")?.with_defaults(self.attrs(1));
        let what = format!("LightSource \"{ty}\"");
        let w = &mut self.warnings;
        let white = Rgb::splat(1.0);
        let scale = p.float("scale", 1.0)?;
        let kind = match ty.as_str() {
            "point" => LightKind::Point {
                i: p.spectrum("I", SpecKind::Illuminant, false, w)?
                    .unwrap_or(white),
                scale,
                power: p.float_opt("power")?,
                from: p.point3("from", Vec3::ZERO)?,
            },
            "spot" => LightKind::Spot {
                i: p.spectrum("I", SpecKind::Illuminant, false, w)?
                    .unwrap_or(white),
                scale,
                power: p.float_opt("power")?,
                from: p.point3("from", Vec3::ZERO)?,
                to: p.point3("to", Vec3::Z)?,
                cone_angle: p.float("coneangle", 30.0)?,
                cone_delta: p.float("conedelta", 5.0)?,
            },
            "distant" => LightKind::Distant {
                l: p.spectrum("L", SpecKind::Illuminant, false, w)?
                    .unwrap_or(white),
                scale,
                from: p.point3("from", Vec3::ZERO)?,
                to: p.point3("to", Vec3::Z)?,
                illuminance: p.float_opt("illuminance")?,
            },
            "infinite" => {
                let l = p.spectrum("L", SpecKind::Illuminant, false, w)?;
                let filename = p.string("filename")?;
                if l.is_some() && filename.is_some() {
                    return Err(SceneError::parse(
                        loc,
                        "LightSource \"infinite\": \"L\" and \"filename\" cannot both be given",
                    ));
                }
                let path = filename.map(|f| self.resolve_path(&f));
                // pbrt-v4 reads the map at scene creation and rejects unreadable files and
                // images with infinite or NaN pixels; report them here with the location.
                let image = match &path {
                    Some(path) => {
                        let what = format!(
                            "LightSource \"infinite\": cannot read \"{}\"",
                            path.display()
                        );
                        let img = crate::image::read_image(path).map_err(|e| {
                            let full = e.to_string();
                            let prefix = format!("{}: ", path.display());
                            let msg = full.strip_prefix(&prefix).unwrap_or(&full);
                            SceneError::parse(loc.clone(), format!("{what}: {msg}"))
                        })?;
                        let n = img.width as usize * img.height as usize;
                        if n == 0 || img.data.len() != 3 * n {
                            return Err(SceneError::parse(
                                loc,
                                format!("{what}: the image has no RGB pixels"),
                            ));
                        }
                        if let Some(bad) = img.data.iter().find(|v| !v.is_finite()) {
                            return Err(SceneError::parse(
                                loc,
                                format!(
                                    "{what}: the image has {bad} pixel values and so is not \
                                     suitable as a light"
                                ),
                            ));
                        }
                        Some(std::sync::Arc::new(EnvImage {
                            width: img.width,
                            height: img.height,
                            rgb: img.data,
                        }))
                    }
                    None => None,
                };
                let filename = path.map(|p| p.display().to_string());
                let w = &mut self.warnings;
                if let Some(l) = p.take("portal") {
                    w.push(Warning::new(
                        l,
                        "LightSource \"infinite\": \"portal\" is not supported yet; ignored",
                    ));
                }
                LightKind::Infinite {
                    l: l.unwrap_or(white),
                    scale,
                    filename,
                    illuminance: p.float_opt("illuminance")?,
                    image,
                }
            }
            _ => {
                p.take_all();
                w.push(Warning::new(
                    loc,
                    format!("LightSource \"{ty}\" is not supported yet; the light is skipped"),
                ));
                return Ok(());
            }
        };
        p.report_unused(&what, &mut self.warnings)?;
        if self.current_object.is_some() {
            self.warn(
                loc.clone(),
                "LightSource inside ObjectBegin/ObjectEnd: added once, not per instance",
            );
        }
        let medium = self.medium_index(&self.gs.media.1.clone())?;
        self.desc.lights.push(LightDesc {
            world_from_light: self.gs.ctm,
            kind,
            medium,
            loc,
        });
        Ok(())
    }

    fn area_light(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_world("AreaLightSource", &loc)?;
        let (ty, _) = self.expect_string("an area light type", "AreaLightSource")?;
        let p = self
            .param_list("AreaLightSource")?
            .with_defaults(self.attrs(1));
        if ty != "diffuse" {
            p.take_all();
            self.warn(
                loc,
                format!("AreaLightSource \"{ty}\" is not supported (only \"diffuse\"); ignored"),
            );
            self.gs.area_light = None;
            return Ok(());
        }
        let l = p.spectrum("L", SpecKind::Illuminant, false, &mut self.warnings)?;
        // pbrt-v4: an emission image replaces "L"; giving both is an error.
        let image = match p.string("filename")? {
            None => None,
            Some(file) => {
                let floc = p.take("filename").unwrap_or(loc.clone());
                if l.is_some() {
                    return Err(SceneError::parse(
                        floc,
                        "AreaLightSource \"diffuse\": both \"L\" and \"filename\" given (pbrt-v4 allows only one)",
                    ));
                }
                // As pbrt-v4's Image::Read: 8-bit PNG is sRGB-encoded, other formats linear.
                let enc = if file.to_ascii_lowercase().ends_with(".png") {
                    "sRGB"
                } else {
                    "linear"
                };
                Some(self.texture_image(&file, enc, &floc, "AreaLightSource \"diffuse\"")?)
            }
        };
        let light = AreaLightDesc {
            l: l.unwrap_or(Rgb::splat(1.0)),
            scale: p.float("scale", 1.0)?,
            two_sided: p.bool("twosided", false)?,
            power: p.float_opt("power")?,
            image,
            loc: loc.clone(),
        };
        p.report_unused("AreaLightSource \"diffuse\"", &mut self.warnings)?;
        self.gs.area_light = Some(light);
        Ok(())
    }

    // -----------------------------------------------------------------------------------
    // Shapes

    fn shape(&mut self, loc: SourceLoc) -> R<()> {
        self.verify_world("Shape", &loc)?;
        let (ty, _) = self.expect_string("a shape type", "Shape")?;
        let p = self.param_list("Shape")?.with_defaults(self.attrs(0));
        let what = format!("Shape \"{ty}\"");
        // A second shape from the same directive: a plymesh's quads (bilinear patches).
        let mut extra_geom: Option<ShapeGeom> = None;
        let geom = match ty.as_str() {
            "sphere" => {
                let radius = p.float("radius", 1.0)?;
                if radius <= 0.0 || radius.is_nan() {
                    return Err(SceneError::parse(
                        loc,
                        format!("{what}: \"radius\" must be positive, got {radius}"),
                    ));
                }
                ShapeGeom::Sphere {
                    radius,
                    z_min: p.float("zmin", -radius)?,
                    z_max: p.float("zmax", radius)?,
                    phi_max: p.float("phimax", 360.0)?,
                }
            }
            "disk" => ShapeGeom::Disk {
                height: p.float("height", 0.0)?,
                radius: p.float("radius", 1.0)?,
                inner_radius: p.float("innerradius", 0.0)?,
                phi_max: p.float("phimax", 360.0)?,
            },
            "cylinder" => ShapeGeom::Cylinder {
                radius: match p.float("radius", 1.0)? {
                    r if r > 0.0 => r,
                    r => {
                        return Err(SceneError::parse(
                            loc,
                            format!("{what}: \"radius\" must be positive, got {r}"),
                        ))
                    }
                },
                z_min: p.float("zmin", -1.0)?,
                z_max: p.float("zmax", 1.0)?,
                phi_max: p.float("phimax", 360.0)?,
            },
            "trianglemesh" => ShapeGeom::TriangleMesh(triangle_mesh(&p, &loc)?),
            "bilinearmesh" => ShapeGeom::BilinearMesh(bilinear_mesh(&p, &loc)?),
            "loopsubdiv" => {
                let (mesh, warning) = loop_subdiv_mesh(&p, &loc)?;
                if let Some((l, m)) = warning {
                    self.warn(l, m);
                }
                ShapeGeom::TriangleMesh(mesh)
            }
            "plymesh" => {
                let Some(file) = p.string("filename")? else {
                    return Err(SceneError::parse(
                        loc,
                        "Shape \"plymesh\": no \"string filename\" parameter given",
                    ));
                };
                let path = self.resolve_path(&file);
                let mut displaced = false;
                for n in ["displacement", "edgelength"] {
                    if let Some(l) = p.take(n) {
                        displaced |= n == "displacement";
                        self.warn(
                            l,
                            format!("Shape \"plymesh\": \"{n}\" is not supported yet; ignored"),
                        );
                    }
                }
                // The file is read, with the others, when this file ends (`plyload.rs`):
                // two slots for its triangles and its quads.
                let shape = match &self.current_object {
                    Some((_, shapes, _)) => ShapeRef::Object(self.desc.objects.len(), shapes.len()),
                    None => ShapeRef::World(self.desc.shapes.len()),
                };
                self.ply_loads.push(plyload::PlyLoad {
                    shape,
                    path,
                    loc: loc.clone(),
                    displaced,
                });
                extra_geom = Some(ShapeGeom::BilinearMesh(BilinearMeshDesc::default()));
                ShapeGeom::TriangleMesh(TriangleMeshDesc::default())
            }
            _ => {
                p.take_all();
                self.warn(
                    loc,
                    format!("Shape \"{ty}\" is not supported yet; the shape is skipped"),
                );
                return Ok(());
            }
        };
        // pbrt-v4 "alpha": a float texture or constant; 1 (the default) is opaque.
        let alpha = match p.texture("alpha")? {
            Some((tex, tloc)) => Some(TexInput::Texture(self.find_texture(&tex, false, &tloc)?)),
            None => {
                let a = p.float("alpha", 1.0)?;
                (a < 1.0).then(|| TexInput::float(a))
            }
        };
        if let Some(l) = p.take("emissionfilename") {
            self.warn(
                l,
                format!("{what}: \"emissionfilename\" is not supported yet; ignored"),
            );
        }
        p.report_unused(&what, &mut self.warnings)?;

        let in_object = self.current_object.is_some();
        let index = match &self.current_object {
            Some((_, shapes, _)) => ShapeRef::Object(self.desc.objects.len(), shapes.len()),
            None => ShapeRef::World(self.desc.shapes.len()),
        };
        let material = self.current_material(Some(index));
        let mut area_light = self.gs.area_light.clone();
        if in_object && area_light.is_some() {
            self.warn(
                loc.clone(),
                "area lights are not supported with object instancing; the area light is ignored",
            );
            area_light = None;
        }
        if extra_geom.is_some() {
            // The second shape waits for the same not-yet-defined named material.
            if let Some((r, n, l)) = self.pending_shape_materials.last().cloned() {
                if r == index {
                    let next = plyload::next_slot(index);
                    self.pending_shape_materials.push((next, n, l));
                }
            }
        }
        let media = MediumInterfaceDesc {
            inside: self.medium_index(&self.gs.media.0.clone())?,
            outside: self.medium_index(&self.gs.media.1.clone())?,
        };
        for geom in std::iter::once(geom).chain(extra_geom) {
            let shape = ShapeDesc {
                geom,
                world_from_object: self.gs.ctm,
                reverse_orientation: self.gs.reverse_orientation,
                material,
                area_light: area_light.clone(),
                loc: loc.clone(),
                alpha: alpha.clone(),
                media,
            };
            match &mut self.current_object {
                Some((_, shapes, _)) => shapes.push(shape),
                None => self.desc.shapes.push(shape),
            }
        }
        Ok(())
    }

    // -----------------------------------------------------------------------------------
    // End of the scene

    fn finish(&mut self) -> R<()> {
        if let Some((_, kind, loc)) = self.pushed.last() {
            let what = match kind {
                PushKind::Attribute => "AttributeBegin",
                PushKind::Object => "ObjectBegin",
            };
            let loc = loc.clone();
            self.warn(loc, format!("{what} is never closed"));
        }
        for (n, world_from_instance, loc) in std::mem::take(&mut self.pending_instances) {
            let Some(&object) = self.objects.get(&n) else {
                return Err(SceneError::parse(
                    loc,
                    format!("ObjectInstance: no object named \"{n}\" (define it with ObjectBegin/ObjectEnd)"),
                ));
            };
            self.desc.instances.push(InstanceDesc {
                object,
                world_from_instance,
                loc,
            });
        }
        for (n, loc) in &self.named_material_uses {
            if !self.named_materials.contains_key(n) {
                return Err(SceneError::parse(
                    loc.clone(),
                    format!("NamedMaterial: no material named \"{n}\" (define it with MakeNamedMaterial)"),
                ));
            }
        }
        for (s, n, loc) in std::mem::take(&mut self.pending_shape_materials) {
            match self.named_materials.get(&n) {
                Some(&i) => {
                    let shape = match s {
                        ShapeRef::World(s) => self.desc.shapes.get_mut(s),
                        // None: an object that is never closed (its shapes are dropped).
                        ShapeRef::Object(o, s) => self
                            .desc
                            .objects
                            .get_mut(o)
                            .and_then(|o| o.shapes.get_mut(s)),
                    };
                    if let Some(shape) = shape {
                        shape.material = i;
                    }
                }
                None => {
                    return Err(SceneError::parse(
                        loc,
                        format!("NamedMaterial: no material named \"{n}\""),
                    ))
                }
            }
        }
        for (m, names, loc) in std::mem::take(&mut self.pending_mix) {
            let mut ids = [0u32; 2];
            for (k, n) in names.iter().enumerate() {
                match self.named_materials.get(n) {
                    Some(&i) => ids[k] = i,
                    None => {
                        return Err(SceneError::parse(
                            loc,
                            format!("mix material: no material named \"{n}\""),
                        ))
                    }
                }
            }
            if let MaterialKind::Mix { materials, .. } = &mut self.desc.materials[m].kind {
                *materials = ids;
            }
        }
        let exposure = self.desc.camera.shutter_close - self.desc.camera.shutter_open;
        if exposure <= 0.0 {
            return Err(SceneError::parse(
                self.desc.camera.loc.clone(),
                "Camera: \"shutteropen\" equals \"shutterclose\": the shutter does not open and the image would be black",
            ));
        }
        self.desc.film.imaging_ratio = exposure * self.desc.film.iso / 100.0;
        let seed = match self.sampler_seed {
            Some(s) => s as i64,
            None => self.option_seed.unwrap_or(0),
        };
        self.desc.sampler.seed = seed as u64;
        let (name, loc) = std::mem::take(&mut self.camera_medium);
        if !name.is_empty() {
            self.desc.camera.medium = match self.named_media.get(&name) {
                Some(&i) => i,
                None => {
                    return Err(SceneError::parse(
                        loc,
                        format!("MediumInterface: the camera's medium \"{name}\" is never defined"),
                    ))
                }
            };
        }
        self.desc.integrator.seed = self
            .integrator_seed
            .unwrap_or(self.option_seed.unwrap_or(0)) as u32;
        self.remove_unused_shapes();
        Ok(())
    }
}

fn triangle_mesh(p: &ParamList, loc: &SourceLoc) -> R<TriangleMeshDesc> {
    let err = |l: &SourceLoc, m: String| SceneError::parse(l.clone(), m);
    let Some((positions, ploc)) = p.point3s("P") else {
        return Err(err(
            loc,
            "Shape \"trianglemesh\": no \"point3 P\" (vertex positions) given".into(),
        ));
    };
    let ploc = ploc.clone();
    if let Some(i) = positions.iter().position(|v| !v.is_finite()) {
        return Err(err(
            &ploc,
            format!("Shape \"trianglemesh\": vertex {i} of \"P\" is not finite"),
        ));
    }
    let n = positions.len();
    let indices: Vec<u32> = match p.ints("indices") {
        Some((idx, iloc)) => {
            if idx.len() % 3 != 0 {
                return Err(err(
                    iloc,
                    format!(
                        "Shape \"trianglemesh\": the number of \"indices\" ({}) is not a multiple of 3",
                        idx.len()
                    ),
                ));
            }
            if let Some(&bad) = idx.iter().find(|&&i| i < 0 || i as usize >= n) {
                return Err(err(
                    iloc,
                    format!(
                        "Shape \"trianglemesh\": vertex index {bad} is out of range ({n} vertices in \"P\")"
                    ),
                ));
            }
            idx.iter().map(|&i| i as u32).collect()
        }
        None if n == 3 => vec![0, 1, 2],
        None => {
            return Err(err(
                loc,
                format!(
                    "Shape \"trianglemesh\": \"integer indices\" must be given (\"P\" has {n} vertices, not 3)"
                ),
            ))
        }
    };
    let normals = match p.normals("N") {
        Some((v, nloc)) => {
            if v.len() != n {
                return Err(err(
                    nloc,
                    format!(
                        "Shape \"trianglemesh\": {} normals \"N\" given for {n} vertices \"P\"",
                        v.len()
                    ),
                ));
            }
            v
        }
        None => Vec::new(),
    };
    let uvs = match p.point2s("uv") {
        Some((v, uloc)) => {
            if v.len() != n {
                return Err(err(
                    uloc,
                    format!(
                        "Shape \"trianglemesh\": {} \"uv\" given for {n} vertices \"P\"",
                        v.len()
                    ),
                ));
            }
            v
        }
        None => Vec::new(),
    };
    Ok(TriangleMeshDesc {
        tangents: Vec::new(),
        positions,
        normals,
        uvs,
        indices,
    })
}

/// `Shape "loopsubdiv"`: "integer levels" 3, "integer indices", "point3 P" (pbrt-v4 reads
/// only these; "scheme" is accepted and ignored as there). The control mesh is subdivided
/// here, at load time, as pbrt-v4 does at scene creation. A control mesh the subdivision
/// cannot handle (not a consistently oriented manifold) is kept unsubdivided with a warning.
fn loop_subdiv_mesh(
    p: &ParamList,
    loc: &SourceLoc,
) -> R<(TriangleMeshDesc, Option<(SourceLoc, String)>)> {
    let err = |l: &SourceLoc, m: String| SceneError::parse(l.clone(), m);
    let levels = p.int("levels", 3)?;
    if levels < 0 {
        return Err(err(
            p.take("levels").as_ref().unwrap_or(loc),
            format!("Shape \"loopsubdiv\": \"levels\" must be at least 0, got {levels}"),
        ));
    }
    let _ = p.string("scheme")?;
    let Some((positions, ploc)) = p.point3s("P") else {
        return Err(err(
            loc,
            "Shape \"loopsubdiv\": no \"point3 P\" (vertex positions) given".into(),
        ));
    };
    let ploc = ploc.clone();
    if let Some(i) = positions.iter().position(|v| !v.is_finite()) {
        return Err(err(
            &ploc,
            format!("Shape \"loopsubdiv\": vertex {i} of \"P\" is not finite"),
        ));
    }
    let Some((idx, iloc)) = p.ints("indices") else {
        return Err(err(
            loc,
            "Shape \"loopsubdiv\": no \"integer indices\" (vertex indices) given".into(),
        ));
    };
    let iloc = iloc.clone();
    if idx.is_empty() || idx.len() % 3 != 0 {
        return Err(err(
            &iloc,
            format!(
                "Shape \"loopsubdiv\": the number of \"indices\" ({}) is not a positive multiple of 3",
                idx.len()
            ),
        ));
    }
    let n = positions.len();
    if let Some(&bad) = idx.iter().find(|&&i| i < 0 || i as usize >= n) {
        return Err(err(
            &iloc,
            format!(
                "Shape \"loopsubdiv\": vertex index {bad} is out of range ({n} vertices in \"P\")"
            ),
        ));
    }
    let indices: Vec<u32> = idx.iter().map(|&i| i as u32).collect();
    match glint::shape::loopsubdiv::loop_subdivide(levels as u32, &indices, &positions) {
        Ok(mesh) => Ok((mesh, None)),
        Err(m) => Ok((
            TriangleMeshDesc {
                tangents: Vec::new(),
                positions,
                normals: Vec::new(),
                uvs: Vec::new(),
                indices,
            },
            Some((
                loc.clone(),
                format!("Shape \"loopsubdiv\": cannot subdivide ({m}); using the control mesh"),
            )),
        )),
    }
}

/// `Shape "bilinearmesh"`: "point3 P", "integer indices" (four per patch: p00 p10 p01 p11;
/// may be omitted for a single patch of four vertices), "normal N", "point2 uv".
fn bilinear_mesh(p: &ParamList, loc: &SourceLoc) -> R<BilinearMeshDesc> {
    let err = |l: &SourceLoc, m: String| SceneError::parse(l.clone(), m);
    let Some((positions, ploc)) = p.point3s("P") else {
        return Err(err(
            loc,
            "Shape \"bilinearmesh\": no \"point3 P\" (vertex positions) given".into(),
        ));
    };
    let ploc = ploc.clone();
    if let Some(i) = positions.iter().position(|v| !v.is_finite()) {
        return Err(err(
            &ploc,
            format!("Shape \"bilinearmesh\": vertex {i} of \"P\" is not finite"),
        ));
    }
    let n = positions.len();
    let indices: Vec<u32> = match p.ints("indices") {
        Some((idx, iloc)) => {
            if idx.is_empty() || idx.len() % 4 != 0 {
                return Err(err(
                    iloc,
                    format!(
                        "Shape \"bilinearmesh\": the number of \"indices\" ({}) is not a positive multiple of 4",
                        idx.len()
                    ),
                ));
            }
            if let Some(&bad) = idx.iter().find(|&&i| i < 0 || i as usize >= n) {
                return Err(err(
                    iloc,
                    format!("Shape \"bilinearmesh\": vertex index {bad} is out of range ({n} vertices in \"P\")"),
                ));
            }
            idx.iter().map(|&i| i as u32).collect()
        }
        None if n == 4 => vec![0, 1, 2, 3],
        None => {
            return Err(err(
                loc,
                format!("Shape \"bilinearmesh\": \"integer indices\" must be given (\"P\" has {n} vertices, not 4)"),
            ))
        }
    };
    let normals = match p.normals("N") {
        Some((v, nloc)) if v.len() != n => {
            return Err(err(
                nloc,
                format!(
                    "Shape \"bilinearmesh\": {} normals \"N\" given for {n} vertices \"P\"",
                    v.len()
                ),
            ))
        }
        Some((v, _)) => v,
        None => Vec::new(),
    };
    let uvs = match p.point2s("uv") {
        Some((v, uloc)) if v.len() != n => {
            return Err(err(
                uloc,
                format!(
                    "Shape \"bilinearmesh\": {} \"uv\" given for {n} vertices \"P\"",
                    v.len()
                ),
            ))
        }
        Some((v, _)) => v,
        None => Vec::new(),
    };
    Ok(BilinearMeshDesc {
        positions,
        normals,
        uvs,
        indices,
    })
}
