//! The landmark finder (`mien landmarks`, `--landmarks auto`): its mapping
//! tables against MediaPipe's published topology, its accuracy on public
//! photos (against dlib's points, kept in tests/photos/) and on drawings
//! with exact points, hard cases, determinism, and its errors.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use common::{fails, mien, root, stderr};
use glam::Vec2;
use image::{Rgba, RgbaImage};
use mien::face::finder::{self, mapping};

/// The edge sets of models/face_mesh_connections.py, by name.
fn topology() -> BTreeMap<String, BTreeSet<(usize, usize)>> {
    let text = std::fs::read_to_string(root().join("models/face_mesh_connections.py")).unwrap();
    let mut sets = BTreeMap::new();
    for block in text.split("\nFACEMESH_").skip(1) {
        let (name, rest) = block.split_once(" = ").unwrap();
        let Some(body) = rest.strip_prefix("frozenset([") else {
            continue;
        };
        let body = &body[..body.find("])").unwrap()];
        let nums: Vec<usize> = body
            .split(|c: char| !c.is_ascii_digit())
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        let edges = nums.chunks(2).map(|e| (e[0].min(e[1]), e[0].max(e[1]))).collect();
        sets.insert(format!("FACEMESH_{name}"), edges);
    }
    sets
}

#[test]
fn every_chain_is_a_path_through_its_edge_set() {
    let sets = topology();
    assert!(sets.len() >= 8, "{:?}", sets.keys());
    for chain in mapping::CHAINS {
        let edges = &sets[chain.edges];
        for w in chain.points.windows(2) {
            let e = (w[0].min(w[1]), w[0].max(w[1]));
            assert!(
                edges.contains(&e),
                "{}: {}–{} is not an edge of {}",
                chain.name,
                w[0],
                w[1],
                chain.edges
            );
        }
        // A side named in the chain is the side of its edge set.
        for side in ["RIGHT", "LEFT"] {
            if chain.edges.contains(side) {
                assert!(
                    chain.name.starts_with(&side.to_lowercase()),
                    "{} runs along {}",
                    chain.name,
                    chain.edges
                );
            }
        }
    }
    // The oval closes, and passes the chin and the forehead top.
    let oval = mapping::FACE_OVAL.points;
    assert_eq!(oval.first(), oval.last());
    assert_eq!(oval.len() - 1, sets["FACEMESH_FACE_OVAL"].len());
    assert!(oval.contains(&mapping::CHIN) && oval[0] == mapping::FOREHEAD);
}

/// Position of mesh point `k` along `chain`.
fn place(chain: &mapping::Chain, k: usize) -> usize {
    chain
        .points
        .iter()
        .position(|&c| c == k)
        .unwrap_or_else(|| panic!("{k} is not on the {}", chain.name))
}

fn assert_runs_in_order<T: Copy + Ord + std::fmt::Debug>(
    table: &[(T, usize)],
    runs: &[(&[T], &mapping::Chain, bool)],
    shared: &[(T, T)],
) {
    let mut of: BTreeMap<T, usize> = table.iter().copied().collect();
    for (id, same_as) in shared {
        of.insert(*id, of[same_as]);
    }
    for (ids, chain, along) in runs {
        let places: Vec<usize> = ids.iter().map(|id| place(chain, of[id])).collect();
        for w in places.windows(2) {
            let ordered = if *along { w[0] < w[1] } else { w[0] > w[1] };
            assert!(
                ordered,
                "{ids:?} must run {} the {}: places {places:?}",
                if *along { "along" } else { "against" },
                chain.name
            );
        }
    }
}

