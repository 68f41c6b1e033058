//! Image comparisons: the test rules of the reference suite (`shared/data/refs/`) and simple
//! error metrics.
//!
//! * [`whitted_compare`]: the Whitted scene's rule, a port of `refs/whitted/crosscheck.py`
//!   (`measures` + `verdict`): per-pixel tolerance pass fraction, mean relative error, ratio
//!   of means, per-region numbers from the label mask, calibrated limits `spp64` / `spp256`.
//! * [`ztest`]: the per-pixel Z-test of `refs/tools/ztest.py` against a reference mean and
//!   per-sample variance (Šidák-corrected rejections, 8×8 block means, image-mean z).
//! * [`rmse`], [`rel_mse`], [`psnr`].
//!
//! All arithmetic is f64, as numpy's. Divisions by zero follow IEEE (and so numpy): a black
//! reference gives `inf` or `NaN` ratios, which fail every limit.

use crate::image::Image;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CompareError {
    #[error("size mismatch: {what} is {got_w}x{got_h}, reference is {ref_w}x{ref_h}")]
    SizeMismatch {
        what: &'static str,
        got_w: u32,
        got_h: u32,
        ref_w: u32,
        ref_h: u32,
    },
    #[error("{what}: data length {len} does not match {w}x{h}")]
    Inconsistent {
        what: &'static str,
        len: usize,
        w: u32,
        h: u32,
    },
    #[error("invalid argument: {0}")]
    Invalid(String),
}

fn check(what: &'static str, img: &Image, r: &Image) -> Result<(), CompareError> {
    if !img.is_consistent() {
        return Err(CompareError::Inconsistent {
            what,
            len: img.data.len(),
            w: img.width,
            h: img.height,
        });
    }
    if (img.width, img.height) != (r.width, r.height) {
        return Err(CompareError::SizeMismatch {
            what,
            got_w: img.width,
            got_h: img.height,
            ref_w: r.width,
            ref_h: r.height,
        });
    }
    Ok(())
}

/// A one-channel 8-bit label image (e.g. `refs/whitted/ref_mask.png` read with
/// [`crate::image::read_png_u8_gray`]), row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct LabelMask {
    pub width: u32,
    pub height: u32,
    pub labels: Vec<u8>,
}

