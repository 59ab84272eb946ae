//! Validation of `[[drives]]` (docs/problem-file.md): one entry per
//! actuator, hub first; each free, servo (with its gains) or locked.

use toml::Spanned;

use super::check::{Allowed, Checker, Dotted};
use super::error::InputError;
use super::raw::{RawDrive, RawMove};
use crate::analysis::{Actuation, MAX_ANGLE_RAD, Move, MoveShape};
use crate::model::{Drive, Hub};

/// Largest servo gain accepted: far above any motor (a 1e9 N·m/rad servo
/// is already a rigid clamp for these arms), far below overflow.
const MAX_GAIN: f64 = 1e12;

/// The drives and the servos' references, one entry per actuator.
pub fn drives(
    c: &Checker,
    raw: &Spanned<Vec<Spanned<RawDrive>>>,
    links: usize,
    hub: Hub,
) -> Result<(Vec<Drive>, Actuation), InputError> {
    c.per_actuator(raw, "drives", links)?;
    let mut drives = Vec::with_capacity(links);
    let mut actuation = Actuation::default();
    for (i, d) in raw.get_ref().iter().enumerate() {
        let key = format!("drives[{}]", i + 1);
        let raw = d.get_ref();
        let drive = drive(c, raw, d.span(), &key)?;
        if i == 0 && hub == Hub::Clamped && drive != Drive::Free && drive != Drive::Locked {
            let msg = "a clamped hub is already locked: its drive must be \"free\" or \"locked\"";
            return Err(c.error(d.span(), "drives[1].kind", msg));
        }
        let servo = matches!(drive, Drive::Servo { .. });
        let only_servo = |s: std::ops::Range<usize>, name: &str| {
            c.error(
                s,
                format!("{key}.{name}"),
                format!("applies to servo drives only, not \"{}\"", drive.name()),
            )
        };
        let motion = match &raw.motion {
            Some(m) if !servo => return Err(only_servo(m.span(), "move")),
            Some(m) => Some(motion(c, m, &format!("{key}.move"))?),
            None => None,
        };
        let feedforward = match &raw.feedforward {
            Some(f) if !servo => return Err(only_servo(f.span(), "feedforward")),
            Some(f) => match f.get_ref().as_str() {
                "none" => false,
                "rigid" => true,
                other => {
                    return Err(c.error(
                        f.span(),
                        format!("{key}.feedforward"),
                        format!("must be one of none, rigid; got {other:?}"),
                    ));
                }
            },
            None => false,
        };
        drives.push(drive);
        actuation.moves.push(motion);
        actuation.feedforward.push(feedforward);
    }
    Ok((drives, actuation))
}

fn motion(c: &Checker, m: &Spanned<RawMove>, key: &str) -> Result<Move, InputError> {
    let k = |name: &'static str| Dotted(key, name);
    let r = m.get_ref();
    let shape_name = r.shape.as_ref().map_or("cycloidal", |s| s.get_ref().as_str());
    if let (Some(f), false) = (&r.ramp_fraction, shape_name == "trapezoidal") {
        return Err(c.error(
            f.span(),
            k("ramp_fraction"),
            format!("applies to shape \"trapezoidal\" only, not \"{shape_name}\""),
        ));
    }
    let shape = match shape_name {
        "cycloidal" => MoveShape::Cycloidal,
        "quintic" => MoveShape::Quintic,
        "trapezoidal" => MoveShape::Trapezoidal {
            ramp_fraction: c.real_or(
                &r.ramp_fraction,
                k("ramp_fraction"),
                Allowed::Above(0.0, 0.5),
                0.25,
            )?,
        },
        other => {
            let s = r.shape.as_ref().map(Spanned::span).unwrap_or(m.span());
            return Err(c.error(
                s,
                k("shape"),
                format!("must be one of cycloidal, quintic, trapezoidal; got {other:?}"),
            ));
        }
    };
    Ok(Move {
        angle_rad: c.real(
            &r.angle_rad,
            k("angle_rad"),
            Allowed::Within(-MAX_ANGLE_RAD, MAX_ANGLE_RAD),
        )?,
        duration_s: c.real(&r.duration_s, k("duration_s"), Allowed::Positive)?,
        start_s: c.real_or(&r.start_s, k("start_s"), Allowed::NonNegative, 0.0)?,
        shape,
    })
}

fn drive(c: &Checker, d: &RawDrive, span: std::ops::Range<usize>, key: &str) -> Result<Drive, InputError> {
    let k = |name: &'static str| Dotted(key, name);
    let kind = d.kind.as_ref().map_or("free", |s| s.get_ref().as_str());
    let servo_only = [
        ("stiffness_nm_rad", d.stiffness_nm_rad.as_ref().map(Spanned::span)),
        ("damping_nms_rad", d.damping_nms_rad.as_ref().map(Spanned::span)),
    ];
    match kind {
        "free" | "locked" => {
            if let Some((name, Some(s))) = servo_only.iter().find(|(_, s)| s.is_some()) {
                return Err(c.error(
                    s.clone(),
                    k(name),
                    format!("applies to servo drives only, not \"{kind}\""),
                ));
            }
            Ok(if kind == "free" {
                Drive::Free
            } else {
                Drive::Locked
            })
        }
        "servo" => {
            let Some(kp) = &d.stiffness_nm_rad else {
                return Err(c.error(
                    span,
                    k("stiffness_nm_rad"),
                    "a servo needs its proportional gain k_p > 0",
                ));
            };
            Ok(Drive::Servo {
                stiffness_nm_rad: c.real(kp, k("stiffness_nm_rad"), Allowed::Above(0.0, MAX_GAIN))?,
                damping_nms_rad: c.real_or(
                    &d.damping_nms_rad,
                    k("damping_nms_rad"),
                    Allowed::Within(0.0, MAX_GAIN),
                    0.0,
                )?,
            })
        }
        other => {
            let s = d.kind.as_ref().map(Spanned::span).unwrap_or(span);
            Err(c.error(
                s,
                k("kind"),
                format!("must be one of free, servo, locked; got {other:?}"),
            ))
        }
    }
}
