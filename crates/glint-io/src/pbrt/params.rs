//! Parameter lists (`"type name" value` / `"type name" [ values ]`) and typed look-ups with
//! pbrt-v4 semantics: a look-up matches name *and* type, the last occurrence wins, every
//! parameter that nothing looked up is reported ("unused parameter"), and one given with a
//! type other than the one looked up is an error (pbrt-v4 reports it as unused and stops).

use super::spectra;
use crate::error::{SceneError, Warning};
use glam::{Vec2, Vec3};
use glint::desc::SourceLoc;
use glint::math::Rgb;
use std::cell::{Cell, RefCell};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PType {
    Integer,
    Float,
    Point2,
    Vector2,
    Point3,
    Vector3,
    Normal,
    Rgb,
    Spectrum,
    Blackbody,
    Bool,
    String,
    Texture,
}

impl PType {
    /// The type of a declaration, with pbrt-v3's aliases (`point`, `vector`, `color`) and
    /// `normal3` accepted.
    pub fn from_decl(s: &str) -> Option<PType> {
        Some(match s {
            "integer" => PType::Integer,
            "float" => PType::Float,
            "point2" => PType::Point2,
            "vector2" => PType::Vector2,
            "point3" | "point" => PType::Point3,
            "vector3" | "vector" => PType::Vector3,
            "normal" | "normal3" => PType::Normal,
            "rgb" | "color" => PType::Rgb,
            "spectrum" => PType::Spectrum,
            "blackbody" => PType::Blackbody,
            "bool" => PType::Bool,
            "string" => PType::String,
            "texture" => PType::Texture,
            _ => return None,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            PType::Integer => "integer",
            PType::Float => "float",
            PType::Point2 => "point2",
            PType::Vector2 => "vector2",
            PType::Point3 => "point3",
            PType::Vector3 => "vector3",
            PType::Normal => "normal",
            PType::Rgb => "rgb",
            PType::Spectrum => "spectrum",
            PType::Blackbody => "blackbody",
            PType::Bool => "bool",
            PType::String => "string",
            PType::Texture => "texture",
        }
    }

    /// Numbers per item for numeric types.
    pub fn per_item(self) -> usize {
        match self {
            PType::Point2 | PType::Vector2 | PType::Spectrum => 2,
            PType::Point3 | PType::Vector3 | PType::Normal | PType::Rgb => 3,
            _ => 1,
        }
    }
}

#[derive(Clone, Debug)]
pub enum Values {
    Nums(Vec<f64>),
    Ints(Vec<i32>),
    Strs(Vec<String>),
    Bools(Vec<bool>),
}

impl Values {
    pub fn len(&self) -> usize {
        match self {
            Values::Nums(v) => v.len(),
            Values::Ints(v) => v.len(),
            Values::Strs(v) => v.len(),
            Values::Bools(v) => v.len(),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Param {
    pub ty: PType,
    pub name: String,
    /// Where the `"type name"` declaration is.
    pub loc: SourceLoc,
    pub values: Values,
    pub used: Cell<bool>,
    /// Set for parameters that come from `Attribute`: never reported as unused.
    pub may_be_unused: bool,
}

impl Param {
    fn decl(&self) -> String {
        format!("\"{} {}\"", self.ty.name(), self.name)
    }
}

/// What a spectrum describes: pbrt-v4 validates RGB values differently for each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecKind {
    /// Reflectances: RGB components must be in [0, 1].
    Albedo,
    /// Unbounded (eta, k): non-negative.
    Unbounded,
    /// Emission: non-negative; blackbody and sampled spectra are normalised to luminance 1.
    Illuminant,
}

#[derive(Debug, Default)]
pub struct ParamList {
    pub params: Vec<Param>,
    /// (name, type) pairs the consumer asked for, to tell type mismatches from unknown names.
    requested: RefCell<Vec<(&'static str, PType)>>,
    /// The scene's search directory (pbrt-v4 resolves every relative file name against the
    /// main file's directory), for spectrum files.
    pub base_dir: PathBuf,
}

type R<T> = Result<T, SceneError>;

impl ParamList {
    pub fn new(params: Vec<Param>) -> ParamList {
        ParamList {
            params,
            requested: RefCell::new(Vec::new()),
            base_dir: PathBuf::new(),
        }
    }

    /// Appends `Attribute` parameters (lower priority than the directive's own).
    pub fn with_defaults(mut self, defaults: &[Param]) -> ParamList {
        if !defaults.is_empty() {
            let mut all: Vec<Param> = defaults.to_vec();
            all.append(&mut self.params);
            self.params = all;
        }
        self
    }

    /// The last parameter called `name` whose type is one of `types`; marks it used.
    fn find(&self, name: &'static str, types: &[PType]) -> Option<&Param> {
        {
            let mut req = self.requested.borrow_mut();
            for &t in types {
                if !req.contains(&(name, t)) {
                    req.push((name, t));
                }
            }
        }
        let p = self
            .params
            .iter()
            .rev()
            .find(|p| p.name == name && types.contains(&p.ty))?;
        p.used.set(true);
        Some(p)
    }

    /// Whether a parameter of that name (any type) was given.
    pub fn has(&self, name: &str) -> bool {
        self.params.iter().any(|p| p.name == name)
    }

    /// Marks every parameter of that name used (for parameters that are handled by a
    /// single warning elsewhere). Returns the first one's location.
    pub fn take(&self, name: &str) -> Option<SourceLoc> {
        let mut loc = None;
        for p in self.params.iter().rev() {
            if p.name == name {
                p.used.set(true);
                loc.get_or_insert_with(|| p.loc.clone());
            }
        }
        loc
    }

    /// Marks every parameter used (for directives that are not supported at all).
    pub fn take_all(&self) {
        for p in &self.params {
            p.used.set(true);
        }
    }

    fn single<'a>(&self, p: &'a Param) -> R<&'a Values> {
        if p.values.len() != p.ty.per_item() {
            return Err(SceneError::parse(
                p.loc.clone(),
                format!(
                    "{} takes a single value, but {} values were given",
                    p.decl(),
                    p.values.len() / p.ty.per_item().max(1)
                ),
            ));
        }
        Ok(&p.values)
    }

    pub fn float(&self, name: &'static str, default: f32) -> R<f32> {
        Ok(self.float_opt(name)?.unwrap_or(default))
    }

    pub fn float_opt(&self, name: &'static str) -> R<Option<f32>> {
        match self.find(name, &[PType::Float]) {
            Some(p) => match self.single(p)? {
                Values::Nums(v) => Ok(Some(v[0] as f32)),
                _ => Ok(None),
            },
            None => Ok(None),
        }
    }

    /// A float that pbrt-v4 also accepts as a float texture: a `"texture name"` gives the
    /// default here (the caller looks the texture up with [`ParamList::texture`]).
    pub fn float_tex(&self, name: &'static str, default: f32, _w: &mut Vec<Warning>) -> R<f32> {
        if let Some(p) = self.find(name, &[PType::Float, PType::Texture]) {
            if p.ty == PType::Texture {
                return Ok(default);
            }
            if let Values::Nums(v) = self.single(p)? {
                return Ok(v[0] as f32);
            }
        }
        Ok(default)
    }

    pub fn int(&self, name: &'static str, default: i32) -> R<i32> {
        match self.find(name, &[PType::Integer]) {
            Some(p) => match self.single(p)? {
                Values::Ints(v) => Ok(v[0]),
                _ => Ok(default),
            },
            None => Ok(default),
        }
    }

    pub fn bool(&self, name: &'static str, default: bool) -> R<bool> {
        match self.find(name, &[PType::Bool]) {
            Some(p) => match self.single(p)? {
                Values::Bools(v) => Ok(v[0]),
                _ => Ok(default),
            },
            None => Ok(default),
        }
    }

    pub fn string(&self, name: &'static str) -> R<Option<String>> {
        match self.find(name, &[PType::String]) {
            Some(p) => match self.single(p)? {
                Values::Strs(v) => Ok(Some(v[0].clone())),
                _ => Ok(None),
            },
            None => Ok(None),
        }
    }

    /// The values of a string array, with the parameter's location.
    pub fn strings(&self, name: &'static str) -> Option<(&[String], &SourceLoc)> {
        let p = self.find(name, &[PType::String])?;
        match &p.values {
            Values::Strs(v) => Some((v.as_slice(), &p.loc)),
            _ => None,
        }
    }

    pub fn floats(&self, name: &'static str) -> Option<(&[f64], &SourceLoc)> {
        let p = self.find(name, &[PType::Float])?;
        match &p.values {
            Values::Nums(v) => Some((v.as_slice(), &p.loc)),
            _ => None,
        }
    }

    pub fn ints(&self, name: &'static str) -> Option<(&[i32], &SourceLoc)> {
        let p = self.find(name, &[PType::Integer])?;
        match &p.values {
            Values::Ints(v) => Some((v.as_slice(), &p.loc)),
            _ => None,
        }
    }

    fn nums_of(&self, name: &'static str, ty: PType) -> Option<(&[f64], &SourceLoc)> {
        let p = self.find(name, &[ty])?;
        match &p.values {
            Values::Nums(v) => Some((v.as_slice(), &p.loc)),
            _ => None,
        }
    }

    pub fn point3s(&self, name: &'static str) -> Option<(Vec<Vec3>, &SourceLoc)> {
        let (v, loc) = self.nums_of(name, PType::Point3)?;
        Some((to_vec3(v), loc))
    }

    pub fn normals(&self, name: &'static str) -> Option<(Vec<Vec3>, &SourceLoc)> {
        let (v, loc) = self.nums_of(name, PType::Normal)?;
        Some((to_vec3(v), loc))
    }

    pub fn point2s(&self, name: &'static str) -> Option<(Vec<Vec2>, &SourceLoc)> {
        let (v, loc) = self.nums_of(name, PType::Point2)?;
        Some((
            v.chunks_exact(2)
                .map(|c| Vec2::new(c[0] as f32, c[1] as f32))
                .collect(),
            loc,
        ))
    }

    pub fn point3(&self, name: &'static str, default: Vec3) -> R<Vec3> {
        match self.find(name, &[PType::Point3]) {
            Some(p) => match self.single(p)? {
                Values::Nums(v) => Ok(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)),
                _ => Ok(default),
            },
            None => Ok(default),
        }
    }