impl LabelMask {
    pub fn from_png(path: &std::path::Path) -> Result<LabelMask, crate::image::ImageError> {
        let (width, height, labels) = crate::image::read_png_u8_gray(path)?;
        Ok(LabelMask {
            width,
            height,
            labels,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Whitted rule (refs/whitted/crosscheck.py)

/// Calibrated limits of the Whitted test rule (`LIMITS` in crosscheck.py).
#[derive(Clone, Debug, PartialEq)]
pub struct WhittedLimits {
    pub pass_frac_min: f64,
    pub mean_rel_err_max: f64,
    pub ratio_of_means_tol: f64,
    /// (region name, mean_rel_err max, ratio tolerance), for the regions of [`WHITTED_REGIONS`].
    pub regions: Vec<(&'static str, f64, f64)>,
}

/// The limit tiers of the README's "Test rule".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WhittedTier {
    /// Any correct renderer at ≥ 64 spp (the default).
    Spp64,
    /// ≥ 256 spp, or a deterministic pattern of ≥ 8×8.
    Spp256,
}

impl WhittedTier {
    pub fn limits(self) -> WhittedLimits {
        match self {
            WhittedTier::Spp64 => WhittedLimits {
                pass_frac_min: 0.935,
                mean_rel_err_max: 0.006,
                ratio_of_means_tol: 0.005,
                regions: vec![
                    ("prism", 0.02, 0.01),
                    ("glass", 0.015, 0.01),
                    ("mirror", 0.03, 0.01),
                ],
            },
            WhittedTier::Spp256 => WhittedLimits {
                pass_frac_min: 0.96,
                mean_rel_err_max: 0.0025,
                ratio_of_means_tol: 0.003,
                regions: vec![
                    ("prism", 0.008, 0.005),
                    ("glass", 0.008, 0.005),
                    ("mirror", 0.013, 0.005),
                ],
            },
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            WhittedTier::Spp64 => "spp64",
            WhittedTier::Spp256 => "spp256",
        }
    }
}

/// The regions of the mask (`REGIONS` in crosscheck.py): name and labels.
pub const WHITTED_REGIONS: [(&str, &[u8]); 3] =
    [("prism", &[2]), ("glass", &[4]), ("mirror", &[6])];

/// Per-pixel tolerance of the rule: `|t − r| ≤ rel · max(r, floor)`.
pub const WHITTED_REL: f64 = 0.02;
pub const WHITTED_FLOOR: f64 = 0.05;

#[derive(Clone, Debug, PartialEq)]
pub struct RegionMeasures {
    pub name: &'static str,
    pub pixels: usize,
    pub pass_frac: f64,
    pub mean_rel_err: f64,
    /// Σ test / Σ ref over the region, per channel.
    pub ratio_of_means: [f64; 3],
}

/// Every measure of the Whitted rule (the dict `measures()` returns, plus `nonfinite`).
#[derive(Clone, Debug, PartialEq)]
pub struct WhittedMeasures {
    pub pass_frac: f64,
    pub pass_frac_blur3: f64,
    pub mean_rel_err: f64,
    pub mean_rel_err_per_channel: [f64; 3],
    pub ratio_of_means: [f64; 3],
    pub rmse: f64,
    pub mean_ref: [f64; 3],
    pub mean_test: [f64; 3],
    pub lit_mask_mismatch_frac: f64,
    /// Regions present in the mask and not black in the reference, in `WHITTED_REGIONS` order.
    /// Empty without a mask.
    pub regions: Vec<RegionMeasures>,
    /// NaN/Inf values in test (counted as 0 for every other measure).
    pub nonfinite: usize,
}

/// One line of the verdict: criterion, value, limit, pass.
#[derive(Clone, Debug, PartialEq)]
pub struct Criterion {
    pub criterion: String,
    pub value: String,
    pub limit: String,
    pub passed: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct WhittedReport {
    pub measures: WhittedMeasures,
    /// The tier applied; `None` = measures only (`--limits none`).
    pub tier: Option<WhittedTier>,
    pub verdict: Vec<Criterion>,
    /// All criteria passed (true when `tier` is `None`, as crosscheck.py's exit status).
    pub passed: bool,
    /// Names of the failed criteria.
    pub failed: Vec<String>,
}

fn box_blur3(a: &[f64], w: usize, h: usize) -> Vec<f64> {
    // numpy.pad(mode="edge") then the mean of the 3x3 neighbourhood.
    let mut out = vec![0.0f64; a.len()];
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut s = 0.0;
                for dy in 0..3 {
                    let yy = (y + dy).saturating_sub(1).min(h - 1);
                    for dx in 0..3 {
                        let xx = (x + dx).saturating_sub(1).min(w - 1);
                        s += a[3 * (yy * w + xx) + c];
                    }
                }
                out[3 * (y * w + x) + c] = s / 9.0;
            }
        }
    }
    out
}

fn pass_mask(r: &[f64], t: &[f64], rel: f64, flo: f64) -> Vec<bool> {
    // One bool per pixel: all three channels within tolerance.
    r.chunks_exact(3)
        .zip(t.chunks_exact(3))
        .map(|(r, t)| (0..3).all(|c| (t[c] - r[c]).abs() <= rel * r[c].max(flo)))
        .collect()
}

fn fmt3(v: &[f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", v[0], v[1], v[2])
}

/// Computes every measure of the Whitted test rule (crosscheck.py `measures`), with
/// tolerance `rel`·max(r, `floor`) per channel (the rule uses [`WHITTED_REL`],
/// [`WHITTED_FLOOR`]). Non-finite test values are counted, then treated as 0.
pub fn whitted_measures(
    reference: &Image,
    test: &Image,
    mask: Option<&LabelMask>,
    rel: f64,
    floor: f64,
) -> Result<WhittedMeasures, CompareError> {
    check("reference", reference, reference)?;
    check("test", test, reference)?;
    if let Some(m) = mask {
        if (m.width, m.height) != (reference.width, reference.height) {
            return Err(CompareError::SizeMismatch {
                what: "mask",
                got_w: m.width,
                got_h: m.height,
                ref_w: reference.width,
                ref_h: reference.height,
            });
        }
        if m.labels.len() != reference.pixel_count() {
            return Err(CompareError::Inconsistent {
                what: "mask",
                len: m.labels.len(),
                w: m.width,
                h: m.height,
            });
        }
    }
    let (w, h) = (reference.width as usize, reference.height as usize);
    let npix = w * h;
    if npix == 0 {
        return Err(CompareError::Invalid("empty image".into()));
    }
    let r: Vec<f64> = reference.data.iter().map(|&v| v as f64).collect();
    let mut nonfinite = 0usize;
    let t: Vec<f64> = test
        .data
        .iter()
        .map(|&v| {
            if v.is_finite() {
                v as f64
            } else {
                nonfinite += 1;
                0.0
            }
        })
        .collect();

    let ok = pass_mask(&r, &t, rel, floor);
    let pass_frac = ok.iter().filter(|&&b| b).count() as f64 / npix as f64;
    let ok_blur = pass_mask(&box_blur3(&r, w, h), &box_blur3(&t, w, h), rel, floor);
    let pass_frac_blur3 = ok_blur.iter().filter(|&&b| b).count() as f64 / npix as f64;

    let mut abs_c = [0.0f64; 3];
    let mut sr = [0.0f64; 3];
    let mut st = [0.0f64; 3];
    let mut sq = 0.0f64;
    for (i, (&rv, &tv)) in r.iter().zip(&t).enumerate() {
        let c = i % 3;
        abs_c[c] += (tv - rv).abs();
        sr[c] += rv;
        st[c] += tv;
        sq += (tv - rv) * (tv - rv);
    }
    let mean_rel_err = abs_c.iter().sum::<f64>() / sr.iter().sum::<f64>();
    let n = npix as f64;
    let mean_ref = sr.map(|s| s / n);
    let mean_test = st.map(|s| s / n);
    let m = WhittedMeasures {
        pass_frac,
        pass_frac_blur3,
        mean_rel_err,
        mean_rel_err_per_channel: [0, 1, 2].map(|c| abs_c[c] / sr[c]),
        ratio_of_means: [0, 1, 2].map(|c| mean_test[c] / mean_ref[c]),
        rmse: (sq / r.len() as f64).sqrt(),
        mean_ref,
        mean_test,
        lit_mask_mismatch_frac: {
            let lum = |a: &[f64]| -> Vec<f64> {
                a.chunks_exact(3)
                    .map(|p| (p[0] + p[1] + p[2]) / 3.0)
                    .collect()
            };
            let (lr, lt) = (lum(&r), lum(&t));
            let max_r = lr.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let thr = 0.05 * max_r.max(1e-9);
            lr.iter()
                .zip(&lt)
                .filter(|(a, b)| (**a > thr) != (**b > thr))
                .count() as f64
                / n
        },
        regions: match mask {
            None => Vec::new(),
            Some(mask) => WHITTED_REGIONS
                .iter()
                .filter_map(|(name, labs)| {
                    let idx: Vec<usize> = (0..npix)
                        .filter(|&i| labs.contains(&mask.labels[i]))
                        .collect();
                    if idx.is_empty() {
                        return None;
                    }
                    let (mut ar, mut at, mut ab) = ([0.0f64; 3], [0.0f64; 3], 0.0f64);
                    for &i in &idx {
                        for c in 0..3 {
                            ar[c] += r[3 * i + c];
                            at[c] += t[3 * i + c];
                            ab += (t[3 * i + c] - r[3 * i + c]).abs();
                        }
                    }
                    let sum_r: f64 = ar.iter().sum();
                    // Region absent or black in the reference: skipped, as crosscheck.py.
                    if sum_r / (3 * idx.len()) as f64 >= 1e-4 {
                        Some(RegionMeasures {
                            name,
                            pixels: idx.len(),
                            pass_frac: idx.iter().filter(|&&i| ok[i]).count() as f64
                                / idx.len() as f64,
                            mean_rel_err: ab / sum_r,
                            ratio_of_means: [0, 1, 2].map(|c| at[c] / ar[c]),
                        })
                    } else {
                        None
                    }
                })
                .collect(),
        },
        nonfinite,
    };
    Ok(m)
}

/// The verdict of crosscheck.py for the given limits: one [`Criterion`] per line.
pub fn whitted_verdict(m: &WhittedMeasures, lim: &WhittedLimits) -> Vec<Criterion> {
    let within = |v: &[f64; 3], tol: f64| v.iter().all(|x| (x - 1.0).abs() <= tol);
    let mut res = vec![
        Criterion {
            criterion: "finite (no NaN/Inf)".into(),
            value: m.nonfinite.to_string(),
            limit: "0".into(),
            passed: m.nonfinite == 0,
        },
        Criterion {
            criterion: "pass_frac".into(),
            value: format!("{:.5}", m.pass_frac),
            limit: format!(">= {}", lim.pass_frac_min),
            passed: m.pass_frac >= lim.pass_frac_min,
        },
        Criterion {
            criterion: "mean_rel_err".into(),
            value: format!("{:.5}", m.mean_rel_err),
            limit: format!("<= {}", lim.mean_rel_err_max),
            passed: m.mean_rel_err <= lim.mean_rel_err_max,
        },
        Criterion {
            criterion: "ratio_of_means R,G,B".into(),
            value: fmt3(&m.ratio_of_means),
            limit: format!("1 +- {}", lim.ratio_of_means_tol),
            passed: within(&m.ratio_of_means, lim.ratio_of_means_tol),
        },
    ];
    for r in &m.regions {
        let Some(&(_, e, tol)) = lim.regions.iter().find(|(n, _, _)| *n == r.name) else {
            continue;
        };
        res.push(Criterion {
            criterion: format!("{} mean_rel_err", r.name),
            value: format!("{:.5}", r.mean_rel_err),
            limit: format!("<= {e}"),
            passed: r.mean_rel_err <= e,
        });
        res.push(Criterion {
            criterion: format!("{} ratio_of_means R,G,B", r.name),
            value: fmt3(&r.ratio_of_means),
            limit: format!("1 +- {tol}"),
            passed: within(&r.ratio_of_means, tol),
        });
    }
    res
}

/// The whole Whitted rule: [`whitted_measures`] with the rule's tolerance, then
/// [`whitted_verdict`] for `tier` (`None`: measures only, `passed` is true).
pub fn whitted_compare(
    reference: &Image,
    test: &Image,
    mask: Option<&LabelMask>,
    tier: Option<WhittedTier>,
) -> Result<WhittedReport, CompareError> {
    let measures = whitted_measures(reference, test, mask, WHITTED_REL, WHITTED_FLOOR)?;
    let verdict = tier
        .map(|t| whitted_verdict(&measures, &t.limits()))
        .unwrap_or_default();
    let failed: Vec<String> = verdict
        .iter()
        .filter(|c| !c.passed)
        .map(|c| c.criterion.clone())
        .collect();
    Ok(WhittedReport {
        measures,
        tier,
        passed: failed.is_empty(),
        failed,
        verdict,
    })
}

// ---------------------------------------------------------------------------------------------
// Z-test (refs/tools/ztest.py)

/// Parameters of [`ztest`] (defaults as ztest.py: α = 0.01, rel_floor = 1e-3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZTestParams {
    /// Family-wise significance level of the Šidák-corrected per-pixel test.
    pub alpha: f64,
    /// The denominator gets `(rel_floor · ref)² + 1e-12` added (zero-variance pixels).
    pub rel_floor: f64,
}

impl Default for ZTestParams {
    fn default() -> Self {
        ZTestParams {
            alpha: 0.01,
            rel_floor: 1e-3,
        }
    }
}

/// The numbers ztest.py reports.
#[derive(Clone, Debug, PartialEq)]
pub struct ZTestReport {
    /// Fraction of channel-pixels with |z| > 3 (a Gaussian gives 0.27%) and > 4 (0.006%).
    pub frac_absz_gt3: f64,
    pub frac_absz_gt4: f64,
    /// Largest |z| (NaN if any z is NaN, as numpy's max).
    pub max_z: f64,
    pub sidak_alpha: f64,
    /// |z| threshold: √2·erfinv(1 − α_pix) with α_pix = 1 − (1 − α)^(1/n).
    pub sidak_z_crit: f64,
    pub sidak_rejections: usize,
    pub channel_pixels: usize,
    /// The same test on 8×8-pixel block means (the image cropped to multiples of 8).
    /// NaN when the image is smaller than one block.
    pub block8_frac_absz_gt3: f64,
    pub block8_max_z: f64,
    /// Signed z of each channel's image mean.
    pub image_mean_z_rgb: [f64; 3],
    /// |z| per channel-pixel, same layout as the images.
    pub zmap: Vec<f64>,
}

/// Per-pixel Z-test of `test` (mean of `spp_test` samples, per-sample variance `test_var`, or
/// `ref_var` standing in when `None`) against `reference` (mean of `spp_ref` samples with
/// per-sample variance `ref_var`): `z = |test − ref| / sqrt(test_var/spp_test +
/// ref_var/spp_ref + (rel_floor·ref)² + 1e-12)`. A port of `ztest()` in ztest.py.
pub fn ztest(
    reference: &Image,
    ref_var: &Image,
    spp_ref: f64,
    test: &Image,
    test_var: Option<&Image>,
    spp_test: f64,
    params: ZTestParams,
) -> Result<ZTestReport, CompareError> {
    check("reference", reference, reference)?;
    check("ref_var", ref_var, reference)?;
    check("test", test, reference)?;
    let test_var = test_var.unwrap_or(ref_var);
    check("test_var", test_var, reference)?;
    if !(spp_ref > 0.0 && spp_test > 0.0) {
        return Err(CompareError::Invalid(format!(
            "sample counts must be positive (spp_ref {spp_ref}, spp_test {spp_test})"
        )));
    }
    if !(params.alpha > 0.0 && params.alpha < 1.0) {
        return Err(CompareError::Invalid(format!(
            "alpha {} not in (0, 1)",
            params.alpha
        )));
    }
    let (w, h) = (reference.width as usize, reference.height as usize);
    let f = |img: &Image, i: usize| img.data[i] as f64;
    let rf = params.rel_floor;
    let n = reference.data.len();
    if n == 0 {
        return Err(CompareError::Invalid("empty image".into()));
    }
    let mut zmap = Vec::with_capacity(n);
    for i in 0..n {
        let r = f(reference, i);
        let den = f(test_var, i) / spp_test + f(ref_var, i) / spp_ref + (rf * r).powi(2) + 1e-12;
        zmap.push((f(test, i) - r).abs() / den.sqrt());
    }
    let nanmax = |v: &[f64]| -> f64 {
        if v.is_empty() {
            return f64::NAN;
        }
        v.iter().copied().fold(f64::NEG_INFINITY, |a, b| {
            if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                a.max(b)
            }
        })
    };
    let frac = |v: &[f64], thr: f64| v.iter().filter(|&&z| z > thr).count() as f64 / v.len() as f64;
    let alpha_pix = 1.0 - (1.0 - params.alpha).powf(1.0 / n as f64);
    let zcrit = std::f64::consts::SQRT_2 * erfinv_newton(1.0 - alpha_pix);

    // 8x8 block means.
    let b = 8usize;
    let (bw, bh) = (w / b, h / b);
    let blk = |img: &Image| -> Vec<f64> {
        let mut out = vec![0.0f64; bw * bh * 3];
        for by in 0..bh {
            for bx in 0..bw {
                for c in 0..3 {
                    let mut s = 0.0;
                    for y in by * b..(by + 1) * b {
                        for x in bx * b..(bx + 1) * b {
                            s += img.data[3 * (y * w + x) + c] as f64;
                        }
                    }
                    out[3 * (by * bw + bx) + c] = s / (b * b) as f64;
                }
            }
        }
        out
    };
    let (bt, br, btv, brv) = (blk(test), blk(reference), blk(test_var), blk(ref_var));
    let zb: Vec<f64> = (0..bt.len())
        .map(|i| {
            let den = (btv[i] / spp_test + brv[i] / spp_ref) / (b * b) as f64
                + (rf * br[i]).powi(2)
                + 1e-12;
            (bt[i] - br[i]).abs() / den.sqrt()
        })
        .collect();

    // Image-mean z per channel.
    let npix = (w * h) as f64;
    let mut sums = [[0.0f64; 3]; 4]; // test, ref, test_var, ref_var
    for i in 0..n {
        let c = i % 3;
        sums[0][c] += f(test, i);
        sums[1][c] += f(reference, i);
        sums[2][c] += f(test_var, i);
        sums[3][c] += f(ref_var, i);
    }
    let image_mean_z_rgb = [0, 1, 2].map(|c| {
        let se = (sums[2][c] / spp_test + sums[3][c] / spp_ref).sqrt() / npix;
        (sums[0][c] / npix - sums[1][c] / npix) / se
    });

    Ok(ZTestReport {
        frac_absz_gt3: frac(&zmap, 3.0),
        frac_absz_gt4: frac(&zmap, 4.0),
        max_z: nanmax(&zmap),
        sidak_alpha: params.alpha,
        sidak_z_crit: zcrit,
        sidak_rejections: zmap.iter().filter(|&&z| z > zcrit).count(),
        channel_pixels: n,
        block8_frac_absz_gt3: if zb.is_empty() {
            f64::NAN
        } else {
            frac(&zb, 3.0)
        },
        block8_max_z: nanmax(&zb),
        image_mean_z_rgb,
        zmap,
    })
}

pub use glint::math::erf::erf;

/// erfinv by Newton iterations on [`erf`], exactly as ztest.py's `_erfinv` (y in (0, 1)).
fn erfinv_newton(y: f64) -> f64 {
    let mut x = if y < 0.5 {
        0.0
    } else {
        (-(1.0 - y).ln() * 2.0).sqrt() / std::f64::consts::SQRT_2
    };
    for _ in 0..100 {
        let err = erf(x) - y;
        x -= err / (std::f64::consts::FRAC_2_SQRT_PI * (-x * x).exp());
        if err.abs() < 1e-15 {
            break;
        }
    }
    x
}

// ---------------------------------------------------------------------------------------------
// Simple metrics

/// ε of [`rel_mse`]: relMSE = mean((t − r)² / (r² + ε)), the customary ε = 0.01 (as used by
/// Rousselle et al. and most denoising papers) keeps dark pixels from dominating.
pub const REL_MSE_EPSILON: f64 = 1e-2;

/// Root-mean-square error over all channel-pixels.
pub fn rmse(test: &Image, reference: &Image) -> Result<f64, CompareError> {
    Ok(mse(test, reference)?.sqrt())
}

/// Mean squared error over all channel-pixels.
pub fn mse(test: &Image, reference: &Image) -> Result<f64, CompareError> {
    check("reference", reference, reference)?;
    check("test", test, reference)?;
    let s: f64 = test
        .data
        .iter()
        .zip(&reference.data)
        .map(|(&t, &r)| (t as f64 - r as f64).powi(2))
        .sum();
    Ok(s / reference.data.len() as f64)
}

/// Relative MSE: mean over channel-pixels of (t − r)² / (r² + [`REL_MSE_EPSILON`]).
pub fn rel_mse(test: &Image, reference: &Image) -> Result<f64, CompareError> {
    check("reference", reference, reference)?;
    check("test", test, reference)?;
    let s: f64 = test
        .data
        .iter()
        .zip(&reference.data)
        .map(|(&t, &r)| {
            let (t, r) = (t as f64, r as f64);
            (t - r).powi(2) / (r * r + REL_MSE_EPSILON)
        })
        .sum();
    Ok(s / reference.data.len() as f64)
}

/// PSNR in dB for signal peak `peak` (1 for display-referred images): 10·log10(peak²/MSE).
/// Identical images give +∞.
pub fn psnr(test: &Image, reference: &Image, peak: f64) -> Result<f64, CompareError> {
    let m = mse(test, reference)?;
    Ok(10.0 * (peak * peak / m).log10())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erf_matches_known_values() {
        // Reference values from CPython's math.erf (correctly rounded libm).
        for (x, e) in [
            (0.0, 0.0),
            (0.5, 0.520_499_877_813_046_5),
            (1.0, 0.842_700_792_949_714_9),
            (1.999, 0.995_301_556_651_370_5),
            (2.0, 0.995_322_265_018_952_7),
            (3.0, 0.999_977_909_503_001_4),
            (-1.5, -0.966_105_146_475_310_7),
        ] {
            assert!((erf(x) - e).abs() < 2e-15, "erf({x}) = {} vs {e}", erf(x));
        }
        // erfc(4) = 1.541725790028002e-08
        assert!(((1.0 - erf(4.0)) / 1.541_725_790_028_002e-8 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn sidak_threshold_for_the_suite() {
        // README: α = 0.01 over 49152 channel-pixels gives |z| > 5.2.
        let n = 49152.0f64;
        let ap = 1.0 - (1.0f64 - 0.01).powf(1.0 / n);
        let z = std::f64::consts::SQRT_2 * erfinv_newton(1.0 - ap);
        assert!((z - 5.2).abs() < 0.05, "{z}");
        // Check it is the right quantile: the two-sided tail at z is α_pix.
        let tail = 1.0 - erf(z / std::f64::consts::SQRT_2);
        assert!((tail / ap - 1.0).abs() < 1e-6, "{tail} {ap}");
    }

    fn img(w: u32, h: u32, f: impl Fn(usize) -> f32) -> Image {
        Image::from_data(w, h, (0..(w * h * 3) as usize).map(f).collect()).unwrap()
    }

    #[test]
    fn identical_images() {
        let a = img(16, 16, |i| (i % 7) as f32 * 0.1 + 0.05);
        let r = whitted_compare(&a, &a, None, Some(WhittedTier::Spp256)).unwrap();
        assert!(r.passed, "{:?}", r.failed);
        assert_eq!(r.measures.pass_frac, 1.0);
        assert_eq!(r.measures.mean_rel_err, 0.0);
        assert_eq!(rmse(&a, &a).unwrap(), 0.0);
        assert_eq!(psnr(&a, &a, 1.0).unwrap(), f64::INFINITY);
        let v = img(16, 16, |_| 0.01);
        let z = ztest(&a, &v, 1024.0, &a, None, 64.0, ZTestParams::default()).unwrap();
        assert_eq!(z.frac_absz_gt3, 0.0);
        assert_eq!(z.sidak_rejections, 0);
        assert_eq!(z.block8_frac_absz_gt3, 0.0);
        assert_eq!(z.image_mean_z_rgb, [0.0; 3]);
    }

    #[test]
    fn nonfinite_fails_and_counts_as_zero() {
        let a = img(4, 4, |_| 0.5);
        let mut t = a.clone();
        t.data[5] = f32::NAN;
        t.data[7] = f32::INFINITY;
        let r = whitted_compare(&a, &t, None, Some(WhittedTier::Spp64)).unwrap();
        assert_eq!(r.measures.nonfinite, 2);
        assert!(!r.passed);
        assert!(r.failed.contains(&"finite (no NaN/Inf)".to_string()));
        // Two channels of two pixels are 0 instead of 0.5: 2 of 16 pixels fail.
        assert_eq!(r.measures.pass_frac, 14.0 / 16.0);
        assert!((r.measures.mean_rel_err - 1.0 / 24.0).abs() < 1e-15);
    }

    #[test]
    fn zero_reference_gives_nonfinite_ratios_that_fail() {
        let a = img(4, 4, |_| 0.0);
        let t = img(4, 4, |_| 0.0005);
        let r = whitted_compare(&a, &t, None, Some(WhittedTier::Spp64)).unwrap();
        assert!(r.measures.mean_rel_err.is_infinite());
        assert!(r.measures.ratio_of_means[0].is_infinite());
        // |0.0005 − 0| ≤ 0.02 · 0.05 = 0.001 passes the per-pixel floor.
        assert_eq!(r.measures.pass_frac, 1.0);
        assert!(!r.passed);
        let r = whitted_compare(&a, &a, None, Some(WhittedTier::Spp64)).unwrap();
        assert!(r.measures.mean_rel_err.is_nan() && !r.passed);
    }

    #[test]
    fn regions_follow_the_mask() {
        let (w, h) = (8u32, 4u32);
        let reference = img(w, h, |_| 1.0);
        // Pixels labelled 2 (prism) are 10% too bright; label 4 (glass) is black in ref.
        let labels: Vec<u8> = (0..32)
            .map(|i| {
                if i < 8 {
                    2
                } else if i < 12 {
                    4
                } else {
                    1
                }
            })
            .collect();
        let mut reference2 = reference.clone();
        for i in 8..12 {
            reference2.set(i % w, i / w, [0.0; 3]);
        }
        let mut t = reference2.clone();
        for i in 0..8 {
            t.set(i % w, i / w, [1.1; 3]);
        }
        let mask = LabelMask {
            width: w,
            height: h,
            labels,
        };
        let r = whitted_compare(&reference2, &t, Some(&mask), Some(WhittedTier::Spp64)).unwrap();
        assert_eq!(
            r.measures.regions.len(),
            1,
            "glass (black) and mirror (absent) skipped"
        );
        let p = &r.measures.regions[0];
        assert_eq!((p.name, p.pixels, p.pass_frac), ("prism", 8, 0.0));
        assert!((p.mean_rel_err - 0.1).abs() < 1e-6);
        assert!(r.failed.contains(&"prism mean_rel_err".to_string()));
        assert!(r.failed.contains(&"prism ratio_of_means R,G,B".to_string()));
        let bad = LabelMask {
            width: 4,
            height: 4,
            labels: vec![0; 16],
        };
        assert!(whitted_compare(&reference2, &t, Some(&bad), None).is_err());
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let a = img(4, 4, |_| 0.5);
        let b = img(4, 3, |_| 0.5);
        assert!(matches!(
            whitted_compare(&a, &b, None, None),
            Err(CompareError::SizeMismatch { .. })
        ));
        assert!(ztest(&a, &a, 1.0, &b, None, 1.0, ZTestParams::default()).is_err());
        assert!(rmse(&a, &b).is_err());
    }

    #[test]
    fn rel_mse_uses_epsilon() {
        let r = img(1, 1, |_| 0.0);
        let t = img(1, 1, |_| 0.1);
        assert!((rel_mse(&t, &r).unwrap() - 0.01 / REL_MSE_EPSILON).abs() < 1e-7);
        let r = img(1, 1, |_| 1.0);
        let t = img(1, 1, |_| 1.5);
        assert!((rel_mse(&t, &r).unwrap() - 0.25 / 1.01).abs() < 1e-12);
        assert!((psnr(&t, &r, 1.0).unwrap() - 10.0 * (1.0f64 / 0.25).log10()).abs() < 1e-12);
    }
}
