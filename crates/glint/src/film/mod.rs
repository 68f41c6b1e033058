//! The film: per-pixel weighted sums of radiance samples (f64), plus the unweighted first and
//! second moments that give each pixel's per-sample variance.
//!
//! Pixels are stored tile by tile so render threads own disjoint tiles and every pixel's
//! sums see its samples in sample-index order, whatever the thread count or pass split.

use crate::math::Rgb;

#[derive(Clone, Copy, Debug, Default)]
pub struct Pixel {
    pub rgb_sum: [f64; 3],
    pub weight_sum: f64,
    /// Σ L and Σ L² (unweighted), and the sample count, for the variance AOV.
    pub l_sum: [f64; 3],
    pub l2_sum: [f64; 3],
    pub n: u32,
}

impl Pixel {
    /// Adds one sample. The caller has already rejected non-finite radiance.
    #[inline]
    pub fn add(&mut self, l: Rgb, weight: f32) {
        let w = weight as f64;
        let c = [l.r as f64, l.g as f64, l.b as f64];
        for (i, ci) in c.into_iter().enumerate() {
            self.rgb_sum[i] += w * ci;
            self.l_sum[i] += ci;
            self.l2_sum[i] += ci * ci;
        }
        self.weight_sum += w;
        self.n += 1;
    }

    /// The filtered pixel value Σ wL / Σ w (black with no weight).
    #[inline]
    pub fn value(&self) -> [f32; 3] {
        if self.weight_sum == 0.0 {
            return [0.0; 3];
        }
        let inv = 1.0 / self.weight_sum;
        [
            (self.rgb_sum[0] * inv) as f32,
            (self.rgb_sum[1] * inv) as f32,
            (self.rgb_sum[2] * inv) as f32,
        ]
    }

    /// Per-sample variance E[L²] − E[L]² of the radiance estimates (not divided by n).
    #[inline]
    pub fn variance(&self) -> [f32; 3] {
        if self.n == 0 {
            return [0.0; 3];
        }
        let n = self.n as f64;
        let mut v = [0.0f32; 3];
        for (i, vi) in v.iter_mut().enumerate() {
            let m = self.l_sum[i] / n;
            *vi = (self.l2_sum[i] / n - m * m).max(0.0) as f32;
        }
        v
    }
}

/// Scales `l` down so its largest channel is at most `max` (pbrt-v4 `RGBFilm::AddSample`).
#[inline]
pub fn clamp_max_component(l: Rgb, max: f32) -> Rgb {
    let m = l.max_component();
    if m > max {
        l * (max / m)
    } else {
        l
    }
}

/// A rectangle of pixels in raster coordinates [x0, x1) × [y0, y1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bounds {
    pub x0: i32,
    pub y0: i32,
    pub x1: i32,
    pub y1: i32,
}

impl Bounds {
    pub fn width(&self) -> i32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> i32 {
        self.y1 - self.y0
    }
    pub fn area(&self) -> usize {
        (self.width().max(0) * self.height().max(0)) as usize
    }
}

#[derive(Clone, Debug)]
pub struct Tile {
    pub bounds: Bounds,
    pub pixels: Vec<Pixel>,
}

impl Tile {
    #[inline]
    pub fn pixel_mut(&mut self, x: i32, y: i32) -> &mut Pixel {
        let w = self.bounds.width();
        &mut self.pixels[((y - self.bounds.y0) * w + (x - self.bounds.x0)) as usize]
    }
}

#[derive(Clone, Debug)]
pub struct Film {
    /// Full image resolution (the camera's raster).
    pub full_resolution: (u32, u32),
    /// The pixels rendered (crop window / pixel bounds).
    pub bounds: Bounds,
    pub tiles: Vec<Tile>,
    /// Samples whose largest channel exceeds this are scaled down to it (pbrt-v4
    /// "maxcomponentvalue").
    pub max_component_value: f32,
    /// Light splatted onto the film from paths traced from the lights (pbrt-v4
    /// `AddSplat`), row-major RGB over `bounds`, already scaled: added to each pixel's
    /// value. Empty when nothing splats.
    pub splats: Vec<f32>,
}

impl Film {
    /// A film over `bounds`, split into `tile_size`² tiles in scanline order.
    pub fn new(
        full_resolution: (u32, u32),
        bounds: Bounds,
        tile_size: u32,
        max_component_value: f32,
    ) -> Film {
        let ts = tile_size.max(1) as i32;
        let mut tiles = Vec::new();
        let mut y = bounds.y0;
        while y < bounds.y1 {
            let mut x = bounds.x0;
            while x < bounds.x1 {
                let b = Bounds {
                    x0: x,
                    y0: y,
                    x1: (x + ts).min(bounds.x1),
                    y1: (y + ts).min(bounds.y1),
                };
                tiles.push(Tile {
                    bounds: b,
                    pixels: vec![Pixel::default(); b.area()],
                });
                x += ts;
            }
            y += ts;
        }
        Film {
            full_resolution,
            bounds,
            tiles,
            max_component_value,
            splats: Vec::new(),
        }
    }

