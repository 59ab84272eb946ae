//! Stage two: raw structs → validated domain types. Every check names the
//! key with 1-based list indices, the allowed range and the value found.

use std::ops::Range;

use toml::Spanned;

use super::Problem;
use super::check::{Allowed, Checker, Dotted, entries};
use super::error::InputError;
use super::raw::{RawGravity, RawHub, RawLink, RawLumped, RawProblem};
use super::torques::torques;
use crate::analysis::{Equations, TorqueProfile};
use crate::model::{Arm, Hub, Link, LumpedBody, OUTSIDE_DOUBLE, Section};
use crate::number::Num;

/// Most elements a link may have: the finest mesh the eigensolver resolves
/// (see [`crate::analysis::MAX_RESOLVED_ELEMENTS`]).
pub const MAX_ELEMENTS: i64 = crate::analysis::MAX_RESOLVED_ELEMENTS as i64;
/// Most links an arm may have.
const MAX_LINKS: usize = 100;
/// Pose angles beyond ±6.3 rad (one turn) are almost certainly degrees.
pub(super) const POSE_LIMIT_RAD: f64 = 6.3;
/// Most unknowns of a model: every link at its finest mesh for ten links.
/// The profile storage holds O(DOFs × border) entries, the border growing
/// with the number of links; this keeps a model within a few hundred MB.
const MAX_DOFS: usize = 40_002;
/// Most natural frequencies a run may report: subspace iteration costs
/// O(DOFs · count²) per iteration, and modal results beyond the lowest few
/// hundred modes of a beam discretization are not converged anyway.
pub const MAX_MODE_COUNT: usize = 500;
/// Longest `name` in bytes: a folder name (255) less room for the
/// staging suffix of the results folder.
const MAX_NAME_BYTES: usize = 200;

pub fn problem(
    c: &Checker,
    raw: RawProblem,
    stem: &str,
    path: &std::path::Path,
    text: &str,
) -> Result<Problem, InputError> {
    let name = match &raw.name {
        Some(n) => checked_name(c, n.get_ref(), n.span())?,
        None => checked_name(c, stem, 0..0).map_err(|mut e| {
            e.message = format!(
                "is not set and the file name {stem:?} is not a valid default ({}); set name = \"…\"",
                e.message
            );
            e
        })?,
    };
    let links_span = raw.links.span();
    let links = raw
        .links
        .get_ref()
        .iter()
        .enumerate()
        .map(|(i, l)| link(c, l.get_ref(), l.span(), &format!("links[{}]", i + 1)))
        .collect::<Result<Vec<_>, _>>()?;
    if links.is_empty() {
        return Err(c.error(links_span, "links", "needs at least one [[links]] entry, got 0"));
    }
    if links.len() > MAX_LINKS {
        let msg = format!("must have at most {MAX_LINKS} entries, got {}", links.len());
        return Err(c.error(links_span, "links", msg));
    }
    let dofs: usize = 2 * links.iter().map(Link::elements).sum::<usize>() + links.len();
    if dofs > MAX_DOFS {
        let msg = format!(
            "give {dofs} unknowns in all (2 per node and 1 per joint); at most {MAX_DOFS} allowed: use fewer elements"
        );
        return Err(c.error(links_span, "links", msg));
    }
    let total_mass_kg: f64 = links.iter().map(Link::mass_kg).sum();
    let hub = match &raw.hub {
        Some(h) => hub(c, h.get_ref(), h.span(), total_mass_kg)?,
        None => Hub::Free { inertia_kg_m2: 0.0 },
    };
    let joints = match &raw.joints {
        None => vec![LumpedBody::default(); links.len() - 1],
        Some(js) => {
            if js.get_ref().len() != links.len() - 1 {
                let msg = match links.len() {
                    1 => format!("needs none (one link has no joints), got {}", js.get_ref().len()),
                    n => format!(
                        "needs {} (one per joint between {n} links), got {}",
                        entries(n - 1),
                        js.get_ref().len()
                    ),
                };
                return Err(c.error(js.span(), "joints", msg));
            }
            js.get_ref()
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    lumped(
                        c,
                        j.get_ref(),
                        j.span(),
                        &format!("joints[{}]", i + 1),
                        total_mass_kg,
                    )
                })
                .collect::<Result<_, _>>()?
        }
    };
    let payload = match &raw.payload {
        Some(p) => lumped(c, p.get_ref(), p.span(), "payload", total_mass_kg)?,
        None => LumpedBody::default(),
    };
    let (drives, actuation) = match &raw.drives {
        None => (vec![], crate::analysis::Actuation::default()),
        Some(d) => super::drives::drives(c, d, links.len(), hub)?,
    };
    let pose_rad = match &raw.pose_rad {
        None => Vec::new(),
        Some(p) => {
            c.per_actuator(p, "pose_rad", links.len())?;
            c.reals(p, "pose_rad", Allowed::Within(-POSE_LIMIT_RAD, POSE_LIMIT_RAD))?
        }
    };
    let arm = Arm {
        links,
        hub,
        joints,
        payload,
        drives,
        pose_rad,
    };
    let elastic = arm.elastic_modes();
    let mode_count = match raw.modes.as_ref().and_then(|m| m.count.as_ref()) {
        Some(n) => c.count(
            n,
            "modes.count",
            Allowed::Count(1, elastic.min(MAX_MODE_COUNT) as i64),
        )?,
        None => 6.min(elastic),
    };
    let torques = match &raw.torques {
        None => vec![TorqueProfile::None; arm.links.len()],
        Some(ts) => torques(c, ts, &arm)?,
    };
    let simulation = super::simulation::simulation(c, raw.simulation.as_ref(), arm.links.len())?;
    let nonlinear = simulation.model == Equations::Nonlinear;
    let gravity_m_s2 = match &raw.gravity {
        None => 0.0,
        Some(g) => gravity(c, g, &arm, nonlinear)?,
    };
    let optimization = match &raw.optimization {
        None => None,
        Some(o) => Some(super::optimization::settings(c, o, &arm, gravity_m_s2)?),
    };
    let pareto = match &raw.optimization {
        None => None,
        Some(o) => super::optimization::pareto(c, o)?,
    };
    let sweep = match &raw.sweep {
        None => None,
        Some(sw) => Some(super::sweep::sweep(c, path, text, sw, optimization.is_some())?),
    };
    let settle_band_m = c.real_or(
        &raw.metrics.as_ref().and_then(|m| m.settle_band_m.clone()),
        "metrics.settle_band_m",
        Allowed::Positive,
        crate::analysis::DEFAULT_SETTLE_BAND_M,
    )?;
    if nonlinear {
        nonlinear_feedforward(c, &raw, &arm, &actuation)?;
    }
    let mut problem = Problem {
        sweep,
        optimization,
        pareto,
        actuation,
        settle_band_m,
        gravity_m_s2,
        name,
        description: raw.description.unwrap_or_default(),
        arm,
        mode_count,
        torques,
        simulation,
        study: None,
    };
    if let Some(st) = &raw.study {
        problem.study = Some(super::study::study(c, path, text, st, &problem)?);
    }
    Ok(problem)
}

