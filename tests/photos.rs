//! Real-photo regressions (tests/photos: two public-domain photos with dlib's
//! points): a smiling face keeps its own teeth when the mouth opens, the
//! painted cavity has the lips' hue, and an open mouth is a U, never a V —
//! on the photos, the sample and the cartoons in other styles.

mod common;

use glam::Vec2;
use image::RgbaImage;
use mien::motion::fap::FapVector;
use mien::{Pose, Subject};

use common::{expression, photo, viseme};

fn render(s: &Subject, faps: &FapVector) -> (Pose, RgbaImage) {
    let pose = s.pose(&common::profiles().rig, faps);
    let mut out = RgbaImage::new(s.image().width(), s.image().height());
    s.render_pose(&pose, &mut out);
    (pose, out)
}

fn luma(c: [u8; 4]) -> f32 {
    0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32
}

/// Mean SSIM of the luma of `a` and `b` over 7 × 7 windows centred on the
/// pixels `at`, each window taking only pixels of `at` (the region's SSIM,
/// not its surroundings'; the usual constants for 8-bit pictures).
fn ssim(a: &RgbaImage, b: &RgbaImage, at: &[(u32, u32)]) -> f32 {
    let (c1, c2) = ((0.01f32 * 255.0).powi(2), (0.03f32 * 255.0).powi(2));
    let member: std::collections::HashSet<(u32, u32)> = at.iter().copied().collect();
    let mut total = 0.0;
    for &(x, y) in at {
        let (mut sa, mut sb, mut saa, mut sbb, mut sab, mut n) = (0.0f32, 0.0, 0.0, 0.0, 0.0, 0.0);
        for yy in y.saturating_sub(3)..(y + 4).min(a.height()) {
            for xx in x.saturating_sub(3)..(x + 4).min(a.width()) {
                if !member.contains(&(xx, yy)) {
                    continue;
                }
                let (p, q) = (luma(a.get_pixel(xx, yy).0), luma(b.get_pixel(xx, yy).0));
                sa += p;
                sb += q;
                saa += p * p;
                sbb += q * q;
                sab += p * q;
                n += 1.0;
            }
        }
        let (ma, mb) = (sa / n, sb / n);
        let (va, vb, cov) = (saa / n - ma * ma, sbb / n - mb * mb, sab / n - ma * mb);
        total += ((2.0 * ma * mb + c1) * (2.0 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
    }
    total / at.len() as f32
}

/// Hue in degrees (0..360) and saturation (0..1) of a colour.
fn hue(c: [u8; 4]) -> (f32, f32) {
    let [r, g, b] = [c[0] as f32, c[1] as f32, c[2] as f32];
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    if max <= 0.0 || max == min {
        return (0.0, 0.0);
    }
    let d = max - min;
    let h = if max == r {
        ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        (b - r) / d + 2.0
    } else {
        (r - g) / d + 4.0
    };
    (h * 60.0, d / max)
}

/// Circular mean of hues (degrees), weighted by saturation.
fn mean_hue(colours: &[[u8; 4]]) -> f32 {
    let (mut x, mut y) = (0.0f32, 0.0f32);
    for &c in colours {
        let (h, s) = hue(c);
        x += s * h.to_radians().cos();
        y += s * h.to_radians().sin();
    }
    y.atan2(x).to_degrees().rem_euclid(360.0)
}

fn pixels_where(img: &RgbaImage, keep: impl Fn(Vec2) -> bool) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in 0..img.height() {
        for x in 0..img.width() {
            if keep(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)) {
                out.push((x, y));
            }
        }
    }
    out
}

