//! Results of a simulation: `response.csv`, streamed row by row, and the
//! response figure (hub angle, joint angle, residual tip 1, residual tip 2;
//! for other N one panel per angle and per tip), drawn from a bounded
//! envelope of each output. The same figure overlays several labelled
//! responses (sweeps, initial vs optimized).

use std::io::{self, Write};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::{Scope, ScopedJoinHandle};

use crate::analysis::{Response, Sample};

use super::plot::{Axis, Curve, Figure, Panel, Series};
use super::table::CsvStream;

/// Time buckets of an envelope: about two per pixel column of a panel.
const BUCKETS: usize = 800;

/// The header of `response.csv` for `n` links, with θ_ref of the
/// actuators in `layout.moves` (0-based).
fn header(n: usize, layout: &RowLayout) -> Vec<String> {
    let mut header: Vec<String> = vec!["t_s".into()];
    header.extend((1..=n).map(|k| format!("theta{k}_rad")));
    header.extend((1..=n).map(|k| format!("tip{k}_m")));
    if layout.x_tip {
        header.push("x_tip_m".into());
    }
    header.push("y_tip_m".into());
    header.extend((1..=n).map(|k| format!("tau{k}_nm")));
    header.extend(layout.moves.iter().map(|k| format!("theta_ref{}_rad", k + 1)));
    header
}

/// `response.csv` (`t_s, theta1_rad, …, thetaN_rad, tip1_m, …, tipN_m,
/// [x_tip_m,] y_tip_m, tau1_nm, …, tauN_nm`, then `theta_refK_rad` of each
/// actuator with a move; `x_tip_m` from the nonlinear model only), one row
/// per sample as it is computed.
pub struct ResponseCsv<W: Write> {
    table: CsvStream<W>,
    layout: RowLayout,
    row: Vec<f64>,
}

/// Which values of a [`Sample`] make a row, in order.
#[derive(Debug, Clone)]
struct RowLayout {
    /// The actuators whose θ_ref is written (0-based).
    moves: Vec<usize>,
    /// Whether the tip's absolute X is written (nonlinear model).
    x_tip: bool,
}

impl RowLayout {
    fn width(&self, links: usize) -> usize {
        3 * links + 2 + self.moves.len() + usize::from(self.x_tip)
    }

    /// Appends the row of `s` to `row`.
    fn extend(&self, s: Sample<'_>, row: &mut Vec<f64>) {
        row.push(s.time_s);
        row.extend_from_slice(s.theta_rad);
        row.extend_from_slice(s.tip_m);
        if self.x_tip {
            row.push(s.x_tip_m.unwrap_or(f64::NAN));
        }
        row.push(s.y_tip_m);
        row.extend_from_slice(s.tau_nm);
        row.extend(self.moves.iter().map(|&k| s.theta_ref_rad[k]));
    }
}

impl<W: Write> ResponseCsv<W> {
    /// `moving[k]` when actuator k follows a move (its θ_ref is written);
    /// `x_tip` for the nonlinear model's absolute tip X.
    pub fn new(w: W, links: usize, moving: &[bool], x_tip: bool) -> io::Result<Self> {
        let moves: Vec<usize> = (0..links)
            .filter(|&k| moving.get(k).copied().unwrap_or(false))
            .collect();
        let layout = RowLayout { moves, x_tip };
        Ok(Self {
            table: CsvStream::new(w, &header(links, &layout))?,
            row: Vec::with_capacity(layout.width(links)),
            layout,
        })
    }

    pub fn push(&mut self, s: Sample<'_>) -> io::Result<()> {
        self.row.clear();
        self.layout.extend(s, &mut self.row);
        self.table.numbers(&self.row)
    }

    pub fn finish(self) -> io::Result<W> {
        self.table.finish()
    }
}

/// Rows per batch handed to the writing thread.
const BATCH_ROWS: usize = 2048;

/// Batches in flight: one being filled, the others queued or being written.
const BATCHES: usize = 3;

/// A [`ResponseCsv`] written on a thread of its own: samples are gathered
/// into batches of rows and sent over a bounded channel, so formatting and
/// writing overlap the integration and memory stays bounded (a few batches).
/// Written batches come back to be filled again: a batch is larger than
/// the allocator's threshold for fresh pages, which the kernel would
/// otherwise clear for every batch. The thread, idle until the first batch
/// is full, makes the other batches and writes their pages once, so that
/// the integration does not stop for those page faults.
pub struct BackgroundCsv<'scope, W: Write + Send> {
    layout: RowLayout,
    width: usize,
    batch: Vec<f64>,
    sender: Option<SyncSender<Vec<f64>>>,
    returned: Receiver<Vec<f64>>,
    thread: Option<ScopedJoinHandle<'scope, io::Result<W>>>,
}

