//! Output: PNG files (atomic) and views drawn over the frame, such as the wireframe.

pub mod png;
pub mod wireframe;

pub use png::{encode_png, write_atomic, write_png};
pub use wireframe::{wireframe, WireLayer};