#[test]
fn every_table_entry_lies_on_its_contour_in_order() {
    assert_runs_in_order(&mapping::FDP_DIRECT, &mapping::FDP_ORDER, &mapping::FDP_SHARED);
    assert_runs_in_order(&mapping::IBUG_DIRECT, &mapping::IBUG_ORDER, &[]);
    // Every FDP ID has exactly one source; so has every iBUG index.
    let mut fdp: Vec<u8> = mapping::FDP_DIRECT.iter().map(|e| e.0).collect();
    fdp.extend(mapping::FDP_CHEEKS.iter().map(|e| e.0));
    fdp.extend(mapping::FDP_BROW_TIPS.iter().map(|e| e.0));
    fdp.extend(2..=16); // the visible outline
    fdp.extend(mapping::FDP_SHARED.iter().map(|e| e.0));
    fdp.extend([47, 48]); // the eyes' centroids
    fdp.sort();
    assert_eq!(fdp, (1..=66).collect::<Vec<u8>>());
    let mut ibug: Vec<usize> = mapping::IBUG_DIRECT.iter().map(|e| e.0).collect();
    ibug.extend(0..=16);
    ibug.sort();
    assert_eq!(ibug, (0..68).collect::<Vec<usize>>());
    // Right is right: each right-side point is on a right-side chain.
    for (id, k) in mapping::FDP_DIRECT {
        for chain in mapping::CHAINS.iter().filter(|c| c.points.contains(&k)) {
            let right = (17..=21).contains(&id) || (27..=32).contains(&id);
            let left = (22..=26).contains(&id) || (33..=38).contains(&id);
            assert!(
                !(right && chain.edges.contains("LEFT")),
                "FDP {id} (right) is mesh {k} on the {}",
                chain.name
            );
            assert!(
                !(left && chain.edges.contains("RIGHT")),
                "FDP {id} (left) is mesh {k} on the {}",
                chain.name
            );
        }
    }
}

fn load(path: &Path) -> RgbaImage {
    mien::load_image(path).unwrap()
}

fn read_pts(path: &Path) -> Vec<Vec2> {
    mien::face::parse_pts(&std::fs::read_to_string(path).unwrap(), path).unwrap()
}

/// Mean point error over the 68 points, in outer eye-corner distances of
/// the reference (the 300-W "inter-ocular" normalisation).
fn nme(found: &[Vec2], reference: &[Vec2]) -> f32 {
    assert_eq!(found.len(), reference.len());
    let span = reference[36].distance(reference[45]);
    found.iter().zip(reference).map(|(a, b)| a.distance(*b)).sum::<f32>() / (found.len() as f32 * span)
}

/// The largest face's iBUG points, found both ways: in as few views as it
/// takes (as `--landmarks auto` does) and in every view (as `mien
/// landmarks --all` does); the two agree within 1 % of the eye-corner
/// distance.
fn largest_ibug(img: &RgbaImage) -> Vec<Vec2> {
    let faces = finder::find_faces(img).unwrap();
    assert!(!faces.is_empty(), "no face found");
    let quick = finder::find_largest_face(img).unwrap().expect("the largest face");
    let (all, quick) = (
        mapping::to_ibug(&faces[0].mesh).to_vec(),
        mapping::to_ibug(&quick.mesh).to_vec(),
    );
    let apart = nme(&quick, &all);
    assert!(
        apart <= 0.01,
        "the quick search lands {:.2}% from the full one",
        apart * 100.0
    );
    quick
}

fn photo(name: &str) -> (RgbaImage, Vec<Vec2>) {
    let dir = root().join("tests/photos");
    (
        load(&dir.join(format!("{name}.jpg"))),
        read_pts(&dir.join(format!("{name}.pts"))),
    )
}

#[test]
fn photos_within_4_percent_of_dlib() {
    for name in ["astronaut", "grace_hopper"] {
        let (img, reference) = photo(name);
        let e = nme(&largest_ibug(&img), &reference);
        println!("{name}: {:.2}% of the eye-corner distance", e * 100.0);
        assert!(e <= 0.04, "{name}: mean error {:.2}%", e * 100.0);
    }
}

