//! `kagami furnace`: directional albedo per view angle on the CPU mirror and on the GPU,
//! energy gain flagged, and the reciprocity residual.

use super::args::FurnaceArgs;
use super::{with_context, Failure};
use crate::brdf::ShadingModel;
use crate::furnace::{self, FurnaceMaterial, Nodes, MUS};


/// Random pairs for the reciprocity residual.
const RECIPROCITY_PAIRS: usize = 20_000;

pub fn run(args: &FurnaceArgs) -> Result<(), Failure> {
    let (theta, phi) = args.nodes;
    let nodes = Nodes { theta: theta as usize, phi: phi as usize };
    let m = FurnaceMaterial { albedo: args.albedo, metallic: args.metallic, smoothness: args.smoothness };
    let models: Vec<ShadingModel> = match args.shading {
        Some(s) => vec![s],
        None => ShadingModel::ALL.to_vec(),
    };
    if !args.json {
        println!("cpu: the mirror, accurate to 1e-4; gpu: rendered with one light per node; gpu-cpu: against the mirror on the same nodes (shading error); node error: that node set's quadrature error");
    }
    with_context(&args.device, |ctx| {
        let mut json_models = Vec::new();
        for &model in &models {
            let gpu = furnace::gpu_with(ctx, model, m, &MUS, nodes, args.multiscatter)?;
            let (rec_abs, rec_rel) = furnace::reciprocity_residual(model, m, RECIPROCITY_PAIRS);
            if !args.json {
                println!(
                    "{} (albedo {}, metallic {}, smoothness {}), {}x{} nodes, device {}:",
                    model.name(), m.albedo, m.metallic, m.smoothness, nodes.theta, nodes.phi, ctx.device.info.name
                );
                println!(
                    "  {:>5} {:>10} {:>10} {:>10} {:>12} {:>10}",
                    "mu", "cpu", "gpu", "gpu-cpu", "node error", ""
                );
            }
            let mut rows = Vec::new();
            for (&mu, &g) in MUS.iter().zip(&gpu) {
                // cpu: accurate to 1e-4; same_nodes: what the GPU's node set integrates.
                let c = furnace::cpu_reference(model, m, mu);
                let same_nodes = furnace::cpu(model, m, mu, nodes);
                let gain = c > 1.0 + furnace::ENERGY_TOLERANCE;
                if !args.json {
                    let flag = if gain { "ENERGY GAIN (E > 1)" } else { "" };
                    println!("  {mu:>5} {c:>10.6} {g:>10.6} {:>10.2e} {:>12.2e} {flag}", g - same_nodes, same_nodes - c);
                }
                rows.push(serde_json::json!({
                    "mu": mu, "cpu": c, "gpu": g, "cpu_same_nodes": same_nodes,
                    "shading_error": g - same_nodes, "node_error": same_nodes - c, "energy_gain": gain
                }));
            }
            if !args.json {
                println!("  reciprocity: max |f(l,v) - f(v,l)| = {rec_abs:.3e} (relative {rec_rel:.3e}) over {RECIPROCITY_PAIRS} random pairs");
            }
            json_models.push(serde_json::json!({
                "shading": model.name(), "albedo": m.albedo, "metallic": m.metallic, "smoothness": m.smoothness,
                "nodes": [nodes.theta, nodes.phi], "rows": rows,
                "reciprocity_abs": rec_abs, "reciprocity_rel": rec_rel,
            }));
        }
        if args.json {
            let v = if json_models.len() == 1 { json_models.remove(0) } else { serde_json::Value::Array(json_models) };
            let mut obj = serde_json::json!({"device": ctx.device.info.name});
            obj["result"] = v;
            println!("{obj}");
        }
        Ok(())
    })
}
