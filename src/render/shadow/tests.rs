use super::*;

fn light(kind: LightKind, shadows: bool) -> Light {
    Light { kind, direction: Vec3::NEG_Y, color: Vec3::ONE, position: Vec3::Y, range: None, shadows }
}

#[test]
fn plan_orders_kinds_and_respects_the_budget() {
    let lights = vec![light(LightKind::Point, true), light(LightKind::Directional, true), light(LightKind::Spot { inner_cone: 0.1, outer_cone: 0.5 }, true), light(LightKind::Directional, false)];
    let p = plan(&lights, &ShadowSettings::ON);
    assert_eq!(p.first, vec![5, 0, 4, gpu::SHADOW_NONE]);
    assert_eq!((p.layers, p.left_out), (11, 0));
    assert_eq!(plan(&lights, &ShadowSettings::OFF).layers, 0);
    let many: Vec<Light> = (0..8).map(|_| light(LightKind::Point, true)).collect();
    let p = plan(&many, &ShadowSettings::ON);
    assert_eq!((p.layers, p.left_out), (30, 3));
}

#[test]
fn splits_run_from_near_to_far_between_log_and_uniform() {
    let s = cascade_splits(0.1, 100.0, 4);
    assert_eq!(s.len(), 5);
    assert!((s[0] - 0.1).abs() < 1e-6 && (s[4] - 100.0).abs() < 1e-3);
    // The first split: half of 0.1 * 1000^(1/4) = 0.562 and half of 25.075.
    assert!((s[1] - 0.5 * (0.1 * 1000f32.powf(0.25) + 25.075)).abs() < 1e-3, "{}", s[1]);
    assert!(s.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn a_cascade_holds_its_slice_and_snaps_to_texels() {
    let camera = Camera { eye: Vec3::new(0.0, 2.0, 6.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.1, far: 50.0 };
    let bounds = (Vec3::splat(-3.0), Vec3::splat(3.0));
    let s = ShadowSettings { map_size: 1024, ..ShadowSettings::ON };
    let dir = Vec3::new(-1.0, -1.0, 0.2).normalize();
    let (layers, reaches): (Vec<ShadowLayer>, Vec<Reach>) = directional_layers(dir, &camera, 1.5, bounds, &s).into_iter().unzip();
    assert_eq!(layers.len(), 4);
    // Each reach holds its slice's corners and lies inside the map.
    let view_to_world = camera.world_to_view().inverse();
    let splits = cascade_splits(visible_depths(&camera, bounds).0, visible_depths(&camera, bounds).1, 4);
    let tan_y = (camera.fov_y_deg.to_radians() * 0.5).tan();
    for (k, (l, r)) in layers.iter().zip(&reaches).enumerate() {
        let m = Mat4::from_cols_array_2d(&l.world_to_clip);
        for d in [splits[k], splits[k + 1]] {
            for (sx, sy) in [(-1.0f32, -1.0f32), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                let q = m.project_point3(view_to_world.transform_point3(Vec3::new(sx * tan_y * 1.5 * d, sy * tan_y * d, -d)));
                // The near side (toward the light) is open: only x, y and the far depth bound.
                assert!(q.x >= r.lo.x && q.y >= r.lo.y && q.cmple(r.hi).all(), "cascade {k}: {q} outside {r:?}");
            }
        }
        // Inside the map's square (which holds the slice's bounding sphere), but for the margin.
        assert!(r.lo.x >= -1.01 && r.hi.x <= 1.01 && r.lo.y >= -1.01 && r.hi.y <= 1.01, "cascade {k}: {r:?}");
    }
    // Every corner of the scene's bounds projects inside the last cascade's depth range.
    for l in &layers {
        let m = Mat4::from_cols_array_2d(&l.world_to_clip);
        for c in corners(bounds.0, bounds.1) {
            let z = m.project_point3(c).z;
            assert!((0.0..=1.0).contains(&z), "{z}");
        }
    }
    // A tiny camera move leaves the texel grid where it was: the origin's texel
    // coordinate changes by a whole number of texels.
    let moved = Camera { eye: camera.eye + Vec3::new(1e-3, 0.0, 0.0), ..camera };
    let again: Vec<ShadowLayer> = directional_layers(dir, &moved, 1.5, bounds, &s).into_iter().map(|l| l.0).collect();
    for (a, b) in layers.iter().zip(&again) {
        assert_eq!(a.params[0], b.params[0]);
        let pa = Mat4::from_cols_array_2d(&a.world_to_clip).project_point3(Vec3::ZERO);
        let pb = Mat4::from_cols_array_2d(&b.world_to_clip).project_point3(Vec3::ZERO);
        let texels = (pa.x - pb.x) * 0.5 * 1024.0;
        assert!((texels - texels.round()).abs() < 1e-2, "{texels}");
    }
}

#[test]
fn casters_beyond_a_cascades_slice_from_the_light_are_culled() {
    // The eye at z = 6 looks at the origin; the light shines down and along -z, so it
    // comes from above and behind the eye: the first cascade's slice (just before the
    // eye) can be shadowed only by what lies above it or nearer the light (z > its).
    let camera = Camera { eye: Vec3::new(0.0, 2.0, 6.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 45.0, near: 0.1, far: 50.0 };
    let bounds = (Vec3::new(-4.0, 0.0, -4.0), Vec3::new(4.0, 6.0, 9.0));
    let s = ShadowSettings { map_size: 1024, ..ShadowSettings::ON };
    let dir = Vec3::new(0.0, -1.0, -1.0).normalize();
    let layers = directional_layers(dir, &camera, 1.5, bounds, &s);
    let (l, r) = &layers[0];
    let cube = |c: Vec3| (c - Vec3::splat(0.25), c + Vec3::splat(0.25));
    // Far side of the scene from the light, behind the slice: culled.
    assert!(!box_reaches(l, r, cube(Vec3::new(0.0, 0.5, -3.0))));
    // Above the slice toward the light (up and nearer +z): kept, as the slice itself.
    assert!(box_reaches(l, r, cube(Vec3::new(0.0, 4.0, 8.0))));
    assert!(box_reaches(l, r, cube(camera.eye + (camera.target - camera.eye).normalize() * 0.5)));
    // Every point of the slice's shadow ray (towards the light) is kept: a caster there
    // could darken it.
    let p = camera.eye + (camera.target - camera.eye).normalize() * 0.3;
    for t in [0.5, 1.0, 2.0] {
        assert!(box_reaches(l, r, cube(p - dir * t)), "a caster {t} toward the light from the slice was culled");
    }
    // Perspective layers reach their whole frustum.
    let spot = spot_layer(Vec3::new(0.0, 5.0, 0.0), Vec3::NEG_Y, 0.5, None, bounds, &s);
    assert!(box_reaches(&spot, &Reach::ALL, cube(Vec3::new(0.0, 0.5, 0.0))));
    assert!(!box_reaches(&spot, &Reach::ALL, cube(Vec3::new(0.0, 8.0, 0.0))), "behind the spot light");
}

#[test]
fn a_point_lights_faces_cover_every_direction() {
    let s = ShadowSettings { map_size: 512, ..ShadowSettings::ON };
    let pos = Vec3::new(0.5, 2.0, -0.3);
    let faces = point_layers(pos, None, (Vec3::splat(-4.0), Vec3::splat(4.0)), &s);
    for d in [Vec3::X, Vec3::NEG_Y, Vec3::new(0.3, 0.9, -0.2), Vec3::new(-0.7, 0.1, 0.7)] {
        let a = d.abs();
        let face = if a.x >= a.y && a.x >= a.z { if d.x >= 0.0 { 0 } else { 1 } } else if a.y >= a.z { if d.y >= 0.0 { 2 } else { 3 } } else if d.z >= 0.0 { 4 } else { 5 };
        let p = Mat4::from_cols_array_2d(&faces[face].world_to_clip).project_point3(pos + d.normalize() * 1.5);
        assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && (0.0..=1.0).contains(&p.z), "{d} -> {p}");
    }
}

#[test]
fn a_compact_depth_range_gets_one_cascade_and_a_deep_one_all() {
    assert_eq!(cascade_count(23.6, 24.7, 4), 1);
    assert_eq!(cascade_count(1.0, 1.5, 4), 1);
    assert_eq!(cascade_count(1.0, 2.0, 4), 2);
    assert_eq!(cascade_count(0.1, 50.0, 4), 4);
    assert_eq!(cascade_count(0.1, 50.0, 2), 2);
    assert_eq!(cascade_count(5.0, 5.0, 4), 1);
    // A model seen from 24 units: one real layer holding the whole range, three unused
    // ones that no depth selects and that cull every caster.
    let camera = Camera { eye: Vec3::new(0.0, 0.0, 24.0), target: Vec3::ZERO, up: Vec3::Y, fov_y_deg: 30.0, near: 0.1, far: 100.0 };
    let bounds = (Vec3::splat(-0.5), Vec3::splat(0.5));
    let s = ShadowSettings { map_size: 1024, ..ShadowSettings::ON };
    let layers = directional_layers(Vec3::new(-1.0, -1.0, -1.0).normalize(), &camera, 1.0, bounds, &s);
    assert_eq!(layers.len(), 4, "the light keeps its four layers");
    let (near, far) = visible_depths(&camera, bounds);
    assert!((layers[0].0.params[1] - far).abs() < 1e-4 && near > 23.0, "the one cascade ends at the far depth {far}: {:?}", layers[0].0.params);
    assert!(box_reaches(&layers[0].0, &layers[0].1, bounds));
    for (l, r) in &layers[1..] {
        assert_eq!(l.params[1], UNUSED_LAYER_DEPTH);
        assert!(!box_reaches(l, r, bounds), "an unused layer culls every caster");
    }
}
