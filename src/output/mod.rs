//! Output: PNG files (atomic) and views drawn from the frame: the wireframe, heat maps with
//! their legends.

mod deflate;
pub mod heatmap;
pub mod legend;
pub mod png;
pub mod wireframe;

pub use heatmap::{heatmap, HeatKind};
pub use png::{encode_png, write_atomic, write_png};
pub use wireframe::{wireframe, WireLayer};
