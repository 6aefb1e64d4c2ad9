use super::testgen::{self, Form};
use super::*;
use crate::scene::Texture;
use glam::Quat;
use serde_json::{json, Value};

/// Float comparisons of values computed in f32 by two equivalent routes.
const EPS: f32 = 1e-5;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kagami-gltf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

type TextureKey = (String, u32, u32, TextureUsage, Vec<Vec<u8>>);

fn texture_key(t: &Option<Arc<Texture>>) -> Option<TextureKey> {
    t.as_ref().map(|t| (t.name.clone(), t.width, t.height, t.usage, t.levels.clone()))
}

use crate::scene::TextureUsage;
use std::sync::Arc;

/// Everything a scene holds, in a comparable form.
fn summary(s: &GltfScene) -> String {
    let mut out = String::new();
    for m in &s.meshes {
        out += &format!("{} {:?} {:?}\n", m.name, m.vertices, m.indices);
    }
    for (m, e) in s.materials.iter().zip(&s.extras) {
        out += &format!(
            "{} {:?} {:?} {:?} {:?} {} {} {} {:?}\n",
            m.name,
            texture_key(&m.albedo),
            texture_key(&m.normal),
            texture_key(&m.metallic_smooth),
            m.albedo_factor,
            m.metallic_factor,
            m.smoothness_factor,
            e.normal_scale,
            (texture_key(&e.occlusion), e.occlusion_strength, texture_key(&e.emissive), e.emissive_factor, e.samplers)
        );
    }
    for i in &s.instances {
        out += &format!("{} {} {:?}\n", i.mesh, i.material, i.model_to_world);
    }
    out + &format!("{:?} {:?} {:?}", s.cameras, s.lights, s.bounds)
}

fn load_glb_edited(edit: impl Fn(&mut Value, &mut Vec<u8>)) -> Result<GltfScene> {
    let (mut json, mut bin) = testgen::build(Form::Glb);
    edit(&mut json, &mut bin);
    load_gltf_slice(&testgen::glb(&json, &bin), Path::new("/nonexistent"), Path::new("edited.glb"))
}

