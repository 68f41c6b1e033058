//! Building textures from `TextureDesc`s: resolves references to earlier textures, turns
//! mapping descriptions into mappings, and builds each image's MIP map once per (image,
//! wrap, filter) so textures that share a file share its pyramid.

use super::checkerboard::CheckerMapping;
use super::{
    fbm, marble, windy, wrinkled, AlphaImageTexture, BilerpTexture, CheckerboardTexture,
    DirectionMixTexture, DotsTexture, FloatTexture, ImageTexture, MipMap, MixTexture, ScaleTexture,
    SpectrumTexture, TexValue, Texture, TextureMapping2D, TextureMapping3D,
};
use crate::desc::{
    FilterFunction, MappingDesc, SourceLoc, TexImage, TexInput, TexType, TextureDesc, TextureKind,
    WrapMode,
};
use crate::math::{Rgb, Transform};
use std::collections::HashMap;
use std::sync::Arc;

/// Every texture of a scene, by `SceneDesc::textures` index: `float[i]` is set for float
/// textures, `spectrum[i]` for spectrum textures.
#[derive(Clone, Debug, Default)]
pub struct SceneTextures {
    pub float: Vec<Option<Arc<FloatTexture>>>,
    pub spectrum: Vec<Option<Arc<SpectrumTexture>>>,
    mipmaps: HashMap<(usize, WrapMode, FilterFunction, u32), Arc<MipMap>>,
    /// The same for images' alpha channels (one float per texel).
    alpha_mipmaps: HashMap<(usize, WrapMode, FilterFunction, u32), Arc<MipMap<f32>>>,
}

pub type BuildResult<T> = Result<T, (SourceLoc, String)>;

impl SceneTextures {
    pub fn build(descs: &[TextureDesc]) -> BuildResult<SceneTextures> {
        let mut st = SceneTextures::default();
        for (i, d) in descs.iter().enumerate() {
            match d.ty {
                TexType::Float => {
                    let t = st.make::<f32>(d, i)?;
                    st.float.push(Some(Arc::new(t)));
                    st.spectrum.push(None);
                }
                TexType::Spectrum => {
                    let t = st.make::<Rgb>(d, i)?;
                    st.spectrum.push(Some(Arc::new(t)));
                    st.float.push(None);
                }
            }
        }
        Ok(st)
    }

    /// The float texture for an input (constants become constant textures).
    pub fn float_input(&self, x: &TexInput, loc: &SourceLoc) -> BuildResult<Arc<FloatTexture>> {
        match x {
            TexInput::Value(v) => Ok(Arc::new(Texture::Constant(v.r))),
            TexInput::Texture(i) => self
                .float
                .get(*i as usize)
                .cloned()
                .flatten()
                .ok_or_else(|| (loc.clone(), format!("texture #{i} is not a float texture"))),
        }
    }

    pub fn spectrum_input(
        &self,
        x: &TexInput,
        loc: &SourceLoc,
    ) -> BuildResult<Arc<SpectrumTexture>> {
        match x {
            TexInput::Value(v) => Ok(Arc::new(Texture::Constant(*v))),
            TexInput::Texture(i) => self
                .spectrum
                .get(*i as usize)
                .cloned()
                .flatten()
                .ok_or_else(|| {
                    (
                        loc.clone(),
                        format!("texture #{i} is not a spectrum texture"),
                    )
                }),
        }
    }

    /// The MIP map of an image with the given lookup settings, shared between textures.
    pub fn mipmap(
        &mut self,
        image: &Arc<TexImage>,
        wrap: WrapMode,
        filter: FilterFunction,
        max_anisotropy: f32,
    ) -> Arc<MipMap> {
        let key = (
            Arc::as_ptr(image) as usize,
            wrap,
            filter,
            max_anisotropy.to_bits(),
        );
        self.mipmaps
            .entry(key)
            .or_insert_with(|| {
                let texels = image
                    .rgb
                    .chunks_exact(3)
                    .map(|c| Rgb::new(c[0], c[1], c[2]))
                    .collect();
                Arc::new(MipMap::new(
                    image.width,
                    image.height,
                    texels,
                    wrap,
                    filter,
                    max_anisotropy,
                ))
            })
            .clone()
    }

