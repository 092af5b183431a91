//! File formats: what wmido reads and writes, and nothing of what the
//! numbers mean beyond checking them.

pub mod default_model;
pub mod expression;
pub mod external_loads;
pub mod file_error;
pub mod function;
pub mod glenoid;
pub mod model;
pub mod motion;
pub mod osim;
pub mod output;
pub mod plot;
pub mod spool;
pub mod store_file;