impl<'scope, W: Write + Send + 'scope> BackgroundCsv<'scope, W> {
    /// Starts the writing thread in `scope`.
    pub fn spawn<'env>(csv: ResponseCsv<W>, links: usize, scope: &'scope Scope<'scope, 'env>) -> Self {
        let (sender, receiver) = sync_channel::<Vec<f64>>(BATCHES - 1);
        let (give_back, returned) = sync_channel::<Vec<f64>>(BATCHES);
        let layout = csv.layout.clone();
        let width = layout.width(links);
        let mut table = csv.table;
        let thread = scope.spawn(move || {
            for _ in 1..BATCHES {
                let mut batch = Vec::with_capacity(BATCH_ROWS * width);
                batch.resize(BATCH_ROWS * width, 0.0);
                batch.clear();
                let _ = give_back.try_send(batch);
            }
            for mut batch in receiver {
                for row in batch.chunks_exact(width) {
                    table.numbers(row)?;
                }
                batch.clear();
                // The integration may have finished and stopped taking them.
                let _ = give_back.try_send(batch);
            }
            table.finish()
        });
        Self {
            layout,
            width,
            batch: Vec::with_capacity(BATCH_ROWS * width),
            sender: Some(sender),
            returned,
            thread: Some(thread),
        }
    }

    pub fn push(&mut self, s: Sample<'_>) -> io::Result<()> {
        self.layout.extend(s, &mut self.batch);
        if self.batch.len() >= BATCH_ROWS * self.width {
            self.send()?;
        }
        Ok(())
    }

    /// Sends the batch; when the thread has stopped, its error.
    fn send(&mut self) -> io::Result<()> {
        let next = self
            .returned
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH_ROWS * self.width));
        let batch = std::mem::replace(&mut self.batch, next);
        let sent = self.sender.as_ref().is_some_and(|s| s.send(batch).is_ok());
        if sent {
            return Ok(());
        }
        self.sender = None;
        match self.join() {
            Err(e) => Err(e),
            Ok(_) => Err(io::Error::other("the response writer stopped")),
        }
    }

    fn join(&mut self) -> io::Result<W> {
        match self.thread.take().map(ScopedJoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(io::Error::other("the response writer panicked")),
            None => Err(io::Error::other("the response writer stopped")),
        }
    }

    /// Hands over the last rows and tells the thread there are no more, so
    /// that it writes them while the caller goes on.
    pub fn end(&mut self) -> io::Result<()> {
        if !self.batch.is_empty() {
            self.send()?;
        }
        self.sender = None;
        Ok(())
    }

    /// Ends the rows ([`Self::end`]) and waits for the thread.
    pub fn finish(mut self) -> io::Result<W> {
        self.end()?;
        self.join()
    }
}

/// Which actuators of a response in memory follow a move: those whose
/// θ_ref ever leaves 0.
fn moving(r: &Response) -> Vec<bool> {
    r.theta_ref_rad
        .iter()
        .map(|x| x.iter().any(|v| v.abs() > 0.0))
        .collect()
}

/// `response.csv` of a response in memory.
pub fn response_table(r: &Response) -> String {
    let mut csv = match ResponseCsv::new(Vec::new(), r.theta_rad.len(), &moving(r), !r.x_tip_m.is_empty()) {
        Ok(csv) => csv,
        Err(_) => return String::new(),
    };
    for s in r.samples() {
        let _ = csv.push(s.view());
    }
    csv.finish()
        .ok()
        .and_then(|b| String::from_utf8(b).ok())
        .unwrap_or_default()
}

/// One output over a time window: every sample when they are few, the
/// min and max per time bucket when they are many (bounded memory).
#[derive(Debug, Clone)]
pub struct Trace {
    start_s: f64,
    end_s: f64,
    /// Samples kept as they are, while at most 2 × [`BUCKETS`].
    raw: Vec<(f64, f64)>,
    /// (min, max) per bucket, once the raw samples overflowed.
    buckets: Vec<(f64, f64)>,
    /// Buckets per second of the window.
    per_second: f64,
}

impl Trace {
    fn new(start_s: f64, end_s: f64) -> Self {
        Self {
            start_s,
            end_s,
            raw: Vec::new(),
            buckets: Vec::new(),
            per_second: BUCKETS as f64 / (end_s - start_s).max(f64::MIN_POSITIVE),
        }
    }

    fn push(&mut self, t: f64, v: f64) {
        if t < self.start_s || t > self.end_s {
            return;
        }
        if self.buckets.is_empty() {
            self.raw.push((t, v));
            if self.raw.len() <= 2 * BUCKETS {
                return;
            }
            self.buckets = vec![(f64::INFINITY, f64::NEG_INFINITY); BUCKETS];
            for (t, v) in std::mem::take(&mut self.raw) {
                self.bucket(t, v);
            }
        } else {
            self.bucket(t, v);
        }
    }