/// Distance from `p` to a closed polygon's outline.
fn edge_distance(p: Vec2, poly: &[Vec2]) -> f32 {
    (0..poly.len())
        .map(|i| common::segment_distance(p, poly[i], poly[(i + 1) % poly.len()]))
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn a_face_showing_its_teeth_keeps_them_when_the_mouth_opens() {
    let s = photo("astronaut");
    assert!(s.palette().shows_teeth, "the astronaut smiles with her teeth");
    assert!(!photo("grace_hopper").palette().shows_teeth);
    assert!(!common::sample_subject().palette().shows_teeth);
    let mesh = s.mesh();
    let neutral_gap = mesh.cavity(mesh.vertices());
    let (upper, lower) = mesh.inner_lips();
    let (h_axis, up) = (s.face().axes().horizontal, s.face().axes().up);
    // The upper half of the neutral gap: above the line midway between the
    // inner lips (at each vertex of the upper line, the nearest across).
    let rest = mesh.vertices();
    let mid_at = |p: Vec2| {
        let height = |ids: &[u32]| {
            ids.iter()
                .map(|&i| rest[i as usize])
                .min_by(|a, b| (*a - p).dot(h_axis).abs().total_cmp(&(*b - p).dot(h_axis).abs()))
                .unwrap()
                .dot(up)
        };
        0.5 * (height(upper) + height(lower))
    };
    for (name, faps) in [
        ("ah", viseme("ah")),
        ("eh", viseme("eh")),
        ("surprise", expression("surprise")),
    ] {
        let (pose, out) = render(&s, &faps);
        let posed_gap = mesh.cavity(pose.vertices());
        let region = pixels_where(&out, |p| {
            common::inside(p, &neutral_gap)
                && p.dot(up) > mid_at(p) + 0.5
                && common::inside(p, &posed_gap)
                && edge_distance(p, &posed_gap) > 1.0
                && edge_distance(p, &neutral_gap) > 0.5
        });
        assert!(
            region.len() >= 20,
            "{name}: only {} upper-teeth pixels still show",
            region.len()
        );
        let kept = ssim(s.image(), &out, &region);
        eprintln!("{name}: SSIM {kept:.3} over {} px", region.len());
        assert!(
            kept >= 0.8,
            "{name}: the upper teeth's SSIM with the neutral picture is {kept:.3}"
        );
        // The mouth did open (the interior was painted around the teeth).
        let open = mien::picture::mouth::opening(s.face(), pose.points());
        assert!(open > 2.0, "{name} opened the mouth by only {open} px");
    }
}

#[test]
fn the_painted_cavity_has_the_lips_hue() {
    for (name, s) in [
        ("grace_hopper", photo("grace_hopper")),
        ("astronaut", photo("astronaut")),
        ("sample", common::sample_subject()),
    ] {
        let l = s.face().landmarks();
        // The lips' hue: the lower lip between its outer and inner lines.
        let lips: Vec<[u8; 4]> = [(60, 66), (61, 65), (62, 64)]
            .iter()
            .flat_map(|&(o, i)| (1..=5).map(move |k| (o, i, k as f32 / 6.0)))
            .map(|(o, i, t)| {
                let p = l.get(o) + (l.get(i) - l.get(o)) * t;
                s.image().get_pixel(p.x as u32, p.y as u32).0
            })
            .collect();
        let want = mean_hue(&lips);
        let (pose, out) = render(&s, &viseme("ah"));
        let gap = s.mesh().cavity(pose.vertices());
        let neutral_gap = s.mesh().cavity(s.mesh().vertices());
        // The painted interior: inside the open gap, off its edge, not teeth
        // (kept or painted: low saturation) and not the neutral gap (kept).
        let painted: Vec<[u8; 4]> = pixels_where(&out, |p| {
            common::inside(p, &gap) && edge_distance(p, &gap) > 1.5 && !common::inside(p, &neutral_gap)
        })
        .into_iter()
        .map(|(x, y)| out.get_pixel(x, y).0)
        .filter(|&c| hue(c).1 > 0.25)
        .collect();
        assert!(
            painted.len() >= 30,
            "{name}: only {} painted cavity pixels",
            painted.len()
        );
        let got = mean_hue(&painted);
        let off = ((got - want + 540.0) % 360.0 - 180.0).abs();
        assert!(
            off <= 10.0,
            "{name}: cavity hue {got:.1}°, the lips' {want:.1}° ({off:.1}° off)"
        );
    }
}

/// The angle (degrees) at the lowest vertex of the posed lower inner lip
/// line, between its neighbours two vertices away on each side.
fn lowest_angle(s: &Subject, pose: &Pose) -> f32 {
    let (_, lower) = s.mesh().inner_lips();
    let v = pose.vertices();
    let up = s.face().axes().up;
    let pts: Vec<Vec2> = lower.iter().map(|&i| v[i as usize]).collect();
    let k = (1..pts.len() - 1)
        .min_by(|&a, &b| pts[a].dot(up).total_cmp(&pts[b].dot(up)))
        .unwrap();
    let (a, b) = (pts[k - 1] - pts[k], pts[k + 1] - pts[k]);
    a.angle_to(b).abs().to_degrees()
}

#[test]
fn an_open_mouth_is_a_u_never_a_v() {
    let mut faces: Vec<(String, Subject)> = vec![
        ("astronaut".into(), photo("astronaut")),
        ("grace_hopper".into(), photo("grace_hopper")),
        ("sample".into(), common::sample_subject()),
    ];
    for style in mien::cartoons::Style::ALL {
        faces.push((style.name().into(), common::cartoon_subject(style)));
    }
    for (name, s) in &faces {
        for v in ["ah", "oh", "eh"] {
            let (pose, _) = render(s, &viseme(v));
            let angle = lowest_angle(s, &pose);
            assert!(
                angle >= 150.0,
                "{name}, {v}: the lower inner lip bends {angle:.1}° at its lowest point"
            );
        }
    }
}
/// Grace Hopper's eye whites are hidden by her glasses and a squint: the
/// brightest quarter of her eye openings is skin. The painted teeth are
/// still near white (saturation at most 0.18) and brighter than her lips.
#[test]
fn painted_teeth_are_white_even_where_the_eye_whites_are_hidden() {
    let luma3 = |c: [u8; 4]| luma(c);
    for name in ["grace_hopper", "astronaut"] {
        let s = photo(name);
        let p = *s.palette();
        let (_, sat) = hue(p.teeth);
        if !p.shows_teeth {
            assert!(
                sat <= mien::picture::mouth::TEETH_MAX_SATURATION + 0.01,
                "{name}: teeth {:?} saturation {sat:.2}",
                p.teeth
            );
            // Brighter than the lips: the tongue is the lips' colour × 0.8, more saturated.
            assert!(
                luma3(p.teeth) > luma3(p.tongue),
                "{name}: teeth {:?} no brighter than the tongue {:?}",
                p.teeth,
                p.tongue
            );
        }
    }
    assert!(!photo("grace_hopper").palette().shows_teeth);
}

/// The painted interior is as fine-grained as the face: on a photo its
/// pixels differ from their 3 × 3 mean about as the lips' do (the median
/// difference over the painted part, off its edges, at least a quarter of
/// the lips' and at most 1.5 × theirs: kept teeth bring their own), while
/// on a flat drawing it stays flat.
#[test]
fn the_painted_interior_has_the_face_s_grain() {
    let luma = |c: [u8; 4]| 0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32;
    // The median |pixel − its 3 × 3 mean| over `at`.
    let median_detail = |img: &RgbaImage, at: &[(u32, u32)]| {
        let mut d: Vec<f32> = at
            .iter()
            .map(|&(x, y)| {
                let mean = (y - 1..=y + 1)
                    .flat_map(|yy| (x - 1..=x + 1).map(move |xx| luma(img.get_pixel(xx, yy).0)))
                    .sum::<f32>()
                    / 9.0;
                (luma(img.get_pixel(x, y).0) - mean).abs()
            })
            .collect();
        d.sort_by(f32::total_cmp);
        d[d.len() / 2]
    };
    for (name, s, photo_like) in [
        ("grace_hopper", photo("grace_hopper"), true),
        ("astronaut", photo("astronaut"), true),
        ("sample", common::sample_subject(), false),
    ] {
        let l = s.face().landmarks();
        let lip: Vec<Vec2> = [59u8, 60, 61, 62, 63, 64, 65, 66].iter().map(|&id| l.get(id)).collect();
        let lip_pixels = pixels_where(s.image(), |p| common::inside(p, &lip) && edge_distance(p, &lip) > 1.5);
        let lips = median_detail(s.image(), &lip_pixels);
        let (pose, out) = render(&s, &viseme("ah"));
        let gap = s.mesh().cavity(pose.vertices());
        let neutral_gap = s.mesh().cavity(s.mesh().vertices());
        let painted = pixels_where(&out, |p| {
            common::inside(p, &gap) && edge_distance(p, &gap) > 2.5 && !common::inside(p, &neutral_gap)
        });
        assert!(painted.len() >= 30, "{name}: {} painted pixels", painted.len());
        let got = median_detail(&out, &painted);
        if photo_like {
            assert!(
                got >= 0.25 * lips && got <= 1.5 * lips,
                "{name}: painted detail {got:.2}, the lips' {lips:.2}"
            );
        } else {
            assert!(
                got < 0.5,
                "{name}: a flat drawing's interior got grain {got:.2} (lips {lips:.2})"
            );
        }
    }
}

/// Each eye's lid gap in a pose: the largest distance from a point of
/// the upper lid to the lower lid's line, as the pose places them.
fn lid_gaps(s: &Subject, pose: &Pose) -> [f32; 2] {
    let eyes = s.mesh().eyes();
    [0, 1].map(|k| line_gap(pose.vertices(), &eyes[k].0, &eyes[k].1))
}

/// `blink` shuts both eyes and `wink` one: on the two photos, the sample
/// face and both cartoon styles, blink leaves both lid gaps under 20 % of
/// the face's own and wink one under 20 % and the other over 80 %. (The
/// landmark finder run on the rendered picture is no judge here: on the
/// astronaut it reads both shut eyes of a blink as two-thirds open.)
#[test]
fn blink_shuts_both_eyes_and_wink_one() {
    use mien::cartoons::Style;
    let faces = [
        ("astronaut", photo("astronaut")),
        ("grace_hopper", photo("grace_hopper")),
        ("sample", common::sample_subject()),
        ("line art", common::cartoon_subject(Style::LineArt)),
        ("flat", common::cartoon_subject(Style::Flat)),
    ];
    let mut report = Vec::new();
    for (name, s) in &faces {
        let rig = &common::profiles().rig;
        let neutral = lid_gaps(s, &s.pose(rig, &FapVector::neutral()));
        let ratio = |expr: &str| {
            let pose = s.pose(rig, &expression(expr));
            let g = lid_gaps(s, &pose);
            [g[0] / neutral[0], g[1] / neutral[1]]
        };
        let (blink, wink) = (ratio("blink"), ratio("wink"));
        report.push(format!(
            "{name}: lid gaps {neutral:.1?} px; blink {blink:.2?}, wink {wink:.2?} of them"
        ));
        assert!(blink.iter().all(|&r| r < 0.2), "{name}: blink leaves {blink:.2?}");
        let (shut, open) = (wink[0].min(wink[1]), wink[0].max(wink[1]));
        assert!(shut < 0.2 && open > 0.8, "{name}: wink leaves {wink:.2?}");
    }
    eprintln!("{}", report.join("\n"));
}

/// The gap between the inner lips in a pose: the largest distance from a
/// vertex of the upper inner lip line to the lower one, as the pose places
/// them.
fn lip_gap(s: &Subject, pose: &Pose) -> f32 {
    let (upper, lower) = s.mesh().inner_lips();
    line_gap(pose.vertices(), upper, lower)
}

/// The largest distance from a vertex of the `upper` chain to the
/// `lower` chain's polyline, as `v` places them.
fn line_gap(v: &[Vec2], upper: &[u32], lower: &[u32]) -> f32 {
    upper
        .iter()
        .map(|&u| {
            lower
                .windows(2)
                .map(|w| common::segment_distance(v[u as usize], v[w[0] as usize], v[w[1] as usize]))
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
}

/// The test faces for the mouth, with what each shows at rest: the two
/// photos (the astronaut shows her teeth, Grace Hopper's lips are closed),
/// the sample, both cartoon styles, and the flat cartoon drawn with its
/// lips parted 8 px.
fn mouth_faces() -> Vec<(&'static str, Subject)> {
    use mien::cartoons::{self, Style};
    let mut parted = cartoons::landmarks(Style::Flat);
    let up = Vec2::new(0.0, -1.0);
    for (id, d) in [(56, 4.0), (57, 4.0), (58, 4.0), (64, -4.0), (65, -4.0), (66, -4.0)] {
        parted.set(id, parted.get(id) + up * d);
    }
    let parted = Subject::new(
        cartoons::draw_points(Style::Flat, &parted),
        parted,
        std::path::Path::new("parted.png"),
        std::path::Path::new("parted.json"),
    )
    .unwrap();
    vec![
        ("astronaut (teeth at rest)", photo("astronaut")),
        ("grace_hopper", photo("grace_hopper")),
        ("sample", common::sample_subject()),
        ("line art", common::cartoon_subject(Style::LineArt)),
        ("flat", common::cartoon_subject(Style::Flat)),
        ("flat, lips parted", parted),
    ]
}

/// The widest gap a closed mouth may keep: a pixel at 512², or the drawn
/// line where the lips touch (`LIP_CONTACT` of the mouth's width: the
/// sample's and the cartoons' 2 px stroke), which a closed mouth keeps
/// within a tenth as the lip line curves.
fn closed_gap(s: &Subject, neutral: f32) -> f32 {
    let scale = s.image().width().max(s.image().height()) as f32 / 512.0;
    let contact = mien::face::LIP_CONTACT * s.face().fapu().mw;
    if neutral <= contact {
        (1.1 * neutral).max(scale)
    } else {
        scale
    }
}

/// `mm` presses the lips together on every face, including one that shows
/// its teeth and one whose lips are parted at rest, and `smile` keeps them
/// closed; neither is held back by the fold guard.
#[test]
fn mm_and_smile_close_the_lips_on_every_face() {
    let rig = &common::profiles().rig;
    let mut report = Vec::new();
    for (name, s) in &mouth_faces() {
        let neutral = lip_gap(s, &s.pose(rig, &FapVector::neutral()));
        let allowed = closed_gap(s, neutral);
        for (pose_name, faps) in [("mm", viseme("mm")), ("smile", expression("smile"))] {
            let pose = s.pose(rig, &faps);
            let gap = lip_gap(s, &pose);
            report.push(format!(
                "{name} {pose_name}: lip gap {neutral:.2} → {gap:.2} px (at most {allowed:.2})"
            ));
            assert!(
                gap <= allowed,
                "{name}: {pose_name} leaves the lips {gap:.2} px apart (drawn {neutral:.2})"
            );
            assert_eq!(
                pose.limited().scale,
                1.0,
                "{name}: {pose_name} held back by the fold guard"
            );
            assert!(
                mien::picture::mouth::opening(s.face(), pose.points()) <= 0.0,
                "{name}: {pose_name} opens the mouth"
            );
        }
    }
    eprintln!("{}", report.join("\n"));
}

/// `ah` opens the mouth more than `eh`, and `eh` more than `mm`, on every
/// face, none of them held back at amount 1.
#[test]
fn ah_opens_more_than_eh_and_eh_more_than_mm() {
    let rig = &common::profiles().rig;
    let mut report = Vec::new();
    for (name, s) in &mouth_faces() {
        let gaps: Vec<f32> = ["mm", "eh", "ah"]
            .iter()
            .map(|v| {
                let pose = s.pose(rig, &viseme(v));
                assert_eq!(pose.limited().scale, 1.0, "{name}: {v} held back by the fold guard");
                lip_gap(s, &pose)
            })
            .collect();
        report.push(format!(
            "{name}: mm {:.1}, eh {:.1}, ah {:.1} px",
            gaps[0], gaps[1], gaps[2]
        ));
        assert!(
            gaps[2] > gaps[1] && gaps[1] > gaps[0],
            "{name}: mm, eh, ah open {gaps:.1?} px"
        );
    }
    eprintln!("{}", report.join("\n"));
}

/// Lips closed over the teeth a photo shows meet in a shadow, not in a
/// dotted line of squeezed teeth: in `mm` and `smile` on the astronaut, no
/// pixel on the line where the lips meet is brighter than the middle of
/// her lower lip (the teeth she shows are far brighter), and the line is
/// darker than the lips beside it.
#[test]
fn closed_lips_meet_in_a_shadow_not_a_line_of_teeth() {
    let s = photo("astronaut");
    let l = s.face().landmarks();
    let lower_lip: Vec<Vec2> = [59, 60, 61, 62, 63, 64, 65, 66].map(|id| l.get(id)).to_vec();
    let lip = pixels_where(s.image(), |p| common::inside(p, &lower_lip));
    let mut lumas: Vec<f32> = lip.iter().map(|&(x, y)| luma(s.image().get_pixel(x, y).0)).collect();
    lumas.sort_by(f32::total_cmp);
    let lip_luma = lumas[lumas.len() / 2];
    for pose_name in ["mm", "smile"] {
        let faps = if pose_name == "mm" {
            viseme("mm")
        } else {
            expression("smile")
        };
        let (pose, img) = render(&s, &faps);
        let v = pose.vertices();
        let (upper, lower) = s.mesh().inner_lips();
        let seam: Vec<Vec2> = upper
            .iter()
            .zip(lower)
            .map(|(&a, &b)| (v[a as usize] + v[b as usize]) * 0.5)
            .collect();
        // The line's middle half (its ends run into the dark corners).
        let n = seam.len();
        let middle = &seam[n / 4..n - n / 4];
        let near = |p: Vec2, r: f32| middle.windows(2).any(|w| common::segment_distance(p, w[0], w[1]) <= r);
        let on = pixels_where(&img, |p| near(p, 0.7));
        assert!(!on.is_empty());
        let brightest = on.iter().map(|&(x, y)| luma(img.get_pixel(x, y).0)).fold(0.0, f32::max);
        let mean =
            |px: &[(u32, u32)]| px.iter().map(|&(x, y)| luma(img.get_pixel(x, y).0)).sum::<f32>() / px.len() as f32;
        let beside = pixels_where(&img, |p| !near(p, 2.5) && near(p, 4.0));
        eprintln!(
            "{pose_name}: seam brightest {brightest:.0}, seam mean {:.0}, beside {:.0}, lower lip median {lip_luma:.0}",
            mean(&on),
            mean(&beside)
        );
        assert!(
            brightest < lip_luma,
            "{pose_name}: a seam pixel at luma {brightest:.0}, the lip at {lip_luma:.0}"
        );
        assert!(
            mean(&on) < mean(&beside) - 10.0,
            "{pose_name}: the lips meet in no shadow"
        );
    }
}
