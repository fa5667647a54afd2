//! The only code that knows about Python: the `aerotether._core` extension,
//! registered here in one place. `system.rs` is the model's class,
//! `convert.rs` the conversions between Python objects and the core's types,
//! `errors.rs` the mapping of errors to exceptions, `flight.rs` the native
//! flights, and `probes.rs` the test-only probes, registered apart.

use pyo3::prelude::*;

mod convert;
mod errors;
mod flight;
mod probes;
mod system;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let profile = if cfg!(debug_assertions) { "debug" } else { "release" };
    // the one version string: Cargo.toml's, read by the Python package
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("build_profile", profile)?;
    m.add("MAX_RODS", crate::model::params::MAX_RODS)?;
    system::register(m)?;
    flight::register(m)?;
    probes::register(m)?;
    Ok(())
}