    /// The MIP map of an image's alpha channel, shared between textures; `None` if the
    /// image has no alpha (or one of the wrong length).
    pub fn alpha_mipmap(
        &mut self,
        image: &Arc<TexImage>,
        wrap: WrapMode,
        filter: FilterFunction,
        max_anisotropy: f32,
    ) -> Option<Arc<MipMap<f32>>> {
        let alpha = image.alpha.as_ref()?;
        if alpha.len() != image.width as usize * image.height as usize || alpha.is_empty() {
            return None;
        }
        let key = (
            Arc::as_ptr(image) as usize,
            wrap,
            filter,
            max_anisotropy.to_bits(),
        );
        Some(
            self.alpha_mipmaps
                .entry(key)
                .or_insert_with(|| {
                    Arc::new(MipMap::new(
                        image.width,
                        image.height,
                        alpha.clone(),
                        wrap,
                        filter,
                        max_anisotropy,
                    ))
                })
                .clone(),
        )
    }

    fn make<T: TexValue + Input>(
        &mut self,
        d: &TextureDesc,
        index: usize,
    ) -> BuildResult<Texture<T>> {
        let loc = &d.loc;
        let texture_from_render = d.world_from_texture.inverse();
        let inp = |st: &SceneTextures, x: &TexInput| -> BuildResult<Arc<Texture<T>>> {
            if let TexInput::Texture(j) = x {
                if *j as usize >= index {
                    return Err((
                        loc.clone(),
                        format!("texture #{j} is not defined before \"{}\"", d.name),
                    ));
                }
            }
            T::input(st, x, loc)
        };
        let finp = |st: &SceneTextures, x: &TexInput| -> BuildResult<Arc<FloatTexture>> {
            if let TexInput::Texture(j) = x {
                if *j as usize >= index {
                    return Err((
                        loc.clone(),
                        format!("texture #{j} is not defined before \"{}\"", d.name),
                    ));
                }
            }
            st.float_input(x, loc)
        };
        let map3 = || TextureMapping3D {
            texture_from_render,
        };
        Ok(match &d.kind {
            TextureKind::Constant { value } => Texture::Constant(T::value(*value)),
            TextureKind::Scale { tex, scale } => Texture::Scale(ScaleTexture {
                tex: inp(self, tex)?,
                scale: finp(self, scale)?,
            }),
            TextureKind::Mix { tex1, tex2, amount } => Texture::Mix(MixTexture {
                tex1: inp(self, tex1)?,
                tex2: inp(self, tex2)?,
                amount: finp(self, amount)?,
            }),
            TextureKind::DirectionMix { tex1, tex2, dir } => {
                Texture::DirectionMix(DirectionMixTexture {
                    tex1: inp(self, tex1)?,
                    tex2: inp(self, tex2)?,
                    dir: d.world_from_texture.vector(*dir).normalize_or_zero(),
                })
            }
            TextureKind::Checkerboard {
                mapping,
                dimension,
                tex1,
                tex2,
            } => Texture::Checkerboard(Box::new(CheckerboardTexture {
                mapping: if *dimension == 3 {
                    CheckerMapping::D3(map3())
                } else {
                    CheckerMapping::D2(mapping_2d(mapping, texture_from_render))
                },
                tex1: inp(self, tex1)?,
                tex2: inp(self, tex2)?,
            })),
            TextureKind::Dots {
                mapping,
                inside,
                outside,
            } => Texture::Dots(Box::new(DotsTexture {
                mapping: mapping_2d(mapping, texture_from_render),
                inside: inp(self, inside)?,
                outside: inp(self, outside)?,
            })),
            TextureKind::Bilerp {
                mapping,
                v00,
                v01,
                v10,
                v11,
            } => Texture::Bilerp(Box::new(BilerpTexture {
                mapping: mapping_2d(mapping, texture_from_render),
                v00: T::value(*v00),
                v01: T::value(*v01),
                v10: T::value(*v10),
                v11: T::value(*v11),
            })),
            TextureKind::ImageMap {
                mapping,
                image,
                filter,
                max_anisotropy,
                wrap,
                scale,
                invert,
                ..
            } => {
                if image.width == 0
                    || image.height == 0
                    || image.rgb.len() != 3 * image.width as usize * image.height as usize
                {
                    return Err((
                        loc.clone(),
                        format!("texture \"{}\": the image has no pixels", d.name),
                    ));
                }
                let mipmap = self.mipmap(image, *wrap, *filter, *max_anisotropy);
                Texture::Image(Box::new(ImageTexture {
                    mapping: mapping_2d(mapping, texture_from_render),
                    mipmap,
                    scale: *scale,
                    invert: *invert,
                }))
            }
            TextureKind::ImageAlpha {
                mapping,
                image,
                filter,
                max_anisotropy,
                wrap,
                scale,
                cutoff,
                ..
            } => match self.alpha_mipmap(image, *wrap, *filter, *max_anisotropy) {
                Some(mipmap) => Texture::ImageAlpha(Box::new(AlphaImageTexture {
                    mapping: mapping_2d(mapping, texture_from_render),
                    mipmap,
                    scale: *scale,
                    cutoff: *cutoff,
                })),
                // An image without alpha is opaque: alpha 1 × scale, through the cutoff.
                None => {
                    let a = match cutoff {
                        Some(c) => f32::from(*scale >= *c),
                        None => scale.clamp(0.0, 1.0),
                    };
                    Texture::Constant(T::value(Rgb::splat(a)))
                }
            },
            TextureKind::Marble {
                octaves,
                roughness,
                scale,
                variation,
            } => Texture::Marble(Box::new(marble::MarbleTexture {
                mapping: map3(),
                octaves: *octaves,
                omega: *roughness,
                scale: *scale,
                variation: *variation,
            })),
            TextureKind::Fbm { octaves, roughness } => Texture::Fbm(Box::new(fbm::FbmTexture {
                mapping: map3(),
                octaves: *octaves,
                omega: *roughness,
            })),
            TextureKind::Wrinkled { octaves, roughness } => {
                Texture::Wrinkled(Box::new(wrinkled::WrinkledTexture {
                    mapping: map3(),
                    octaves: *octaves,
                    omega: *roughness,
                }))
            }
            TextureKind::Windy => Texture::Windy(Box::new(windy::WindyTexture { mapping: map3() })),
        })
    }
}

