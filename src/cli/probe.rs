//! `kagami probe`: the GPU-vs-mirror error table of every BRDF term and model.

use super::args::ProbeArgs;
use super::{with_context, Failure};
use crate::probe;
use crate::render::Precision;

pub fn run(args: &ProbeArgs) -> Result<(), Failure> {
    with_context(&args.device, |ctx| {
        let inputs = probe::grid();
        let gpu = probe::run_gpu(ctx, &inputs, args.precision)?;
        let stats = probe::compare(&inputs, &gpu);
        // The fp32 bounds are the fp32 port's contract; fp16 is measured, not judged,
        // except that it must never write a NaN or Inf.
        let judged = args.precision == Precision::F32;
        if args.json {
            let rows: Vec<_> = stats
                .iter()
                .map(|s| serde_json::json!({"name": s.name, "max_abs": s.max_abs, "max_rel": s.max_rel, "median_rel": s.median_rel, "p99_rel": s.p99_rel, "ill_conditioned": s.ill_conditioned, "non_finite": s.non_finite, "violations": s.violations}))
                .collect();
            println!("{}", serde_json::json!({"device": ctx.device.info.name, "precision": args.precision.name(), "records": inputs.len(), "functions": rows}));
        } else {
            println!("probe on {} ({} shading): {} records, bound: rel <= {:e} where |f64| > {:e}, abs <= {:e} elsewhere", ctx.device.info.name, args.precision.name(), inputs.len(), probe::MAX_REL, probe::REL_FLOOR, probe::MAX_ABS);
            println!("plus, per record, twice the spread of the mirror under a 4-ulp turn of L and V (fp32 input rounding); 'ill-cond.' counts records where that spread exceeds the plain bound");
            if !judged {
                println!("fp16: 'violations' counts records outside the fp32 bound, for information; only non-finite outputs fail");
            }
            println!("{:<34} {:>12} {:>12} {:>12} {:>12} {:>10} {:>10} {:>10}", "function", "max abs", "max rel", "median rel", "p99 rel", "ill-cond.", "non-finite", "violations");
            for s in &stats {
                println!("{:<34} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>10} {:>10} {:>10}", s.name, s.max_abs, s.max_rel, s.median_rel, s.p99_rel, s.ill_conditioned, s.non_finite, s.violations);
            }
        }
        let bad: Vec<&probe::ErrorStats> = stats.iter().filter(|s| (judged && s.violations > 0) || s.non_finite > 0).collect();
        if bad.is_empty() {
            if !args.json {
                println!("{}", if judged { "all within bounds" } else { "no non-finite output" });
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
