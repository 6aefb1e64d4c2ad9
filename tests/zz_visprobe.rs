mod common;
use common::*;

fn render(dir: &std::path::Path, name: &str, args: &[&str]) -> Frame {
    let exr = dir.join(format!("{name}.exr"));
    let png = dir.join(format!("{name}.png"));
    let mut full = vec!["render", "--exr", exr.to_str().unwrap(), "--out", png.to_str().unwrap()];
    full.extend_from_slice(args);
    run_ok(&full);
    read_exr(&exr)
}

fn stats(f: &Frame, c: &Frame, what: &str) {
    let mut worst_rel = 0.0f32;
    let mut worst_abs = 0.0f32;
    let mut at = 0;
    let mut differ = 0;
    let mut px_rel = vec![0.0f32; (f.width * f.height) as usize];
    for (i, (a, b)) in f.rgba.iter().zip(&c.rgba).enumerate() {
        if a.to_bits() != b.to_bits() { differ += 1; }
        let d = (a - b).abs();
        let m = a.abs().max(b.abs());
        worst_abs = worst_abs.max(d);
        let r = if m > 0.0 { d / m } else { 0.0 };
        px_rel[i / 4] = px_rel[i / 4].max(r);
        if r > worst_rel && m > 1e-3 { worst_rel = r; at = i / 4; }
    }
    // shift ratio
    let (w, h) = (f.width as i64, f.height as i64);
    let mut ratios = Vec::new();
    let mut worst_ratio = (0.0f32, 0usize);
    for (i, (a, b)) in f.rgba.iter().zip(&c.rgba).enumerate() {
        let d = (a - b).abs();
        let slack = 1e-5 * a.abs().max(b.abs()) + 1e-7;
        if d <= slack { continue; }
        let p = (i / 4) as i64; let ch = i % 4; let (x, y) = (p % w, p / w);
        let mut g = 0.0f32;
        for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= w || ny >= h { continue; }
            let j = ((ny * w + nx) * 4) as usize + ch;
            g = g.max((f.rgba[j] - a).abs()).max((c.rgba[j] - b).abs());
        }
        let r = (d - slack) / g.max(1e-30);
        ratios.push(r);
        if r > worst_ratio.0 { worst_ratio = (r, i / 4); }
    }
    ratios.sort_by(|a, b| b.total_cmp(a));
    eprintln!("SHIFT {what}: {} values beyond 1e-5 rel; worst shift ratio {:e} at ({}, {}), top: {:?}; > 1/256: {}, > 1/64: {}, >1/16: {}", ratios.len(), worst_ratio.0, worst_ratio.1 as i64 % w, worst_ratio.1 as i64 / w, &ratios[..ratios.len().min(6)],
        ratios.iter().filter(|&&r| r > 1.0/256.0).count(), ratios.iter().filter(|&&r| r > 1.0/64.0).count(), ratios.iter().filter(|&&r| r > 1.0/16.0).count());
    let mut sorted = px_rel.clone();
    sorted.sort_by(|a, b| b.total_cmp(a));
    let n = sorted.len();
    eprintln!("STATS {what}: differ {differ}/{} values, worst rel {worst_rel:e} at pixel ({}, {}), worst abs {worst_abs:e}, pixel rel p99.9 {:e} p99 {:e} p90 {:e} median {:e}, >1e-4: {}, >1e-3: {}, >1e-2: {}",
        f.rgba.len(), at as u32 % f.width, at as u32 / f.width, sorted[n / 1000], sorted[n / 100], sorted[n / 10], sorted[n / 2],
        sorted.iter().filter(|&&r| r > 1e-4).count(), sorted.iter().filter(|&&r| r > 1e-3).count(), sorted.iter().filter(|&&r| r > 1e-2).count());
}

#[test]
fn probe() {
    let dir = scratch("visprobe");
    let extra: Vec<String> = std::env::var("VISPROBE").unwrap_or_default().split_whitespace().map(String::from).collect();
    let extra: Vec<&str> = extra.iter().map(|s| s.as_str()).collect();
    for shading in ["lambert", "simple", "disney", "standard", "frostbite"] {
        let scene = std::env::var("VISSCENE").unwrap_or("spheres".into()); let mut a = vec![scene.as_str(), "--size", "321x179", "--env", "none", "--shading", shading];
        a.extend_from_slice(&extra);
        let f = render(&dir, &format!("{shading}-f"), &a);
        let mut b = a.clone(); b.extend_from_slice(&["--path", "compute"]);
        let c = render(&dir, &format!("{shading}-c"), &b);
        stats(&f, &c, shading);
    }
}

#[test]
fn heat() {
    let dir = scratch("visheat");
    let extra: Vec<String> = std::env::var("VISPROBE").unwrap_or_default().split_whitespace().map(String::from).collect();
    let extra: Vec<&str> = extra.iter().map(|s| s.as_str()).collect();
    let mut a = vec!["spheres", "--size", "321x179", "--env", "none"];
    a.extend_from_slice(&extra);
    let f = render(&dir, "f", &a);
    let mut b = a.clone(); b.extend_from_slice(&["--path", "compute"]);
    let c = render(&dir, "c", &b);
    let mut img = image::RgbImage::new(f.width, f.height);
    for y in 0..f.height { for x in 0..f.width {
        let (p, q) = (f.px(x, y), c.px(x, y));
        let mut r = 0.0f32;
        for k in 0..3 { let m = p[k].abs().max(q[k].abs()); if m > 0.0 { r = r.max((p[k]-q[k]).abs()/m); } }
        let v = if r == 0.0 { 0 } else { ((r.log10() + 7.0) / 6.0 * 255.0).clamp(1.0, 255.0) as u8 };
        img.put_pixel(x, y, image::Rgb([v, if r > 1e-3 { 255 } else { 0 }, 0]));
    }}
    img.save("/tmp/vt/heat.png").unwrap();
}
