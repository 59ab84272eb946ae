//! Validation of `[optimization]` (docs/problem-file.md), including feasibility: the
//! mass targets must be reachable within the diameter bounds.

use toml::Spanned;

use super::check::{Allowed, Checker};
use super::error::InputError;
use super::raw::RawOptimization;
use super::validate::POSE_LIMIT_RAD;
use crate::model::Arm;
use crate::number::Num;
use crate::optimize::{
    MassTarget, Objective, OptimizationSettings, Parametrization, ParetoLevels, StaticLimit,
};

pub fn settings(
    c: &Checker,
    o: &Spanned<RawOptimization>,
    arm: &Arm,
    gravity_m_s2: f64,
) -> Result<OptimizationSettings, InputError> {
    let span = o.span();
    let o = o.get_ref();
    let objective = objective(c, o, span.clone())?;
    let static_limit = static_limit(c, o, arm, gravity_m_s2)?;
    let n = arm.links.len();
    let links = match &o.links {
        None => (0..n).collect(),
        Some(ls) => {
            let mut links = Vec::new();
            for (i, l) in ls.get_ref().iter().enumerate() {
                let k = c.count(
                    l,
                    format!("optimization.links[{}]", i + 1),
                    Allowed::Count(1, n as i64),
                )? - 1;
                if links.contains(&k) {
                    return Err(c.error(
                        l.span(),
                        format!("optimization.links[{}]", i + 1),
                        format!("link {} is listed twice", k + 1),
                    ));
                }
                links.push(k);
            }
            if links.is_empty() {
                return Err(c.error(
                    ls.span(),
                    "optimization.links",
                    "needs at least one link, got none",
                ));
            }
            links.sort_unstable();
            links
        }
    };
    let parametrization = match &o.parametrization {
        None => Parametrization::Nodal,
        Some(p) => parametrization(c, p, arm, &links)?,
    };
    let diameter_min_m = c.real(
        &o.diameter_min_m,
        "optimization.diameter_min_m",
        Allowed::Positive,
    )?;
    if let Some((k, wall)) = links
        .iter()
        .filter_map(|&k| arm.links[k].section.wall_m().map(|w| (k, w)))
        .find(|&(_, w)| diameter_min_m <= 2.0 * w)
    {
        let msg = format!(
            "must exceed twice link {}'s tube wall ({} m), got {}",
            k + 1,
            Num(2.0 * wall),
            Num(diameter_min_m)
        );
        return Err(c.error(o.diameter_min_m.span(), "optimization.diameter_min_m", msg));
    }
    let max_key = "optimization.diameter_max_m";
    let diameter_max_m = c.real(&o.diameter_max_m, max_key, Allowed::Positive)?;
    if diameter_max_m <= diameter_min_m {
        let msg = format!(
            "must be > diameter_min_m = {}, got {}",
            Num(diameter_min_m),
            Num(diameter_max_m)
        );
        return Err(c.error(o.diameter_max_m.span(), max_key, msg));
    }
    let mass = match (&o.mass, &o.mass_max_kg) {
        (Some(_), Some(m)) => {
            return Err(c.error(
                m.span(),
                "optimization.mass_max_kg",
                "give either mass = \"initial\" or mass_max_kg, not both",
            ));
        }
        (Some(m), None) if m.get_ref() != "initial" => {
            return Err(c.error(
                m.span(),
                "optimization.mass",
                format!("must be \"initial\" (or give mass_max_kg), got {:?}", m.get_ref()),
            ));
        }
        (_, Some(m)) => {
            let values = c.reals(m, "optimization.mass_max_kg", Allowed::Positive)?;
            if values.len() != links.len() {
                let msg = format!(
                    "needs one mass per designed link ({}), got {}",
                    links.len(),
                    values.len()
                );
                return Err(c.error(m.span(), "optimization.mass_max_kg", msg));
            }
            MassTarget::Max(values)
        }
        _ => MassTarget::Initial,
    };
    if objective == Objective::MaxFundamental {
        feasible(
            c,
            o,
            span.clone(),
            arm,
            &links,
            &mass,
            diameter_min_m,
            diameter_max_m,
        )?;
    }
    let elastic = arm.elastic_modes();
    let modes_in_bound = match &o.modes_in_bound {
        Some(m) => c.count(
            m,
            "optimization.modes_in_bound",
            Allowed::Count(1, elastic.min(20) as i64),
        )?,
        None => 3.min(elastic),
    };
    let max_iterations = match &o.max_iterations {
        Some(m) => c.count(m, "optimization.max_iterations", Allowed::Count(1, 100_000))? as u64,
        None => 100,
    };
    let move_limit = c.real_or(
        &o.move_limit,
        "optimization.move_limit",
        Allowed::Above(0.0, 1.0),
        0.1,
    )?;
    let tolerance = c.real_or(
        &o.tolerance,
        "optimization.tolerance",
        Allowed::Within(1e-15, 0.1),
        1e-6,
    )?;
    let poses_rad = match &o.poses_rad {
        None => Vec::new(),
        Some(poses) => {
            if poses.get_ref().is_empty() {
                return Err(c.error(
                    poses.span(),
                    "optimization.poses_rad",
                    "needs at least one pose".to_string(),
                ));
            }
            poses
                .get_ref()
                .iter()
                .enumerate()
                .map(|(i, pose)| {
                    let key = format!("optimization.poses_rad[{}]", i + 1);
                    c.per_actuator(pose, &key, n)?;
                    c.reals(pose, &key, Allowed::Within(-POSE_LIMIT_RAD, POSE_LIMIT_RAD))
                })
                .collect::<Result<Vec<_>, _>>()?
        }
    };
    Ok(OptimizationSettings {
        objective,
        static_limit,
        links,
        parametrization,
        diameter_min_m,
        diameter_max_m,
        mass,
        modes_in_bound,
        max_iterations,
        move_limit,
        tolerance,
        poses_rad,
    })
}

