//! The checks at the start of a run, before any step: the mass matrix at
//! y0 must be solvable to working precision, and with a step limit, the
//! rounding noise of the right-hand side at y0 must not already demand far
//! more steps than the limit allows. SI units (s, m).

use crate::equations::assembly::{mass_matrix_into, Workspace};
use crate::equations::guards::check_state;
use crate::equations::rhs::rhs_into;
use crate::flight::error::RunError;
use crate::linalg::ldlt::scaled_condition;
use crate::model::params::Params;
use crate::ode::{Atol, Options};

/// The largest condition number of the diagonally scaled mass matrix at
/// y0 ([`scaled_condition`]) a run accepts: 1/eps (4.5e15).
/// Beyond it the solve of M q̈ = g has no correct digit (relative error about
/// cond eps >= 1; LAPACK's and `scipy.linalg.solve`'s "singular to working
/// precision", rcond < eps): the equations of motion are rounding noise.
/// Not lower: the heaviest legitimate chains measured reach 8e7 (a 430 t
/// orbiter, the Mars tether in 30 rods), and the step-collapse case 6.5e8,
/// whose cond is no worse than that of systems that integrate well, is
/// caught by the noise probe instead (its stiff spring turns the rounding
/// noise of q̈ into huge accelerations; with a soft spring the same mass
/// matrix integrates in 2 steps).
pub const COND_MAX: f64 = 1.0 / f64::EPSILON;

/// A run is refused at its start when the rounding noise of f at y0 alone
/// would need more than `NOISE_MARGIN × max_steps` steps
/// ([`noise_step`]). DOP853 took 2 to 110 times the probe's step on the five
/// ill-conditioned systems measured (the step-collapse case and its orbiter
/// scaled by 10⁻¹ to 10⁻⁴), so a refused run would have needed about
/// max_steps steps or more.
pub const NOISE_MARGIN: f64 = 100.0;

/// Pairs of state perturbations of [`noise_step`].
const NOISE_PROBES: usize = 3;

/// The step below which the rounding noise of the rhs at (t0, y0) alone
/// fills DOP853's error tolerance: `1 / rms_j(σ_j / (atol_j + rtol |y0_j|))`
/// (s), with σ_j the noise of f_j, from second differences
/// `f(y0 + δ) + f(y0 − δ) − 2 f(y0)` over [`NOISE_PROBES`] perturbations
/// `δ_j = ±2 eps y0_j` (fixed pseudo-random signs; a second difference
/// cancels the smooth response, noise of size σ leaves √6 σ). The error
/// estimate of a step h is h × (a combination of stage derivatives), so
/// noise in f that does not shrink with h fills it at h ≈ this step: a
/// step-size collapse. Infinite if f has no measurable noise; `None` if the
/// rhs fails at y0 (the integrator then reports that). 7 rhs evaluations.
pub fn noise_step(p: &Params, t0: f64, y0: &[f64], rtol: f64, atol: &[f64]) -> Option<f64> {
    let n2 = y0.len();
    let mut ws = Workspace::new(p);
    let (mut f0, mut fp, mut fm) = (vec![0.0; n2], vec![0.0; n2], vec![0.0; n2]);
    rhs_into(p, &mut ws, t0, y0, &mut f0).ok()?;
    let mut var = vec![0.0; n2];
    let mut yp = y0.to_vec();
    let mut ym = y0.to_vec();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..NOISE_PROBES {
        for j in 0..n2 {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let d = if state >> 63 == 1 { 2.0 } else { -2.0 } * f64::EPSILON * y0[j];
            yp[j] = y0[j] + d;
            ym[j] = y0[j] - d;
        }
        rhs_into(p, &mut ws, t0, &yp, &mut fp).ok()?;
        rhs_into(p, &mut ws, t0, &ym, &mut fm).ok()?;
        for j in 0..n2 {
            let s2 = fp[j] + fm[j] - 2.0 * f0[j];
            var[j] += s2 * s2 / 6.0;
        }
    }
    let rtol = rtol.max(100.0 * f64::EPSILON); // as the solver raises it
    let e2 = (0..n2)
        .map(|j| var[j] / NOISE_PROBES as f64 / (atol[j] + rtol * y0[j].abs()).powi(2))
        .sum::<f64>()
        / n2 as f64;
    Some(if e2 > 0.0 { 1.0 / e2.sqrt() } else { f64::INFINITY })
}

