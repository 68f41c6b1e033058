//! `SceneDesc`: the format-neutral description of a scene that every importer produces.
//!
//! Plain data with pbrt-v4 semantics and defaults (parameter names in the comments). Every
//! entry carries the [`SourceLoc`] it came from so the scene builder can name it in warnings
//! and errors. Nothing here knows which file format it came from.

use crate::math::{Rgb, Transform};
use glam::{Vec2, Vec3};
use std::fmt;
use std::sync::Arc;

/// Where something was written: file, line and column (1-based).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct SourceLoc {
    pub file: Arc<str>,
    pub line: u32,
    pub col: u32,
}

impl SourceLoc {
    pub fn new(file: impl Into<Arc<str>>, line: u32, col: u32) -> SourceLoc {
        SourceLoc {
            file: file.into(),
            line,
            col,
        }
    }
}

impl fmt::Display for SourceLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.col)
    }
}

#[derive(Clone, Debug, Default)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    pub film: FilmDesc,
    pub sampler: SamplerDesc,
    pub filter: FilterDesc,
    pub integrator: IntegratorDesc,
    /// Shapes refer to materials by index into this list.
    pub materials: Vec<MaterialDesc>,
    pub shapes: Vec<ShapeDesc>,
    pub lights: Vec<LightDesc>,
    /// Named objects (`ObjectBegin`/`ObjectEnd`): shapes built once, in their own space, and
    /// drawn by any number of [`InstanceDesc`]s.
    pub objects: Vec<ObjectDesc>,
    pub instances: Vec<InstanceDesc>,
    /// `Texture` definitions; materials and other textures refer to them by index (a
    /// texture only refers to textures before it).
    pub textures: Vec<TextureDesc>,
    /// Participating media (`MakeNamedMedium`); shapes and the camera refer to them by
    /// index.
    pub media: Vec<MediumDesc>,
}

// ---------------------------------------------------------------------------------------------
// Media

/// A participating medium (pbrt-v4 `MakeNamedMedium`).
#[derive(Clone, Debug)]
pub struct MediumDesc {
    pub name: String,
    pub kind: MediumKind,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub enum MediumKind {
    /// pbrt-v4 `homogeneous`: "sigma_a" 1, "sigma_s" 1 (per unit length, times "scale" 1),
    /// Henyey–Greenstein "g" 0, emitted radiance "Le" 0 (times "Lescale" 1).
    Homogeneous {
        sigma_a: Rgb,
        sigma_s: Rgb,
        g: f32,
        le: Rgb,
    },
}

/// Which media lie on either side of a surface (pbrt-v4 `MediumInterface`): `inside` is
/// the side the surface normal points away from. `None` is vacuum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct MediumInterfaceDesc {
    pub inside: Option<u32>,
    pub outside: Option<u32>,
}

impl MediumInterfaceDesc {
    /// Whether crossing the surface changes the medium (pbrt-v4 `IsMediumTransition`);
    /// other surfaces leave a ray in the medium it was in.
    pub fn is_transition(&self) -> bool {
        self.inside != self.outside
    }
}

// ---------------------------------------------------------------------------------------------
// Camera

#[derive(Clone, Debug)]
pub struct CameraDesc {
    /// The CTM when `Camera` appeared: camera space from world space.
    pub camera_from_world: Transform,
    pub kind: CameraKind,
    /// "shutteropen" 0, "shutterclose" 1.
    pub shutter_open: f32,
    pub shutter_close: f32,
    /// "lensradius" 0, "focaldistance" 1e6.
    pub lens_radius: f32,
    pub focal_distance: f32,
    /// "screenwindow": [xmin, xmax, ymin, ymax]; `None` = pbrt-v4 default from the aspect ratio.
    pub screen_window: Option<[f32; 4]>,
    /// "frameaspectratio"; `None` = film x/y resolution.
    pub frame_aspect_ratio: Option<f32>,
    /// The medium the camera sits in (pbrt-v4: the outside medium of the
    /// `MediumInterface` in effect at `Camera`); `None` is vacuum.
    pub medium: Option<u32>,
    pub loc: SourceLoc,
}

