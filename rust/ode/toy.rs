//! Small test problems for the integrators, written so that a Python rhs
//! with the same expressions in the same order gives the same bits
//! (`tests/flight/test_dop853.py` implements each one again for scipy). No `powf`:
//! `r^3` is `r2 * sqrt(r2)`, as in the Python twin.
//!
//! * [`Arenstorf`]: the planar restricted three-body problem in the rotating
//!   frame, Earth–Moon mass ratio (Hairer, Nørsett & Wanner, *Solving ODEs
//!   I*, Sec. II.0, Eq. 0.1); state `[x, y, vx, vy]`, dimensionless.
//! * [`VanDerPol`]: `x'' = mu (1 - x²) x' - x`; state `[x, x']`.
//! * [`Kepler`]: the planar two-body problem `r'' = -mu r / |r|³`; state
//!   `[x, y, vx, vy]`.
//! * [`ToyEvents`]: `|(y0, y1)| - r` (radius) or `y_k - c` (component).

use super::{EventSpec, Events, OdeRhs};
use std::convert::Infallible;

/// Arenstorf orbit: mass ratio and the initial state and period of the
/// closed orbit of Hairer et al. (their Fig. 0.1).
#[derive(Clone, Copy, Debug)]
pub struct Arenstorf {
    pub mu: f64,
}

// The published digits of the orbit are kept although f64 holds fewer.
#[allow(clippy::excessive_precision)]
impl Arenstorf {
    pub const MU: f64 = 0.012277471;
    pub const Y0: [f64; 4] = [0.994, 0.0, 0.0, -2.00158510637908252240537862224];
    pub const PERIOD: f64 = 17.0652165601579625588917206249;
}

impl Default for Arenstorf {
    fn default() -> Self {
        Self { mu: Self::MU }
    }
}

impl OdeRhs for Arenstorf {
    type Error = Infallible;
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), Infallible> {
        let mu = self.mu;
        let mu1 = 1.0 - mu;
        let (x, yy, vx, vy) = (y[0], y[1], y[2], y[3]);
        let a = x + mu;
        let b = x - mu1;
        let r1 = a * a + yy * yy;
        let r2 = b * b + yy * yy;
        let d1 = r1 * r1.sqrt();
        let d2 = r2 * r2.sqrt();
        d[0] = vx;
        d[1] = vy;
        d[2] = x + 2.0 * vy - mu1 * a / d1 - mu * b / d2;
        d[3] = yy - 2.0 * vx - mu1 * yy / d1 - mu * yy / d2;
        Ok(())
    }
}

#[derive(Clone, Copy, Debug)]
pub struct VanDerPol {
    pub mu: f64,
}

impl OdeRhs for VanDerPol {
    type Error = Infallible;
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), Infallible> {
        let (x, v) = (y[0], y[1]);
        d[0] = v;
        d[1] = self.mu * (1.0 - x * x) * v - x;
        Ok(())
    }
}

#[derive(Clone, Copy, Debug)]
pub struct Kepler {
    pub mu: f64,
}

impl OdeRhs for Kepler {
    type Error = Infallible;
    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), Infallible> {
        let (x, yy) = (y[0], y[1]);
        let r2 = x * x + yy * yy;
        let r3 = r2 * r2.sqrt();
        d[0] = y[2];
        d[1] = y[3];
        d[2] = -self.mu * x / r3;
        d[3] = -self.mu * yy / r3;
        Ok(())
    }
}

/// What a toy event measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ToyEventKind {
    /// `sqrt(y0² + y1²) - r`.
    Radius(f64),
    /// `y[k] - c`.
    Component(usize, f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToyEvent {
    pub kind: ToyEventKind,
    pub spec: EventSpec,
}

impl ToyEvent {
    pub fn radius(r: f64, direction: f64, terminal: Option<u32>) -> Self {
        Self {
            kind: ToyEventKind::Radius(r),
            spec: EventSpec::new(direction, terminal),
        }
    }
    pub fn component(k: usize, c: f64, direction: f64, terminal: Option<u32>) -> Self {
        Self {
            kind: ToyEventKind::Component(k, c),
            spec: EventSpec::new(direction, terminal),
        }
    }
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct ToyEvents(pub Vec<ToyEvent>);

impl Events for ToyEvents {
    fn len(&self) -> usize {
        self.0.len()
    }
    fn spec(&self, i: usize) -> EventSpec {
        self.0[i].spec
    }
    fn g(&mut self, i: usize, _t: f64, y: &[f64]) -> f64 {
        match self.0[i].kind {
            ToyEventKind::Radius(r) => (y[0] * y[0] + y[1] * y[1]).sqrt() - r,
            ToyEventKind::Component(k, c) => y[k] - c,
        }
    }
}