/// Largest gravity accepted, m/s²: far above any planet's surface.
const MAX_GRAVITY_M_S2: f64 = 1000.0;

/// The nonlinear model's rigid feed-forward is the rigid arm's inverse
/// dynamics along the references: every moving actuator must then follow
/// one (servo) or be locked; a free joint would need its own rigid motion
/// integrated alongside.
fn nonlinear_feedforward(
    c: &Checker,
    raw: &RawProblem,
    arm: &Arm,
    actuation: &crate::analysis::Actuation,
) -> Result<(), InputError> {
    if !actuation.feedforward.iter().any(|&f| f) {
        return Ok(());
    }
    let free = (0..arm.links.len()).find(|&k| arm.moves(k) && arm.drive(k) == crate::model::Drive::Free);
    match free {
        None => Ok(()),
        Some(k) => {
            let span = raw
                .simulation
                .as_ref()
                .and_then(|s| s.model.as_ref())
                .map(Spanned::span)
                .unwrap_or_default();
            Err(c.error(
                span,
                "simulation.model",
                format!(
                    "\"nonlinear\" with feedforward = \"rigid\" needs every moving actuator to be a servo, \
                     and actuator {} is free (use the linear model, or drive it by a servo)",
                    k + 1
                ),
            ))
        }
    }
}

/// `[gravity]`: g in range, and for the linear model every actuator held
/// (servo, locked or the clamped hub): it has no equilibrium with a free
/// joint under a load. The nonlinear model carries the full weight.
fn gravity(c: &Checker, g: &Spanned<RawGravity>, arm: &Arm, nonlinear: bool) -> Result<f64, InputError> {
    let value = c.real_or(
        &g.get_ref().acceleration_m_s2,
        "gravity.acceleration_m_s2",
        Allowed::Within(0.0, MAX_GRAVITY_M_S2),
        0.0,
    )?;
    let free = (0..arm.links.len())
        .find(|&k| arm.drive(k) == crate::model::Drive::Free && !(k == 0 && arm.hub == Hub::Clamped));
    match free {
        Some(k) if value > 0.0 && !nonlinear => Err(c.error(
            g.span(),
            "gravity",
            format!(
                "actuator {} is free: under gravity the linear model needs every joint held; \
                 give it a [[drives]] entry of kind \"servo\" or \"locked\", or set [simulation] model = \"nonlinear\"",
                k + 1
            ),
        )),
        _ => Ok(value),
    }
}