/// `objective` and `fundamental_min_hz`: min-mass needs the frequency and
/// chooses the masses itself (no `mass`, `mass_max_kg` or `pareto`).
fn objective(
    c: &Checker,
    o: &RawOptimization,
    span: std::ops::Range<usize>,
) -> Result<Objective, InputError> {
    let min_mass = match &o.objective {
        None => false,
        Some(s) => match s.get_ref().as_str() {
            "max-fundamental" => false,
            "min-mass" => true,
            other => {
                let msg = format!("must be \"max-fundamental\" or \"min-mass\", got {other:?}");
                return Err(c.error(s.span(), "optimization.objective", msg));
            }
        },
    };
    if !min_mass {
        if let Some(f) = &o.fundamental_min_hz {
            let msg = "is the target of objective = \"min-mass\"; add that objective or remove the key";
            return Err(c.error(f.span(), "optimization.fundamental_min_hz", msg));
        }
        return Ok(Objective::MaxFundamental);
    }
    let Some(f) = &o.fundamental_min_hz else {
        let msg = "objective = \"min-mass\" needs fundamental_min_hz, the frequency to reach";
        return Err(c.error(span, "optimization.fundamental_min_hz", msg));
    };
    let fundamental_min_hz = c.real(f, "optimization.fundamental_min_hz", Allowed::Positive)?;
    let chosen = [
        ("mass", o.mass.as_ref().map(|m| m.span())),
        ("mass_max_kg", o.mass_max_kg.as_ref().map(|m| m.span())),
        ("pareto", o.pareto.as_ref().map(|m| m.span())),
    ];
    if let Some((key, Some(at))) = chosen.into_iter().find(|(_, s)| s.is_some()) {
        let msg = "does not apply to objective = \"min-mass\", which chooses the designed links' masses";
        return Err(c.error(at, format!("optimization.{key}"), msg));
    }
    Ok(Objective::MinMass { fundamental_min_hz })
}

/// `static_tip_deflection_max_m`: needs `[gravity]` and every moving
/// actuator held (the static equilibrium must exist).
fn static_limit(
    c: &Checker,
    o: &RawOptimization,
    arm: &Arm,
    gravity_m_s2: f64,
) -> Result<Option<StaticLimit>, InputError> {
    let Some(v) = &o.static_tip_deflection_max_m else {
        return Ok(None);
    };
    let key = "optimization.static_tip_deflection_max_m";
    let tip_deflection_max_m = c.real(v, key, Allowed::Positive)?;
    if gravity_m_s2 == 0.0 {
        return Err(c.error(v.span(), key, "needs a load: give [gravity] acceleration_m_s2"));
    }
    if let Some(k) = (0..arm.links.len()).find(|&k| arm.moves(k) && arm.drive(k) == crate::model::Drive::Free)
    {
        let msg = format!(
            "needs the static equilibrium, but actuator {} is free: give it a [[drives]] entry of kind \"servo\" or \"locked\"",
            k + 1
        );
        return Err(c.error(v.span(), key, msg));
    }
    Ok(Some(StaticLimit {
        tip_deflection_max_m,
        gravity_m_s2,
    }))
}

