//! `[simulation]` (docs/problem-file.md): the model, the window and step
//! (with the limits that keep a run within the machine), Newmark's
//! parameters, Rayleigh damping.

use toml::Spanned;

use super::check::{Allowed, Checker};
use super::error::InputError;
use super::raw::RawSimulation;
use crate::analysis::{Equations, MAX_STEPS, Newmark, Rayleigh, Simulation};
use crate::number::Num;
/// Most output values a simulation keeps in memory: the residual tip
/// deflections after the excitation window (the spectrum needs them all),
/// 8 bytes each: 1 GiB.
const MAX_RECORDED_VALUES: f64 = 134_217_728.0;

/// The validated `[simulation]` of an arm with `links` links (defaults
/// for a missing section).
pub fn simulation(c: &Checker, s: Option<&RawSimulation>, links: usize) -> Result<Simulation, InputError> {
    let d = Simulation::default();
    let Some(s) = s else {
        return Ok(d);
    };
    let end_key = "simulation.end_time_s";
    let dt_key = "simulation.time_step_s";
    let end_time_s = c.real_or(&s.end_time_s, end_key, Allowed::Positive, d.end_time_s)?;
    // The default step passes the same checks as a written one; the error
    // then points at end_time_s, the value that made it fail.
    let (dt_span, dt_name) = match (&s.time_step_s, &s.end_time_s) {
        (Some(dt), _) => (dt.span(), dt_key.to_string()),
        (None, Some(end)) => (
            end.span(),
            format!("{end_key} (with the default {dt_key} = {})", Num(d.time_step_s)),
        ),
        (None, None) => (0..0, dt_key.to_string()),
    };
    let time_step_s = match &s.time_step_s {
        Some(dt) => c.real(dt, dt_key, Allowed::Within(1e-9, end_time_s))?,
        None if d.time_step_s > end_time_s => {
            let msg = format!(
                "must be ≥ the time step {} s, got {end}; set {dt_key} ≤ {end}",
                Num(d.time_step_s),
                end = Num(end_time_s)
            );
            return Err(c.error(dt_span, &dt_name, msg));
        }
        None => d.time_step_s,
    };
    let steps = end_time_s / time_step_s;
    if steps > MAX_STEPS {
        let msg =
            format!("gives {steps:.3e} steps (end_time_s / time_step_s); at most {MAX_STEPS:e} allowed");
        return Err(c.error(dt_span, &dt_name, msg));
    }
    // The residual window can be the whole run: its tip deflections are kept.
    let recorded = steps * links as f64;
    if recorded > MAX_RECORDED_VALUES {
        let msg = format!(
            "needs {:.1} GiB for the residual tip deflections ({steps:.3e} steps × {links} tips × 8 bytes); at most {:.1} GiB allowed",
            recorded * 8.0 / 1073741824.0,
            MAX_RECORDED_VALUES * 8.0 / 1073741824.0
        );
        return Err(c.error(dt_span, &dt_name, msg));
    }
    let newmark = match &s.newmark {
        None => d.newmark,
        Some(n) => {
            let gamma = c.real_or(
                &n.gamma,
                "simulation.newmark.gamma",
                Allowed::Within(0.5, 1.0),
                0.5,
            )?;
            let beta_key = "simulation.newmark.beta";
            let beta = c.real_or(&n.beta, beta_key, Allowed::Within(0.0, 1.0), 0.25)?;
            let nm = Newmark { beta, gamma };
            if !nm.is_unconditionally_stable() {
                let span = n
                    .beta
                    .as_ref()
                    .or(n.gamma.as_ref())
                    .map(Spanned::span)
                    .unwrap_or_default();
                let msg = format!(
                    "must be ≥ γ/2 = {} for unconditional stability (2β ≥ γ ≥ ½), got {}",
                    Num(gamma / 2.0),
                    Num(beta)
                );
                return Err(c.error(span, beta_key, msg));
            }
            nm
        }
    };
    let rayleigh = match &s.rayleigh {
        None => d.rayleigh,
        Some(r) => Rayleigh {
            alpha: c.real_or(&r.alpha, "simulation.rayleigh.alpha", Allowed::NonNegative, 0.0)?,
            beta: c.real_or(&r.beta, "simulation.rayleigh.beta", Allowed::NonNegative, 0.0)?,
        },
    };
    let model = match s.model.as_ref().map(|m| (m, m.get_ref().as_str())) {
        None | Some((_, "linear")) => Equations::Linear,
        Some((_, "nonlinear")) => Equations::Nonlinear,
        Some((m, other)) => {
            return Err(c.error(
                m.span(),
                "simulation.model",
                format!("must be one of linear, nonlinear; got {other:?}"),
            ));
        }
    };
    Ok(Simulation {
        model,
        end_time_s,
        time_step_s,
        newmark,
        rayleigh,
    })
}