/// The checks at the start of a run, before any step: the mass matrix at
/// y0 must be solvable to working precision ([`COND_MAX`]), and with a step
/// limit, the rhs's rounding noise must not already demand far more steps
/// than it allows ([`NOISE_MARGIN`]). A state the model refuses, or options
/// the solver refuses, pass here: the integrator reports them as before.
/// Cost: one mass matrix and its eigenvalues, 7 rhs evaluations (~30 µs at
/// N = 3, against ~15 000 rhs evaluations of a Mars pass).
pub fn start_check(p: &Params, t_span: (f64, f64), y0: &[f64], opts: &Options) -> Result<(), RunError> {
    let n = p.n_coords();
    let (t0, t1) = t_span;
    if y0.len() != 2 * n || !t0.is_finite() || !t1.is_finite() || check_state(p, t0, y0).is_err() {
        return Ok(());
    }
    let mut ws = Workspace::new(p);
    let mut m = vec![0.0; n * n];
    if mass_matrix_into(p, &mut ws, t0, y0, &mut m).is_err() {
        return Ok(());
    }
    let cond = scaled_condition(&m, n);
    if cond > COND_MAX {
        return Err(RunError::IllConditioned { cond, t0, masses: p.mass_range() });
    }
    let Some(max_steps) = opts.max_steps else { return Ok(()) };
    let atol = match &opts.atol {
        Atol::Scalar(a) => vec![*a; 2 * n],
        Atol::Vector(v) if v.len() == 2 * n => v.clone(),
        Atol::Vector(_) => return Ok(()),
    };
    if atol.iter().any(|a| !(*a >= 0.0)) || !(opts.rtol > 0.0) {
        return Ok(());
    }
    let Some(h_noise) = noise_step(p, t0, y0, opts.rtol, &atol) else { return Ok(()) };
    let needed = (t1 - t0).abs() / h_noise;
    if needed > NOISE_MARGIN * max_steps as f64 {
        return Err(RunError::NoiseLimited { max_steps, h_noise, needed, t0, t1, cond });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::events::TetherEvent;
    use crate::flight::integrate;
    use crate::flight::testing::{opts, state};
    use crate::model::params::testing::all_features;

    #[test]
    fn start_check_refuses_a_singular_mass_matrix_and_a_hopeless_step_count() {
        let ev = TetherEvent::builtin(false, None, None);
        // an orbiter 1e20 times heavier (inertia alike) than the rest: the
        // rods' angle modes that leave it in place have ~1e-20 of the inertia
        // of its own, so the scaled M is singular to working precision
        let mut p = all_features(2);
        let o = p.orbiter.as_mut().unwrap();
        o.mass *= 1e20;
        o.inertia *= 1e20;
        let y0 = state(&p);
        match integrate(&p, &y0, (0.0, 1.0), &opts(), &ev, None) {
            Err(e @ RunError::IllConditioned { .. }) => {
                let m = e.to_string();
                assert!(m.starts_with("mass matrix: its condition number") && m.contains("heaviest orbiter"), "{m}");
            }
            other => panic!("expected IllConditioned, got {other:?}"),
        }
        // the plain model: noise-free to ~1e-12 relative; one step allowed
        // for 1e12 s cannot do (the probe's step is far below 1e10 s)
        let p = all_features(2);
        let y0 = state(&p);
        let one = Options { max_steps: Some(1), ..opts() };
        match integrate(&p, &y0, (0.0, 1e12), &one, &ev, None) {
            Err(e @ RunError::NoiseLimited { .. }) => {
                assert!(e.to_string().starts_with("max_steps = 1 cannot be enough: 0 steps taken"), "{e}")
            }
            other => panic!("expected NoiseLimited, got {other:?}"),
        }
        // and with enough steps for its span it runs as without a limit
        let free = integrate(&p, &y0, (0.0, 1.0), &opts(), &ev, None).unwrap();
        let ample = Options { max_steps: Some(free.sol.n_accepted), ..opts() };
        assert_eq!(integrate(&p, &y0, (0.0, 1.0), &ample, &ev, None).unwrap(), free);
    }

}
