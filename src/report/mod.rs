//! Results (docs/results.md): the results folder, CSV tables, SVG plots and the
//! JSON summary. Sees only result types, never a problem file.

mod axis;
mod files;
mod modes;
mod optimization;
mod order;
mod plot;
mod records;
mod response;
mod statics;
mod study;
mod summary;
mod sweep;
mod table;
mod totals;

pub use axis::SI_PREFIXES;
pub use files::{NAME_MAX_BYTES, OutputDir, OutputError, Staging, replaceable, without_temporary_name};
pub use modes::{mode_shape_table, modes_figure, modes_table};
pub use optimization::{
    Comparison, OptimizationSummary, history_table, pareto_figure, pareto_table, profile_table, shape_figure,
};
pub use plot::{Axis, CHAR_W_11PX, Curve, Figure, Guide, Panel, Series};
pub use records::{RowSpan, complete_rows, read_record, row_variant};
pub use response::{BackgroundCsv, ResponseCsv, ResponseTraces, Trace, response_figure, response_table};
pub use statics::{PeakStress, StaticSummary, deflection_table, statics_figure};
pub use study::{Metric, MetricSet, csv_line, study_header, study_metrics, study_row, warnings_cell};
pub use summary::{Inputs, LinkSummary, SCHEMA_VERSION, Summary, to_json};
pub use sweep::{SweepRow, SweptOptimization, metrics_figure, sweep_table, unit_of};
pub use table::{CsvStream, Table};
pub use totals::{MetricStatistics, StudyTotals, WARNING_KINDS_LISTED, WarningKind, study_totals};