impl Default for CameraDesc {
    fn default() -> Self {
        CameraDesc {
            camera_from_world: Transform::IDENTITY,
            kind: CameraKind::Perspective { fov: 90.0 },
            shutter_open: 0.0,
            shutter_close: 1.0,
            lens_radius: 0.0,
            focal_distance: 1e6,
            screen_window: None,
            frame_aspect_ratio: None,
            medium: None,
            loc: SourceLoc::default(),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum CameraKind {
    /// "fov" 90 (degrees, spanning the shorter image axis).
    Perspective {
        fov: f32,
    },
    Orthographic,
    /// "mapping" "equalarea" (default) or "equirectangular": the whole sphere of directions
    /// on the film (pbrt-v4 `SphericalCamera`).
    Spherical {
        mapping: SphericalMapping,
    },
}

/// How a spherical camera lays the sphere of directions onto the film.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SphericalMapping {
    /// Clarberg's equal-area octahedral square (pbrt-v4 `EqualAreaSquareToSphere`).
    EqualArea,
    /// θ = π·v, φ = 2π·u.
    EquiRectangular,
}

// ---------------------------------------------------------------------------------------------
// Film

#[derive(Clone, Debug)]
pub struct FilmDesc {
    /// "xresolution" 1280, "yresolution" 720.
    pub x_resolution: u32,
    pub y_resolution: u32,
    /// "filename" "pbrt.exr".
    pub filename: String,
    /// "cropwindow" [0 1 0 1] in NDC: [x0, x1, y0, y1].
    pub crop_window: [f32; 4],
    /// "pixelbounds" [x0 x1 y0 y1] in pixels, overrides the crop window.
    pub pixel_bounds: Option<[i32; 4]>,
    /// "maxcomponentvalue" +inf: samples are clamped so their largest channel is at most this.
    pub max_component_value: f32,
    /// pbrt-v4's sensor imaging ratio, exposure time · "iso" / 100 (exposure time = the
    /// camera's shutterclose − shutteropen); every sample is scaled by it before clamping.
    pub imaging_ratio: f32,
    /// "iso" 100 (the pbrt-v4 reader turns it into `imaging_ratio`).
    pub iso: f32,
    /// "whitebalance": pbrt-v4's sensor white balance as a matrix on linear RGB (row-major),
    /// applied to every sample with the imaging ratio; `None` = no white balancing.
    pub white_balance: Option<[[f32; 3]; 3]>,
    pub loc: SourceLoc,
}

impl Default for FilmDesc {
    fn default() -> Self {
        FilmDesc {
            x_resolution: 1280,
            y_resolution: 720,
            filename: "pbrt.exr".into(),
            crop_window: [0.0, 1.0, 0.0, 1.0],
            pixel_bounds: None,
            max_component_value: f32::INFINITY,
            imaging_ratio: 1.0,
            iso: 100.0,
            white_balance: None,
            loc: SourceLoc::default(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Sampler

#[derive(Clone, Debug, PartialEq)]
pub enum SamplerKind {
    Independent,
    /// "xsamples" 4, "ysamples" 4, "jitter" true; spp = xsamples·ysamples.
    Stratified {
        x_samples: u32,
        y_samples: u32,
        jitter: bool,
    },
    Halton,
    Sobol,
    PaddedSobol,
    ZSobol,
}

/// "string randomization" of the low-discrepancy samplers (pbrt-v4's `RandomizeStrategy`).
/// `Default` is the sampler's own default: "permutedigits" for halton, "fastowen" for
/// sobol, paddedsobol and zsobol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Randomization {
    #[default]
    Default,
    None,
    PermuteDigits,
    FastOwen,
    Owen,
}

#[derive(Clone, Debug)]
pub struct SamplerDesc {
    pub kind: SamplerKind,
    /// "pixelsamples" 16.
    pub spp: u32,
    /// "seed" (also `Option "seed"`), 0.
    pub seed: u64,
    /// "randomization" (halton, sobol, paddedsobol, zsobol).
    pub randomization: Randomization,
    pub loc: SourceLoc,
}

impl Default for SamplerDesc {
    fn default() -> Self {
        SamplerDesc {
            kind: SamplerKind::ZSobol,
            spp: 16,
            seed: 0,
            randomization: Randomization::Default,
            loc: SourceLoc::default(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Pixel filter

#[derive(Clone, Debug, PartialEq)]
pub enum FilterKind {
    /// radius 0.5.
    Box,
    /// radius 2.
    Triangle,
    /// radius 1.5, "sigma" 0.5.
    Gaussian { sigma: f32 },
    /// radius 2, "B" 1/3, "C" 1/3.
    Mitchell { b: f32, c: f32 },
    /// radius 4, "tau" 3.
    LanczosSinc { tau: f32 },
}

#[derive(Clone, Debug)]
pub struct FilterDesc {
    pub kind: FilterKind,
    /// "xradius", "yradius".
    pub radius: Vec2,
    pub loc: SourceLoc,
}

impl Default for FilterDesc {
    fn default() -> Self {
        FilterDesc {
            kind: FilterKind::Gaussian { sigma: 0.5 },
            radius: Vec2::splat(1.5),
            loc: SourceLoc::default(),
        }
    }
}

impl FilterKind {
    /// pbrt-v4's default radius for each filter.
    pub fn default_radius(&self) -> f32 {
        match self {
            FilterKind::Box => 0.5,
            FilterKind::Triangle | FilterKind::Mitchell { .. } => 2.0,
            FilterKind::Gaussian { .. } => 1.5,
            FilterKind::LanczosSinc { .. } => 4.0,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Integrator

#[derive(Clone, Debug)]
pub struct IntegratorDesc {
    /// The pbrt-v4 integrator name ("volpath" is pbrt-v4's default).
    pub name: String,
    /// "maxdepth" 5.
    pub max_depth: i32,
    /// "regularize" false.
    pub regularize: bool,
    /// "lightsampler" "bvh".
    pub light_sampler: String,
    /// ambientocclusion: "cossample" true, "maxdistance" +inf.
    pub cos_sample: bool,
    pub max_distance: f32,
    /// whitted: "lightsamples" 4, shadow rays per area light at each diffuse hit.
    pub light_samples: u32,
    /// simplepath: "samplelights" true (and "samplebsdf", which glint always does).
    pub sample_lights: bool,
    /// sppm: "radius" 1, the initial photon search radius.
    pub radius: f32,
    /// sppm: "photonsperiteration" −1 (one photon per pixel).
    pub photons_per_iteration: i64,
    /// sppm: "seed" (the Halton permutations of its photons); pbrt-v4's default is the
    /// global seed, which the reader puts here.
    pub seed: u32,
    pub loc: SourceLoc,
}

impl Default for IntegratorDesc {
    fn default() -> Self {
        IntegratorDesc {
            name: "volpath".into(),
            max_depth: 5,
            regularize: false,
            light_sampler: "bvh".into(),
            cos_sample: true,
            max_distance: f32::INFINITY,
            light_samples: 4,
            sample_lights: true,
            radius: 1.0,
            photons_per_iteration: -1,
            seed: 0,
            loc: SourceLoc::default(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Materials

#[derive(Clone, Debug, Default)]
pub struct MaterialDesc {
    /// The `MakeNamedMaterial` name, if any.
    pub name: Option<String>,
    pub kind: MaterialKind,
    pub loc: SourceLoc,
    /// Texture-valued parameters, displacement and normal map.
    pub textures: MaterialTextures,
}

/// The textured parts of a material: each entry overrides the constant of the same pbrt-v4
/// parameter in `MaterialKind`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialTextures {
    /// (pbrt-v4 parameter name, e.g. "reflectance" or "conductor.uroughness", index into
    /// `SceneDesc::textures`). Float parameters refer to float textures, spectrum
    /// parameters to spectrum textures.
    pub params: Vec<(String, u32)>,
    /// "displacement": a float texture for bump mapping.
    pub displacement: Option<u32>,
    /// "normalmap": a tangent-space normal map image (linear RGB).
    pub normal_map: Option<Arc<TexImage>>,
    /// How `normal_map` is looked up.
    pub normal_map_lookup: NormalMapLookup,
}

/// Where a normal map is read: pbrt-v4 reads it at the surface's (u, v), repeating
/// (`NormalMap`, materials.h); glTF's KHR_texture_transform scales and offsets the uvs
/// first, s = su·u + du, t = sv·v + dv (the image is then read at (s, 1 − t), as image
/// textures are), and its sampler may clamp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalMapLookup {
    pub su: f32,
    pub sv: f32,
    pub du: f32,
    pub dv: f32,
    pub wrap: WrapMode,
}

impl Default for NormalMapLookup {
    fn default() -> Self {
        NormalMapLookup {
            su: 1.0,
            sv: 1.0,
            du: 0.0,
            dv: 0.0,
            wrap: WrapMode::Repeat,
        }
    }
}

impl MaterialTextures {
    pub fn is_empty(&self) -> bool {
        self.params.is_empty() && self.displacement.is_none() && self.normal_map.is_none()
    }
}

/// Microfacet roughness as pbrt-v4 gives it: "roughness" sets both, "uroughness" /
/// "vroughness" override; "remaproughness" true maps perceptual roughness to α.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roughness {
    pub u: f32,
    pub v: f32,
    pub remap: bool,
}

impl Default for Roughness {
    fn default() -> Self {
        Roughness {
            u: 0.0,
            v: 0.0,
            remap: true,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum MaterialKind {
    /// "reflectance" 0.5.
    Diffuse {
        reflectance: Rgb,
    },
    /// "eta" (metal-Cu-eta), "k" (metal-Cu-k), or "reflectance" (overrides eta/k, pbrt-v4's
    /// artist-friendly path).
    Conductor {
        eta: Rgb,
        k: Rgb,
        reflectance: Option<Rgb>,
        roughness: Roughness,
    },
    /// "eta" 1.5.
    Dielectric {
        eta: f32,
        roughness: Roughness,
    },
    ThinDielectric {
        eta: f32,
    },
    /// "reflectance" 0.25, "transmittance" 0.25, "scale" 1.
    DiffuseTransmission {
        reflectance: Rgb,
        transmittance: Rgb,
        scale: f32,
    },
    /// pbrt-v4 coateddiffuse: "reflectance" 0.5, "albedo" 0, "g" 0, "thickness" 0.01,
    /// "eta" 1.5, "maxdepth" 10, "nsamples" 1, roughness 0.
    CoatedDiffuse {
        reflectance: Rgb,
        albedo: Rgb,
        g: f32,
        thickness: f32,
        eta: f32,
        roughness: Roughness,
        max_depth: u32,
        n_samples: u32,
    },
    /// pbrt-v4 coatedconductor: interface.* and conductor.* parameters.
    CoatedConductor {
        interface_eta: f32,
        interface_roughness: Roughness,
        conductor_eta: Rgb,
        conductor_k: Rgb,
        reflectance: Option<Rgb>,
        conductor_roughness: Roughness,
        albedo: Rgb,
        g: f32,
        thickness: f32,
        max_depth: u32,
        n_samples: u32,
    },
    /// "materials" [a b] (indices into `SceneDesc::materials`), "amount" 0.5.
    Mix {
        materials: [u32; 2],
        amount: f32,
    },
    /// Marks a medium boundary: no scattering surface at all.
    Interface,
}

impl Default for MaterialKind {
    fn default() -> Self {
        MaterialKind::Diffuse {
            reflectance: Rgb::splat(0.5),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Object instancing

/// A named object: its shapes keep their own `world_from_object` (the CTM at each `Shape`
/// inside the definition), as pbrt-v4 does; an instance then applies its own transform on top.
#[derive(Clone, Debug, Default)]
pub struct ObjectDesc {
    pub name: String,
    pub shapes: Vec<ShapeDesc>,
    pub loc: SourceLoc,
}

/// `ObjectInstance`: object `object` (index into `SceneDesc::objects`) drawn with
/// world-from-instance = the CTM at the directive (pbrt-v4 `renderFromInstance`).
#[derive(Clone, Debug)]
pub struct InstanceDesc {
    pub object: u32,
    pub world_from_instance: Transform,
    pub loc: SourceLoc,
}

// ---------------------------------------------------------------------------------------------
// Shapes

#[derive(Clone, Debug)]
pub struct ShapeDesc {
    pub geom: ShapeGeom,
    /// The CTM at the `Shape` directive: world from object.
    pub world_from_object: Transform,
    /// `ReverseOrientation` was in effect.
    pub reverse_orientation: bool,
    pub material: u32,
    pub area_light: Option<AreaLightDesc>,
    /// "alpha": a float texture (index into `SceneDesc::textures`) or constant; `None` is
    /// opaque (alpha 1).
    pub alpha: Option<TexInput>,
    /// The media on either side (the `MediumInterface` in effect at `Shape`).
    pub media: MediumInterfaceDesc,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug)]
pub enum ShapeGeom {
    /// "radius" 1, "zmin" −radius, "zmax" radius, "phimax" 360.
    Sphere {
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max: f32,
    },
    /// "height" 0, "radius" 1, "innerradius" 0, "phimax" 360.
    Disk {
        height: f32,
        radius: f32,
        inner_radius: f32,
        phi_max: f32,
    },
    /// "radius" 1, "zmin" −1, "zmax" 1, "phimax" 360.
    Cylinder {
        radius: f32,
        z_min: f32,
        z_max: f32,
        phi_max: f32,
    },
    /// `trianglemesh`, `plymesh` (its triangles), `loopsubdiv` (subdivided at load time) and
    /// other meshes, in object space.
    TriangleMesh(TriangleMeshDesc),
    /// `bilinearmesh` and the quads of `plymesh`, in object space.
    BilinearMesh(BilinearMeshDesc),
}

/// Bilinear patches: four `indices` per patch, corners p00, p10, p01, p11 (pbrt-v4 order).
/// `normals` and `uvs` are either empty or one per vertex.
#[derive(Clone, Debug, Default)]
pub struct BilinearMeshDesc {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<u32>,
}

/// An indexed triangle mesh. `normals` and `uvs` are either empty or one per vertex.
#[derive(Clone, Debug, Default)]
pub struct TriangleMeshDesc {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<u32>,
    /// Per-vertex tangent frames (glTF TANGENT): xyz the tangent, w = ±1 the sign of the
    /// bitangent w·(n × t); empty or one per vertex, and only with normals.
    pub tangents: Vec<[f32; 4]>,
}

/// `AreaLightSource "diffuse"`: "L" (illuminant), "scale" 1, "twosided" false, "power",
/// "filename". With an image (linear RGB, read from "filename"), the radiance at surface
/// coordinates (u, v) is `scale` × the image bilinearly looked up at (u, 1 − v) with clamp
/// wrap, and `l` is unused (pbrt-v4 `DiffuseAreaLight`).
#[derive(Clone, Debug, PartialEq)]
pub struct AreaLightDesc {
    pub l: Rgb,
    pub scale: f32,
    pub two_sided: bool,
    pub power: Option<f32>,
    pub image: Option<Arc<TexImage>>,
    pub loc: SourceLoc,
}

// ---------------------------------------------------------------------------------------------
// Lights

#[derive(Clone, Debug)]
pub struct LightDesc {
    /// The CTM at the `LightSource` directive.
    pub world_from_light: Transform,
    pub kind: LightKind,
    /// The medium the light sits in (the outside medium of the `MediumInterface` in
    /// effect); `None` is vacuum.
    pub medium: Option<u32>,
    pub loc: SourceLoc,
}

#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// "I" (illuminant), "scale" 1, "power", "from" (0,0,0).
    Point {
        i: Rgb,
        scale: f32,
        power: Option<f32>,
        from: Vec3,
    },
    /// "I", "scale", "power", "from" (0,0,0), "to" (0,0,1), "coneangle" 30, "conedelta" 5.
    Spot {
        i: Rgb,
        scale: f32,
        power: Option<f32>,
        from: Vec3,
        to: Vec3,
        cone_angle: f32,
        cone_delta: f32,
    },
    /// "L", "scale", "from" (0,0,0), "to" (0,0,1), "illuminance": light arrives travelling
    /// from `from` towards `to`.
    Distant {
        l: Rgb,
        scale: f32,
        from: Vec3,
        to: Vec3,
        illuminance: Option<f32>,
    },
    /// "L", "scale", "filename", "illuminance". `image` is the environment map read from
    /// `filename` (kept for messages): square images are pbrt-v4 equal-area maps, others
    /// equirectangular; `None` with no filename is a uniform light of radiance `l`.
    Infinite {
        l: Rgb,
        scale: f32,
        filename: Option<String>,
        illuminance: Option<f32>,
        image: Option<std::sync::Arc<EnvImage>>,
    },
}

/// An environment map's pixels: linear RGB, `rgb[3 * (y * width + x) + c]`, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvImage {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<f32>,
}

// ---------------------------------------------------------------------------------------------
// Textures

/// A texture parameter: a constant (floats are stored as grey RGB) or another texture.
#[derive(Clone, Debug, PartialEq)]
pub enum TexInput {
    Value(Rgb),
    Texture(u32),
}

impl TexInput {
    pub fn float(v: f32) -> TexInput {
        TexInput::Value(Rgb::splat(v))
    }
}

/// Whether a texture yields floats or spectra (pbrt-v4 keeps separate name spaces).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexType {
    Float,
    Spectrum,
}

#[derive(Clone, Debug)]
pub struct TextureDesc {
    pub name: String,
    pub ty: TexType,
    pub kind: TextureKind,
    /// The CTM at the `Texture` directive: render (world) space from texture space.
    pub world_from_texture: Transform,
    pub loc: SourceLoc,
}

/// pbrt-v4 2D texture mappings ("mapping" parameter).
#[derive(Clone, Debug, PartialEq)]
pub enum MappingDesc {
    /// "uscale" 1, "vscale" 1, "udelta" 0, "vdelta" 0.
    Uv {
        su: f32,
        sv: f32,
        du: f32,
        dv: f32,
    },
    Spherical,
    Cylindrical,
    /// "v1" (1,0,0), "v2" (0,1,0), "udelta", "vdelta".
    Planar {
        v1: Vec3,
        v2: Vec3,
        du: f32,
        dv: f32,
    },
}

impl Default for MappingDesc {
    fn default() -> Self {
        MappingDesc::Uv {
            su: 1.0,
            sv: 1.0,
            du: 0.0,
            dv: 0.0,
        }
    }
}

/// Image-texture lookups outside [0, 1]² (pbrt-v4 `WrapMode`, "wrap" parameter).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum WrapMode {
    #[default]
    Repeat,
    Black,
    Clamp,
    OctahedralSphere,
}

impl WrapMode {
    pub fn parse(s: &str) -> Option<WrapMode> {
        Some(match s {
            "repeat" => WrapMode::Repeat,
            "black" => WrapMode::Black,
            "clamp" => WrapMode::Clamp,
            "octahedralsphere" => WrapMode::OctahedralSphere,
            _ => return None,
        })
    }
}

/// pbrt-v4 `FilterFunction` ("filter" parameter of image textures, default "bilinear").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum FilterFunction {
    Point,
    #[default]
    Bilinear,
    Trilinear,
    Ewa,
}

impl FilterFunction {
    pub fn parse(s: &str) -> Option<FilterFunction> {
        Some(match s {
            "point" => FilterFunction::Point,
            "bilinear" => FilterFunction::Bilinear,
            "trilinear" => FilterFunction::Trilinear,
            "ewa" | "EWA" => FilterFunction::Ewa,
            _ => return None,
        })
    }
}

/// Decoded image pixels for textures: linear values, `rgb[3 * (y * width + x) + c]`, top
/// row first (single-channel images are stored grey).
#[derive(Clone, Debug, PartialEq)]
pub struct TexImage {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<f32>,
    /// The file's alpha channel, `alpha[y * width + x]` in [0, 1], never colour-decoded:
    /// `None` when the file has none or every texel is 1 (pbrt-v4 `MIPMap::CreateFromFile`
    /// drops an all-ones alpha), and when no texture reads it (readers keep it only for
    /// `TextureKind::ImageAlpha`). An image read only for `ImageAlpha` may leave `rgb`
    /// empty.
    pub alpha: Option<Vec<f32>>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum TextureKind {
    /// "value" (1).
    Constant {
        value: Rgb,
    },
    /// "tex" (1) × "scale" (1).
    Scale {
        tex: TexInput,
        scale: TexInput,
    },
    /// "tex1" (0), "tex2" (1), "amount" (0.5).
    Mix {
        tex1: TexInput,
        tex2: TexInput,
        amount: TexInput,
    },
    /// "tex1" (0), "tex2" (1), "dir" (0,1,0) in texture space.
    DirectionMix {
        tex1: TexInput,
        tex2: TexInput,
        dir: Vec3,
    },
    /// "dimension" 2 or 3, "tex1" (1), "tex2" (0).
    Checkerboard {
        mapping: MappingDesc,
        dimension: u8,
        tex1: TexInput,
        tex2: TexInput,
    },
    /// "inside" (1), "outside" (0).
    Dots {
        mapping: MappingDesc,
        inside: TexInput,
        outside: TexInput,
    },
    /// "v00" 0, "v01" 1, "v10" 0, "v11" 1.
    Bilerp {
        mapping: MappingDesc,
        v00: Rgb,
        v01: Rgb,
        v10: Rgb,
        v11: Rgb,
    },
    /// "filename", "filter" bilinear, "maxanisotropy" 8, "wrap" repeat, "scale" 1,
    /// "invert" false; `image` already decoded with "encoding".
    ImageMap {
        mapping: MappingDesc,
        filename: String,
        image: Arc<TexImage>,
        filter: FilterFunction,
        max_anisotropy: f32,
        wrap: WrapMode,
        scale: f32,
        invert: bool,
    },
    /// Not a pbrt-v4 texture (pbrt-v4's float "imagemap" reads channel 0, never alpha): the
    /// alpha channel of `image` (`TexImage::alpha`; an image without one is opaque) as a
    /// float texture, for the cut-outs of glTF `alphaMode` and MTL `map_d`. The filtered
    /// alpha times `scale`; with `cutoff` (glTF MASK) it becomes 1 where that is
    /// ≥ `cutoff` and 0 below.
    ImageAlpha {
        mapping: MappingDesc,
        filename: String,
        image: Arc<TexImage>,
        filter: FilterFunction,
        max_anisotropy: f32,
        wrap: WrapMode,
        scale: f32,
        cutoff: Option<f32>,
    },
    /// "octaves" 8, "roughness" 0.5, "scale" 1, "variation" 0.2.
    Marble {
        octaves: i32,
        roughness: f32,
        scale: f32,
        variation: f32,
    },
    /// "octaves" 8, "roughness" 0.5.
    Fbm {
        octaves: i32,
        roughness: f32,
    },
    Wrinkled {
        octaves: i32,
        roughness: f32,
    },
    Windy,
}
