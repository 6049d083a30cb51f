//! Writing the HTML report of an evaluation.

use std::path::Path;

use mudra::evaluate::{EvalReport, EvaluateConfig, to_report::report_input};

/// Writes `dir/index.html` and its figures.
pub fn write(dir: &Path, r: &EvalReport, cfg: &EvaluateConfig) -> anyhow::Result<()> {
    let configuration = serde_json::json!({
        "pipelines": cfg.pipelines,
        "classifiers": cfg.classifiers,
        "split": cfg.split,
        "negatives": cfg.negatives,
        "rejection_k": cfg.rejection_k,
    });
    mudra::report::write_report(dir, &report_input("mudra evaluation", r, configuration))?;
    Ok(())
}
