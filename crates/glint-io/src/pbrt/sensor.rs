//! pbrt-v4's `PixelSensor` white balance for the default "cie1931" sensor, reduced to a
//! 3×3 matrix on linear sRGB.
//!
//! With "whitebalance" T ≠ 0, pbrt-v4 adapts the sensor's XYZ from the white of its CIE
//! daylight illuminant `Spectra::D(T)` to the colour space's white by von Kries scaling in
//! Bradford LMS space (`WhiteBalance(srcWhite, targetWhite)`). For an RGB renderer the whole
//! chain, linear sRGB → XYZ → white balance → linear sRGB, is the matrix returned here.
//!
//! The source white is pbrt-v4's: the correlated colour temperature T·1.4388/1.4380; below
//! 4000 K a blackbody of that temperature, else the CIE daylight locus chromaticity
//! (x_D from the CIE 015 cubic in 1/T, y_D = −3x_D² + 2.870x_D − 0.275). pbrt-v4 integrates
//! the reconstructed D spectrum instead of using (x_D, y_D); the two agree to ~1e-3 in xy.

use super::spectra::blackbody_rgb;

/// Linear sRGB → XYZ (IEC 61966-2-1).
const SRGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.4124564, 0.3575761, 0.1804375],
    [0.2126729, 0.7151522, 0.0721750],
    [0.0193339, 0.1191920, 0.9503041],
];
/// XYZ → linear sRGB.
const XYZ_TO_SRGB: [[f64; 3]; 3] = [
    [3.2404542, -1.5371385, -0.4985314],
    [-0.9692660, 1.8760108, 0.0415560],
    [0.0556434, -0.2040259, 1.0572252],
];
/// Bradford cone responses (pbrt-v4 `LMSFromXYZ`) and the inverse.
const LMS_FROM_XYZ: [[f64; 3]; 3] = [
    [0.8951, 0.2664, -0.1614],
    [-0.7502, 1.7135, 0.0367],
    [0.0389, -0.0685, 1.0296],
];
const XYZ_FROM_LMS: [[f64; 3]; 3] = [
    [0.986993, -0.147054, 0.159963],
    [0.432305, 0.51836, 0.0492912],
    [-0.00852866, 0.0400428, 0.968487],
];
/// The sRGB (D65) white point.
const D65_XY: [f64; 2] = [0.3127, 0.3290];

type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn apply(a: &M3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

fn xyz_from_xy(xy: [f64; 2]) -> [f64; 3] {
    [xy[0] / xy[1], 1.0, (1.0 - xy[0] - xy[1]) / xy[1]]
}

/// Chromaticity of pbrt-v4's `Spectra::D(t)`.
pub fn illuminant_d_xy(t: f64) -> [f64; 2] {
    let cct = t * 1.4388 / 1.4380;
    if cct < 4000.0 {
        let rgb = blackbody_rgb(cct as f32);
        let xyz = apply(&SRGB_TO_XYZ, [rgb.r as f64, rgb.g as f64, rgb.b as f64]);
        let s = xyz[0] + xyz[1] + xyz[2];
        return [xyz[0] / s, xyz[1] / s];
    }
    let x = if cct <= 7000.0 {
        -4.607e9 / cct.powi(3) + 2.9678e6 / cct.powi(2) + 0.09911e3 / cct + 0.244063
    } else {
        -2.0064e9 / cct.powi(3) + 1.9018e6 / cct.powi(2) + 0.24748e3 / cct + 0.23704
    };
    [x, -3.0 * x * x + 2.870 * x - 0.275]
}

/// The linear-sRGB white-balance matrix for "whitebalance" `t` kelvin (row-major).
pub fn white_balance_matrix(t: f32) -> [[f32; 3]; 3] {
    let src = apply(&LMS_FROM_XYZ, xyz_from_xy(illuminant_d_xy(t as f64)));
    let dst = apply(&LMS_FROM_XYZ, xyz_from_xy(D65_XY));
    let mut diag = [[0.0; 3]; 3];
    for i in 0..3 {
        diag[i][i] = dst[i] / src[i];
    }
    let wb = mul(&XYZ_FROM_LMS, &mul(&diag, &LMS_FROM_XYZ));
    let m = mul(&XYZ_TO_SRGB, &mul(&wb, &SRGB_TO_XYZ));
    m.map(|r| r.map(|v| v as f32))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply32(m: &[[f32; 3]; 3], v: [f32; 3]) -> [f32; 3] {
        [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
    }

    #[test]
    fn the_source_white_becomes_the_srgb_white() {
        // Von Kries: the illuminant's own colour maps to a neutral grey (equal channels).
        for t in [2500.0f32, 3200.0, 4500.0, 5000.0, 8000.0, 12000.0] {
            let xy = illuminant_d_xy(t as f64);
            let rgb = apply(&XYZ_TO_SRGB, xyz_from_xy(xy)).map(|v| v as f32);
            let out = apply32(&white_balance_matrix(t), rgb);
            let mean = (out[0] + out[1] + out[2]) / 3.0;
            for c in out {
                assert!((c - mean).abs() < 2e-3 * mean, "{t} K: {out:?}");
            }
        }
    }

    #[test]
    fn daylight_locus_at_6504_k_is_d65_so_the_matrix_is_nearly_identity() {
        // CIE D65 is the daylight illuminant at 6504 K (CCT with c2 = 1.4388e-2 m·K).
        let m = white_balance_matrix(6504.0 * 1.4380 / 1.4388);
        for (i, row) in m.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 5e-3, "{m:?}");
            }
        }
        // A low temperature (reddish light) is corrected by boosting blue.
        let warm = white_balance_matrix(3000.0);
        let out = apply32(&warm, [1.0, 1.0, 1.0]);
        assert!(out[2] > out[1] && out[1] > out[0], "{out:?}");
    }
}