/// The picture turned by `deg` about its centre (bilinear, grey outside)
/// and the map of its points.
fn turned(img: &RgbaImage, deg: f32) -> (RgbaImage, impl Fn(Vec2) -> Vec2) {
    let c = Vec2::new(img.width() as f32, img.height() as f32) / 2.0;
    let (s, co) = deg.to_radians().sin_cos();
    let fwd = move |p: Vec2| {
        let d = p - c;
        c + Vec2::new(co * d.x - s * d.y, s * d.x + co * d.y)
    };
    let back = move |q: Vec2| {
        let d = q - c;
        c + Vec2::new(co * d.x + s * d.y, -s * d.x + co * d.y)
    };
    let out = RgbaImage::from_fn(img.width(), img.height(), |x, y| {
        let p = back(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)) - 0.5;
        let (x0, y0) = (p.x.floor(), p.y.floor());
        let (fx, fy) = (p.x - x0, p.y - y0);
        let at = |xi: f32, yi: f32| {
            if xi < 0.0 || yi < 0.0 || xi >= img.width() as f32 || yi >= img.height() as f32 {
                [128.0, 128.0, 128.0]
            } else {
                let q = img.get_pixel(xi as u32, yi as u32).0;
                [q[0] as f32, q[1] as f32, q[2] as f32]
            }
        };
        let (a, b, cc, d) = (at(x0, y0), at(x0 + 1.0, y0), at(x0, y0 + 1.0), at(x0 + 1.0, y0 + 1.0));
        let v: [f32; 3] = std::array::from_fn(|i| {
            let top = a[i] + (b[i] - a[i]) * fx;
            let bottom = cc[i] + (d[i] - cc[i]) * fx;
            top + (bottom - top) * fy
        });
        Rgba([v[0].round() as u8, v[1].round() as u8, v[2].round() as u8, 255])
    });
    (out, fwd)
}

#[test]
fn small_tilted_and_upside_down_faces_within_6_percent() {
    let (img, reference) = photo("astronaut");
    // Small: the 512 px photo (a face about 160 px wide) in a 1024 px picture.
    let mut big = RgbaImage::from_pixel(1024, 1024, Rgba([128, 128, 128, 255]));
    image::imageops::overlay(&mut big, &img, 420, 380);
    let shifted: Vec<Vec2> = reference.iter().map(|p| *p + Vec2::new(420.0, 380.0)).collect();
    let mut cases = vec![("small", nme(&largest_ibug(&big), &shifted))];
    for deg in [30.0, -30.0, 90.0, 180.0] {
        let (t, map) = turned(&img, deg);
        let moved: Vec<Vec2> = reference.iter().map(|&p| map(p)).collect();
        cases.push((
            if deg == 180.0 { "upside down" } else { "turned" },
            nme(&largest_ibug(&t), &moved),
        ));
    }
    for (what, e) in &cases {
        println!("{what}: {:.2}%", e * 100.0);
    }
    assert!(cases.iter().all(|c| c.1 <= 0.06), "{cases:?}");
}

