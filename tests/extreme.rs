//! Extreme but valid input renders without folds, NaNs or unwritten pixels:
//! amount 3, every FAP at its range ends, a 16×16 face, a 4096×4096 image and
//! a face touching the image border.

mod common;

use std::path::Path;

use glam::Vec2;
use image::RgbaImage;
use image::imageops::{FilterType, resize};
use mien::Subject;
use mien::motion::fap::{FAPS, FapVector};

/// Checks one pose on `s`: finite points, an unfolded mesh, every pixel
/// painted (but on collapsed lines, see warp::coverage), and an output that
/// is the input wherever no vertex moved near it, and the same bytes twice.
fn check(s: &Subject, v: &FapVector, what: &str) {
    // Creases are shading drawn from the posed points, not deformation:
    // this checks the warp's locality without them (render.rs checks where
    // creases darken).
    let mut rig = common::profiles().rig;
    rig.crease_nasolabial = 0.0;
    rig.crease_glabella = 0.0;
    rig.crease_forehead = 0.0;
    rig.crease_crows_feet = 0.0;
    let pose = s.pose(&rig, v);
    assert!(pose.points().iter().all(|p| p.is_finite()), "{what}: non-finite point");
    assert_eq!(s.mesh().folds(pose.vertices()), 0, "{what}: folds");
    let (w, h) = s.image().dimensions();
    let cov = mien::picture::warp::coverage(s.mesh(), pose.vertices(), w as usize, h as usize);
    let unpainted = cov.iter().filter(|&&c| c == 0).count();
    // Only pixel centres on a collapsed line may go unclaimed.
    assert!(
        unpainted <= (w + h) as usize / 4,
        "{what}: {unpainted} pixels unpainted"
    );
    let mut out = RgbaImage::new(w, h);
    s.render_pose(&pose, &mut out);
    // The deformation is local: outside every triangle that has a moved
    // vertex (its box, where it was and where it went, a pixel wider for the
    // sampler) and the open mouth between the inner lips, the input is
    // untouched.
    let (nv, pv) = (s.mesh().vertices(), pose.vertices());
    let mut near = vec![false; w as usize * h as usize];
    let (upper, lower) = s.mesh().inner_lips();
    let mouth: Vec<u32> = upper.iter().chain(lower).copied().collect();
    let areas = s.mesh().triangles().iter().map(|t| t.to_vec()).chain([mouth]);
    for t in areas {
        let t: Vec<usize> = t.iter().map(|&i| i as usize).collect();
        if t.iter().all(|&i| nv[i] == pv[i]) {
            continue;
        }
        let corners = t.iter().flat_map(|&i| [nv[i], pv[i]]);
        let lo = corners.clone().fold(Vec2::splat(f32::INFINITY), Vec2::min) - Vec2::splat(1.5);
        let hi = corners.fold(Vec2::splat(f32::NEG_INFINITY), Vec2::max) + Vec2::splat(1.5);
        let (x0, y0) = (lo.x.max(0.0) as usize, lo.y.max(0.0) as usize);
        let (x1, y1) = (
            (hi.x.max(0.0) as usize).min(w as usize - 1),
            (hi.y.max(0.0) as usize).min(h as usize - 1),
        );
        for y in y0..=y1 {
            near[y * w as usize + x0..=y * w as usize + x1].fill(true);
        }
    }
    let changed_away = out
        .pixels()
        .zip(s.image().pixels())
        .zip(&near)
        .filter(|((o, i), near)| !**near && o != i)
        .count();
    assert_eq!(changed_away, 0, "{what}: pixels changed away from every moved triangle");
    let mut again = RgbaImage::new(w, h);
    s.render_pose(&pose, &mut again);
    assert!(again == out, "{what}: two renders of one pose differ");
}

fn scaled_subject(side: u32) -> Subject {
    let img = resize(&mien::sample::draw(), side, side, FilterType::Triangle);
    let k = side as f32 / mien::sample::SIZE as f32;
    let l = mien::sample::landmarks().map(|p| p * k);
    Subject::new(img, l, Path::new("scaled.png"), Path::new("scaled.json")).unwrap()
}

#[test]
fn amount_3_and_every_fap_at_its_range_ends() {
    let s = common::sample_subject();
    let profiles = common::profiles();
    for p in profiles.expressions.iter().chain(&profiles.visemes) {
        check(&s, &p.faps.scaled(3.0), &format!("{} × 3", p.name));
        check(&s, &p.faps.scaled(-1.0), &format!("{} × -1", p.name));
    }
    let (mut lo, mut hi) = (FapVector::neutral(), FapVector::neutral());
    for info in FAPS.iter() {
        let (a, b) = info.range.unwrap_or((-1.0, 2.0));
        for x in [a, b] {
            let mut v = FapVector::neutral();
            v.set(info.fap, x);
            check(&s, &v, &format!("{} = {x}", info.name));
        }
        lo.set(info.fap, a);
        hi.set(info.fap, b);
    }
    check(&s, &lo, "every FAP at its low end");
    check(&s, &hi, "every FAP at its high end");
}

#[test]
fn a_16_pixel_face_and_a_4096_pixel_image() {
    let profiles = common::profiles();
    for side in [16, 4096] {
        let s = scaled_subject(side);
        for name in ["laugh", "surprise", "kiss", "blink"] {
            let faps = profiles
                .expression(name, mien::error::Place::new("t", ""))
                .unwrap()
                .faps;
            check(&s, &faps, &format!("{name} at {side} px"));
        }
        // Neutral is still the identity.
        let (out, _) = s.render(&profiles.rig, &FapVector::neutral());
        assert!(out.as_raw() == s.image().as_raw());
    }
}

#[test]
fn a_face_touching_the_border() {
    // Shift the sample face so its contour and chin touch the left and
    // bottom edges.
    let src = mien::sample::draw();
    let l = mien::sample::landmarks();
    let shift = Vec2::new(-l.get(2).x, 512.0 - l.get(9).y);
    let mut img = RgbaImage::new(512, 512);
    for (x, y, p) in src.enumerate_pixels() {
        let (nx, ny) = (x as i64 + shift.x as i64, y as i64 + shift.y as i64);
        if (0..512).contains(&nx) && (0..512).contains(&ny) {
            img.put_pixel(nx as u32, ny as u32, *p);
        }
    }
    let moved = l.map(|p| (p + Vec2::new(shift.x.trunc(), shift.y.trunc())).clamp(Vec2::ZERO, Vec2::splat(512.0)));
    let s = Subject::new(img, moved, Path::new("edge.png"), Path::new("edge.json")).unwrap();
    let profiles = common::profiles();
    for p in profiles.expressions.iter().chain(&profiles.visemes) {
        check(&s, &p.faps, &format!("{} at the border", p.name));
        check(&s, &p.faps.scaled(1.5), &format!("{} × 1.5 at the border", p.name));
    }
}