fn parametrization(
    c: &Checker,
    p: &Spanned<toml::Value>,
    arm: &Arm,
    links: &[usize],
) -> Result<Parametrization, InputError> {
    let key = "optimization.parametrization";
    let expected = "must be \"nodal\", \"linear\" or { bspline = k }";
    match p.get_ref() {
        toml::Value::String(s) if s == "nodal" => Ok(Parametrization::Nodal),
        toml::Value::String(s) if s == "linear" => Ok(Parametrization::Linear),
        toml::Value::Table(t) if t.len() == 1 && t.contains_key("bspline") => {
            let fewest = links
                .iter()
                .map(|&k| arm.links[k].elements() + 1)
                .min()
                .unwrap_or(2);
            match t["bspline"].as_integer() {
                Some(k) if (2..=fewest as i64).contains(&k) => Ok(Parametrization::Bspline(k as usize)),
                Some(k) => Err(c.error(
                    p.span(),
                    format!("{key}.bspline"),
                    format!("must be in 2..={fewest} (control points ≤ nodes), got {k}"),
                )),
                None => Err(c.error(
                    p.span(),
                    format!("{key}.bspline"),
                    format!("must be an integer, got {}", t["bspline"]),
                )),
            }
        }
        other => Err(c.error(p.span(), key, format!("{expected}, got {other}"))),
    }
}

/// Each designed link's mass target must lie between the masses at d_min
/// and d_max everywhere (equality), or above the mass at d_min (bound).
#[allow(clippy::too_many_arguments)]
fn feasible(
    c: &Checker,
    o: &RawOptimization,
    span: std::ops::Range<usize>,
    arm: &Arm,
    links: &[usize],
    mass: &MassTarget,
    lo: f64,
    hi: f64,
) -> Result<(), InputError> {
    for (i, &k) in links.iter().enumerate() {
        let link = &arm.links[k];
        let at = |d: f64| {
            link.clone()
                .with_diameters(vec![d; link.diameters_m.len()])
                .mass_kg()
        };
        let (min, max) = (at(lo), at(hi));
        match mass {
            MassTarget::Initial => {
                let m = link.mass_kg();
                if m < min || m > max {
                    let msg = format!(
                        "link {} keeps its initial mass {m:.6} kg, but the diameter bounds allow only [{min:.6}, {max:.6}] kg",
                        k + 1
                    );
                    return Err(c.error(span, "optimization", msg));
                }
            }
            MassTarget::Max(values) | MassTarget::Equal(values) => {
                if values[i] < min {
                    let msg = format!(
                        "[{}] must be ≥ {min:.6} kg, the mass of link {} at diameter_min_m everywhere, got {}",
                        i + 1,
                        k + 1,
                        values[i]
                    );
                    let at_span = o
                        .mass_max_kg
                        .as_ref()
                        .map_or(span.clone(), |m| m.get_ref()[i].span());
                    return Err(c.error(at_span, "optimization.mass_max_kg", msg));
                }
            }
        }
    }
    Ok(())
}

/// Largest mass ratio of a Pareto level, and most levels.
const PARETO_MAX_RATIO: f64 = 10.0;
const PARETO_MAX_POINTS: i64 = 50;

/// `[optimization] pareto`: 0 < mass_from < mass_to ≤ 10, 2 to 50 points,
/// levels of each link's initial mass (so not with `mass_max_kg`).
pub fn pareto(c: &Checker, o: &Spanned<RawOptimization>) -> Result<Option<ParetoLevels>, InputError> {
    let raw = o.get_ref();
    let Some(p) = &raw.pareto else {
        return Ok(None);
    };
    if raw.mass_max_kg.is_some() {
        return Err(c.error(
            p.span(),
            "optimization.pareto",
            "levels multiply each link's initial mass: give mass = \"initial\", not mass_max_kg".to_string(),
        ));
    }
    let r = p.get_ref();
    let from = c.real(
        &r.mass_from,
        "optimization.pareto.mass_from",
        Allowed::Above(0.0, PARETO_MAX_RATIO),
    )?;
    let to = c.real(
        &r.mass_to,
        "optimization.pareto.mass_to",
        Allowed::Above(0.0, PARETO_MAX_RATIO),
    )?;
    if to <= from {
        let msg = format!("must be > mass_from = {}, got {}", Num(from), Num(to));
        return Err(c.error(r.mass_to.span(), "optimization.pareto.mass_to", msg));
    }
    let points = c.count(
        &r.points,
        "optimization.pareto.points",
        Allowed::Count(2, PARETO_MAX_POINTS),
    )?;
    Ok(Some(ParetoLevels {
        mass_from: from,
        mass_to: to,
        points,
    }))
}
