//! Rotated square crops of a frame into a model's input (`warpAffine`), and
//! back from the crop to the frame's pixels.

use opencv::core::{Mat, Rect, Scalar, Size, BORDER_CONSTANT};
use opencv::imgproc;
use opencv::prelude::*;

/// A square of `size` pixels centred at (cx, cy) in a frame, turned by
/// `angle` (radians; image axes, x right and y down, so a positive angle
/// turns clockwise as seen). A point (u, v) ∈ [0, 1]² of the crop is at
/// `to_image(u, v)` in the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotatedRect {
    pub cx: f64,
    pub cy: f64,
    pub size: f64,
    pub angle: f64,
}

impl RotatedRect {
    /// The whole frame, letterboxed into a square (the detector's input).
    pub fn letterbox(width: i32, height: i32) -> Self {
        Self {
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
            size: width.max(height) as f64,
            angle: 0.0,
        }
    }

    /// A crop-frame offset (pixels) turned into the frame's axes.
    pub fn rotate(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.angle.sin_cos();
        (c * x - s * y, s * x + c * y)
    }

    pub fn to_image(&self, u: f64, v: f64) -> (f64, f64) {
        let (x, y) = self.rotate((u - 0.5) * self.size, (v - 0.5) * self.size);
        (self.cx + x, self.cy + y)
    }

    /// Crop pixel (x, y) of an `n`-pixel crop → frame; the inverse map warpAffine takes.
    fn inverse_map(&self, n: usize) -> [[f64; 3]; 2] {
        let k = self.size / n as f64;
        let (s, c) = self.angle.sin_cos();
        let (ox, oy) = self.to_image(0.0, 0.0);
        [[c * k, -s * k, ox], [s * k, c * k, oy]]
    }
}

/// The Gaussian blur (σ, frame pixels) a crop that shrinks the frame `k`
/// times applies first: half the sampling step, so what the warp samples
/// is the average of the pixels around it.
pub fn antialias_sigma(k: f64) -> f64 {
    if k > 1.0 {
        k / 2.0
    } else {
        0.0
    }
}

/// The crop as an `n`×`n` BGR image (outside the frame: black), sampled
/// as it is: fine detail (a small, far hand) kept, and its noise.
pub fn crop_sharp(frame: &Mat, rect: &RotatedRect, n: usize) -> opencv::Result<Mat> {
    warp(frame, rect, n)
}

/// The crop as an `n`×`n` BGR image (outside the frame: black). A crop
/// that shrinks the frame low-passes it first (`antialias_sigma`): the warp
/// alone takes one 2×2 neighbourhood per output pixel, so a 640×480 frame
/// warped into the palm detector's 192×192 keeps all the per-pixel sensor
/// noise of a dim camera, which the detector was not trained on.
pub fn crop(frame: &Mat, rect: &RotatedRect, n: usize) -> opencv::Result<Mat> {
    let sigma = antialias_sigma(rect.size / n as f64);
    if sigma < 0.3 {
        return warp(frame, rect, n);
    }
    // Only the part of the frame the crop covers (its circumscribed
    // circle, plus the blur's reach) is blurred.
    let reach = rect.size * std::f64::consts::FRAC_1_SQRT_2 + 3.0 * sigma + 2.0;
    let x0 = (rect.cx - reach).floor().max(0.0) as i32;
    let y0 = (rect.cy - reach).floor().max(0.0) as i32;
    let x1 = ((rect.cx + reach).ceil() as i32).min(frame.cols());
    let y1 = ((rect.cy + reach).ceil() as i32).min(frame.rows());
    if x1 - x0 < 2 || y1 - y0 < 2 {
        return warp(frame, rect, n);
    }
    let region = Mat::roi(frame, Rect::new(x0, y0, x1 - x0, y1 - y0))?;
    let mut blurred = Mat::default();
    imgproc::gaussian_blur(
        &region,
        &mut blurred,
        Size::default(),
        sigma,
        sigma,
        opencv::core::BORDER_REPLICATE,
    )?;
    let r = RotatedRect {
        cx: rect.cx - x0 as f64,
        cy: rect.cy - y0 as f64,
        ..*rect
    };
    warp(&blurred, &r, n)
}

fn warp(frame: &Mat, rect: &RotatedRect, n: usize) -> opencv::Result<Mat> {
    let m = rect.inverse_map(n);
    let map = Mat::from_slice_2d(&m)?;
    let mut out = Mat::default();
    imgproc::warp_affine(
        frame,
        &mut out,
        &map,
        Size::new(n as i32, n as i32),
        imgproc::INTER_LINEAR | imgproc::WARP_INVERSE_MAP,
        BORDER_CONSTANT,
        Scalar::all(0.0),
    )?;
    Ok(out)
}

/// An `n`×`n` BGR u8 crop as the models' input: RGB, NCHW, [0, 1].
pub fn to_nchw_rgb(crop: &Mat, out: &mut Vec<f32>) -> opencv::Result<()> {
    let n = (crop.rows() * crop.cols()) as usize;
    let bytes = crop.data_bytes()?;
    out.clear();
    out.resize(3 * n, 0.0);
    let (r, rest) = out.split_at_mut(n);
    let (g, b) = rest.split_at_mut(n);
    for (i, px) in bytes.chunks_exact(3).enumerate() {
        b[i] = px[0] as f32 / 255.0;
        g[i] = px[1] as f32 / 255.0;
        r[i] = px[2] as f32 / 255.0;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Vec3b, CV_8UC3};

    #[test]
    fn the_crop_corners_map_back_to_the_frame() {
        let r = RotatedRect {
            cx: 50.0,
            cy: 40.0,
            size: 20.0,
            angle: std::f64::consts::FRAC_PI_2,
        };
        let (x, y) = r.to_image(0.5, 0.0); // the crop's top middle
        assert!(
            (x - 60.0).abs() < 1e-9 && (y - 40.0).abs() < 1e-9,
            "{x} {y}"
        );
        let m = r.inverse_map(10);
        let (x, y) = (
            m[0][0] * 5.0 + m[0][1] * 0.0 + m[0][2],
            m[1][0] * 5.0 + m[1][1] * 0.0 + m[1][2],
        );
        assert!(
            (x - 60.0).abs() < 1e-9 && (y - 40.0).abs() < 1e-9,
            "{x} {y}"
        );
    }

    #[test]
    fn a_crop_of_a_marked_pixel_finds_it_where_the_rect_says() {
        let mut frame =
            Mat::new_rows_cols_with_default(100, 100, CV_8UC3, Scalar::all(0.0)).unwrap();
        // A white 4×4 square right of the centre.
        for y in 48..52 {
            for x in 68..72 {
                *frame.at_2d_mut::<Vec3b>(y, x).unwrap() = Vec3b::from([255, 255, 255]);
            }
        }
        // Turned by 90°: the crop's top points at the image's +x.
        let r = RotatedRect {
            cx: 50.0,
            cy: 50.0,
            size: 50.0,
            angle: std::f64::consts::FRAC_PI_2,
        };
        let c = crop(&frame, &r, 50).unwrap();
        let at = |x: i32, y: i32| c.at_2d::<Vec3b>(y, x).unwrap()[0];
        assert!(at(25, 5) > 200, "the square is at the crop's top");
        assert_eq!(at(25, 45), 0);
        let mut t = Vec::new();
        to_nchw_rgb(&c, &mut t).unwrap();
        assert_eq!(t.len(), 3 * 2500);
        assert!(t[5 * 50 + 25] > 0.8);
    }
}
