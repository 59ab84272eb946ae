//! Validation of `[[drives]]` (docs/problem-file.md): one entry per
//! actuator, hub first; each free, servo (with its gains) or locked.

use toml::Spanned;

use super::check::{Allowed, Checker};
use super::error::InputError;
use super::raw::RawDrive;
use crate::model::{Drive, Hub};

/// Largest servo gain accepted: far above any motor (a 1e9 N·m/rad servo
/// is already a rigid clamp for these arms), far below overflow.
const MAX_GAIN: f64 = 1e12;

pub fn drives(
    c: &Checker,
    raw: &Spanned<Vec<Spanned<RawDrive>>>,
    links: usize,
    hub: Hub,
) -> Result<Vec<Drive>, InputError> {
    if raw.get_ref().len() != links {
        let msg = format!(
            "needs {links} entries (hub, then each joint), got {}",
            raw.get_ref().len()
        );
        return Err(c.error(raw.span(), "drives", msg));
    }
    raw.get_ref()
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let drive = drive(c, d.get_ref(), d.span(), &format!("drives[{}]", i + 1))?;
            if i == 0 && hub == Hub::Clamped && drive != Drive::Free && drive != Drive::Locked {
                let msg = "a clamped hub is already locked: its drive must be \"free\" or \"locked\"";
                return Err(c.error(d.span(), "drives[1].kind", msg));
            }
            Ok(drive)
        })
        .collect()
}

fn drive(c: &Checker, d: &RawDrive, span: std::ops::Range<usize>, key: &str) -> Result<Drive, InputError> {
    let k = |name: &str| format!("{key}.{name}");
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
                    &k(name),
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
                    &k("stiffness_nm_rad"),
                    "a servo needs its proportional gain k_p > 0",
                ));
            };
            Ok(Drive::Servo {
                stiffness_nm_rad: c.real(kp, &k("stiffness_nm_rad"), Allowed::Above(0.0, MAX_GAIN))?,
                damping_nms_rad: c.real_or(
                    &d.damping_nms_rad,
                    &k("damping_nms_rad"),
                    Allowed::Within(0.0, MAX_GAIN),
                    0.0,
                )?,
            })
        }
        other => {
            let s = d.kind.as_ref().map(Spanned::span).unwrap_or(span);
            Err(c.error(
                s,
                &k("kind"),
                format!("must be one of free, servo, locked; got {other:?}"),
            ))
        }
    }
}
