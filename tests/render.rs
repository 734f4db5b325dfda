//! Rendering properties on the sample face: neutral is the identity, no pose
//! folds the mesh, seams are exact, threads do not change a byte, the
//! deformation stays local, open mouths and shut eyes look as SPEC §6 says,
//! and a few golden images (tolerance stated below; a failure leaves
//! expected / actual / diff pictures in target/golden/).

mod common;

use std::path::{Path, PathBuf};

use glam::Vec2;
use image::RgbaImage;
use mien::Subject;
use mien::motion::fap::FapVector;
use mien::motion::profile::Profile;

fn all_profiles() -> Vec<Profile> {
    let p = common::profiles();
    p.expressions.into_iter().chain(p.visemes).collect()
}

#[test]
fn neutral_renders_the_input_byte_identically() {
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let (out, limited) = s.render(&rig, &FapVector::neutral());
    assert_eq!(limited.scale, 1.0);
    assert!(out.as_raw() == s.image().as_raw(), "neutral changed pixels");
    // Every profile at amount 0 is neutral too.
    for p in all_profiles() {
        let (out, _) = s.render(&rig, &p.faps.scaled(0.0));
        assert!(
            out.as_raw() == s.image().as_raw(),
            "{} at amount 0 changed pixels",
            p.name
        );
    }
    let neutral = common::profiles()
        .expression("neutral", mien::error::Place::new("t", ""))
        .unwrap()
        .faps;
    assert!(neutral.is_neutral());
}

#[test]
fn no_profile_folds_the_mesh_at_amount_1_or_1_5() {
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let mut held = Vec::new();
    for p in all_profiles() {
        let pose = s.pose(&rig, &p.faps);
        assert_eq!(
            pose.limited().scale,
            1.0,
            "{} at amount 1 needed the fold guard",
            p.name
        );
        assert_eq!(s.mesh().folds(pose.vertices()), 0, "{}", p.name);
        let pose = s.pose(&rig, &p.faps.scaled(1.5));
        assert_eq!(s.mesh().folds(pose.vertices()), 0, "{} at 1.5 folds", p.name);
        if pose.limited().scale < 1.0 {
            held.push((p.name.clone(), pose.limited().scale));
        }
    }
    // The guard may hold exaggerated poses back, but not to nothing.
    for (name, scale) in &held {
        assert!(*scale > 0.5, "{name} at 1.5 held to {scale}");
    }
}

#[test]
fn fold_guard_holds_a_folding_pose_back() {
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    // Brows pulled down through the eyes: folds without the guard.
    let mut v = FapVector::neutral();
    for f in mien::motion::fap::Fap::all().filter(|f| (31..=36).contains(&f.number())) {
        v.set(f, -4.0);
    }
    let raw = mien::motion::rig::pose(s.face(), &rig, &v);
    assert!(
        s.mesh().folds(&s.mesh().posed_vertices(&raw)) > 0,
        "test pose should fold"
    );
    let pose = s.pose(&rig, &v);
    assert!(pose.limited().scale < 1.0 && pose.limited().scale > 0.0);
    assert_eq!(s.mesh().folds(pose.vertices()), 0);
}

#[test]
fn the_fold_guard_holds_back_only_the_points_that_fold() {
    use mien::motion::fap::Fap;
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    // Brows pulled down through the eyes, and the jaw opened: only the
    // brows' part folds.
    let mut v = FapVector::neutral();
    for f in Fap::all().filter(|f| (31..=36).contains(&f.number())) {
        v.set(f, -4.0);
    }
    v.set(Fap::from_name("open_jaw").unwrap(), 0.6);
    let raw = mien::motion::rig::pose(s.face(), &rig, &v);
    assert!(s.mesh().folds(&s.mesh().posed_vertices(&raw)) > 0);
    let mut jaw_only = FapVector::neutral();
    jaw_only.set(Fap::from_name("open_jaw").unwrap(), 0.6);
    let j = mien::motion::rig::pose(s.face(), &rig, &jaw_only);
    assert_eq!(s.mesh().folds(&s.mesh().posed_vertices(&j)), 0, "the jaw alone folds");
    let pose = s.pose(&rig, &v);
    assert_eq!(s.mesh().folds(pose.vertices()), 0);
    let held = pose.limited();
    assert!(held.scale < 1.0, "{held:?}");
    let ids = held.ids();
    assert!(
        ids.iter().any(|id| (17..=26).contains(id)),
        "no brow point held: {ids:?}"
    );
    // The jaw and the mouth moved in full.
    for id in [8u8, 9, 10, 59, 61, 63, 65] {
        assert!(!ids.contains(&id), "point {id} held back: {ids:?}");
        assert_eq!(pose.points()[id as usize - 1], raw[id as usize - 1], "point {id}");
    }
    // Every point held moved by the share reported; the others in full.
    let neutral = s.face().landmarks().positions();
    for i in 0..raw.len() {
        let want = if ids.contains(&(i as u8 + 1)) {
            neutral[i] + (raw[i] - neutral[i]) * held.scale
        } else {
            raw[i]
        };
        assert!(pose.points()[i].distance(want) < 1e-4, "point {}", i + 1);
    }
}

