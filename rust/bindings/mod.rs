//! The only code that knows about Python: the `aerotether._core` extension.
//! `system.rs` wraps the model, `ode.rs` the Rust-native integrators.

use pyo3::prelude::*;

mod ode;
mod system;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let profile = if cfg!(debug_assertions) { "debug" } else { "release" };
    m.add("build_profile", profile)?;
    m.add("MAX_RODS", crate::params::MAX_RODS)?;
    system::register(m)?;
    ode::register(m)?;
    Ok(())
}