    /// A spectrum parameter as RGB (`rgb`, `blackbody`, `spectrum` given as a named spectrum
    /// or as (wavelength, value) pairs). With `allow_texture`, a `"texture name"` is accepted
    /// with a warning. `None`: not given (or not usable; a warning says so).
    pub fn spectrum(
        &self,
        name: &'static str,
        kind: SpecKind,
        allow_texture: bool,
        w: &mut Vec<Warning>,
    ) -> R<Option<Rgb>> {
        let types: &[PType] = if allow_texture {
            &[
                PType::Rgb,
                PType::Spectrum,
                PType::Blackbody,
                PType::Texture,
            ]
        } else {
            &[PType::Rgb, PType::Spectrum, PType::Blackbody]
        };
        let Some(p) = self.find(name, types) else {
            return Ok(None);
        };
        let loc = &p.loc;
        match (p.ty, &p.values) {
            (PType::Rgb, Values::Nums(v)) => {
                self.single(p)?;
                let rgb = Rgb::new(v[0] as f32, v[1] as f32, v[2] as f32);
                if rgb.r < 0.0 || rgb.g < 0.0 || rgb.b < 0.0 {
                    return Err(SceneError::parse(
                        loc.clone(),
                        format!("RGB parameter {} has a negative component", p.decl()),
                    ));
                }
                if kind == SpecKind::Albedo && (rgb.r > 1.0 || rgb.g > 1.0 || rgb.b > 1.0) {
                    return Err(SceneError::parse(
                        loc.clone(),
                        format!(
                            "RGB parameter {} has a component > 1 (it is a reflectance)",
                            p.decl()
                        ),
                    ));
                }
                Ok(Some(rgb))
            }
            (PType::Blackbody, Values::Nums(v)) => {
                self.single(p)?;
                Ok(Some(spectra::blackbody_rgb(v[0] as f32)))
            }
            (PType::Spectrum, Values::Strs(v)) => {
                if v.len() != 1 {
                    return Err(SceneError::parse(
                        loc.clone(),
                        format!("{} takes a single named spectrum", p.decl()),
                    ));
                }
                match spectra::named_rgb(&v[0]) {
                    Some(rgb) => {
                        if !spectra::named_rgb_is_exact(&v[0]) {
                            w.push(Warning::new(
                                loc.clone(),
                                format!(
                                    "{}: named spectrum \"{}\" approximated by RGB ({}, {}, {})",
                                    p.decl(),
                                    v[0],
                                    rgb.r,
                                    rgb.g,
                                    rgb.b
                                ),
                            ));
                        }
                        Ok(Some(rgb))
                    }
                    None if looks_like_file(&v[0]) => {
                        let pairs = read_spectrum_file(&self.base_dir, &v[0], loc)?;
                        Ok(Some(if kind == SpecKind::Illuminant {
                            spectra::sampled_illuminant_rgb(&pairs)
                        } else {
                            spectra::sampled_rgb(&pairs)
                        }))
                    }
                    None => {
                        w.push(Warning::new(
                            loc.clone(),
                            format!(
                                "{}: unknown named spectrum or spectrum file \"{}\"; using the default",
                                p.decl(),
                                v[0]
                            ),
                        ));
                        Ok(None)
                    }
                }
            }
            (PType::Spectrum, Values::Nums(v)) => {
                // Emission is normalised to luminance 1 like the blackbody; other spectra
                // are reduced per channel (see spectra.rs).
                let rgb = if kind == SpecKind::Illuminant {
                    spectra::sampled_illuminant_rgb(v)
                } else {
                    spectra::sampled_rgb(v)
                };
                Ok(Some(rgb))
            }
            // The caller resolves textures with `texture()`.
            (PType::Texture, _) => Ok(None),
            _ => Ok(None),
        }
    }