#[test]
fn several_faces_are_all_found_largest_first() {
    let (a, ra) = photo("astronaut");
    let (g, rg) = photo("grace_hopper");
    let mut both = RgbaImage::from_pixel(1100, 640, Rgba([200, 200, 200, 255]));
    image::imageops::overlay(&mut both, &a, 0, 40);
    image::imageops::overlay(&mut both, &g, 560, 0);
    let faces = finder::find_faces(&both).unwrap();
    assert_eq!(
        faces.len(),
        2,
        "{:?}",
        faces.iter().map(|f| f.eye_span()).collect::<Vec<_>>()
    );
    let ra: Vec<Vec2> = ra.iter().map(|p| *p + Vec2::new(0.0, 40.0)).collect();
    let rg: Vec<Vec2> = rg.iter().map(|p| *p + Vec2::new(560.0, 0.0)).collect();
    // Grace Hopper's face is the larger.
    assert!(nme(&mapping::to_ibug(&faces[0].mesh), &rg) <= 0.04);
    assert!(nme(&mapping::to_ibug(&faces[1].mesh), &ra) <= 0.04);
    // `mien landmarks --all` writes both, largest first; without it, one.
    let d = tmp("all");
    let picture = d.join("both.png");
    both.save(&picture).unwrap();
    let out = d.join("faces.pts");
    let o = landmarks(&picture, &out, &["--all"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(nme(&read_pts(&out), &rg) <= 0.04);
    assert!(nme(&read_pts(&d.join("faces-2.pts")), &ra) <= 0.04);
    assert!(!d.join("faces-3.pts").exists());
    let one = d.join("one.json");
    let o = landmarks(&picture, &one, &[]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("--all looks for every face"));
    assert!(one.exists() && !d.join("one-2.json").exists());
    // The largest face alone (as --landmarks auto finds it) is the same face.
    let largest = finder::find_largest_face(&both).unwrap().unwrap();
    assert!(nme(&mapping::to_ibug(&largest.mesh), &rg) <= 0.04);
}

/// A drawing's exact points in iBUG's layout, the brows along their
/// centre line (where iBUG's annotators, and so dlib, put them; the
/// sample's 66 points trace both brow edges).
fn drawn_ibug(exact: &mien::face::Landmarks) -> Vec<Vec2> {
    let mut r = common::ibug_from(exact, 0.0);
    let p = |id: u8| exact.get(id);
    let mid = |a: Vec2, b: Vec2| (a + b) / 2.0;
    for (first, [tip, upper_mid, upper_inner, lower_inner, lower_mid], outward) in
        [(17, [17u8, 18, 19, 20, 21], false), (22, [22, 23, 24, 25, 26], true)]
    {
        let (o, m, i) = (
            p(tip),
            mid(p(upper_mid), p(lower_mid)),
            mid(p(upper_inner), p(lower_inner)),
        );
        let line = [o, mid(o, m), m, mid(m, i), i];
        for k in 0..5 {
            r[first + k] = if outward { line[4 - k] } else { line[k] };
        }
    }
    r
}

#[test]
fn drawn_faces_within_6_percent_of_their_exact_points() {
    let mut drawings = vec![("sample", mien::sample::draw(), mien::sample::landmarks())];
    for s in mien::cartoons::Style::ALL {
        drawings.push((s.name(), mien::cartoons::draw(s), mien::cartoons::landmarks(s)));
    }
    for (name, img, exact) in drawings {
        let reference = drawn_ibug(&exact);
        let faces = finder::find_faces(&img).unwrap();
        assert_eq!(faces.len(), 1, "{name}");
        let e = nme(&mapping::to_ibug(&faces[0].mesh), &reference);
        // mien's own 66 points, against the exact ones the drawing was made from.
        let fdp = mapping::to_fdp(&faces[0].mesh);
        let span = exact.get(27).distance(exact.get(36));
        let e66 = (1..=66u8).map(|id| fdp.get(id).distance(exact.get(id))).sum::<f32>() / (66.0 * span);
        println!("{name}: iBUG 68 {:.2}%, mien 66 {:.2}%", e * 100.0, e66 * 100.0);
        assert!(e <= 0.06, "{name}: {:.2}%", e * 100.0);
        // The points pass mien's own checks.
        mien::face::Face::new(fdp, img.width(), img.height(), Path::new(name)).unwrap();
    }
}

#[test]
fn the_finder_is_deterministic_on_any_thread_count() {
    let (img, _) = photo("grace_hopper");
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| finder::find_faces(&img).unwrap())
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(1));
}