/// Names become folder names under results/: keep them to a safe alphabet
/// and a length a file system takes. `span` locates the value (0..0 for
/// the default taken from the file name).
fn checked_name(c: &Checker, s: &str, span: Range<usize>) -> Result<String, InputError> {
    let ok = !s.is_empty()
        && s.chars()
            .all(|ch| ch.is_ascii_alphanumeric() || "-_.".contains(ch))
        && !s.starts_with('.');
    if !ok {
        return Err(c.error(
            span,
            "name",
            format!(
                "must be letters, digits, '-', '_' or '.', not starting with '.' (a folder name), got {s:?}"
            ),
        ));
    }
    if s.len() > MAX_NAME_BYTES {
        return Err(c.error(
            span,
            "name",
            format!(
                "must be at most {MAX_NAME_BYTES} characters (a folder name), got {}",
                s.len()
            ),
        ));
    }
    Ok(s.to_string())
}

/// `section = "solid"` or `{ tube_wall_m = t }`, t < d/2 at every node.
fn section(
    c: &Checker,
    v: &Spanned<toml::Value>,
    key: impl std::fmt::Display,
    diameters_m: &[f64],
) -> Result<Section, InputError> {
    let expected = "must be \"solid\" or { tube_wall_m = t }";
    match v.get_ref() {
        toml::Value::String(s) if s == "solid" => Ok(Section::Solid),
        toml::Value::Table(t) if t.len() == 1 && t.contains_key("tube_wall_m") => {
            let wall = t["tube_wall_m"]
                .as_float()
                .or_else(|| t["tube_wall_m"].as_integer().map(|i| i as f64));
            let thinnest = diameters_m.iter().copied().fold(f64::INFINITY, f64::min);
            match wall {
                Some(w) if w.is_finite() && w > 0.0 && 2.0 * w < thinnest => Ok(Section::Tube { wall_m: w }),
                Some(w) => Err(c.error(
                    v.span(),
                    format!("{key}.tube_wall_m"),
                    format!(
                        "must be in (0, d/2) with d = {} m the thinnest nodal diameter, got {}",
                        Num(thinnest),
                        Num(w)
                    ),
                )),
                None => Err(c.error(
                    v.span(),
                    format!("{key}.tube_wall_m"),
                    format!("must be a number, got {}", t["tube_wall_m"]),
                )),
            }
        }
        other => Err(c.error(v.span(), key, format!("{expected}, got {other}"))),
    }
}

fn link(c: &Checker, l: &RawLink, span: Range<usize>, key: &str) -> Result<Link, InputError> {
    let k = |name: &'static str| Dotted(key, name);
    let length_m = c.real(&l.length_m, k("length_m"), Allowed::Positive)?;
    let elements = c.count(&l.elements, k("elements"), Allowed::Count(1, MAX_ELEMENTS))?;
    let youngs_modulus_pa = c.real(&l.youngs_modulus_pa, k("youngs_modulus_pa"), Allowed::Positive)?;
    let density_kg_m3 = c.real(&l.density_kg_m3, k("density_kg_m3"), Allowed::Positive)?;
    let given = [l.diameter_m.is_some(), l.diameters_m.is_some(), l.taper.is_some()];
    let diameters_m = match (&l.diameter_m, &l.diameters_m, &l.taper) {
        _ if given.iter().filter(|&&g| g).count() > 1 => {
            return Err(c.error(
                span,
                key,
                "give exactly one of diameter_m, diameters_m, taper; got more than one",
            ));
        }
        (Some(d), _, _) => vec![c.real(d, k("diameter_m"), Allowed::Positive)?; elements + 1],
        (_, Some(ds), _) => {
            let values = c.reals(ds, k("diameters_m"), Allowed::Positive)?;
            if values.len() != elements + 1 {
                let msg = format!(
                    "needs elements + 1 = {} nodal values, got {}",
                    elements + 1,
                    values.len()
                );
                return Err(c.error(ds.span(), k("diameters_m"), msg));
            }
            values
        }
        (_, _, Some(t)) => {
            let root = c.real(&t.get_ref().root_m, k("taper.root_m"), Allowed::Positive)?;
            let tip = c.real(&t.get_ref().tip_m, k("taper.tip_m"), Allowed::Positive)?;
            (0..=elements)
                .map(|i| root + (tip - root) * i as f64 / elements as f64)
                .collect()
        }
        (None, None, None) => {
            return Err(c.error(
                span,
                key,
                "needs its diameter: one of diameter_m, diameters_m or taper",
            ));
        }
    };
    let section = match &l.section {
        None => Section::Solid,
        Some(v) => section(c, v, k("section"), &diameters_m)?,
    };
    let link = Link {
        length_m,
        youngs_modulus_pa,
        density_kg_m3,
        diameters_m,
        section,
        yield_strength_pa: l
            .yield_strength_pa
            .as_ref()
            .map(|y| c.real(y, k("yield_strength_pa"), Allowed::Positive))
            .transpose()?,
    };
    if !link.mass_kg().is_finite() {
        let msg = format!(
            "has a mass of {} kg, beyond double precision",
            Num(link.mass_kg())
        );
        return Err(c.error(span, key, msg));
    }
    if let Some(what) = link.out_of_range() {
        let msg = format!("gives {what}, {OUTSIDE_DOUBLE}: use other units");
        return Err(c.error(span, key, msg));
    }
    Ok(link)
}

