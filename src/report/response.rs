//! Results of a simulation: `response.csv` and the four-panel
//! `response.svg` (hub angle, joint angle, residual tip 1, residual tip 2;
//! for other N one panel per angle and per tip). The same figure overlays
//! several labelled responses (sweeps, initial vs optimized).

use crate::analysis::Response;

use super::plot::{Figure, Panel, Series};
use super::table::Table;

/// `t_s, theta1_rad, …, thetaN_rad, tip1_m, …, tipN_m, y_tip_m`.
pub fn response_table(r: &Response) -> String {
    let n = r.theta_rad.len();
    let mut header: Vec<String> = vec!["t_s".into()];
    header.extend((1..=n).map(|k| format!("theta{k}_rad")));
    header.extend((1..=n).map(|k| format!("tip{k}_m")));
    header.push("y_tip_m".into());
    let mut t = Table::new(&header);
    let mut row = Vec::with_capacity(header.len());
    for i in 0..r.time_s.len() {
        row.clear();
        row.push(r.time_s[i]);
        row.extend(r.theta_rad.iter().map(|x| x[i]));
        row.extend(r.tip_m.iter().map(|x| x[i]));
        row.push(r.y_tip_m[i]);
        t.numbers(&row);
    }
    t.into_string()
}

/// One curve per run of `quantity(run)` against time, at times `keep` accepts.
fn curves(
    runs: &[(String, &Response)],
    quantity: impl Fn(&Response) -> &[f64],
    keep: impl Fn(&Response, f64) -> bool,
) -> Vec<Series> {
    runs.iter()
        .map(|(label, r)| Series {
            label: label.clone(),
            points: r
                .time_s
                .iter()
                .copied()
                .zip(quantity(r).iter().copied())
                .filter(|&(t, _)| keep(r, t))
                .collect(),
        })
        .collect()
}

/// One panel per joint angle (whole run) and per tip (after the
/// excitation window, where it has one), one curve per response.
pub fn response_figure(title: &str, runs: &[(String, &Response)]) -> Figure {
    let Some((_, first)) = runs.first() else {
        return Figure {
            title: title.to_string(),
            columns: 2,
            panels: vec![],
        };
    };
    let n = first.theta_rad.len();
    let mut panels = Vec::new();
    for k in 0..n {
        panels.push(Panel {
            title: if k == 0 {
                "hub angle θ1".to_string()
            } else {
                format!("joint angle θ{}", k + 1)
            },
            x_label: "time t (s)".into(),
            y_label: format!("θ{} (rad)", k + 1),
            series: curves(runs, |r| &r.theta_rad[k], |_, _| true),
        });
    }
    let start = first.excitation_end_s;
    let residual = start > 0.0 && start < *first.time_s.last().unwrap_or(&0.0);
    for k in 0..n {
        panels.push(Panel {
            title: if residual {
                format!("residual tip {} (t > {start} s)", k + 1)
            } else {
                format!("tip {} deflection", k + 1)
            },
            x_label: "time t (s)".into(),
            y_label: format!("w{0}(L{0}) (m)", k + 1),
            series: curves(runs, |r| &r.tip_m[k], |r, t| !residual || t >= r.excitation_end_s),
        });
    }
    // The seed's layout for N = 2: angles on the top row, tips below.
    Figure {
        title: title.to_string(),
        columns: n.max(2),
        panels,
    }
}
