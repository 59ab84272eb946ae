//! Results (SPEC §5): the results folder, CSV tables, SVG plots and the
//! JSON summary. Sees only result types, never a problem file.

mod files;
mod modes;
mod optimization;
mod plot;
mod response;
mod summary;
mod sweep;
mod table;

pub use files::OutputDir;
pub use modes::{mode_shape_table, modes_figure, modes_table};
pub use optimization::{Comparison, OptimizationSummary, history_table, shape_figure};
pub use plot::{Figure, Panel, Series};
pub use response::{response_figure, response_table};
pub use summary::{LinkSummary, Summary};
pub use sweep::{SweepRow, metrics_figure, sweep_table};
pub use table::Table;
