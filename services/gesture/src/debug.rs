//! What the service saw, drawn on the frame: the crop, the 21 landmarks and
//! their bones, the gesture and its direction. Written with imgcodecs.

use crate::classify::Classified;
use crate::hands::Hand;
use opencv::core::{Mat, Point, Scalar, Vector};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};
use std::path::Path;

/// The bones between MediaPipe's 21 landmarks.
const BONES: [(usize, usize); 21] = [
    (0, 1),
    (1, 2),
    (2, 3),
    (3, 4),
    (0, 5),
    (5, 6),
    (6, 7),
    (7, 8),
    (5, 9),
    (9, 10),
    (10, 11),
    (11, 12),
    (9, 13),
    (13, 14),
    (14, 15),
    (15, 16),
    (13, 17),
    (0, 17),
    (17, 18),
    (18, 19),
    (19, 20),
];

fn pt(x: f64, y: f64) -> Point {
    Point::new(x.round() as i32, y.round() as i32)
}

/// A copy of `frame` with every hand drawn and `caption` at the top.
pub fn annotate(frame: &Mat, hands: &[(Hand, Classified)], caption: &str) -> opencv::Result<Mat> {
    let mut img = frame.try_clone()?;
    let green = Scalar::new(0.0, 220.0, 0.0, 0.0);
    let red = Scalar::new(0.0, 0.0, 255.0, 0.0);
    let blue = Scalar::new(255.0, 128.0, 0.0, 0.0);
    for (hand, seen) in hands {
        let [cx, cy, size, angle] = hand.crop;
        let rect = crate::crop::RotatedRect {
            cx,
            cy,
            size,
            angle,
        };
        let corners: Vector<Point> = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
            .iter()
            .map(|&(u, v)| {
                let (x, y) = rect.to_image(u, v);
                pt(x, y)
            })
            .collect();
        let polys: Vector<Vector<Point>> = std::iter::once(corners).collect();
        imgproc::polylines(&mut img, &polys, true, blue, 1, imgproc::LINE_AA, 0)?;
        let lm = &hand.landmarks;
        for (a, b) in BONES {
            imgproc::line(
                &mut img,
                pt(lm[a][0], lm[a][1]),
                pt(lm[b][0], lm[b][1]),
                green,
                2,
                imgproc::LINE_AA,
                0,
            )?;
        }
        for p in lm {
            imgproc::circle(&mut img, pt(p[0], p[1]), 3, red, -1, imgproc::LINE_AA, 0)?;
        }
        if let Some(d) = seen.direction {
            let from = pt(lm[9][0], lm[9][1]);
            let to = pt(lm[9][0] + d[0] * size * 0.5, lm[9][1] + d[1] * size * 0.5);
            imgproc::arrowed_line(&mut img, from, to, red, 3, imgproc::LINE_AA, 0, 0.2)?;
        }
        let label = format!(
            "{} bends {:.0}/{:.0}/{:.0}/{:.0}",
            seen.gesture.map_or("no gesture", |g| g.name()),
            seen.bend_deg[0],
            seen.bend_deg[1],
            seen.bend_deg[2],
            seen.bend_deg[3]
        );
        let (x, y) = rect.to_image(0.0, 0.0);
        imgproc::put_text(
            &mut img,
            &label,
            pt(x.max(0.0), (y - 6.0).max(12.0)),
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.5,
            blue,
            1,
            imgproc::LINE_AA,
            false,
        )?;
    }
    imgproc::put_text(
        &mut img,
        caption,
        Point::new(8, 20),
        imgproc::FONT_HERSHEY_SIMPLEX,
        0.6,
        red,
        2,
        imgproc::LINE_AA,
        false,
    )?;
    Ok(img)
}

pub fn write(path: &Path, img: &Mat) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let ok = imgcodecs::imwrite(path, img, &Vector::new())?;
    anyhow::ensure!(ok, "imwrite refused {}", path.display());
    Ok(())
}

/// `seen` drawn on `image`, written to `path`; a failure is logged, not fatal.
pub fn write_seen(path: &Path, image: &Mat, seen: &crate::sight::Sight) {
    let hands: Vec<_> = seen
        .hands
        .iter()
        .map(|h| (h.hand.clone(), h.classified.clone()))
        .collect();
    let result = annotate(image, &hands, &seen.caption())
        .map_err(anyhow::Error::from)
        .and_then(|img| write(path, &img));
    match result {
        Ok(()) => tracing::debug!(path = %path.display(), "debug image written"),
        Err(e) => tracing::warn!(path = %path.display(), error = %e, "debug image not written"),
    }
}