    /// An index of refraction: `float` or `spectrum` (named glass, sampled: value at
    /// 550 nm, with a warning); a float texture gets a warning.
    pub fn ior(&self, name: &'static str, default: f32, w: &mut Vec<Warning>) -> R<f32> {
        let Some(p) = self.find(name, &[PType::Float, PType::Spectrum, PType::Texture]) else {
            return Ok(default);
        };
        match (p.ty, &p.values) {
            (PType::Float, Values::Nums(v)) => {
                self.single(p)?;
                Ok(v[0] as f32)
            }
            (PType::Spectrum, Values::Strs(v)) => match spectra::named_ior(&v[0]) {
                Some(eta) => {
                    w.push(Warning::new(
                        p.loc.clone(),
                        format!(
                            "{}: dispersion is not supported; \"{}\" uses its index {eta} at ~550 nm",
                            p.decl(),
                            v[0]
                        ),
                    ));
                    Ok(eta)
                }
                None => {
                    w.push(Warning::new(
                        p.loc.clone(),
                        format!(
                            "{}: unknown named spectrum \"{}\"; using {default}",
                            p.decl(),
                            v[0]
                        ),
                    ));
                    Ok(default)
                }
            },
            (PType::Spectrum, Values::Nums(v)) => {
                let eta = spectra::piecewise_linear(v, 550.0) as f32;
                w.push(Warning::new(
                    p.loc.clone(),
                    format!(
                        "{}: dispersion is not supported; using the value {eta} at 550 nm",
                        p.decl()
                    ),
                ));
                Ok(eta)
            }
            // A float texture: the caller resolves it with `texture()`.
            _ => Ok(default),
        }
    }

