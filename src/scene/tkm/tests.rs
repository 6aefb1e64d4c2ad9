use super::super::dds::tests::{book_assets, fourcc_file};
use super::*;

/// One mesh part to write: texture names per material, (position, uv) per vertex,
/// triangles as stored (1-based).
#[derive(Clone)]
pub(crate) struct PartSpec {
    pub materials: Vec<[&'static str; 5]>,
    pub vertices: Vec<([f32; 3], [f32; 2])>,
    pub index_size: u8,
    pub triangles: Vec<Vec<[u32; 3]>>,
}

pub(crate) fn tkm_file(flat: bool, parts: &[PartSpec]) -> Vec<u8> {
    let mut f = vec![TKM_VERSION, flat as u8];
    f.extend_from_slice(&(parts.len() as u16).to_le_bytes());
    for part in parts {
        f.extend_from_slice(&(part.materials.len() as u32).to_le_bytes());
        f.extend_from_slice(&(part.vertices.len() as u32).to_le_bytes());
        f.extend_from_slice(&[part.index_size, 0, 0, 0]);
        for names in &part.materials {
            for name in names {
                f.extend_from_slice(&(name.len() as u32).to_le_bytes());
                if !name.is_empty() {
                    f.extend_from_slice(name.as_bytes());
                    f.push(0);
                }
            }
        }
        for (pos, uv) in &part.vertices {
            let floats = [pos[0], pos[1], pos[2], 0.0, 0.0, 1.0, uv[0], uv[1], 1.0, 0.0, 0.0, 0.0];
            floats.iter().for_each(|v| f.extend_from_slice(&v.to_le_bytes()));
            [0i16, -1, -1, -1].iter().for_each(|v| f.extend_from_slice(&v.to_le_bytes()));
        }
        for list in &part.triangles {
            f.extend_from_slice(&(list.len() as i32).to_le_bytes());
            for &i in list.iter().flatten() {
                if part.index_size == 2 {
                    f.extend_from_slice(&(i as u16).to_le_bytes());
                } else {
                    f.extend_from_slice(&i.to_le_bytes());
                }
            }
        }
    }
    f
}

/// A unit quad in the book's left-handed world, facing its camera at -Z: clockwise seen
/// from there (Direct3D front face), UV origin top-left.
pub(crate) fn book_quad(names: [&'static str; 5], index_size: u8) -> PartSpec {
    PartSpec {
        materials: vec![names],
        vertices: vec![
            ([0., 0., 0.], [0., 1.]),
            ([0., 1., 0.], [0., 0.]),
            ([1., 1., 0.], [1., 0.]),
            ([1., 0., 0.], [1., 1.]),
        ],
        index_size,
        triangles: vec![vec![[1, 2, 3], [1, 3, 4]]],
    }
}

fn p() -> &'static Path {
    Path::new("t.tkm")
}

fn err(bytes: &[u8]) -> String {
    match parse_tkm(bytes, p()) {
        Err(Error::Invalid { msg, .. }) => msg,
        other => panic!("expected Invalid, got {other:?}"),
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

fn temp_dir(test: &str) -> PathBuf {
    crate::testdata::scratch_dir(&format!("tkm-{test}"))
}

#[test]
fn book_models_parse_to_their_last_byte() {
    let Some(dir) = book_assets("book_models_parse_to_their_last_byte") else { return };
    // (file, parts, vertices, triangles, flat) — monster and human as measured here.
    type Expect<'a> = (&'a str, usize, Option<usize>, Option<usize>, bool);
    let expect: [Expect; 5] = [
        ("lantern.tkm", 1, Some(4620), Some(1540), true),
        ("Shield.tkm", 1, Some(2463), Some(2226), false),
        ("monster.tkm", 1, None, None, false),
        ("human.tkm", 1, None, None, false),
        ("bg/bg.tkm", 32, None, Some(46552), false),
    ];
    for (name, parts, vertices, triangles, flat) in expect {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let raw = parse_tkm(&bytes, &dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(raw.trailing_bytes, 0, "{name} parses to its last byte");
        let v: usize = raw.parts.iter().map(|p| p.vertices.len()).sum();
        let t: usize = raw.parts.iter().flat_map(|p| &p.triangles).map(Vec::len).sum();
        let m: usize = raw.parts.iter().map(|p| p.materials.len()).sum();
        eprintln!(
            "{name}: {} parts, {m} materials, {v} vertices, {t} triangles, flat {}",
            raw.parts.len(),
            raw.flat_shading
        );
        assert!(raw.parts.len() >= parts.min(1), "{name}");
        if parts > 1 {
            assert_eq!(raw.parts.len(), parts, "{name}");
        }
        if let Some(n) = vertices {
            assert_eq!(v, n, "{name} vertices");
        }
        if let Some(n) = triangles {
            assert_eq!(t, n, "{name} triangles");
        }
        if name == "lantern.tkm" {
            assert_eq!(raw.parts.len(), 1);
        }
        assert_eq!(raw.flat_shading, flat, "{name} flat flag");
    }
}

#[test]
fn book_models_load_with_textures_and_finite_frames() {
    let Some(dir) = book_assets("book_models_load_with_textures_and_finite_frames") else { return };
    for name in ["lantern.tkm", "Shield.tkm", "monster.tkm", "human.tkm", "bg/bg.tkm"] {
        let start = std::time::Instant::now();
        let model = load_tkm(&dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let slots = |f: fn(&Material) -> bool| model.materials.iter().filter(|m| f(m)).count();
        eprintln!(
            "{name}: loaded in {ms:.1} ms: {} meshes, textures albedo {}/{n} normal {}/{n} metallic-smooth {}/{n}, {} warnings",
            model.meshes.len(),
            slots(|m| m.albedo.is_some()),
            slots(|m| m.normal.is_some()),
            slots(|m| m.metallic_smooth.is_some()),
            model.warnings.len(),
            n = model.materials.len()
        );
        for w in &model.warnings {
            eprintln!("  warning: {w}");
        }
        assert_eq!(model.parts.len(), model.meshes.len());
        for mesh in &model.meshes {
            assert_eq!(mesh.indices.len() % 3, 0);
            assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.vertices.len()), "{}", mesh.name);
            for v in &mesh.vertices {
                for a in [v.normal, v.tangent, v.binormal] {
                    assert!(a.is_finite() && (a.length() - 1.0).abs() < 1e-4, "{}: {v:?}", mesh.name);
                }
            }
        }
        match name {
            "lantern.tkm" | "Shield.tkm" => {
                assert!(model.warnings.is_empty(), "{:?}", model.warnings);
                let m = &model.materials[0];
                assert!(m.albedo.is_some() && m.normal.is_some() && m.metallic_smooth.is_some());
            }
            "human.tkm" => assert!(model.materials.iter().all(|m| m.albedo.is_none() && m.normal.is_none())),
            "monster.tkm" => {
                assert!(model.materials.iter().all(|m| m.albedo.is_none()));
                assert!(model.warnings.iter().any(|w| w.contains("monster.tkm") && w.contains("not found")));
            }
            _ => {}
        }
    }
}

/// The converted frames against the book's construction written out here from
/// book-assets/README.md (per triangle, unit dP/du and dP/dv from positions and UVs, summed
/// per vertex and normalized), in f32 as the book's C++ computes it, in the book's own
/// world, then mirrored: not through `tangents::rebuild`, which the conversion itself uses.
#[test]
fn book_lantern_conversion_is_the_mirror_of_the_books_own_frames() {
    let Some(dir) = book_assets("book_lantern_conversion_is_the_mirror_of_the_books_own_frames") else { return };
    for name in ["lantern.tkm", "Shield.tkm"] {
        let raw = parse_tkm(&std::fs::read(dir.join(name)).unwrap(), p()).unwrap();
        let (meshes, _, _) = build_meshes(&raw, name);
        let part = &raw.parts[0];
        let pos: Vec<Vec3> = part.vertices.iter().map(|v| v.position).collect();
        let tris: Vec<[u32; 3]> = part.triangles.iter().flatten().copied().collect();
        let (mut tsum, mut bsum) = (vec![Vec3::ZERO; pos.len()], vec![Vec3::ZERO; pos.len()]);
        for t in &tris {
            let [a, b, c] = t.map(|i| i as usize);
            let (e1, e2) = (pos[b] - pos[a], pos[c] - pos[a]);
            let [ua, ub, uc] = [a, b, c].map(|i| part.vertices[i].uv);
            let (d1, d2) = (ub - ua, uc - ua);
            let det = d1.x * d2.y - d2.x * d1.y;
            if det == 0.0 {
                continue;
            }
            let tangent = ((e1 * d2.y - e2 * d1.y) / det).normalize_or_zero();
            let binormal = ((e2 * d1.x - e1 * d2.x) / det).normalize_or_zero();
            for i in [a, b, c] {
                tsum[i] += tangent;
                bsum[i] += binormal;
            }
        }
        let mesh = &meshes[0];
        let mirror = |v: Vec3| model_to_world(v.normalize());
        let mut made_up = 0;
        for (i, v) in mesh.vertices.iter().enumerate() {
            assert_eq!(v.position, model_to_world(part.vertices[i].position));
            let usable = |s: Vec3| s.length() > 1e-6 && s.normalize().cross(v.normal).length_squared() > 1e-12;
            if usable(tsum[i]) && usable(bsum[i]) {
                assert!(close(v.tangent, mirror(tsum[i])), "{name} vertex {i}: tangent {:?}, book {:?}", v.tangent, mirror(tsum[i]));
                assert!(close(v.binormal, mirror(bsum[i])), "{name} vertex {i}: binormal {:?}, book {:?}", v.binormal, mirror(bsum[i]));
            } else {
                // Degenerate UVs: the book has no frame here; kagami makes one up with
                // its own handedness.
                assert!(close(v.tangent.cross(v.binormal), -v.normal), "{name} vertex {i}: {v:?}");
                made_up += 1;
            }
        }
        eprintln!("{name}: {made_up} of {} vertices with made-up tangent frames (degenerate UVs)", mesh.vertices.len());
        assert!(made_up * 100 < mesh.vertices.len(), "{name}: {made_up} made-up frames");
        // Winding reversed: (a, b, c) stored becomes (a, c, b).
        assert_eq!(&mesh.indices[..3], &[tris[0][0], tris[0][2], tris[0][1]]);
    }
}

#[test]
fn converted_quad_faces_plus_z_counter_clockwise_and_normal_maps_mirror() {
    let bytes = tkm_file(false, &[book_quad(["", "", "", "", ""], 2)]);
    let raw = parse_tkm(&bytes, p()).unwrap();
    let (meshes, owners, warnings) = build_meshes(&raw, "quad");
    assert!(warnings.is_empty() && owners == [(0, 0)]);
    let m = &meshes[0];
    // The book's quad faces its -Z; in kagami's world that is model_to_world(-Z) = -Y.
    let (normal, tangent, binormal) = (model_to_world(-Vec3::Z), model_to_world(Vec3::X), model_to_world(-Vec3::Y));
    for t in m.indices.chunks(3) {
        let [a, b, c] = [0, 1, 2].map(|k| m.vertices[t[k] as usize].position);
        let n = (b - a).cross(c - a);
        assert!(n.dot(normal) > 0.0, "counter-clockwise seen from the side the face points to");
    }
    for v in &m.vertices {
        assert!(close(v.normal, normal) && close(v.tangent, tangent) && close(v.binormal, binormal), "{v:?}");
        // A normal-map texel (x, y, z) in the book's world and in kagami's.
        let map = Vec3::new(0.5, 0.3, 0.8);
        let book = Vec3::X * map.x + -Vec3::Y * map.y + -Vec3::Z * map.z; // T, B, N in the book's world
        let ours = v.tangent * map.x + v.binormal * map.y + v.normal * map.z;
        assert!(close(ours, model_to_world(book)));
        assert!(close(v.tangent.cross(v.binormal), -v.normal), "documented handedness");
    }
}

#[test]
fn malformed_files_name_what_is_wrong() {
    let good = tkm_file(true, &[book_quad(["a.png", "", "", "", ""], 4)]);
    assert!(parse_tkm(&good, p()).is_ok());
    let mut bad = good.clone();
    bad[0] = 101;
    assert_eq!(err(&bad), "TKM version 101, expected 100");
    assert!(err(&good[..2]).contains("header"));
    let m = err(&good[..good.len() - 5]);
    assert!(m.contains("mesh part 0 material 0: 2 triangles of 4-byte indices: needs 24 bytes"), "{m}");
    // Vertex count far past the file: refused before allocating.
    let mut huge = good.clone();
    huge[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    let m = err(&huge);
    assert!(m.contains("mesh part 0: 4294967295 vertices of 56 bytes: needs 240518168520 bytes"), "{m}");
    let mut huge = good.clone();
    huge[4..8].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(err(&huge).contains("4294967295 materials"));
    let mut huge = good.clone();
    huge[2..4].copy_from_slice(&u16::MAX.to_le_bytes());
    assert!(err(&huge).contains("65535 mesh parts"));
    let mut bad = good.clone();
    bad[12] = 3;
    assert_eq!(err(&bad), "mesh part 0: index size 3, expected 2 or 4");
    // Name: length 5 at offset 16, "a.png" then NUL at 25.
    let mut bad = good.clone();
    bad[25] = b'x';
    assert!(err(&bad).contains("albedo name: not NUL-terminated"));
    let mut bad = good.clone();
    bad[16..20].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
    assert!(err(&bad).contains("mesh part 0 material 0 albedo name: needs 4294967281 bytes"));
    // Vertices start after 5 names: 16 + (4 + 5 + 1) + 4 * 4 = 42.
    let vertex = |v: usize, field: usize| 42 + 56 * v + 4 * field;
    let mut bad = good.clone();
    bad[vertex(2, 1)..vertex(2, 1) + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(err(&bad), "mesh part 0 vertex 2: position [1, NaN, 0] is not finite");
    let mut bad = good.clone();
    bad[vertex(3, 7)..vertex(3, 7) + 4].copy_from_slice(&f32::INFINITY.to_le_bytes());
    assert!(err(&bad).contains("vertex 3: UV"));
    let indices = 42 + 56 * 4;
    let mut bad = good.clone();
    bad[indices..indices + 4].copy_from_slice(&(-1i32).to_le_bytes());
    assert!(err(&bad).contains("polygon count -1 is negative"));
    let mut bad = good.clone();
    bad[indices + 4..indices + 8].copy_from_slice(&0u32.to_le_bytes());
    assert_eq!(err(&bad), "mesh part 0 material 0 triangle 0: index 0 is outside 1..=4 (indices are 1-based)");
    let mut bad = good.clone();
    bad[indices + 20..indices + 24].copy_from_slice(&5u32.to_le_bytes());
    assert!(err(&bad).contains("triangle 1: index 5 is outside 1..=4"));
    let mut long = good.clone();
    long.push(0);
    assert_eq!(parse_tkm(&long, p()).unwrap().trailing_bytes, 1);
}

#[test]
fn several_materials_split_a_part_into_compact_meshes() {
    let mut part = book_quad(["", "", "", "", ""], 2);
    part.materials.push(["", "", "", "", ""]);
    part.materials.push(["", "", "", "", ""]);
    part.triangles = vec![vec![[1, 2, 3]], vec![], vec![[1, 3, 4]]];
    let raw = parse_tkm(&tkm_file(false, &[part]), p()).unwrap();
    let (meshes, owners, warnings) = build_meshes(&raw, "split");
    assert_eq!(owners, [(0, 0), (0, 2)]);
    assert_eq!(warnings, ["split: mesh part 0 material 1 has no triangles; skipped"]);
    assert_eq!(meshes[1].vertices.len(), 3);
    assert_eq!(meshes[1].indices, [0, 1, 2]);
    assert_eq!(meshes[1].vertices[1].position, model_to_world(Vec3::new(1., 0., 0.)), "reversed: (1,3,4) -> (1,4,3)");
}

#[test]
fn textures_are_found_case_insensitively_shared_and_missing_ones_warned_once() {
    let dir = temp_dir("textures");
    let red = [0x00u8, 0xF8, 0x00, 0xF8, 0, 0, 0, 0];
    std::fs::write(dir.join("SHARED.DDS"), fourcc_file(b"DXT1", 4, 4, 1, &red)).unwrap();
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("sub/n.dds"), fourcc_file(b"DXT1", 4, 4, 1, &red)).unwrap();
    std::fs::write(dir.join("broken.dds"), b"DDS nonsense").unwrap();
    let mut part = book_quad(["shared.png", "sub\\N.tga", "missing.png", "", ""], 2);
    part.materials.push(["Shared.PNG", "shared.tga", "missing.png", "", ""]);
    part.materials.push(["broken.png", "", "noext", "", ""]);
    part.triangles = vec![vec![[1, 2, 3]], vec![[1, 3, 4]], vec![[1, 2, 4]]];
    let path = dir.join("model.tkm");
    std::fs::write(&path, tkm_file(false, &[part])).unwrap();
    let model = load_tkm(&path).unwrap();
    let [a, b, c] = [0, 1, 2].map(|i| &model.materials[i]);
    let (a_albedo, b_albedo) = (a.albedo.as_ref().unwrap(), b.albedo.as_ref().unwrap());
    assert!(Arc::ptr_eq(a_albedo, b_albedo), "one load for one file and usage");
    assert_eq!(a_albedo.usage, TextureUsage::Color);
    assert_eq!(a.normal.as_ref().unwrap().usage, TextureUsage::Data);
    assert_eq!(b.normal.as_ref().unwrap().usage, TextureUsage::Data, "shared.tga -> SHARED.DDS as data");
    assert!(a.metallic_smooth.is_none() && c.albedo.is_none() && c.metallic_smooth.is_none());
    assert_eq!(model.warnings.len(), 3, "{:#?}", model.warnings);
    let w = model.warnings.join("\n");
    assert!(
        w.contains("missing.dds not found (named 'missing.png')")
            && w.contains("mesh part 0 material 0 specular (metallic-smooth) map (and 1 more slots)"),
        "{w}"
    );
    assert!(w.contains("broken.dds could not be loaded") && w.contains("shorter than the 128-byte DDS header"), "{w}");
    assert!(w.contains("noext.dds not found") && w.starts_with("model.tkm: "), "{w}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn flat_flag_keeps_face_normals_at_shared_positions() {
    // Two triangles meeting at 45° along x = 0, edge vertices duplicated. In kagami's
    // world (model_to_world) their normals are -Y and (-1, -1, 0)/√2: dot > 0, so they
    // are averaged.
    let vertices = vec![
        ([0., 0., 0.], [0., 0.]),
        ([0., 1., 0.], [0., 1.]),
        ([1., 1., 0.], [1., 1.]),
        ([0., 0., 0.], [0., 0.]),
        ([0., 1., 0.], [0., 1.]),
        ([1., 0., -1.], [1., 1.]),
    ];
    let part = PartSpec {
        materials: vec![["", "", "", "", ""]],
        vertices,
        index_size: 2,
        triangles: vec![vec![[1, 2, 3], [4, 5, 6]]],
    };
    let normal0 = |flat| {
        build_meshes(&parse_tkm(&tkm_file(flat, std::slice::from_ref(&part)), p()).unwrap(), "f").0[0].vertices[0]
            .normal
    };
    let (flat, smooth) = (normal0(true), normal0(false));
    assert!(close(flat, -Vec3::Y), "{flat}");
    assert!(close(smooth, (-Vec3::Y + Vec3::new(-1., -1., 0.).normalize()).normalize()), "{smooth}");
}

#[test]
fn read_failures_are_io_errors() {
    assert!(matches!(load_tkm(Path::new("/nonexistent/m.tkm")), Err(Error::Io { .. })));
}