#[test]
fn every_pixel_is_painted_exactly_once() {
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let (w, h) = s.image().dimensions();
    for p in all_profiles() {
        for amount in [1.0, 1.5] {
            let pose = s.pose(&rig, &p.faps.scaled(amount));
            let cov = mien::picture::warp::coverage(s.mesh(), pose.vertices(), w as usize, h as usize);
            // Collapsed triangles (see warp::coverage) are the one allowed
            // exception: only pixel centres within 0.01 px of one.
            let collapsed: Vec<[Vec2; 3]> = s
                .mesh()
                .triangles()
                .iter()
                .map(|t| t.map(|i| pose.vertices()[i as usize]))
                .filter(|[a, b, c]| {
                    mien::picture::mesh::signed_area(*a, *b, *c).abs() < mien::picture::mesh::FOLD_TOLERANCE
                })
                .collect();
            for (i, &c) in cov.iter().enumerate() {
                if c == 1 {
                    continue;
                }
                let centre = Vec2::new((i % w as usize) as f32 + 0.5, (i / w as usize) as f32 + 0.5);
                let on_collapsed = collapsed
                    .iter()
                    .any(|t| (0..3).any(|k| common::segment_distance(centre, t[k], t[(k + 1) % 3]) < 0.01));
                assert!(on_collapsed, "{} × {amount}: pixel {centre} covered {c} times", p.name);
            }
        }
    }
}

/// The AVX2 warp and the portable one give the same bytes: on the sample
/// face, a photo, both cartoon styles and a cut-out (alpha edges take the
/// alpha-weighted loop), in every expression and viseme. Without AVX2 on
/// this CPU there is nothing to compare: the test says it skipped and
/// passes, unless `MIEN_REQUIRE` names `avx2`.
#[test]
fn the_vector_warp_gives_the_portable_warps_bytes() {
    use mien::picture::warp::{Kernel, warp_with};
    if !Kernel::Avx2.available() {
        common::skip(
            "avx2",
            "the_vector_warp_gives_the_portable_warps_bytes",
            "no AVX2 on this CPU: only the portable warp runs",
        );
        return;
    }
    let root = common::root();
    let photo = Subject::load(
        &root.join("tests/photos/astronaut.jpg"),
        &root.join("tests/photos/astronaut.pts"),
    )
    .unwrap();
    // The sample face cut out: transparent outside an ellipse round the head.
    let mut cut = mien::sample::draw();
    let (cw, ch) = (cut.width() as f32, cut.height() as f32);
    for (x, y, p) in cut.enumerate_pixels_mut() {
        let (dx, dy) = ((x as f32 - cw / 2.0) / (0.42 * cw), (y as f32 - ch / 2.0) / (0.48 * ch));
        if dx * dx + dy * dy > 1.0 {
            p.0[3] = 0;
        }
    }
    let cut = Subject::new(
        cut,
        mien::sample::landmarks(),
        Path::new("cut.png"),
        Path::new("cut.json"),
    )
    .unwrap();
    let subjects = [
        ("sample", common::sample_subject()),
        ("astronaut", photo),
        ("line art", common::cartoon_subject(mien::cartoons::Style::LineArt)),
        ("flat", common::cartoon_subject(mien::cartoons::Style::Flat)),
        ("cut-out", cut),
    ];
    let profiles = common::profiles();
    let mut moved = 0;
    for (name, s) in &subjects {
        for p in profiles.expressions.iter().chain(&profiles.visemes) {
            let pose = s.pose(&profiles.rig, &p.faps);
            let (w, h) = s.image().dimensions();
            let run = |k: Kernel| {
                let mut out = RgbaImage::new(w, h);
                warp_with(k, s.source(), s.mesh(), pose.vertices(), &mut out);
                out
            };
            let (portable, vector) = (run(Kernel::Portable), run(Kernel::Avx2));
            moved += usize::from(portable.as_raw() != s.image().as_raw());
            if let Some(i) = portable.as_raw().iter().zip(vector.as_raw()).position(|(a, b)| a != b) {
                let px = i / 4;
                panic!(
                    "{name}, {}: pixel ({}, {}) channel {}: portable {}, AVX2 {}",
                    p.name,
                    px % w as usize,
                    px / w as usize,
                    i % 4,
                    portable.as_raw()[i],
                    vector.as_raw()[i]
                );
            }
        }
    }
    // Not a comparison of untouched copies: the poses did move pixels.
    assert!(moved > 60, "only {moved} poses moved anything");
}

