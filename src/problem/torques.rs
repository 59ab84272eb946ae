//! Validation of `[[torques]]`: one profile per actuator, each in range,
//! none on a clamped hub or a locked drive.

use std::ops::Range;

use toml::Spanned;

use super::check::{Allowed, Checker, Dotted};
use super::error::InputError;
use super::raw::RawTorque;
use crate::analysis::{MAX_TORQUE_NM, TorqueProfile};
use crate::model::{Arm, Hub};
use crate::number::Num;

pub(super) fn torques(
    c: &Checker,
    ts: &Spanned<Vec<Spanned<RawTorque>>>,
    arm: &Arm,
) -> Result<Vec<TorqueProfile>, InputError> {
    let n = arm.links.len();
    c.per_actuator(ts, "torques", n)?;
    let profiles = ts
        .get_ref()
        .iter()
        .enumerate()
        .map(|(i, t)| torque(c, t.get_ref(), t.span(), &format!("torques[{}]", i + 1)))
        .collect::<Result<Vec<_>, _>>()?;
    if arm.hub == Hub::Clamped && profiles[0] != TorqueProfile::None {
        let t = &ts.get_ref()[0];
        return Err(c.error(
            t.span(),
            "torques[1]",
            "a clamped hub has no actuator: profile must be \"none\"",
        ));
    }
    if let Some(k) =
        (0..n).find(|&k| arm.drive(k) == crate::model::Drive::Locked && profiles[k] != TorqueProfile::None)
    {
        let t = &ts.get_ref()[k];
        return Err(c.error(
            t.span(),
            format!("torques[{}]", k + 1),
            "a locked drive holds its joint: profile must be \"none\"",
        ));
    }
    Ok(profiles)
}

fn torque(c: &Checker, t: &RawTorque, span: Range<usize>, key: &str) -> Result<TorqueProfile, InputError> {
    let k = |name: &'static str| Dotted(key, name);
    let profile = t.profile.as_ref().map_or("none", |p| p.get_ref().as_str());
    let only = |allowed: &[&str]| -> Result<(), InputError> {
        // Where each key is given.
        let present = [
            ("amplitude_nm", t.amplitude_nm.as_ref().map(Spanned::span)),
            ("duration_s", t.duration_s.as_ref().map(Spanned::span)),
            ("ramp_fraction", t.ramp_fraction.as_ref().map(Spanned::span)),
            ("times_s", t.times_s.as_ref().map(Spanned::span)),
            ("values_nm", t.values_nm.as_ref().map(Spanned::span)),
        ];
        let misplaced = present
            .into_iter()
            .find_map(|(name, at)| at.filter(|_| !allowed.contains(&name)).map(|at| (name, at)));
        match misplaced {
            Some((name, at)) => Err(c.error(at, k(name), format!("does not apply to profile \"{profile}\""))),
            None => Ok(()),
        }
    };
    let amplitude = || {
        c.real_or(
            &t.amplitude_nm,
            k("amplitude_nm"),
            Allowed::Within(-MAX_TORQUE_NM, MAX_TORQUE_NM),
            0.0,
        )
    };
    let duration = || c.real_or(&t.duration_s, k("duration_s"), Allowed::Positive, 2.0);
    let shaped = ["amplitude_nm", "duration_s"];
    Ok(match profile {
        "none" => {
            only(&[])?;
            TorqueProfile::None
        }
        "sine" => {
            only(&shaped)?;
            TorqueProfile::Sine {
                amplitude_nm: amplitude()?,
                duration_s: duration()?,
            }
        }
        "bang-bang" => {
            only(&shaped)?;
            TorqueProfile::BangBang {
                amplitude_nm: amplitude()?,
                duration_s: duration()?,
            }
        }
        "triangular" => {
            only(&shaped)?;
            TorqueProfile::Triangular {
                amplitude_nm: amplitude()?,
                duration_s: duration()?,
            }
        }
        "trapezoidal" => {
            only(&["amplitude_nm", "duration_s", "ramp_fraction"])?;
            let ramp_fraction = c.real_or(
                &t.ramp_fraction,
                k("ramp_fraction"),
                Allowed::Above(0.0, 0.5),
                0.25,
            )?;
            TorqueProfile::Trapezoidal {
                amplitude_nm: amplitude()?,
                duration_s: duration()?,
                ramp_fraction,
            }
        }
        "table" => {
            only(&["times_s", "values_nm"])?;
            table(c, t, span, key)?
        }
        other => {
            let msg = format!(
                "must be one of sine, bang-bang, triangular, trapezoidal, table, none; got {other:?}"
            );
            let at = t.profile.as_ref().map_or(span, |p| p.span());
            return Err(c.error(at, k("profile"), msg));
        }
    })
}

fn table(c: &Checker, t: &RawTorque, span: Range<usize>, key: &str) -> Result<TorqueProfile, InputError> {
    let (Some(times), Some(values)) = (&t.times_s, &t.values_nm) else {
        return Err(c.error(span, key, "profile \"table\" needs times_s and values_nm"));
    };
    let times_s = c.reals(times, format!("{key}.times_s"), Allowed::NonNegative)?;
    let values_nm = c.reals(
        values,
        format!("{key}.values_nm"),
        Allowed::Within(-MAX_TORQUE_NM, MAX_TORQUE_NM),
    )?;
    if times_s.len() < 2 || times_s.len() != values_nm.len() {
        let msg = format!(
            "needs as many values as times_s ({}, at least 2), got {}",
            times_s.len(),
            values_nm.len()
        );
        return Err(c.error(values.span(), format!("{key}.values_nm"), msg));
    }
    if let Some(i) = (1..times_s.len()).find(|&i| times_s[i] <= times_s[i - 1]) {
        let msg = format!(
            "must be strictly increasing, got {} after {}",
            Num(times_s[i]),
            Num(times_s[i - 1])
        );
        return Err(c.error(
            times.get_ref()[i].span(),
            format!("{key}.times_s[{}]", i + 1),
            msg,
        ));
    }
    Ok(TorqueProfile::Table { times_s, values_nm })
}