    /// A `"texture name"` parameter: the texture's name and the parameter's location.
    pub fn texture(&self, name: &'static str) -> R<Option<(String, SourceLoc)>> {
        match self.find(name, &[PType::Texture]) {
            Some(p) => match self.single(p)? {
                Values::Strs(v) => Ok(Some((v[0].clone(), p.loc.clone()))),
                _ => Ok(None),
            },
            None => Ok(None),
        }
    }

    /// A `vector3` parameter.
    pub fn vector3(&self, name: &'static str, default: Vec3) -> R<Vec3> {
        match self.find(name, &[PType::Vector3]) {
            Some(p) => match self.single(p)? {
                Values::Nums(v) => Ok(Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)),
                _ => Ok(default),
            },
            None => Ok(default),
        }
    }

    /// Reports parameters nothing looked up: a warning each, or an error when the name was
    /// looked up with another type (pbrt-v4 stops on both).
    pub fn report_unused(&self, what: &str, w: &mut Vec<Warning>) -> R<()> {
        let req = self.requested.borrow();
        for p in &self.params {
            if p.used.get() || p.may_be_unused {
                continue;
            }
            let wanted: Vec<String> = req
                .iter()
                .filter(|(n, _)| *n == p.name)
                .map(|(n, t)| format!("\"{} {n}\"", t.name()))
                .collect();
            if !wanted.is_empty() {
                return Err(SceneError::parse(
                    p.loc.clone(),
                    format!(
                        "{}: wrong parameter type for {what}: expected {}",
                        p.decl(),
                        wanted.join(" or ")
                    ),
                ));
            }
            w.push(Warning::new(
                p.loc.clone(),
                format!("unused parameter {} ({what} does not use it)", p.decl()),
            ));
        }
        Ok(())
    }
}

