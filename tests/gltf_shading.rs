//! glTF occlusion and emission as the corrected model shades them: emission adds the
//! factor; occlusion scales the ambient term only, blended by its strength. Both compute
//! paths must shade every frame here as the forward pass does: the G-buffer path (which
//! stores both in its G-buffer) bitwise on lavapipe, the visibility buffer within its
//! shift bound (common::assert_visbuf_agrees; these quads' textures are magnified).

mod common;
use common::*;

fn quad_gltf(dir: &std::path::Path, name: &str, material: &str) -> std::path::PathBuf {
    // One quad facing +Z, 2×2 units, with UVs; positions, normals and UVs in one buffer.
    let mut bin: Vec<u8> = Vec::new();
    let pos: [[f32; 3]; 4] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    for p in pos {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for _ in 0..4 {
        for c in [0.0f32, 0.0, 1.0] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for uv in [[0.0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]] {
        for c in uv {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let json = format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
        "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}}],
        "materials": [{material}],
        "buffers": [{{"uri": "{name}.bin", "byteLength": {len}}}],
        "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
                        {{"buffer": 0, "byteOffset": 96, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 128, "byteLength": 12}}],
        "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
                      {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
                      {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
                      {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#,
        len = bin.len()
    );
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).unwrap();
    path
}

/// The centre pixel of the forward frame, after checking that both compute paths draw the
/// same frame.
fn centre(dir: &std::path::Path, gltf: &std::path::Path, extra: &[&str]) -> [f32; 4] {
    let mut frames = Vec::new();
    let mut lavapipe = false;
    for path in ["forward", "gbuffer", "compute"] {
        let exr = dir.join(format!("c-{path}.exr"));
        let png = dir.join("c.png");
        let mut args = vec!["render", gltf.to_str().unwrap(), "--shading", "standard", "--size", "16x16", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap(), "--path", path, "--stats"];
        args.extend_from_slice(extra);
        lavapipe = ran_on_lavapipe(&String::from_utf8_lossy(&run_ok(&args).stdout));
        frames.push(read_exr(&exr));
    }
    assert_paths_agree(&frames[0], &frames[1], lavapipe, &gltf.display().to_string());
    assert_visbuf_agrees(&frames[0], &frames[2], false, &gltf.display().to_string());
    frames[0].px(8, 8)
}

#[test]
fn emission_adds_its_factor() {
    let dir = scratch("gltf-shading");
    // Black base colour: only emission and nothing else (no light, no ambient).
    let black = r#"{"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0}}"#;
    let emissive = r#"{"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0}, "emissiveFactor": [0.25, 0.5, 0.75]}"#;
    let no_light = ["--light", "dir=0,0,1,color=0", "--ambient", "0", "--env", "none"];
    let a = centre(&dir, &quad_gltf(&dir, "black", black), &no_light);
    let b = centre(&dir, &quad_gltf(&dir, "emissive", emissive), &no_light);
    assert_eq!(&a[..3], &[0.0, 0.0, 0.0], "{a:?}");
    for (got, want) in b[..3].iter().zip([0.25, 0.5, 0.75]) {
        assert!((got - want).abs() < 1e-6, "emission {b:?}");
    }
}

#[test]
fn occlusion_scales_the_ambient_term_by_its_strength_and_leaves_direct_light_alone() {
    let dir = scratch("gltf-occlusion");
    // A 1×1 occlusion map of 128/255.
    image::save_buffer(dir.join("ao.png"), &[128, 128, 128, 255], 1, 1, image::ColorType::Rgba8).unwrap();
    let ao = 128.0f32 / 255.0;
    let material = |strength: f32| {
        format!(
            r#"{{"pbrMetallicRoughness": {{"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0}}, "occlusionTexture": {{"index": 0, "strength": {strength}}}}}"#
        )
    };
    let with_image = |name: &str, m: String| {
        let p = quad_gltf(&dir, name, &m);
        let text = std::fs::read_to_string(&p).unwrap();
        let text = text.replacen(r#""materials""#, r#""images": [{"uri": "ao.png"}], "textures": [{"source": 0}], "materials""#, 1);
        std::fs::write(&p, text).unwrap();
        p
    };
    let plain = quad_gltf(&dir, "plain", r#"{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0}}"#.to_string().as_str());
    let ambient_only = ["--light", "dir=0,0,1,color=0", "--ambient", "1", "--env", "none"];
    let base = centre(&dir, &plain, &ambient_only)[0];
    for strength in [1.0f32, 0.5] {
        let got = centre(&dir, &with_image(&format!("ao{strength}"), material(strength)), &ambient_only)[0];
        let want = base * (1.0 + strength * (ao - 1.0));
        assert!((got - want).abs() < 1e-5 * base.max(1e-3), "strength {strength}: {got} vs {want} (unoccluded {base})");
    }
    // Direct light only: occlusion changes nothing.
    let direct = ["--light", "dir=0,0,-1,color=1", "--ambient", "0", "--env", "none"];
    let lit = centre(&dir, &plain, &direct)[0];
    let lit_ao = centre(&dir, &with_image("ao-direct", material(1.0)), &direct)[0];
    assert!(lit > 0.0 && (lit - lit_ao).abs() < 1e-6, "{lit} vs {lit_ao}");
}