fn invalid_msg(r: Result<GltfScene>) -> String {
    match r {
        Err(Error::Invalid { path, msg }) => {
            assert_eq!(path, Path::new("edited.glb"));
            msg
        }
        Err(e) => panic!("expected Error::Invalid, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

/// Byte offset in the binary buffer of accessor `a` (its view's offset plus its own).
fn accessor_offset(json: &Value, a: usize) -> usize {
    let acc = &json["accessors"][a];
    let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    (view["byteOffset"].as_u64().unwrap() + acc["byteOffset"].as_u64().unwrap_or(0)) as usize
}

fn put_f32(bin: &mut [u8], at: usize, v: f32) {
    bin[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn three_forms_load_identically() {
    let dir = temp_dir("forms");
    let paths = testgen::write_test_scenes(&dir).unwrap();
    let scenes: Vec<GltfScene> = paths.iter().map(|p| load_gltf(p).unwrap()).collect();
    let first = summary(&scenes[0]);
    for (p, s) in paths.iter().zip(&scenes).skip(1) {
        assert!(summary(s) == first, "{} differs from {}", p.display(), paths[0].display());
    }
    assert_eq!(scenes[0].meshes.len(), 4);
    assert_eq!(scenes[0].materials.len(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn quad_is_textured_and_normal_mapped() {
    let s = load_gltf_slice(&testgen::glb_bytes(), Path::new(""), Path::new("t.glb")).unwrap();
    let quad = &s.meshes[0];
    assert_eq!(quad.indices, vec![0, 1, 2, 0, 2, 3]);
    for v in &quad.vertices {
        assert!(v.normal.abs_diff_eq(Vec3::Z, EPS));
        assert!(v.tangent.abs_diff_eq(Vec3::X, EPS), "tangent {}", v.tangent);
        // Up the image (green of an OpenGL-style map) is +Y here: v grows downwards.
        assert!(v.binormal.abs_diff_eq(Vec3::Y, EPS), "binormal {}", v.binormal);
    }
    let m = &s.materials[0];
    assert_eq!(m.albedo.as_ref().unwrap().usage, TextureUsage::Color);
    assert_eq!(m.normal.as_ref().unwrap().usage, TextureUsage::Data);
    assert_eq!((m.metallic_factor, m.smoothness_factor), (1.0, 1.0));
    let ms = m.metallic_smooth.as_ref().unwrap();
    assert_eq!((ms.width, ms.height, ms.levels.len()), (4, 4, 3));
    for (i, px) in ms.levels[0].chunks_exact(4).enumerate() {
        let (x, y) = (i as f32 % 4.0, (i / 4) as f32);
        let metal = (80.0 * x / 255.0 * 0.8 * 255.0).round() as u8;
        let smooth = ((1.0 - 60.0 * y / 255.0 * 0.5) * 255.0).round() as u8;
        assert_eq!(px, [metal, metal, metal, smooth], "texel {i}");
    }
    assert_eq!(s.extras[0].normal_scale, 0.5);
    let sampler = s.extras[0].samplers[0];
    assert_eq!(
        sampler,
        SamplerDesc {
            mag: Filter::Nearest,
            min: Filter::Nearest,
            mipmap: Some(Filter::Nearest),
            wrap_u: Wrap::ClampToEdge,
            wrap_v: Wrap::MirroredRepeat
        }
    );
    assert_eq!(s.extras[0].samplers[1], SamplerDesc::default());
}

#[test]
fn cube_has_flat_normals_and_several_materials() {
    let s = load_gltf_slice(&testgen::embedded_bytes(), Path::new(""), Path::new("t.gltf")).unwrap();
    for mesh in &s.meshes[1..] {
        assert_eq!(mesh.vertices.len(), 12, "{}: unwelded, 3 vertices per triangle", mesh.name);
        for tri in mesh.vertices.chunks_exact(3) {
            let face = (tri[1].position - tri[0].position).cross(tri[2].position - tri[0].position).normalize();
            assert!(tri.iter().all(|v| v.normal.abs_diff_eq(face, EPS)));
            assert!(face.abs().max_element() > 1.0 - EPS, "axis-aligned face normal {face}");
        }
    }
    let materials: Vec<usize> = s.instances.iter().map(|i| i.material).collect();
    assert_eq!(materials, vec![0, 1, 2, 3]);
    assert_eq!(s.materials[3].name, "glTF default material");
    // Without a metallicRoughnessTexture there is no map: the factors are the values,
    // exactly as the file (or the spec's defaults) gives them.
    let default = &s.materials[3];
    assert!(default.metallic_smooth.is_none());
    assert_eq!((default.metallic_factor, default.smoothness_factor), (1.0, 0.0), "glTF default: metallic 1, roughness 1");
    let red = &s.materials[1];
    assert_eq!(red.albedo_factor, [0.9, 0.1, 0.1, 1.0]);
    assert!(red.metallic_smooth.is_none());
    assert_eq!((red.metallic_factor, red.smoothness_factor), (0.0, 0.75), "testgen's red: metallic 0, roughness 0.25");
    assert!(s.extras[2].occlusion.is_some() && s.extras[2].emissive_factor == [0.1, 0.2, 0.3]);
    assert_eq!(s.extras[2].occlusion_strength, 0.7);
    // The albedo image is shared by two materials: decoded and uploaded once.
    assert!(Arc::ptr_eq(s.materials[0].albedo.as_ref().unwrap(), s.materials[2].albedo.as_ref().unwrap()));
}

#[test]
fn transforms_cameras_lights_and_bounds() {
    let s = load_gltf_slice(&testgen::glb_bytes(), Path::new(""), Path::new("t.glb")).unwrap();
    let quad = s.instances[0].model_to_world;
    assert!(quad.transform_point3(Vec3::ZERO).abs_diff_eq(Vec3::new(-1.5, 0.0, -3.0), EPS));
    let cube = s.instances[1].model_to_world;
    let expect = Mat4::from_scale_rotation_translation(
        Vec3::splat(0.5),
        Quat::from_rotation_y(std::f32::consts::FRAC_PI_4),
        Vec3::new(1.5, 0.0, -3.0),
    );
    assert!(cube.abs_diff_eq(expect, EPS));
    assert_eq!(s.cameras.len(), 1);
    let cam = s.cameras[0];
    assert!(
        cam.eye.abs_diff_eq(Vec3::new(0.0, 1.0, 5.0), EPS) && cam.target.abs_diff_eq(Vec3::new(0.0, 1.0, 4.0), EPS)
    );
    assert!((cam.fov_y_deg - 0.8f32.to_degrees()).abs() < EPS && cam.near == 0.1 && cam.far == 100.0);
    assert_eq!(s.lights.len(), 2);
    let sun = s.lights[0];
    assert!(sun.direction.abs_diff_eq(Quat::from_rotation_x(-std::f32::consts::FRAC_PI_4) * Vec3::NEG_Z, EPS));
    assert!(sun.color.abs_diff_eq(Vec3::new(3.0, 2.7, 2.4), EPS));
    // The bulb: a point light of 10 cd (white by default) at its node, no range.
    let bulb = s.lights[1];
    assert_eq!(bulb.kind, super::LightKind::Point);
    assert!(bulb.position.abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), EPS) && bulb.color.abs_diff_eq(Vec3::splat(10.0), EPS) && bulb.range.is_none());
    assert!(!s.warnings.iter().any(|w| w.contains("light")), "{:?}", s.warnings);
    assert!(!s.warnings.iter().any(|w| w.contains("loaded but not yet shaded")));
    let half = 0.5 * std::f32::consts::SQRT_2; // the cube's XZ corner radius after scale 0.5 and 45°
    assert!(s.bounds.0.abs_diff_eq(Vec3::new(-2.5, -1.0, -3.0 - half), EPS), "{:?}", s.bounds);
    assert!(s.bounds.1.abs_diff_eq(Vec3::new(1.5 + half, 1.0, -3.0 + half), EPS), "{:?}", s.bounds);
}

#[test]
fn stored_tangents_follow_gltf_bitangent_sign() {
    let s = load_glb_edited(|json, bin| {
        let at = bin.len();
        for _ in 0..4 {
            [0.0f32, 1.0, 0.0, -1.0].iter().for_each(|v| bin.extend_from_slice(&v.to_le_bytes()));
        }
        json["buffers"][0]["byteLength"] = json!(bin.len());
        let view = json["bufferViews"].as_array().unwrap().len();
        json["bufferViews"].as_array_mut().unwrap().push(json!({"buffer": 0, "byteOffset": at, "byteLength": 64}));
        let acc = json["accessors"].as_array().unwrap().len();
        json["accessors"]
            .as_array_mut()
            .unwrap()
            .push(json!({"bufferView": view, "componentType": 5126, "count": 4, "type": "VEC4"}));
        json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = json!(acc);
    })
    .unwrap();
    for v in &s.meshes[0].vertices {
        assert!(v.tangent.abs_diff_eq(Vec3::Y, EPS));
        assert!(v.binormal.abs_diff_eq(Vec3::Z.cross(Vec3::Y) * -1.0, EPS), "B = cross(N, T) * w");
    }
}

#[test]
fn malformed_json_is_named() {
    let r = load_gltf_slice(b"{\"asset\": {\"version\": ", Path::new(""), Path::new("edited.glb"));
    assert!(invalid_msg(r).starts_with("malformed glTF JSON: EOF while parsing"));
    let r = load_gltf_slice(b"glTF\x02\0\0\0\xff\0\0\0", Path::new(""), Path::new("edited.glb"));
    assert!(invalid_msg(r).starts_with("malformed GLB container"));
}

#[test]
fn accessor_out_of_range() {
    let msg = invalid_msg(load_glb_edited(|j, _| j["accessors"][0]["count"] = json!(1000)));
    assert!(msg.contains("mesh 0 primitive 0 POSITION (accessor 0): 1000 elements of 12 bytes"), "{msg}");
    assert!(msg.contains("but the buffer view has 48"), "{msg}");
    let msg = invalid_msg(load_glb_edited(|j, _| j["accessors"][1]["byteOffset"] = json!(40)));
    assert!(msg.contains("NORMAL (accessor 1)") && msg.contains("from offset 40"), "{msg}");
}

#[test]
fn buffer_view_past_the_buffer() {
    let msg = invalid_msg(load_glb_edited(|j, _| j["bufferViews"][2]["byteLength"] = json!(1_000_000)));
    assert!(msg.contains("buffer view 2 (bytes 96.., 1000000 long) runs past the end of buffer 0"), "{msg}");
}

#[test]
fn index_past_vertex_count() {
    let msg = invalid_msg(load_glb_edited(|j, bin| {
        let at = accessor_offset(j, 3);
        bin[at + 4..at + 6].copy_from_slice(&9u16.to_le_bytes());
    }));
    assert!(msg.contains("mesh 0 primitive 0 indices (accessor 3): index 2 has value 9, past the 4 vertices"), "{msg}");
}

#[test]
fn missing_and_short_buffers() {
    let dir = temp_dir("buffers");
    let paths = testgen::write_test_scenes(&dir).unwrap();
    let bin = std::fs::read(dir.join("scene.bin")).unwrap();
    std::fs::write(dir.join("scene.bin"), &bin[..100]).unwrap();
    match load_gltf(&paths[0]) {
        Err(Error::Invalid { path, msg }) => {
            assert_eq!(path, paths[0]);
            assert!(
                msg.contains(&format!("buffer 0: byteLength is {} but", bin.len()))
                    && msg.contains("scene.bin holds only 100 bytes"),
                "{msg}"
            );
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    std::fs::remove_file(dir.join("scene.bin")).unwrap();
    // A missing buffer names the glTF that needs it, and the file it looked for.
    match load_gltf(&paths[0]) {
        Err(Error::Invalid { path, msg }) => {
            assert_eq!(path, paths[0]);
            assert!(msg.contains("buffer 0") && msg.contains(&dir.join("scene.bin").display().to_string()), "{msg}");
        }
        other => panic!("{:?}", other.map(|_| ())),
    }
    let msg = invalid_msg(load_glb_edited(|_, bin| bin.truncate(64)));
    assert!(msg.contains("but the GLB binary chunk holds only 64 bytes"), "{msg}");
    let glb = testgen::glb_bytes();
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let mut no_bin = glb[..20 + json_len].to_vec();
    let len = no_bin.len() as u32;
    no_bin[8..12].copy_from_slice(&len.to_le_bytes());
    let msg = invalid_msg(load_gltf_slice(&no_bin, Path::new(""), Path::new("edited.glb")));
    assert!(msg.contains("buffer 0 refers to a GLB binary chunk, which this file lacks"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unsupported_required_extension() {
    let msg = invalid_msg(load_glb_edited(|j, _| {
        j["extensionsUsed"] = json!(["EXT_lights_image_based"]);
        j["extensionsRequired"] = json!(["EXT_lights_image_based"]);
    }));
    assert!(msg.starts_with("requires extension EXT_lights_image_based, which kagami does not support"), "{msg}");
}

#[test]
fn non_finite_positions_skip_the_primitive() {
    let s = load_glb_edited(|j, bin| put_f32(bin, accessor_offset(j, 0) + 4, f32::NAN)).unwrap();
    assert_eq!(s.meshes.len(), 3);
    assert!(
        s.warnings.iter().any(|w| w.contains("mesh 0 primitive 0: vertex 0 has a non-finite position")),
        "{:?}",
        s.warnings
    );
    let s = load_glb_edited(|j, bin| put_f32(bin, accessor_offset(j, 4) + 8, f32::INFINITY)).unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("mesh 1 primitive 0: vertex 0 has a non-finite position")));
}

#[test]
fn zero_normals_and_degenerate_uvs_stay_finite() {
    let s = load_glb_edited(|j, bin| {
        let (n, uv) = (accessor_offset(j, 1), accessor_offset(j, 2));
        (0..3).for_each(|k| put_f32(bin, n + 4 * k, 0.0));
        put_f32(bin, n + 12, f32::NAN);
        (0..8).for_each(|k| put_f32(bin, uv + 4 * k, 0.5));
    })
    .unwrap();
    for v in &s.meshes[0].vertices {
        assert!(v.normal.abs_diff_eq(Vec3::Z, EPS), "{}", v.normal);
        assert!(v.tangent.is_finite() && v.binormal.is_finite() && v.tangent.is_normalized());
        assert!(v.tangent.dot(v.normal).abs() < EPS);
    }
    assert!(s.warnings.iter().any(|w| w.contains("2 zero-length or non-finite normals replaced")), "{:?}", s.warnings);
    assert!(s.warnings.iter().any(|w| w.contains("4 vertices had no usable tangent")), "{:?}", s.warnings);
}

#[test]
fn missing_image_warns_once_and_leaves_slots_empty() {
    let dir = temp_dir("images");
    let paths = testgen::write_test_scenes(&dir).unwrap();
    std::fs::remove_file(dir.join("albedo.png")).unwrap();
    let s = load_gltf(&paths[0]).unwrap();
    let about: Vec<&String> = s.warnings.iter().filter(|w| w.contains("albedo.png")).collect();
    assert_eq!(about.len(), 1, "{:?}", s.warnings);
    assert!(
        about[0].starts_with("scene.gltf: image 0 file ") && about[0].contains("could not be read"),
        "{}",
        about[0]
    );
    assert!(s.materials[0].albedo.is_none() && s.materials[2].albedo.is_none());
    assert!(s.materials[0].normal.is_some(), "normal map.png (percent-encoded URI) still loads");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cycles_modes_and_counts_warn() {
    let s = load_glb_edited(|j, _| {
        j["nodes"][1]["children"] = json!([0]);
        j["meshes"][1]["primitives"][2]["mode"] = json!(1);
    })
    .unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("node 0 is reached twice")), "{:?}", s.warnings);
    assert!(s.warnings.iter().any(|w| w.contains("mesh 1 primitive 2: mode Lines is not supported")));
    let s = load_glb_edited(|j, _| j["accessors"][3]["count"] = json!(5)).unwrap();
    assert!(s.warnings.iter().any(|w| w.contains("5 indices is not a multiple of 3; the last 2 ignored")));
    let msg = invalid_msg(load_glb_edited(|j, _| j["accessors"][2]["count"] = json!(3)));
    assert!(msg.contains("mesh 0 primitive 0: TEXCOORD_0 has 3 elements but POSITION has 4"), "{msg}");
}

/// Inputs the fuzzer found panicking inside the `gltf` crate, kept as regressions.
#[test]
fn fuzz_regressions() {
    let msg =
        invalid_msg(load_glb_edited(|j, _| j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(255)));
    assert_eq!(msg, "mesh 0 primitive 0: POSITION names accessor 255, but there are 9");
    let msg = invalid_msg(load_glb_edited(|j, _| j["images"][1]["mimeType"] = json!(null)));
    assert_eq!(msg, "image 1 is in a bufferView but has no mimeType (glTF requires one)");
    let msg = invalid_msg(load_glb_edited(|j, _| j["images"][2] = json!({})));
    assert_eq!(msg, "image 2 has neither a uri nor a bufferView");
}

#[test]
fn sparse_accessor_overrides_elements() {
    let s = load_glb_edited(|j, bin| {
        let at = bin.len();
        bin.extend_from_slice(&[1, 0, 0, 0]);
        [5.0f32, 6.0, 7.0].iter().for_each(|v| bin.extend_from_slice(&v.to_le_bytes()));
        j["buffers"][0]["byteLength"] = json!(bin.len());
        let views = j["bufferViews"].as_array_mut().unwrap();
        views.push(json!({"buffer": 0, "byteOffset": at, "byteLength": 4}));
        views.push(json!({"buffer": 0, "byteOffset": at + 4, "byteLength": 12}));
        let n = views.len();
        j["accessors"][0]["sparse"] = json!({"count": 1, "indices": {"bufferView": n - 2, "componentType": 5121}, "values": {"bufferView": n - 1}});
    })
    .unwrap();
    assert_eq!(s.meshes[0].vertices[1].position, Vec3::new(5.0, 6.0, 7.0));
}

#[test]
fn data_uri_decoding() {
    assert_eq!(decode_data_uri("x;base64,aGVsbG8=").unwrap(), b"hello");
    assert_eq!(
        decode_data_uri(&format!(";base64,{}", testgen::base64(&[0, 1, 2, 253, 254, 255, 7]))).unwrap(),
        vec![0, 1, 2, 253, 254, 255, 7]
    );
    assert_eq!(decode_data_uri("text/plain,a%20b").unwrap(), b"a b");
    assert!(decode_data_uri(";base64,a*b").unwrap_err().contains("0x2a at 1"));
    assert_eq!(resolve_uri(Path::new("d"), "normal%20map.png"), Path::new("d/normal map.png"));
}

/// Every Khronos conformance model in ../shared/gltf-samples loads, or (one that
/// requires an extension kagami lacks) is refused with the message naming it; never
/// another error or a panic. Skipped, visibly, without the models.
#[test]
fn conformance_models_load() {
    let Some(root) = crate::testdata::gltf_samples_or_skip("conformance_models_load") else { return };
    let mut files = Vec::new();
    let mut stack = vec![root.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "gltf" || e == "glb") {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 10, "{}: only {} glTF files", root.display(), files.len());
    for f in &files {
        match std::panic::catch_unwind(|| load_gltf(f)) {
            Ok(Ok(_)) => {}
            Ok(Err(e)) if e.to_string().contains("which kagami does not support") => eprintln!("refused: {e}"),
            Ok(Err(e)) => panic!("{} does not load: {e}", f.display()),
            Err(_) => panic!("{} panicked", f.display()),
        }
    }
}

/// Load time of a large generated scene: an n × n grid (normal-mapped, no stored
/// tangents, so MikkTSpace runs). `cargo test --release big_grid -- --ignored --nocapture`.
#[test]
#[ignore = "timing; run with --release --ignored"]
fn big_grid_load_time() {
    let n = 700u32;
    let (mut json, mut bin) = testgen::build(Form::Glb);
    let mut pos = Vec::new();
    let mut uv = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
            pos.extend([u * 10.0, (u * 20.0).sin() * (v * 20.0).cos() * 0.2, v * 10.0]);
            uv.extend([u * 8.0, v * 8.0]);
        }
    }
    let mut idx = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let i = y * (n + 1) + x;
            idx.extend([i, i + n + 1, i + 1, i + 1, i + n + 1, i + n + 2]);
        }
    }
    let mut add = |data: &[u8], acc: Value, json: &mut Value| {
        let at = bin.len();
        bin.extend_from_slice(data);
        let views = json["bufferViews"].as_array_mut().unwrap();
        views.push(json!({"buffer": 0, "byteOffset": at, "byteLength": data.len()}));
        let mut acc = acc;
        acc["bufferView"] = json!(views.len() - 1);
        let accs = json["accessors"].as_array_mut().unwrap();
        accs.push(acc);
        accs.len() - 1
    };
    let count = pos.len() / 3;
    let p = add(
        bytemuck::cast_slice(&pos),
        json!({"componentType": 5126, "count": count, "type": "VEC3", "min": [0.0, -1.0, 0.0], "max": [10.0, 1.0, 10.0]}),
        &mut json,
    );
    let t = add(bytemuck::cast_slice(&uv), json!({"componentType": 5126, "count": count, "type": "VEC2"}), &mut json);
    let i = add(
        bytemuck::cast_slice(&idx),
        json!({"componentType": 5125, "count": idx.len(), "type": "SCALAR"}),
        &mut json,
    );
    json["buffers"][0]["byteLength"] = json!(bin.len());
    json["meshes"][0]["primitives"][0] =
        json!({"attributes": {"POSITION": p, "TEXCOORD_0": t}, "indices": i, "material": 0});
    let glb = testgen::glb(&json, &bin);
    let start = std::time::Instant::now();
    let s = load_gltf_slice(&glb, Path::new(""), Path::new("grid.glb")).unwrap();
    let verts: usize = s.meshes.iter().map(|m| m.vertices.len()).sum();
    eprintln!(
        "grid.glb: {} MB, {verts} vertices, {} triangles, loaded in {:.2} s",
        glb.len() / 1_000_000,
        idx.len() / 3,
        start.elapsed().as_secs_f64()
    );
}

/// The tangent frame is made for the materials the table of material features says
/// need it: a normal map, a clearcoat normal map, KHR_materials_anisotropy with or
/// without its texture; not for a clearcoat without a normal map or a plain material.
#[test]
fn the_table_says_which_materials_need_tangents() {
    let material = |v: serde_json::Value| -> gltf::json::Material { serde_json::from_value(v).expect("a glTF material") };
    let cases = [
        (serde_json::json!({"normalTexture": {"index": 0}}), true),
        (serde_json::json!({"extensions": {"KHR_materials_clearcoat": {"clearcoatNormalTexture": {"index": 0}}}}), true),
        (serde_json::json!({"extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": 1.0}}}), false),
        (serde_json::json!({"extensions": {"KHR_materials_anisotropy": {}}}), true),
        (serde_json::json!({"extensions": {"KHR_materials_anisotropy": {"anisotropyStrength": 0.5, "anisotropyTexture": {"index": 0}}}}), true),
        (serde_json::json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}), false),
        (serde_json::json!({}), false),
    ];
    for (json, want) in cases {
        assert_eq!(super::walk::needs_tangents(&material(json.clone())), want, "{json}");
    }
}