fn hub(c: &Checker, h: &RawHub, span: Range<usize>, total_mass_kg: f64) -> Result<Hub, InputError> {
    if h.clamped.as_ref().is_some_and(|b| *b.get_ref()) {
        if h.inertia_kg_m2.is_some() || h.mass_ratio.is_some() || h.radius_m.is_some() {
            return Err(c.error(
                span,
                "hub",
                "a clamped hub takes no inertia_kg_m2, mass_ratio or radius_m",
            ));
        }
        return Ok(Hub::Clamped);
    }
    let inertia_kg_m2 = match (&h.inertia_kg_m2, &h.mass_ratio, &h.radius_m) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(c.error(
                span,
                "hub",
                "give either inertia_kg_m2 or mass_ratio with radius_m, not both",
            ));
        }
        (Some(j), None, None) => c.real(j, "hub.inertia_kg_m2", Allowed::NonNegative)?,
        (None, Some(beta), Some(radius)) => {
            let beta = c.real(beta, "hub.mass_ratio", Allowed::NonNegative)?;
            let r = c.real(radius, "hub.radius_m", Allowed::Positive)?;
            let j = 0.5 * beta * total_mass_kg * r * r;
            if !j.is_finite() {
                let msg = format!(
                    "gives a hub inertia ½ m r² of {} kg·m², beyond double precision",
                    Num(j)
                );
                return Err(c.error(radius.span(), "hub.radius_m", msg));
            }
            j
        }
        (None, Some(_), None) => {
            return Err(c.error(
                span,
                "hub",
                "mass_ratio needs radius_m (the hub is a solid disc: J = ½ m r²)",
            ));
        }
        (None, None, Some(_)) => return Err(c.error(span, "hub", "radius_m needs mass_ratio")),
        (None, None, None) => 0.0,
    };
    Ok(Hub::Free { inertia_kg_m2 })
}

fn lumped(
    c: &Checker,
    b: &RawLumped,
    span: Range<usize>,
    key: &str,
    total_mass_kg: f64,
) -> Result<LumpedBody, InputError> {
    let mass_kg = match (&b.mass_ratio, &b.mass_kg) {
        (Some(_), Some(_)) => {
            return Err(c.error(span, key, "give either mass_ratio or mass_kg, not both"));
        }
        (Some(r), None) => {
            let m = c.real(r, Dotted(key, "mass_ratio"), Allowed::NonNegative)? * total_mass_kg;
            if !m.is_finite() {
                let msg = format!("gives a mass of {} kg, beyond double precision", Num(m));
                return Err(c.error(r.span(), format!("{key}.mass_ratio"), msg));
            }
            m
        }
        (None, Some(m)) => c.real(m, Dotted(key, "mass_kg"), Allowed::NonNegative)?,
        (None, None) => 0.0,
    };
    let inertia_kg_m2 = c.real_or(
        &b.inertia_kg_m2,
        Dotted(key, "inertia_kg_m2"),
        Allowed::NonNegative,
        0.0,
    )?;
    Ok(LumpedBody {
        mass_kg,
        inertia_kg_m2,
    })
}