    /// pbrt-v4 `Film::GetPixelBounds`: the crop window in NDC, rounded up to whole pixels, or
    /// explicit pixel bounds; clipped to the image.
    pub fn pixel_bounds(
        full: (u32, u32),
        crop: [f32; 4],
        pixel_bounds: Option<[i32; 4]>,
    ) -> Bounds {
        let (w, h) = (full.0 as i32, full.1 as i32);
        let b = match pixel_bounds {
            Some([x0, x1, y0, y1]) => Bounds { x0, y0, x1, y1 },
            None => Bounds {
                x0: (full.0 as f32 * crop[0].min(crop[1])).ceil() as i32,
                x1: (full.0 as f32 * crop[0].max(crop[1])).ceil() as i32,
                y0: (full.1 as f32 * crop[2].min(crop[3])).ceil() as i32,
                y1: (full.1 as f32 * crop[2].max(crop[3])).ceil() as i32,
            },
        };
        Bounds {
            x0: b.x0.clamp(0, w),
            y0: b.y0.clamp(0, h),
            x1: b.x1.clamp(0, w),
            y1: b.y1.clamp(0, h),
        }
    }

    /// Scales a sample down so its largest channel is at most `max_component_value`.
    #[inline]
    pub fn clamp_sample(&self, l: Rgb) -> Rgb {
        clamp_max_component(l, self.max_component_value)
    }

    fn gather(&self, f: impl Fn(&Pixel) -> [f32; 3]) -> Vec<f32> {
        let w = self.bounds.width().max(0) as usize;
        let mut out = vec![0.0f32; 3 * self.bounds.area()];
        for t in &self.tiles {
            for y in t.bounds.y0..t.bounds.y1 {
                for x in t.bounds.x0..t.bounds.x1 {
                    let p = &t.pixels
                        [((y - t.bounds.y0) * t.bounds.width() + (x - t.bounds.x0)) as usize];
                    let i = 3 * ((y - self.bounds.y0) as usize * w + (x - self.bounds.x0) as usize);
                    out[i..i + 3].copy_from_slice(&f(p));
                }
            }
        }
        out
    }

    /// Linear RGB of the rendered region, row-major, top row first.
    pub fn rgb(&self) -> Vec<f32> {
        let mut v = self.gather(Pixel::value);
        if self.splats.len() == v.len() {
            for (a, s) in v.iter_mut().zip(&self.splats) {
                *a += s;
            }
        }
        v
    }

    /// Per-pixel, per-sample variance of the radiance estimates.
    pub fn variance(&self) -> Vec<f32> {
        self.gather(Pixel::variance)
    }

    /// Samples taken in each pixel, as a float image channel.
    pub fn sample_counts(&self) -> Vec<u32> {
        let g = self.gather(|p| [p.n as f32; 3]);
        g.chunks(3).map(|c| c[0] as u32).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn film_averages_linear_radiance_before_any_clamping() {
        // Early-clamping regression: half the samples 4.0 and half 0.0 must average to 2.0;
        // a film that clamped each sample to 1 would give 0.5.
        let mut f = Film::new(
            (1, 1),
            Bounds {
                x0: 0,
                y0: 0,
                x1: 1,
                y1: 1,
            },
            16,
            f32::INFINITY,
        );
        for i in 0..8 {
            let l = if i % 2 == 0 {
                Rgb::splat(4.0)
            } else {
                Rgb::BLACK
            };
            let l = f.clamp_sample(l);
            f.tiles[0].pixel_mut(0, 0).add(l, 1.0);
        }
        assert_eq!(f.rgb(), vec![2.0, 2.0, 2.0]);
        assert_eq!(f.variance(), vec![4.0, 4.0, 4.0]);
    }

    #[test]
    fn max_component_value_scales_samples() {
        let f = Film::new(
            (1, 1),
            Bounds {
                x0: 0,
                y0: 0,
                x1: 1,
                y1: 1,
            },
            16,
            2.0,
        );
        assert_eq!(
            f.clamp_sample(Rgb::new(4.0, 1.0, 0.0)),
            Rgb::new(2.0, 0.5, 0.0)
        );
    }

    #[test]
    fn crop_window_rounds_up_like_pbrt() {
        let b = Film::pixel_bounds((100, 50), [0.25, 0.755, 0.0, 0.5], None);
        assert_eq!(
            b,
            Bounds {
                x0: 25,
                x1: 76,
                y0: 0,
                y1: 25
            }
        );
        assert_eq!(
            Film::pixel_bounds((10, 10), [0.0, 1.0, 0.0, 1.0], Some([2, 20, -3, 5])),
            Bounds {
                x0: 2,
                x1: 10,
                y0: 0,
                y1: 5
            }
        );
    }

    #[test]
    fn tiles_cover_bounds_exactly_once() {
        let b = Bounds {
            x0: 3,
            y0: 1,
            x1: 50,
            y1: 37,
        };
        let f = Film::new((64, 64), b, 16, f32::INFINITY);
        let covered: usize = f.tiles.iter().map(|t| t.bounds.area()).sum();
        assert_eq!(covered, b.area());
    }
}