#[test]
fn one_thread_and_many_threads_render_the_same_bytes() {
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let faps = common::profiles()
        .expression("laugh", mien::error::Place::new("t", ""))
        .unwrap()
        .faps;
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| s.render(&rig, &faps).0)
    };
    let one = render(1);
    for n in [2, 3, 8] {
        assert!(one.as_raw() == render(n).as_raw(), "{n} threads differ from 1");
    }
}

#[test]
fn hair_background_and_border_stay_still() {
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let (w, h) = s.image().dimensions();
    for p in all_profiles() {
        let (out, _) = s.render(&rig, &p.faps.scaled(1.5));
        for y in 0..h {
            for x in 0..w {
                // Top of the head and the image border are outside the
                // deforming region (the anchor ring).
                let fixed = y < 70 || x < 8 || y < 8 || x >= w - 8 || y >= h - 8;
                if fixed {
                    assert_eq!(
                        out.get_pixel(x, y),
                        s.image().get_pixel(x, y),
                        "{} moved ({x}, {y})",
                        p.name
                    );
                }
            }
        }
        // Transparency is kept: the transparent background does not shrink or
        // grow by more than a sliver.
        let clear = |img: &RgbaImage| img.pixels().filter(|p| p.0[3] == 0).count() as f32;
        let ratio = clear(&out) / clear(s.image());
        assert!((0.97..1.03).contains(&ratio), "{}: transparent area ×{ratio}", p.name);
    }
}

fn luma(p: [u8; 4]) -> f32 {
    0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32
}

#[test]
fn an_open_mouth_shows_a_dark_interior_not_lip_pixels() {
    let s = common::sample_subject();
    let profiles = common::profiles();
    let ah = profiles.viseme("ah", mien::error::Place::new("t", "")).unwrap().faps;
    let pose = s.pose(&profiles.rig, &ah);
    let mut out = RgbaImage::new(512, 512);
    s.render_pose(&pose, &mut out);
    // Middle of the opening, between the posed inner lips.
    let c = (pose.points()[56] + pose.points()[64]) * 0.5;
    let px = out.get_pixel(c.x as u32, c.y as u32).0;
    assert!(luma(px) < 90.0, "cavity centre {px:?} is not dark");
    // Halfway between the centre and a corner, also inside.
    let q = c.lerp(pose.points()[50], 0.5);
    assert!(luma(out.get_pixel(q.x as u32, q.y as u32).0) < 140.0);
    // The edge is antialiased: along the column through the centre some
    // pixels are partway between the cavity and the lip colours.
    let lip = s.image().get_pixel(256, 366).0;
    let col: Vec<f32> = (330..420).map(|y| luma(out.get_pixel(256, y).0)).collect();
    let between = col
        .iter()
        .filter(|&&l| l > luma(px) + 10.0 && l < luma(lip) - 10.0)
        .count();
    assert!(between >= 1, "no antialiased edge pixels");
}

