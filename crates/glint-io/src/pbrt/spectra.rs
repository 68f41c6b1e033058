//! RGB stand-ins for pbrt-v4's spectral inputs: named spectra, blackbody emitters and
//! sampled (wavelength, value) spectra. glint renders in RGB, so these are approximations;
//! callers warn where the approximation is coarse.

use glint::math::Rgb;

/// RGB (sRGB primaries, linear) approximations of pbrt-v4's named metal spectra and its
/// standard illuminants.
pub fn named_rgb(name: &str) -> Option<Rgb> {
    Some(match name {
        "metal-Cu-eta" => Rgb::new(0.200438, 0.924033, 1.10221),
        "metal-Cu-k" => Rgb::new(3.91295, 2.45285, 2.14219),
        "metal-Au-eta" => Rgb::new(0.143119, 0.374957, 1.44248),
        "metal-Au-k" => Rgb::new(3.98316, 2.38572, 1.60322),
        "metal-Ag-eta" => Rgb::new(0.155265, 0.116723, 0.138342),
        "metal-Ag-k" => Rgb::new(4.82835, 3.12225, 2.14696),
        "metal-Al-eta" => Rgb::new(1.65746, 0.880369, 0.521229),
        "metal-Al-k" => Rgb::new(9.22387, 6.26952, 4.837),
        // The sRGB white point: RGB (1, 1, 1) in pbrt-v4's RGB illuminant spectra.
        "stdillum-D65" => Rgb::splat(1.0),
        // CIE A is a 2856 K Planckian radiator; D50 is close to a 5003 K one.
        "stdillum-A" => blackbody_rgb(2856.0),
        "stdillum-D50" => blackbody_rgb(5003.0),
        _ => return None,
    })
}

/// Whether a named spectrum is one that [`named_rgb`] knows exactly enough to use silently.
pub fn named_rgb_is_exact(name: &str) -> bool {
    name == "stdillum-D65"
}

/// Index of refraction at ~550 nm (nd, 587.6 nm, for the Schott glasses) of pbrt-v4's named
/// glass spectra.
pub fn named_ior(name: &str) -> Option<f32> {
    Some(match name {
        "glass-BK7" => 1.5168,
        "glass-BAF10" => 1.6700,
        "glass-FK51A" => 1.4866,
        "glass-LASF9" => 1.8503,
        "glass-F5" => 1.6034,
        "glass-F10" => 1.6200,
        "glass-F11" => 1.6209,
        "fused-silica" | "glass-fused-silica" => 1.4585,
        _ => return None,
    })
}

/// Lobe of the Wyman–Sloan–Shirley (2013) fit of the CIE 1931 matching functions.
fn lobe(l: f64, mu: f64, s1: f64, s2: f64) -> f64 {
    let t = (l - mu) / if l < mu { s1 } else { s2 };
    (-0.5 * t * t).exp()
}

fn cie_xyz(l: f64) -> [f64; 3] {
    let x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7)
        - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    let y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    let z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
    [x, y, z]
}

fn xyz_to_linear_srgb(x: f64, y: f64, z: f64) -> [f64; 3] {
    [
        3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
        -0.9692660 * x + 1.8760108 * y + 0.0415560 * z,
        0.0556434 * x - 0.2040259 * y + 1.0572252 * z,
    ]
}

/// Linear sRGB of a spectrum given as a function of wavelength (nm), normalised to
/// luminance 1 (pbrt-v4 normalises emission spectra photometrically); black if the
/// spectrum has no luminance.
fn spectrum_to_rgb_normalized(f: impl Fn(f64) -> f64) -> Rgb {
    let (mut x, mut y, mut z) = (0.0, 0.0, 0.0);
    let mut l = 360.0;
    while l <= 830.0 {
        let s = f(l);
        let c = cie_xyz(l);
        x += s * c[0];
        y += s * c[1];
        z += s * c[2];
        l += 1.0;
    }
    let rgb = xyz_to_linear_srgb(x, y, z).map(|c| c.max(0.0));
    let lum = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    if lum.is_nan() || lum <= 0.0 || !lum.is_finite() {
        return Rgb::splat(0.0);
    }
    Rgb::new(
        (rgb[0] / lum) as f32,
        (rgb[1] / lum) as f32,
        (rgb[2] / lum) as f32,
    )
}

/// The colour of a blackbody at `t` kelvin, luminance 1 (white-balanced to D65, so that a
/// 6500 K emitter is close to RGB (1, 1, 1)).
pub fn blackbody_rgb(t: f32) -> Rgb {
    let t = t as f64;
    if t.is_nan() || t <= 0.0 || !t.is_finite() {
        return Rgb::splat(0.0);
    }
    const C: f64 = 299792458.0;
    const H: f64 = 6.62606957e-34;
    const KB: f64 = 1.3806488e-23;
    spectrum_to_rgb_normalized(|l_nm| {
        let l = l_nm * 1e-9;
        2.0 * H * C * C / (l.powi(5) * (((H * C) / (l * KB * t)).exp() - 1.0))
    })
}

/// Evaluates a piecewise-linear spectrum given as (wavelength nm, value) pairs.
pub fn piecewise_linear(pairs: &[f64], l: f64) -> f64 {
    let n = pairs.len() / 2;
    if n == 0 {
        return 0.0;
    }
    let lam = |i: usize| pairs[2 * i];
    let val = |i: usize| pairs[2 * i + 1];
    if l <= lam(0) {
        return val(0);
    }
    if l >= lam(n - 1) {
        return val(n - 1);
    }
    for i in 0..n - 1 {
        if l >= lam(i) && l <= lam(i + 1) {
            let d = lam(i + 1) - lam(i);
            let t = if d > 0.0 { (l - lam(i)) / d } else { 0.0 };
            return val(i) * (1.0 - t) + val(i + 1) * t;
        }
    }
    val(n - 1)
}

/// A coarse RGB for a sampled spectrum: its values at 610, 550 and 465 nm.
pub fn sampled_rgb(pairs: &[f64]) -> Rgb {
    Rgb::new(
        piecewise_linear(pairs, 610.0) as f32,
        piecewise_linear(pairs, 550.0) as f32,
        piecewise_linear(pairs, 465.0) as f32,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blackbody_near_d65_is_nearly_white_and_low_temperatures_are_red() {
        let w = blackbody_rgb(6504.0);
        assert!((w.r - 1.0).abs() < 0.15 && (w.g - 1.0).abs() < 0.15 && (w.b - 1.0).abs() < 0.2);
        let r = blackbody_rgb(2000.0);
        assert!(r.r > r.g && r.g > r.b);
        let lum = 0.2126 * r.r + 0.7152 * r.g + 0.0722 * r.b;
        assert!((lum - 1.0).abs() < 1e-3);
    }

    #[test]
    fn sampled_spectrum_interpolates() {
        let s = [400.0, 0.0, 700.0, 3.0];
        assert!((piecewise_linear(&s, 550.0) - 1.5).abs() < 1e-9);
        assert_eq!(piecewise_linear(&s, 300.0), 0.0);
        assert_eq!(piecewise_linear(&s, 800.0), 3.0);
    }
}