    fn bucket(&mut self, t: f64, v: f64) {
        // t is in the window: the cheaper signed conversion serves.
        let i = ((t - self.start_s) * self.per_second) as i64;
        let b = &mut self.buckets[(i.max(0) as usize).min(BUCKETS - 1)];
        *b = (b.0.min(v), b.1.max(v));
    }

    /// The curve to draw: a line through the samples, or the band.
    pub fn curve(&self) -> Curve {
        if self.buckets.is_empty() {
            return Curve::Line(self.raw.clone());
        }
        let width = (self.end_s - self.start_s) / BUCKETS as f64;
        Curve::Band(
            self.buckets
                .iter()
                .enumerate()
                .filter(|(_, b)| b.0 <= b.1)
                .map(|(i, b)| (self.start_s + (i as f64 + 0.5) * width, b.0, b.1))
                .collect(),
        )
    }
}

/// What the response figure needs of one run: each angle over the whole
/// run, each tip after the excitation window (over the whole run when the
/// window covers it all or there is none).
#[derive(Debug, Clone)]
pub struct ResponseTraces {
    pub theta: Vec<Trace>,
    /// θ_ref of each actuator with a move.
    pub reference: Vec<Option<Trace>>,
    pub tip: Vec<Trace>,
    /// Where the tip traces start: the end of the excitation, or 0.
    pub residual_from_s: Option<f64>,
}

impl ResponseTraces {
    /// `moves[k]` when actuator k follows a move.
    pub fn new(links: usize, end_time_s: f64, excitation_end_s: f64, moves: &[bool]) -> Self {
        let residual = excitation_end_s > 0.0 && excitation_end_s < end_time_s;
        let from = if residual { excitation_end_s } else { 0.0 };
        Self {
            theta: vec![Trace::new(0.0, end_time_s); links],
            reference: (0..links)
                .map(|k| {
                    moves
                        .get(k)
                        .copied()
                        .unwrap_or(false)
                        .then(|| Trace::new(0.0, end_time_s))
                })
                .collect(),
            tip: vec![Trace::new(from, end_time_s); links],
            residual_from_s: residual.then_some(excitation_end_s),
        }
    }

    /// The traces of a response in memory.
    pub fn of(r: &Response) -> Self {
        let end = r.time_s.last().copied().unwrap_or(0.0);
        let mut traces = Self::new(r.theta_rad.len(), end, r.excitation_end_s, &moving(r));
        for s in r.samples() {
            traces.push(s.view());
        }
        traces
    }

    pub fn push(&mut self, s: Sample<'_>) {
        for (trace, &v) in self.theta.iter_mut().zip(s.theta_rad) {
            trace.push(s.time_s, v);
        }
        for (trace, &v) in self.tip.iter_mut().zip(s.tip_m) {
            trace.push(s.time_s, v);
        }
        for (trace, &v) in self.reference.iter_mut().zip(s.theta_ref_rad) {
            if let Some(trace) = trace {
                trace.push(s.time_s, v);
            }
        }
    }
}