#[test]
fn shut_eyes_close_without_smearing_the_eye() {
    let s = common::sample_subject();
    let profiles = common::profiles();
    let blink = profiles
        .expression("wink", mien::error::Place::new("t", ""))
        .unwrap()
        .faps;
    let (out, _) = s.render(&profiles.rig, &blink);
    // The right eye (image left, points 27..32): no white of the eye and no
    // iris blue left inside its neutral outline, nor just below it.
    let eye: Vec<Vec2> = (27..=32).map(|id| s.face().landmarks().get(id)).collect();
    let mut white_or_blue = 0;
    for y in 210..275 {
        for x in 150..236 {
            let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            if !common::inside(c, &eye) && y < 262 {
                continue;
            }
            let p = out.get_pixel(x, y).0;
            let white = p[0] > 235 && p[1] > 235 && p[2] > 235;
            let blue = p[2] as i32 > p[0] as i32 + 30;
            if white || blue {
                white_or_blue += 1;
            }
        }
    }
    assert!(
        white_or_blue <= 3,
        "{white_or_blue} eye pixels left showing in a shut eye"
    );
    // A lash line where the lids meet: dark in the middle of the lid.
    let pose = s.pose(&profiles.rig, &blink);
    let (upper, _) = &s.mesh().eyes()[0];
    let mid = pose.vertices()[upper[upper.len() / 2] as usize];
    let p = out.get_pixel(mid.x as u32, mid.y as u32).0;
    assert!(luma(p) < 110.0, "the shut lid's middle is {p:?}, not a lash line");
    // The left eye stays open.
    let open = out.get_pixel(346, 240).0;
    assert!(open[0] > 235 && open[1] > 235, "left eye white at {open:?}");
}

#[test]
fn a_half_closed_eye_is_covered_by_its_lid_not_squashed() {
    use mien::motion::fap::Fap;
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let mut faps = FapVector::neutral();
    for name in ["close_t_l_eyelid", "close_t_r_eyelid"] {
        faps.set(Fap::from_name(name).unwrap(), 0.5);
    }
    let pose = s.pose(&rig, &faps);
    let mut out = RgbaImage::new(s.image().width(), s.image().height());
    s.render_pose(&pose, &mut out);
    let v = pose.vertices();
    let neutral = s.mesh().vertices();
    for (upper, lower) in s.mesh().eyes() {
        let open: Vec<Vec2> = upper
            .iter()
            .chain(&lower[1..lower.len() - 1])
            .map(|&i| v[i as usize])
            .collect();
        let was: Vec<Vec2> = upper
            .iter()
            .chain(&lower[1..lower.len() - 1])
            .map(|&i| neutral[i as usize])
            .collect();
        let area = |p: &[Vec2]| {
            (0..p.len())
                .map(|i| p[i].perp_dot(p[(i + 1) % p.len()]))
                .sum::<f32>()
                .abs()
        };
        let share = area(&open) / area(&was);
        assert!((0.3..0.8).contains(&share), "the eye is {share} open");
        // What is still open shows the eye as it was, pixel for pixel: the
        // iris clipped by the lid, not squashed under it.
        let (mut inner, mut worst) = (0, 0u8);
        for y in 0..out.height() {
            for x in 0..out.width() {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                if mien::picture::draw::signed_distance(c, &open) > -1.5 {
                    continue;
                }
                inner += 1;
                let (a, b) = (out.get_pixel(x, y).0, s.image().get_pixel(x, y).0);
                worst = worst.max((0..4).map(|k| a[k].abs_diff(b[k])).max().unwrap());
            }
        }
        assert!(inner > 200, "only {inner} pixels inside the open part");
        assert!(worst <= 1, "the open part differs from the neutral eye by {worst}");
    }
}

#[test]
fn the_mouth_interior_takes_its_colours_from_the_face() {
    let luma = |c: [u8; 4]| 0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32;
    // The cartoon: white eye whites, red lips, no teeth drawn.
    let s = common::sample_subject();
    let p = *s.palette();
    assert!(p.teeth[..3].iter().all(|&c| c >= 215), "teeth {:?}", p.teeth);
    assert!(
        p.cavity[0] > p.cavity[1] + 10 && p.cavity[0] > p.cavity[2] + 10,
        "cavity {:?}",
        p.cavity
    );
    assert!(luma(p.cavity) < 60.0 && luma(p.tongue) > 2.0 * luma(p.cavity));
    // A smiling photo showing its teeth: the teeth are its own (the
    // brightest half of the closed mouth's inside), not a stock white.
    let root = common::root();
    let photo = mien::Subject::load(
        &root.join("tests/photos/astronaut.jpg"),
        &root.join("tests/photos/astronaut.pts"),
    )
    .unwrap();
    let p = *photo.palette();
    let cavity = photo.mesh().cavity(photo.mesh().vertices());
    let mut shown: Vec<[u8; 4]> = Vec::new();
    for y in 0..photo.image().height() {
        for x in 0..photo.image().width() {
            if common::inside(Vec2::new(x as f32 + 0.5, y as f32 + 0.5), &cavity) {
                shown.push(photo.image().get_pixel(x, y).0);
            }
        }
    }
    shown.sort_by(|a, b| luma(*b).total_cmp(&luma(*a)));
    let bright = &shown[..shown.len() / 2];
    let mean: Vec<f32> = (0..3)
        .map(|k| bright.iter().map(|c| c[k] as f32).sum::<f32>() / bright.len() as f32)
        .collect();
    for (k, m) in mean.iter().enumerate() {
        let want = m * 0.94;
        assert!(
            (p.teeth[k] as f32 - want).abs() <= 2.0,
            "teeth {:?}, the picture's own teeth × 0.94 {want} in channel {k}",
            p.teeth
        );
    }
    assert!(luma(p.cavity) < 0.4 * luma(p.tongue));
}