/// Runs `mien landmarks --face FACE -o OUT EXTRA…`.
fn landmarks(face: &Path, out: &Path, extra: &[&str]) -> common::Output {
    let mut args = vec![
        "landmarks",
        "--face",
        face.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    mien(&args)
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mien-finder-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn auto_renders_what_the_written_file_renders() {
    let d = tmp("auto");
    let face = root().join("tests/photos/astronaut.jpg");
    let face = face.to_str().unwrap();
    let json = d.join("a.json");
    let pts = d.join("a.pts");
    for out in [&json, &pts] {
        let o = mien(&["landmarks", "--face", face, "-o", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let again = d.join("again.json");
    let o = common::Command::new(common::bin())
        .args(["landmarks", "--face", face, "-o", again.to_str().unwrap()])
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(&json).unwrap(),
        std::fs::read(&again).unwrap(),
        "same bytes on 1 thread"
    );
    let still = |landmarks: &str, out: &str| {
        let out = d.join(out);
        let o = mien(&[
            "still",
            "--face",
            face,
            "--landmarks",
            landmarks,
            "--profile",
            "smile",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(out).unwrap()
    };
    let auto = still("auto", "auto.png");
    assert_eq!(auto, still(json.to_str().unwrap(), "file.png"));
    // --landmarks left out means auto.
    let o = mien(&[
        "still",
        "--face",
        face,
        "--profile",
        "smile",
        "-o",
        d.join("default.png").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(auto, std::fs::read(d.join("default.png")).unwrap());
    // The .pts file imports to a face mien accepts.
    let o = mien(&[
        "inspect",
        "--face",
        face,
        "--landmarks",
        pts.to_str().unwrap(),
        "-o",
        d.join("i.png").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Only the two derived points (irises) in the JSON.
    let text = std::fs::read_to_string(&json).unwrap();
    assert_eq!(text.matches("\"derived\": true").count(), 2, "{text}");
}

#[test]
fn a_timeline_may_ask_for_auto_or_leave_landmarks_out() {
    let d = tmp("timeline");
    let face = root().join("faces/sample.png");
    for (name, line) in [("auto.toml", "landmarks = \"auto\"\n"), ("none.toml", "")] {
        let tl = d.join(name);
        std::fs::write(
            &tl,
            format!(
                "face = {:?}\n{line}fps = 10\nduration = 0.5\n[[keys]]\nat = 0.2\nexpression = \"smile\"\n",
                face
            ),
        )
        .unwrap();
        let o = mien(&["render", tl.to_str().unwrap(), "--check"]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
}

#[test]
fn no_face_and_corrupt_pictures_are_errors_that_write_nothing() {
    let d = tmp("errors");
    let blank = d.join("blank.png");
    RgbaImage::from_fn(320, 240, |x, y| Rgba([(x / 2) as u8, (y / 2) as u8, 90, 255]))
        .save(&blank)
        .unwrap();
    let out = d.join("points.json");
    fails(
        &[
            "landmarks",
            "--face",
            blank.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ],
        &out,
        &["no face found", "blank.png", "mien inspect"],
    );
    // An existing output stays as it was.
    std::fs::write(&out, "keep me").unwrap();
    let o = mien(&[
        "landmarks",
        "--face",
        blank.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    let corrupt = d.join("corrupt.png");
    let mut bytes = std::fs::read(root().join("faces/sample.png")).unwrap();
    bytes.truncate(bytes.len() / 3);
    std::fs::write(&corrupt, bytes).unwrap();
    let out2 = d.join("c.json");
    fails(
        &[
            "landmarks",
            "--face",
            corrupt.to_str().unwrap(),
            "-o",
            out2.to_str().unwrap(),
        ],
        &out2,
        &["corrupt.png"],
    );
    let o = mien(&[
        "still",
        "--face",
        blank.to_str().unwrap(),
        "--landmarks",
        "auto",
        "--profile",
        "smile",
        "-o",
        d.join("s.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no face found"), "{}", stderr(&o));
    assert!(!d.join("s.png").exists());
    // An unknown output kind is refused before any work.
    fails(
        &[
            "landmarks",
            "--face",
            blank.to_str().unwrap(),
            "-o",
            d.join("p.txt").to_str().unwrap(),
        ],
        &d.join("p.txt"),
        &[".json", ".pts"],
    );
    let names: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 3, "only the inputs and the kept file: {names:?}");
}

#[test]
fn models_carry_their_licence_and_provenance() {
    use sha2::Digest;
    let models = root().join("models");
    let licence = std::fs::read_to_string(models.join("LICENSE")).unwrap();
    assert!(licence.contains("Apache License") && licence.contains("Version 2.0"));
    let note = std::fs::read_to_string(models.join("PROVENANCE.md")).unwrap();
    assert!(note.contains("mediapipe==0.10.21"));
    for name in ["face_detection_short_range.onnx", "face_landmark.onnx"] {
        let bytes = std::fs::read(models.join(name)).unwrap();
        let sha = sha2::Sha256::digest(&bytes);
        let hex: String = sha.iter().map(|b| format!("{b:02x}")).collect();
        assert!(note.contains(&hex), "PROVENANCE.md lacks {name}'s sha256 {hex}");
    }
    assert!(root().join("tools/mediapipe-to-onnx.py").exists());
}
