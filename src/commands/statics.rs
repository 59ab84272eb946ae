//! `flexarm static FILE`: the equilibrium under gravity with the drives
//! holding.

use std::path::Path;

use super::{Analyzed, CommandError, Options, analyze, commit, frequency_table, prepare, stdout, write};
use crate::analysis::{Loads, Statics, deflection_warnings, solve_statics_under};
use crate::number::Num;
use crate::problem::Problem;
use crate::report::{StaticSummary, deflection_table, statics_figure};

pub fn statics(path: &Path, opts: &Options) -> Result<String, CommandError> {
    let problem = Problem::load(path)?;
    held(&problem, path)?;
    let staging = prepare(opts, &problem.name)?;
    let (a, s, block) = equilibrium("static", problem, path)?;
    let g = a.problem.gravity_m_s2;
    let dir = staging.dir();
    write(&dir, "deflection.csv", deflection_table(&s))?;
    write(&dir, "static.svg", statics_figure(&a.problem.name, &s).to_svg())?;
    let json = a.summary.to_json();
    write(&dir, "summary.json", &json)?;
    let folder = commit(staging)?;
    super::warn(opts, "", &a.summary.warnings);
    Ok(stdout(opts, json, || {
        let mut t = frequency_table(&a);
        t.push_str(&format!("  static equilibrium under g = {} m/s²\n", Num(g)));
        for (k, w) in s.tip_deflection_m.iter().enumerate() {
            t.push_str(&format!(
                "  link {}: tip deflection {}",
                k + 1,
                super::text::si(*w, "m", 4)
            ));
            if let Some(p) = block.peak_stress.iter().find(|p| p.link == k + 1) {
                t.push_str(&format!(
                    ", peak stress {} at x = {} m",
                    super::text::si(p.stress_pa, "Pa", 4),
                    super::text::plain(p.x_m, 4)
                ));
                if let Some(f) = p.safety_factor {
                    t.push_str(&format!(", safety factor {}", super::text::plain(f, 3)));
                }
            }
            t.push('\n');
        }
        for (k, theta) in s.theta_rad.iter().enumerate() {
            if *theta != 0.0 {
                t.push_str(&format!(
                    "  θ{} sags by {}\n",
                    k + 1,
                    super::text::si(*theta, "rad", 4)
                ));
            }
        }
        t.push_str(&format!("results in {}\n", folder.display()));
        t
    }))
}

/// The equilibrium under the problem's gravity with the drives holding:
/// the analyzed problem (its summary with the `static` block), the
/// solution along the links and that block. `file` names the problem in
/// errors.
pub(crate) fn equilibrium(
    command: &str,
    problem: Problem,
    file: &Path,
) -> Result<(Analyzed, Statics, StaticSummary), CommandError> {
    held(&problem, file)?;
    let mut a = analyze(command, problem, false)?;
    let g = a.problem.gravity_m_s2;
    let loads = Loads::new(&a.model, &[], &a.problem.actuation).with_gravity(&a.model, g);
    let s = solve_statics_under(
        &a.model,
        &loads.static_load().unwrap_or_else(|| vec![0.0; a.model.len()]),
    )?;
    let yield_pa: Vec<Option<f64>> = a.problem.arm.links.iter().map(|l| l.yield_strength_pa).collect();
    let block = StaticSummary::new(&s, g, &yield_pa);
    a.summary.statics = Some(block.clone());
    let lengths = a.problem.arm.lengths_m();
    a.summary
        .warnings
        .extend(deflection_warnings(&s.tip_deflection_m, &lengths));
    Ok((a, s, block))
}

/// Whether the problem has a load and every actuator holds against it.
pub(super) fn held(problem: &Problem, file: &Path) -> Result<(), CommandError> {
    if problem.gravity_m_s2 == 0.0 {
        return Err(CommandError::Usage(format!(
            "{}: has no load for `static` (give [gravity] acceleration_m_s2)",
            file.display()
        )));
    }
    // The nonlinear model lets a free joint carry gravity in a run; a
    // static equilibrium still needs every joint held.
    let arm = &problem.arm;
    if let Some(k) = (0..arm.links.len()).find(|&k| arm.moves(k) && arm.drive(k) == crate::model::Drive::Free)
    {
        return Err(CommandError::Usage(format!(
            "{}: actuator {} is free, so the arm has no static equilibrium under gravity; give it a [[drives]] entry of kind \"servo\" or \"locked\"",
            file.display(),
            k + 1
        )));
    }
    Ok(())
}