#[test]
fn an_open_jaw_rounds_the_lower_lip_into_a_u() {
    use mien::motion::fap::Fap;
    let s = common::sample_subject();
    let rig = common::profiles().rig;
    let mut faps = FapVector::neutral();
    faps.set(Fap::from_name("open_jaw").unwrap(), 0.8);
    let pose = s.pose(&rig, &faps);
    let (v, n) = (pose.vertices(), s.mesh().vertices());
    let (_, lower) = s.mesh().inner_lips();
    let up = s.face().axes().up;
    let drop = |i: u32| (n[i as usize] - v[i as usize]).dot(up);
    let (a, b) = (lower[0], lower[lower.len() - 1]);
    let mid = 64; // point 65, the middle of the lower inner line
    let d = drop(mid) - (drop(a) + drop(b)) * 0.5;
    assert!(d > 5.0, "the jaw opened the mouth by {d} px");
    // Every vertex of the line drops at least along the ellipse from
    // corner to corner through the middle (a U, not a V).
    let (na, nb) = (n[a as usize], n[b as usize]);
    let across = (nb - na).normalize();
    let span = (nb - na).dot(across);
    let tm = (n[mid as usize] - na).dot(across) / span;
    for &i in &lower[1..lower.len() - 1] {
        let t = (n[i as usize] - na).dot(across) / span;
        let s = if t < tm { (tm - t) / tm } else { (t - tm) / (1.0 - tm) };
        let base = drop(a) + (drop(b) - drop(a)) * t;
        let want = d * (1.0 - s * s).max(0.0).sqrt();
        assert!(
            drop(i) - base >= want - 0.05,
            "vertex {i} at {t:.2} across drops {:.2}, the ellipse {want:.2}",
            drop(i) - base
        );
    }
}

// --- golden images -------------------------------------------------------

/// Per-channel difference allowed on any pixel, and the share of pixels
/// allowed to exceed a difference of 1 (rounding on other CPUs).
const GOLDEN_MAX_DIFF: u8 = 8;
const GOLDEN_MAX_SHARE_OVER_1: f32 = 0.002;

/// Compares `img` with tests/golden/`name`.png; with MIEN_BLESS set, writes
/// it instead and returns false (the caller then fails on purpose).
fn golden(name: &str, img: &RgbaImage) -> bool {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("tests/golden").join(format!("{name}.png"));
    if std::env::var_os("MIEN_BLESS").is_some() {
        img.save(&path).unwrap();
        eprintln!("wrote {}", path.display());
        return false;
    }
    let expected = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (MIEN_BLESS=1 writes it)", path.display()))
        .to_rgba8();
    assert_eq!(expected.dimensions(), img.dimensions(), "{name}: size changed");
    let mut diff = RgbaImage::new(img.width(), img.height());
    let (mut worst, mut over1) = (0u8, 0usize);
    for ((e, a), d) in expected.pixels().zip(img.pixels()).zip(diff.pixels_mut()) {
        let m = (0..4).map(|k| e.0[k].abs_diff(a.0[k])).max().unwrap();
        worst = worst.max(m);
        if m > 1 {
            over1 += 1;
        }
        let v = (m as u32 * 16).min(255) as u8;
        *d = image::Rgba([v, 0, 0, 255]);
    }
    let share = over1 as f32 / (img.width() * img.height()) as f32;
    if worst > GOLDEN_MAX_DIFF || share > GOLDEN_MAX_SHARE_OVER_1 {
        let out: PathBuf = root.join("target/golden");
        std::fs::create_dir_all(&out).unwrap();
        expected.save(out.join(format!("{name}.expected.png"))).unwrap();
        img.save(out.join(format!("{name}.actual.png"))).unwrap();
        diff.save(out.join(format!("{name}.diff.png"))).unwrap();
        panic!(
            "{name}: worst channel difference {worst} (allowed {GOLDEN_MAX_DIFF}), {:.3}% of pixels over 1 (allowed {:.3}%); see {}",
            share * 100.0,
            GOLDEN_MAX_SHARE_OVER_1 * 100.0,
            out.display()
        );
    }
    true
}