fn to_vec3(v: &[f64]) -> Vec<Vec3> {
    v.chunks_exact(3)
        .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
        .collect()
}

/// A `spectrum` string that is not a named spectrum is a file name when it has a directory
/// part or an extension (pbrt-v4 tries the name, then the file; glint keeps unknown bare
/// names as warnings so scenes naming spectra it lacks still render).
fn looks_like_file(name: &str) -> bool {
    name.contains('/') || name.contains('\\') || Path::new(name).extension().is_some()
}

/// Reads a pbrt-v4 spectrum file (`PiecewiseLinearSpectrum::Read`): whitespace-separated
/// (wavelength nm, value) pairs, `#` comments to the end of a line, wavelengths increasing.
/// Relative names resolve against the scene's search directory.
fn read_spectrum_file(base_dir: &Path, name: &str, loc: &SourceLoc) -> R<Vec<f64>> {
    let path = base_dir.join(name);
    let err = |m: String| SceneError::parse(loc.clone(), m);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| err(format!("spectrum file \"{}\": {e}", path.display())))?;
    let mut v = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        for tok in line.split_whitespace() {
            match tok.parse::<f64>() {
                Ok(x) if x.is_finite() => v.push(x),
                _ => {
                    return Err(err(format!(
                        "spectrum file \"{}\" line {}: expected a number, found \"{tok}\"",
                        path.display(),
                        i + 1
                    )))
                }
            }
        }
    }
    if v.len() < 2 || v.len() % 2 != 0 {
        return Err(err(format!(
            "spectrum file \"{}\": expected (wavelength, value) pairs, found {} numbers",
            path.display(),
            v.len()
        )));
    }
    if v.chunks(2)
        .zip(v.chunks(2).skip(1))
        .any(|(a, b)| b[0] <= a[0])
    {
        return Err(err(format!(
            "spectrum file \"{}\": wavelengths must increase",
            path.display()
        )));
    }
    Ok(v)
}
