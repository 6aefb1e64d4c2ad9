//! `kagami probe`: the GPU-vs-mirror error table of every BRDF term and model.

use super::args::ProbeArgs;
use super::{with_context, Failure};
use crate::probe;

pub fn run(args: &ProbeArgs) -> Result<(), Failure> {
    with_context(&args.device, |ctx| {
        let inputs = probe::grid();
        let gpu = probe::run_gpu(ctx, &inputs)?;
        let stats = probe::compare(&inputs, &gpu);
        if args.json {
            let rows: Vec<_> = stats
                .iter()
                .map(|s| serde_json::json!({"name": s.name, "max_abs": s.max_abs, "max_rel": s.max_rel, "ill_conditioned": s.ill_conditioned, "non_finite": s.non_finite, "violations": s.violations}))
                .collect();
            println!("{}", serde_json::json!({"device": ctx.device.info.name, "records": inputs.len(), "functions": rows}));
        } else {
            println!("probe on {}: {} records, bound: rel <= {:e} where |f64| > {:e}, abs <= {:e} elsewhere", ctx.device.info.name, inputs.len(), probe::MAX_REL, probe::REL_FLOOR, probe::MAX_ABS);
            println!("plus, per record, twice the spread of the mirror under a 4-ulp turn of L and V (fp32 input rounding); 'ill-cond.' counts records where that spread exceeds the plain bound");
            println!("{:<34} {:>12} {:>12} {:>10} {:>10} {:>10}", "function", "max abs", "max rel", "ill-cond.", "non-finite", "violations");
            for s in &stats {
                println!("{:<34} {:>12.3e} {:>12.3e} {:>10} {:>10} {:>10}", s.name, s.max_abs, s.max_rel, s.ill_conditioned, s.non_finite, s.violations);
            }
        }
        let bad: Vec<&probe::ErrorStats> = stats.iter().filter(|s| s.violations > 0 || s.non_finite > 0).collect();
        if bad.is_empty() {
            if !args.json {
                println!("all within bounds");
            }
            return Ok(());
        }
        for s in &bad {
            if let Some(i) = s.worst_record {
                let p = &inputs[i];
                let k = stats.iter().position(|x| x.name == s.name).unwrap_or(0);
                let want = probe::mirror(p)[k];
                let got = gpu[i * probe::PROBE_OUTPUTS + k];
                eprintln!("{}: first bad record {i}: {p:?}: gpu {got:e}, mirror {want:e}", s.name);
            }
        }
        Err(Failure::other(format!("{} probe output(s) outside the bounds", bad.len())))
    })
}