/// One panel per joint angle (whole run) and per tip (after the
/// excitation window, where it has one), one curve per labelled run.
pub fn response_figure(title: &str, runs: &[(String, &ResponseTraces)]) -> Figure {
    let n = runs.first().map_or(0, |(_, r)| r.theta.len());
    let residual_from = runs.first().and_then(|(_, r)| r.residual_from_s);
    let time = || Axis::new("time t", "s");
    let series = |pick: &dyn Fn(&ResponseTraces) -> &Trace| -> Vec<Series> {
        runs.iter()
            .map(|(label, r)| Series {
                label: label.clone(),
                curve: pick(r).curve(),
            })
            .collect()
    };
    let mut panels = Vec::new();
    for k in 0..n {
        panels.push(Panel {
            title: if k == 0 {
                "hub angle θ1".to_string()
            } else {
                format!("joint angle θ{}", k + 1)
            },
            x: time(),
            y: Axis::new(format!("θ{}", k + 1), "rad"),
            series: {
                let mut s = series(&|r| &r.theta[k]);
                // The reference of the first run next to the angles.
                if let Some((label, Some(reference))) = runs.first().map(|(l, r)| (l, &r.reference[k])) {
                    let name = if label.is_empty() {
                        "θ_ref".to_string()
                    } else {
                        format!("θ_ref ({label})")
                    };
                    if s.len() == 1 && s[0].label.is_empty() {
                        s[0].label = format!("θ{}", k + 1);
                    }
                    s.push(Series {
                        label: name,
                        curve: reference.curve(),
                    });
                }
                s
            },
            guides: vec![],
        });
    }
    for k in 0..n {
        panels.push(Panel {
            title: match residual_from {
                Some(t) => format!("residual tip {} (t > {t} s)", k + 1),
                None => format!("tip {} deflection", k + 1),
            },
            x: time(),
            y: Axis::new(format!("w{0}(L{0})", k + 1), "m"),
            series: series(&|r| &r.tip[k]),
            guides: vec![],
        });
    }
    // The seed's layout for N = 2: angles on the top row, tips below.
    Figure {
        title: title.to_string(),
        columns: n.max(2),
        panels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples of a two-link run with a move on actuator 2.
    fn samples(count: usize) -> Vec<crate::analysis::OwnedSample> {
        (0..count)
            .map(|i| {
                let t = i as f64 * 1e-4;
                crate::analysis::OwnedSample {
                    step: i,
                    time_s: t,
                    theta_rad: vec![t.sin(), -t],
                    tip_m: vec![1e-7 * t, (t * 40.0).cos()],
                    y_tip_m: 0.1 * t,
                    x_tip_m: None,
                    tau_nm: vec![1.0 / (1.0 + t), 0.0],
                    theta_ref_rad: vec![0.0, t * t],
                }
            })
            .collect()
    }

    /// The background writer writes what the direct one writes, byte for
    /// byte, over several batches and a partial last one.
    #[test]
    fn background_csv_writes_the_same_bytes() {
        let all = samples(2 * BATCH_ROWS + 17);
        let mut direct = ResponseCsv::new(Vec::new(), 2, &[false, true], false).unwrap();
        for s in &all {
            direct.push(s.view()).unwrap();
        }
        let direct = direct.finish().unwrap();
        let background = std::thread::scope(|scope| {
            let csv = ResponseCsv::new(Vec::new(), 2, &[false, true], false).unwrap();
            let mut csv = BackgroundCsv::spawn(csv, 2, scope);
            for s in &all {
                csv.push(s.view()).unwrap();
            }
            csv.finish().unwrap()
        });
        assert_eq!(background, direct);
        assert_eq!(direct.iter().filter(|&&b| b == b'\n').count(), all.len() + 1);
    }

    /// A writer that fails once `limit` bytes are written (a full disk).
    struct Full {
        written: usize,
        limit: usize,
    }

    impl Write for Full {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            if self.written + buf.len() > self.limit {
                return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
            }
            self.written += buf.len();
            Ok(buf.len())
        }

        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// The writing thread's error reaches the caller, from `push` while
    /// samples still come or from `finish`, never lost.
    #[test]
    fn background_csv_reports_the_writer_error() {
        let all = samples(40 * BATCH_ROWS);
        for limit in [100, 1 << 20] {
            let error = std::thread::scope(|scope| {
                let csv = ResponseCsv::new(Full { written: 0, limit }, 2, &[false, true], false).unwrap();
                let mut csv = BackgroundCsv::spawn(csv, 2, scope);
                for s in &all {
                    if let Err(e) = csv.push(s.view()) {
                        return e;
                    }
                }
                csv.finish().err().expect("the disk is full")
            });
            assert_eq!(error.kind(), io::ErrorKind::StorageFull, "limit {limit}: {error}");
        }
    }

    /// Memory does not grow with the number of steps: a million samples
    /// leave at most 2 × BUCKETS values per trace, and the envelope keeps
    /// the extremes of a dense oscillation exactly.
    #[test]
    fn traces_stay_bounded_and_keep_the_extremes() {
        let steps = 1_000_000;
        let mut traces = ResponseTraces::new(1, 1.0, 0.5, &[]);
        let mut max_after = f64::MIN;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            let w = (t * 9000.0).sin() * (1.0 + t);
            if t >= 0.5 {
                max_after = max_after.max(w);
            }
            traces.push(Sample {
                step: i,
                time_s: t,
                theta_rad: &[t],
                tip_m: &[w],
                y_tip_m: w,
                x_tip_m: None,
                tau_nm: &[0.0],
                theta_ref_rad: &[0.0],
                peak_stress: &[],
            });
        }
        for trace in traces.theta.iter().chain(&traces.tip) {
            assert!(trace.raw.len() + trace.buckets.len() <= 2 * BUCKETS);
        }
        let Curve::Band(band) = traces.tip[0].curve() else {
            panic!("a dense signal is drawn as a band");
        };
        let top = band.iter().fold(f64::MIN, |m, b| m.max(b.2));
        assert_eq!(
            top.to_bits(),
            max_after.to_bits(),
            "the largest sample survives exactly"
        );
        assert!(band.first().unwrap().0 >= 0.5, "tips start after the excitation");
    }
}