/// The texture value type's view of inputs and constants.
pub trait Input: TexValue {
    fn input(st: &SceneTextures, x: &TexInput, loc: &SourceLoc) -> BuildResult<Arc<Texture<Self>>>;
    fn value(v: Rgb) -> Self;
}

impl Input for f32 {
    fn input(st: &SceneTextures, x: &TexInput, loc: &SourceLoc) -> BuildResult<Arc<FloatTexture>> {
        st.float_input(x, loc)
    }
    fn value(v: Rgb) -> f32 {
        v.r
    }
}

impl Input for Rgb {
    fn input(
        st: &SceneTextures,
        x: &TexInput,
        loc: &SourceLoc,
    ) -> BuildResult<Arc<SpectrumTexture>> {
        st.spectrum_input(x, loc)
    }
    fn value(v: Rgb) -> Rgb {
        v
    }
}

pub fn mapping_2d(m: &MappingDesc, texture_from_render: Transform) -> TextureMapping2D {
    match m {
        MappingDesc::Uv { su, sv, du, dv } => TextureMapping2D::Uv {
            su: *su,
            sv: *sv,
            du: *du,
            dv: *dv,
        },
        MappingDesc::Spherical => TextureMapping2D::Spherical {
            texture_from_render,
        },
        MappingDesc::Cylindrical => TextureMapping2D::Cylindrical {
            texture_from_render,
        },
        MappingDesc::Planar { v1, v2, du, dv } => TextureMapping2D::Planar {
            texture_from_render,
            vs: *v1,
            vt: *v2,
            ds: *du,
            dt: *dv,
        },
    }
}