#[test]
fn golden_images() {
    let s = common::sample_subject();
    let profiles = common::profiles();
    let place = || mien::error::Place::new("t", "");
    let mut compared = true;
    for name in ["smile", "surprise", "kiss"] {
        let faps = profiles.expression(name, place()).unwrap().faps;
        compared &= golden(name, &s.render(&profiles.rig, &faps).0);
    }
    let ah = profiles.viseme("ah", place()).unwrap().faps;
    compared &= golden("viseme-ah", &s.render(&profiles.rig, &ah).0);
    assert!(
        compared,
        "MIEN_BLESS rewrote the golden images and fails on purpose: look at them, commit, rerun without it"
    );
}

/// Creases (docs/rendering.md): each expression darkens its own creases —
/// a smile the nasolabial folds, anger the glabella, surprise the forehead,
/// a laugh the crow's feet (and its nasolabial folds) —
/// by about its strength at the line's middle (in linear light), and
/// nothing else: with the strengths at 0 the frame is the same but there.
#[test]
fn creases_darken_where_their_expression_folds_the_skin() {
    let s = common::sample_subject();
    let profiles = common::profiles();
    let l = s.face().landmarks();
    let linear = |c: u8| {
        let s = c as f32 / 255.0;
        if s <= 0.04045 {
            s / 12.92
        } else {
            ((s + 0.055) / 1.055).powf(2.4)
        }
    };
    // (expression, crease index, the points whose box (40 px wider) it may darken)
    for (name, k, ids) in [
        ("smile", 0, &[27u8, 36, 42, 46, 51, 55][..]),
        ("angry", 2, &[19, 24]),
        ("surprise", 3, &[17, 22, 1]),
    ] {
        let faps = profiles
            .expression(name, mien::error::Place::new("t", ""))
            .unwrap()
            .faps;
        let (with, _) = s.render(&profiles.rig, &faps);
        let mut flat = profiles.rig;
        flat.crease_nasolabial = 0.0;
        flat.crease_glabella = 0.0;
        flat.crease_forehead = 0.0;
        flat.crease_crows_feet = 0.0;
        let (without, _) = s.render(&flat, &faps);
        let pose = s.pose(&profiles.rig, &faps);
        let depth = pose.creases()[k];
        assert!(depth > 0.15, "{name} drives crease {k} only to {depth}");
        let (mut changed, mut darkest, mut outside) = (0, 1.0f32, 0);
        let lo = ids.iter().fold(Vec2::splat(f32::INFINITY), |m, &id| m.min(l.get(id))) - Vec2::splat(40.0);
        let hi = ids
            .iter()
            .fold(Vec2::splat(f32::NEG_INFINITY), |m, &id| m.max(l.get(id)))
            + Vec2::splat(40.0);
        for (x, y, px) in with.enumerate_pixels() {
            let q = without.get_pixel(x, y);
            if px == q {
                continue;
            }
            changed += 1;
            let p = Vec2::new(x as f32, y as f32);
            if p.x < lo.x || p.y < lo.y || p.x > hi.x || p.y > hi.y {
                outside += 1;
            }
            for c in 0..3 {
                assert!(px.0[c] <= q.0[c], "{name}: a crease brightened ({x}, {y})");
                if q.0[c] > 40 {
                    darkest = darkest.min(linear(px.0[c]) / linear(q.0[c]));
                }
            }
            assert_eq!(px.0[3], q.0[3], "{name}: a crease changed alpha");
        }
        assert!(changed > 30, "{name}: only {changed} pixels darkened");
        assert_eq!(outside, 0, "{name}: {outside} pixels darkened away from the crease");
        assert!(
            (darkest - (1.0 - depth)).abs() < 0.06,
            "{name}: darkest {darkest:.3}, depth {depth:.3}"
        );
    }
}
