//! The equations of motion in Kane's form (formulation.md §2-3):
//!
//! ```text
//!   M = Σ_b m_b J_bᵀ J_b + W_bᵀ I^p_b W_b
//!   h = Σ_b m_b J_bᵀ κ_b + W_bᵀ (I^p_b λ_b + Ω_b × I^p_b Ω_b)
//!   M q̈ = Q − h,      dy/dt = [q̇, q̈]
//! ```
//!
//! One pass up the chain probe → rods → orbiter. The partials of the chain
//! point B_i (rod i's base) are carried in `Workspace::chain`; a body only
//! depends on coordinates before it, so body b touches the leading c_b×c_b
//! block of M only. For rod i with axis b_i the partials of a point at
//! distance ℓ along it are `J1 + ℓ J2` (J1: partials of B_i; J2: partials of
//! b_i, non-zero for φ1, φ2, α_i1, α_i2 only), so everything applied along a
//! rod is gathered into two conjugate vectors (one for J_c = J1 + (y/2) J2,
//! one for J2). `g = Q − h` is accumulated the same way.
//!
//! Units SI; vectors p components.

use crate::atmosphere::density_of;
use crate::kinematics::body_radii;
use crate::chain_solve::{self, ChainWork};
use crate::dcm::{ry, rz};
use crate::error::ModelError;
use crate::forces::{drag, gravity, springs};
use crate::kinematics::{inertia_p, EndAxes, Frame, RodRot, M3, ROD_POINTS, V3};
use crate::mass_matrix::{add_cross_chain, add_dense, add_dense_force, add_gram, add_sparse, fold_upper, ldlt_factor_solve, Cols};
use crate::params::{EndBody, Params, Segment};
use crate::state::{self, orbiter, rod, state_label};

/// Preallocated scratch for one parameter set (one per thread).
#[derive(Debug, Clone)]
pub struct Workspace {
    n: usize,
    /// n×n, lower triangle: M, then its L D Lᵀ factor.
    pub(crate) mass: Vec<f64>,
    /// n: Q − h, then q̈.
    pub(crate) gen: Vec<f64>,
    /// n: scratch for the factorization, then the reciprocal pivots.
    diag: Vec<f64>,
    chain: Cols,
    jt: Cols,
    /// Generators and scratch of the O(N) chain solve (`chain_solve`).
    chain_work: ChainWork,
    /// 2n scratch, free for callers (e.g. the bindings' input/output copies).
    pub buf: Vec<f64>,
    /// 2n: right-hand side and residual of the chain solve's refinement.
    refine: Vec<f64>,
}

impl Workspace {
    pub fn new(p: &Params) -> Self {
        let n = p.n_coords();
        Workspace {
            n,
            mass: vec![0.0; n * n],
            gen: vec![0.0; n],
            diag: vec![0.0; n],
            chain: Cols::new(n),
            jt: Cols::new(n),
            chain_work: ChainWork::new(p.n_rods()),
            buf: vec![0.0; 2 * n],
            refine: vec![0.0; 2 * n],
        }
    }
}

/// From this many rods on, `rhs_into` solves M q̈ = g by the O(N) chain
/// elimination (`chain_solve`) instead of the dense O(n³) L D Lᵀ: where the
/// two break even (Mars-like parameters, `rhs_into`: N = 6 dense 2.48 vs
/// chain 2.81 µs, N = 7 2.97 vs 3.20, N = 8 3.58 vs 3.63; formulation.md §6).
pub const CHAIN_SOLVE_MIN_RODS: usize = 8;

/// `|cos| < 1e-6` guard threshold (formulation.md §5).
pub(crate) const COS_MIN: f64 = 1e-6;

/// Guards on (t, y) (formulation.md §5): length, finiteness, R_p > 0, the
/// coordinate singularities.
pub fn check_state(p: &Params, t: f64, y: &[f64]) -> Result<(), ModelError> {
    check_values(p, t, y)?;
    let nr = p.n_rods();
    check_cos(y[state::IDX_PHI + 1].cos(), || ModelError::ProbeOverPole { phi2: y[state::IDX_PHI + 1] })?;
    check_axis(y[state::IDX_AP + 1].cos(), "probe", y[state::IDX_AP + 1])?;
    for i in 0..nr {
        let a2 = y[rod(i) + 1];
        check_cos(a2.cos(), || ModelError::AxisVertical { body: format!("rod {}", i + 1), alpha2: a2 })?;
    }
    check_axis(y[orbiter(nr) + 1].cos(), "orbiter", y[orbiter(nr) + 1])
}

/// The singularity guard on a cosine (|cos| < [`COS_MIN`] is an error).
#[inline]
fn check_cos(cos: f64, err: impl FnOnce() -> ModelError) -> Result<(), ModelError> {
    if cos.abs() < COS_MIN {
        Err(err())
    } else {
        Ok(())
    }
}

#[inline]
fn check_axis(cos2: f64, body: &str, alpha2: f64) -> Result<(), ModelError> {
    check_cos(cos2, || ModelError::AxisVertical { body: body.into(), alpha2 })
}

/// The guards of [`check_state`] before the singularities: length,
/// finiteness, R_p > 0. ([`assemble`] checks the singularities on the
/// cosines the kinematics computes anyway, in the same order and with the
/// same messages.)
fn check_values(p: &Params, t: f64, y: &[f64]) -> Result<(), ModelError> {
    let nr = p.n_rods();
    let n = p.n_coords();
    if y.len() != 2 * n {
        return Err(ModelError::Length { what: "y", expected: 2 * n, got: y.len(), rule: "2n" });
    }
    if !t.is_finite() {
        return Err(ModelError::NonFinite { what: "t".into(), value: t });
    }
    if let Some(j) = y.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::NonFinite { what: format!("y[{j}] ({})", state_label(nr, j)), value: y[j] });
    }
    if !(y[state::IDX_R] > 0.0) {
        return Err(ModelError::RadiusNotPositive { value: y[0] });
    }
    Ok(())
}

/// How many times its natural scale a state entry may be before a failure
/// of the model at that state is blamed on it ([`blame_state`]): 1e8 planet
/// radii, rod lengths, turns, circular speeds or orbital rates is no state
/// of a tether (a 100 rad/s spin is 1e5 Mars orbital rates).
const ABSURD_RATIO: f64 = 1e8;

/// The natural scale of state entry `j` and what it is: R_p the planet
/// radius, x_i rod i's length + unstretched length (m), angles one turn
/// (rad), R_p_dot and x_i_dot the circular speed at the surface √(μ/R)
/// (m/s), angle rates the orbital rate there √(μ/R³) (rad/s).
fn entry_scale(p: &Params, j: usize) -> (f64, &'static str) {
    let n = p.n_coords();
    let (r, mu) = (p.planet.radius, p.planet.mu);
    let (k, rate) = if j < n { (j, false) } else { (j - n, true) };
    let rod_i = (state::IDX_RODS..state::orbiter(p.n_rods())).contains(&k).then(|| (k - state::IDX_RODS) / 3);
    let is_x = rod_i.is_some_and(|i| k == state::rod_x(i));
    match (k == state::IDX_R || is_x, rate) {
        (true, true) => ((mu / r).sqrt(), "m/s, the circular speed at the surface"),
        (false, true) => ((mu / (r * r * r)).sqrt(), "rad/s, the orbital rate at the surface"),
        (true, false) if k == state::IDX_R => (r, "m, the planet radius"),
        (true, false) => {
            let s = &p.tether.segments[rod_i.unwrap_or(0)];
            (s.length + s.unstretched, "m, the rod's length")
        }
        (false, false) => (std::f64::consts::TAU, "rad, one turn"),
    }
}

/// `cause` (a failure of the model at a finite state: the mass matrix or
/// the derivative) restated as the state's or the parameters' fault, in
/// this order:
///
/// * an entry of `y` absurdly large, [`ABSURD_RATIO`] times its scale or
///   more, or R_p absurdly small (1e-8 planet radii: gravity overflows); or
///   `t` when moving attachments (`attach_rate`) have moved that many metres
///   by then (the offsets are metres: one of 1e9 m at t = 1e11 s fails M's
///   factorization); the one furthest out is named;
/// * else a parameter no tether has ([`absurd_parameter`]);
/// * else, with an atmosphere, a body (probe, orbiter, lowest rod point)
///   below the surface: the exponential density grows as e^(depth / H) and
///   overflows the drag (a run stops at the impact event long before); or,
///   above ground, a density that overflows the drag by itself.
///
/// The usual reason is a unit or index mix-up in the caller's state or
/// parameters. Runs only after a failure, never on the success path.
#[cold]
fn blame_state(p: &Params, t: f64, y: &[f64], cause: ModelError) -> ModelError {
    let limit = ABSURD_RATIO.log10();
    // log10(|y_j| / scale_j): no overflow for |y_j| up to f64::MAX
    let excess = |j: usize| {
        let lr = y[j].abs().log10() - entry_scale(p, j).0.log10();
        if j == state::IDX_R { lr.abs() } else { lr }
    };
    let worst = (0..y.len()).map(|j| (j, excess(j))).filter(|(_, e)| e.is_finite()).max_by(|a, b| a.1.total_cmp(&b.1));
    // t's scale: the time in which the fastest attachment moves 1 m
    let rate = p.probe.attach_rate.norm().max(p.orbiter.attach_rate.norm());
    let t_scale = 1.0 / rate;
    let t_excess = t.abs().log10() - t_scale.log10();
    if t_excess.is_finite() && t_excess >= limit && worst.is_none_or(|(_, e)| t_excess > e) {
        return ModelError::StateOutOfRange {
            entry: "t".into(),
            value: t,
            log10_ratio: t_excess.round(),
            scale: t_scale,
            what: "s, the time in which the attachments (attach_rate) move 1 m",
            cause: Box::new(cause),
        };
    }
    if let Some((j, e)) = worst {
        if e >= limit {
            let (scale, what) = entry_scale(p, j);
            return ModelError::StateOutOfRange {
                entry: format!("y[{j}] ({})", state_label(p.n_rods(), j)),
                value: y[j],
                log10_ratio: (y[j].abs().log10() - scale.log10()).round(),
                scale,
                what,
                cause: Box::new(cause),
            };
        }
    }
    if let Some(blamed) = absurd_parameter(p, &cause) {
        return blamed;
    }
    if let Some(a) = &p.atmosphere {
        let r = body_radii(p, t, y);
        let bodies = [("probe", y[state::IDX_R]), ("orbiter", r.orbiter), ("tether", r.tether_min)];
        let deepest = bodies.iter().filter(|b| b.1.is_finite()).min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some(&(body, radius)) = deepest {
            if radius < p.planet.radius {
                return ModelError::Underground { body, depth: p.planet.radius - radius, cause: Box::new(cause) };
            }
            // above ground: an atmosphere whose density there, times the
            // square of an orbital speed (1e4 m/s) and an area (1e8 m²),
            // overflows: no drag is computable
            let rho = density_of(p, radius);
            if !(rho * 1e16).is_finite() {
                return ModelError::param(
                    "atmosphere",
                    format!(
                        "its density rho_ref e^((h_ref - h) / scale_height) at the {body}'s altitude h = {:.4e} m \
                         is {rho:e} kg/m^3 (rho_ref = {}, h_ref = {}, scale_height = {}), so the drag overflows \
                         and the model fails ({cause}); check the three and their units (kg/m^3, m, m)",
                        radius - p.planet.radius,
                        a.rho_ref,
                        a.h_ref,
                        a.scale_height
                    ),
                );
            }
            // a drag no atmosphere pass has: ABSURD_RATIO times the weight of
            // the body it acts on, at the circular speed, in the density at
            // the deepest body (was 'the derivative is not finite')
            let (mu, r) = (p.planet.mu, p.planet.radius);
            let (v2, g) = (mu / r, mu / (r * r));
            let drag_ratio = |e: &DragArea| 0.5 * rho * e.1 * v2 / (e.2 * g);
            // the first of the worst (rods of one tether.cd tie)
            let worst = drag_areas(p).into_iter().fold(None::<DragArea>, |w, e| match w {
                Some(w) if drag_ratio(&w).total_cmp(&drag_ratio(&e)).is_ge() => Some(w),
                _ => Some(e),
            });
            if let Some(e) = worst {
                let ratio = drag_ratio(&e);
                if ratio >= ABSURD_RATIO || ratio.is_nan() {
                    return ModelError::param(
                        e.0,
                        format!(
                            "its drag area cd A = {:.4e} m^2 in the density {rho:.4e} kg/m^3 at the {body}'s altitude \
                             h = {:.4e} m makes a drag 0.5 rho cd A v^2 at the circular speed ({:.4e} m/s) of {:.1e} \
                             times the weight it acts on ({:.4e} kg), so the model fails ({cause}); check {} and the \
                             atmosphere's rho_ref (kg/m^3)",
                            e.1,
                            radius - r,
                            v2.sqrt(),
                            ratio,
                            e.2,
                            e.3
                        ),
                    );
                }
            }
        }
    }
    cause
}

/// A drag element: its field, cd × area (m²), the mass it acts on (kg) and
/// what to check.
type DragArea = (String, f64, f64, &'static str);

/// Each drag element: the end bodies' spheres (cd A) and plates (2 A,
/// Newtonian), and each rod (tether.cd × diameter × length).
fn drag_areas(p: &Params) -> Vec<DragArea> {
    let mut out = Vec::new();
    for (name, b) in [("probe", &p.probe), ("orbiter", &p.orbiter)] {
        if let Some(s) = &b.sphere {
            out.push((format!("{name}.sphere"), s.cd * s.area, b.mass, "its cd (about 1) and area (m^2)"));
        }
        if let Some(pl) = &b.plate {
            out.push((format!("{name}.plate"), 2.0 * pl.area, b.mass, "its area (m^2)"));
        }
    }
    for (i, s) in p.tether.segments.iter().enumerate() {
        out.push((format!("tether.segments[{i}]"), p.tether.cd * s.diameter * s.length, s.mass, "tether.cd (about 2.2), the rod's diameter and length (m)"));
    }
    out
}

/// A parameter no tether has, named, when the model failed (`cause`) at a
/// plausible state: a rod or a scale height 1/[`ABSURD_RATIO`] of the
/// planet radius; an attach vector or a rod or unstretched length of
/// [`ABSURD_RATIO`] planet radii; an attach rate of [`ABSURD_RATIO`]
/// circular speeds; for a failed factorization, body masses spanning
/// [`ABSURD_RATIO`] or moments of inertia its square.
#[cold]
fn absurd_parameter(p: &Params, cause: &ModelError) -> Option<ModelError> {
    // a rod 1e8 times shorter than the planet radius: its inertia vanishes from M
    for (i, s) in p.tether.segments.iter().enumerate() {
        if s.length <= p.planet.radius / ABSURD_RATIO {
            return Some(ModelError::param(
                format!("tether.segments[{i}].length"),
                format!("{:e} m is 1/{:.1e} of the planet radius, too short to model, so the model fails ({cause}); give it in m", s.length, p.planet.radius / s.length),
            ));
        }
    }
    if let Some(a) = &p.atmosphere {
        if a.scale_height <= p.planet.radius / ABSURD_RATIO {
            return Some(ModelError::param(
                "atmosphere.scale_height",
                format!("{:e} m is 1/{:.1e} of the planet radius, so the drag overflows and the model fails ({cause}); give it in m (Mars: 11.1e3)", a.scale_height, p.planet.radius / a.scale_height),
            ));
        }
    }
    // a length parameter no tether has (ABSURD_RATIO planet radii)
    let mut lengths = vec![("probe.attach".to_string(), p.probe.attach.amax()), ("orbiter.attach".to_string(), p.orbiter.attach.amax())];
    for (i, s) in p.tether.segments.iter().enumerate() {
        lengths.push((format!("tether.segments[{i}].length"), s.length));
        lengths.push((format!("tether.segments[{i}].unstretched"), s.unstretched));
    }
    if let Some((field, v)) = lengths.into_iter().max_by(|a, b| a.1.total_cmp(&b.1)) {
        if v >= ABSURD_RATIO * p.planet.radius {
            let radii = v / p.planet.radius;
            return Some(ModelError::param(
                field,
                format!("{v:e} m is {radii:.1e} planet radii, no tether's size, so the model fails ({cause}); give it in m"),
            ));
        }
    }
    // an attachment moving at ABSURD_RATIO circular speeds
    let v_circ = (p.planet.mu / p.planet.radius).sqrt();
    for (field, rate) in [("probe.attach_rate", p.probe.attach_rate.amax()), ("orbiter.attach_rate", p.orbiter.attach_rate.amax())] {
        if rate >= ABSURD_RATIO * v_circ {
            return Some(ModelError::param(
                field,
                format!(
                    "{rate:e} m/s is {:.1e} times the circular speed at the surface ({v_circ:.4e} m/s), so the model \
                     fails ({cause}); give it in m/s (the attach point's velocity in the body frame)",
                    rate / v_circ
                ),
            ));
        }
    }
    if matches!(cause, ModelError::MassMatrix { .. }) {
        let [lo, hi] = p.mass_range();
        let ratio = hi.1 / lo.1;
        if ratio >= ABSURD_RATIO {
            return Some(ModelError::MassesDisparate { ratio, lo, hi, cause: Box::new(cause.clone()) });
        }
        // moments of inertia (kg m², ~ m L²) spanning ABSURD_RATIO²: the end
        // bodies' principal diagonal and the rods' m y² / 12
        let mut moments = Vec::new(); // (field, which moment, kg m²)
        for (name, b) in [("probe", &p.probe), ("orbiter", &p.orbiter)] {
            for k in 0..3 {
                moments.push((format!("{name}.inertia"), format!("{name}.inertia[{k}][{k}]"), b.inertia[(k, k)]));
            }
        }
        for (i, s) in p.tether.segments.iter().enumerate() {
            let field = format!("tether.segments[{i}]");
            moments.push((field.clone(), format!("{field} (m y^2 / 12)"), s.mass * s.length * s.length / 12.0));
        }
        let lo = moments.iter().filter(|m| m.2 > 0.0).min_by(|a, b| a.2.total_cmp(&b.2));
        let hi = moments.iter().max_by(|a, b| a.2.total_cmp(&b.2));
        if let (Some(lo), Some(hi)) = (lo, hi) {
            if hi.2 / lo.2 >= ABSURD_RATIO * ABSURD_RATIO {
                return Some(ModelError::param(
                    hi.0.clone(),
                    format!("a moment of inertia {} = {:e} kg m^2 is {:.1e} times {} = {:e} kg m^2: so disparate \
                             that the mass matrix has no precision left, so the model fails ({cause}); check the units (kg m^2, kg, m)",
                            hi.1, hi.2, hi.2 / lo.2, lo.1, lo.2),
                ));
            }
        }
        // an attach point far out on a body of no size: its arm m|a|^2
        // swamps the body's own inertia in M
        for (name, b) in [("probe", &p.probe), ("orbiter", &p.orbiter)] {
            let arm = b.attach.norm();
            let gyration = (inertia_across(&b.inertia, &b.attach) / b.mass).sqrt();
            if arm > 0.0 && gyration > 0.0 && arm / gyration >= ABSURD_RATIO.sqrt() {
                return Some(ModelError::param(
                    format!("{name}.attach"),
                    format!("the attach point is {arm:.4e} m from the {name}'s c.m., {:.1e} times the {name}'s radius of \
                             gyration across that arm (sqrt(I / m) = {gyration:.4e} m), though an attach point is on \
                             the body; the mass matrix has no precision left, so the model fails ({cause}); check \
                             the units (m, kg, kg m^2)",
                            arm / gyration),
                ));
            }
        }
    }
    // gravity overflowing at the surface (mu near f64::MAX)
    let heaviest = p.mass_range()[1].1;
    let (mu, r) = (p.planet.mu, p.planet.radius);
    if !(mu * heaviest).is_finite() || !(mu / (r * r) * heaviest).is_finite() {
        return Some(ModelError::param(
            "planet.mu",
            format!("{mu:e} m^3/s^2 overflows the gravity force mu m / r^2 (N) on the heaviest body ({heaviest:e} \
                     kg), so the model fails ({cause}); give it in m^3/s^2 (Mars: 4.2828e13)"),
        ));
    }
    None
}

/// The smallest moment of inertia `inertia` (kg m²) has about an axis
/// across `arm` (perpendicular to it): what resists the body turning the
/// arm. The whole smallest moment for a zero arm.
fn inertia_across(inertia: &M3, arm: &V3) -> f64 {
    let Some(u) = arm.try_normalize(0.0) else {
        return inertia.symmetric_eigenvalues().min();
    };
    // an orthonormal pair across u
    let helper = if u.x.abs() < 0.9 { V3::x() } else { V3::y() };
    let e1 = u.cross(&helper).normalize();
    let e2 = u.cross(&e1);
    let (a, b, c) = (e1.dot(&(inertia * e1)), e1.dot(&(inertia * e2)), e2.dot(&(inertia * e2)));
    // the smaller eigenvalue of [[a, b], [b, c]]
    0.5 * (a + c) - (0.25 * (a - c) * (a - c) + b * b).sqrt()
}

#[inline]
fn angles3(q: &[f64], i: usize) -> [f64; 3] {
    [q[i], q[i + 1], q[i + 2]]
}

/// Forces on an end body: conjugates of its J (linear) and W (angular),
/// gravity + sphere + plate − inertia terms; also returns I^p.
#[inline]
fn end_body_terms(p: &Params, b: &EndBody, fr: &Frame, er: &EndAxes, r: &V3, rhod: &V3, rhodd0: &V3) -> (M3, V3, V3, V3) {
    let v = fr.velocity(r, rhod);
    let kappa = fr.accel0(r, rhod, rhodd0);
    let ip = inertia_p(&er.t, &b.inertia);
    let om_b = fr.om + er.om_rel;
    let lam = fr.omd0 + er.lam_rel + fr.om.cross(&om_b);
    let mut f = gravity::force(p.planet.mu, b.mass, r);
    let mut tau = V3::zeros();
    if p.atmosphere.is_some() {
        if let Some(s) = &b.sphere {
            let rho = density_of(p, r.norm());
            f += drag::sphere(rho, s.cd, s.area, &fr.wind(r, &v));
        }
        if let Some(pl) = &b.plate {
            let rc = er.t * pl.center;
            let rcp = r + rc;
            let vcp = v + om_b.cross(&rc);
            let n = er.t * pl.normal;
            let fp = drag::plate(density_of(p, rcp.norm()), pl.area, &n, &fr.wind(&rcp, &vcp));
            f += fp;
            tau += rc.cross(&fp);
        }
    }
    let ipo = ip * om_b;
    let plin = f - kappa * b.mass;
    let pang = tau - (ip * lam + om_b.cross(&ipo));
    (ip, plin, pang, om_b)
}

/// Assemble M (lower triangle, `ws.mass`) and g = Q − h (`ws.gen`) at (t, y).
pub fn assemble(p: &Params, ws: &mut Workspace, t: f64, y: &[f64]) -> Result<(), ModelError> {
    check_values(p, t, y)?;
    let nr = p.n_rods();
    let n = p.n_coords();
    debug_assert_eq!(ws.n, n, "workspace built for another parameter set");
    let (q, qd) = y.split_at(n);
    let Workspace { mass, gen, chain, jt, chain_work, .. } = ws;
    mass.fill(0.0);
    gen.fill(0.0);
    let mu = p.planet.mu;
    let e1 = V3::x();
    let e2 = V3::y();
    let fr = Frame::new(q[2], qd[1], qd[2], p.planet.rotation_rate);
    check_cos(fr.w.z, || ModelError::ProbeOverPole { phi2: q[2] })?;
    let atm = p.atmosphere.as_ref();

    // ---- probe: R = R_p e1, ρ̇ = Ṙ_p e1, ρ̈0 = 0 ------------------------------
    let pr = EndAxes::new(angles3(q, 3), angles3(qd, 3));
    check_axis(pr.cos2, "probe", q[4])?;
    let rpos = e1 * q[0];
    let rhod = e1 * qd[0];
    let (c1, c2) = fr.phi_columns(&rpos);
    jt.set(0, e1);
    jt.set(1, c1);
    jt.set(2, c2);
    let (ip, plin, pang, _) = end_body_terms(p, &p.probe, &fr, &pr, &rpos, &rhod, &V3::zeros());
    let wcols = [(1, fr.w), (2, e2), (3, pr.u[0]), (4, pr.u[1]), (5, pr.u[2])];
    add_dense(mass, n, jt, 3, p.probe.mass);
    add_sparse(mass, n, &wcols, &ip);
    add_dense_force(gen, jt, 3, &plin);
    for (j, w) in &wcols {
        gen[*j] += w.dot(&pang);
    }

    // ---- tether foot B1 = P + T_p r_p(t) -----------------------------------
    let att = pr.point(&(p.probe.attach + p.probe.attach_rate * t), &p.probe.attach_rate);
    let mut b_pos = rpos + att.pos;
    let mut b_rhod = rhod + att.rhod;
    let mut b_rhodd0 = att.rhodd0;
    let (c1, c2) = fr.phi_columns(&b_pos);
    chain.set(0, e1);
    chain.set(1, c1);
    chain.set(2, c2);
    for a in 0..3 {
        chain.set(3 + a, att.d[a]);
    }
    // Every body after the probe has J_b = C_i(b) + E_b, C_i the partials of
    // the chain point B_i and E_b sparse. Σ_b m_b C_i(b)ᵀ C_i(b) is built from
    // C_{k+1} = C_k + Δ_k as W_tot C_0ᵀC_0 + Σ_k W_{k+1} (C_kᵀΔ_k + Δ_kᵀC_k + Δ_kᵀΔ_k),
    // W_{k+1} the mass of the bodies beyond rod k: O(n N) instead of O(n² N).
    let mut beyond: f64 = p.orbiter.mass + p.tether.segments.iter().map(|s| s.mass).sum::<f64>();
    add_dense(mass, n, chain, 6, beyond);

    // ---- rods ---------------------------------------------------------------
    for (i, seg) in p.tether.segments.iter().enumerate() {
        let k0 = rod(i);
        let rr = RodRot::new(q[k0], q[k0 + 1], qd[k0], qd[k0 + 1]);
        check_cos(rr.ax.cos2, || ModelError::AxisVertical { body: format!("rod {}", i + 1), alpha2: q[k0 + 1] })?;
        let b = rr.ax.b;
        let (x, xd) = (q[k0 + 2], qd[k0 + 2]);
        let yl = seg.length;
        let len = yl + seg.unstretched + x;
        let (wb, e2b) = fr.phi_columns(&b);
        // J2 (partials of b, the vectors v below), sparse, increasing columns
        let j2 = [(1, wb), (2, e2b), (k0, rr.ax.db[0]), (k0 + 1, rr.ax.db[1])];
        // c.m. at ℓc = y/2
        let lc = 0.5 * yl;
        let rc = b_pos + b * lc;
        let rhod_c = b_rhod + rr.bdot * lc;
        let rhodd0_c = b_rhodd0 + rr.bdd0 * lc;
        let kappa = fr.accel0(&rc, &rhod_c, &rhodd0_c);
        // conjugates: pc of J_c, p2 of J2
        let mut pc = -kappa * seg.mass;
        let mut p2 = V3::zeros();
        for s in ROD_POINTS {
            let l = s * yl;
            let f = gravity::force(mu, 0.5 * seg.mass, &(b_pos + b * l));
            pc += f;
            p2 += f * (l - lc);
        }
        if let Some(a) = atm {
            let d1 = fr.wind(&b_pos, &fr.velocity(&b_pos, &b_rhod));
            let d2 = rr.bdot + (fr.om - fr.om_pl).cross(&b);
            let k_rho = a.rho_ref * ((a.h_ref + p.planet.radius - b_pos.norm()) / a.scale_height).exp();
            let aa = b.x / a.scale_height;
            let (f1, f2) = drag::rod(&d1, &d2, &b, k_rho, aa, p.tether.cd, seg.diameter, yl);
            pc += f1;
            p2 += f2 - f1 * lc;
        }
        // rotation: I^p = J (1 − b bᵀ), J = m y²/12
        let jr = seg.mass * yl * yl / 12.0;
        let ip = (M3::identity() - b * b.transpose()) * jr;
        let om_b = fr.om + rr.om_rel;
        let lam = fr.omd0 + rr.lam_rel + fr.om.cross(&om_b);
        let pang = -(ip * lam + om_b.cross(&(ip * om_b)));
        let wcols = [(1, fr.w), (2, e2), (k0, V3::z()), (k0 + 1, rr.ax.u2)];
        // Translation of the rod's own c.m. (J_c = C + E_rod, weight m) and of
        // the bodies beyond it (J = C + Δ + ..., weight S = their mass): E_rod
        // and Δ share the columns of b's partials v (E_rod = ℓc v, Δ = L v
        // plus b in the x_i column), so one cross update and one Gram:
        //   Cᵀ(m E + S Δ) = Cᵀ[(m ℓc + S L) v | S b],
        //   m EᵀE + S ΔᵀΔ = (m ℓc² + S L²) vᵀv, S L vᵀb, S bᵀb.
        beyond -= seg.mass;
        let w1 = seg.mass * lc + beyond * len;
        let w2 = seg.mass * lc * lc + beyond * len * len;
        let cross = [wb * w1, e2b * w1, rr.ax.db[0] * w1, rr.ax.db[1] * w1, b * beyond];
        add_cross_chain(mass, n, chain, k0, &cross, 1.0);
        for (a, &(ia, va)) in j2.iter().enumerate() {
            for &(ic, vc) in &j2[..=a] {
                mass[ia * n + ic] += w2 * va.dot(&vc);
            }
            mass[(k0 + 2) * n + ia] += beyond * len * va.dot(&b);
        }
        mass[(k0 + 2) * n + k0 + 2] += beyond * b.dot(&b);
        add_sparse(mass, n, &wcols, &ip);
        add_dense_force(gen, chain, k0, &pc);
        let p2c = p2 + pc * lc;
        for (j, v) in &j2 {
            gen[*j] += v.dot(&p2c);
        }
        for (j, w) in &wcols {
            gen[*j] += w.dot(&pang);
        }
        gen[k0 + 2] -= springs::tension(seg, x, xd);
        // generators of the chain coupling (chain_solve): U_i, V_i = S_i U_i + m_i U_i^own
        let u = M3::from_columns(&[rr.ax.db[0] * len, rr.ax.db[1] * len, b]);
        let u_own = M3::from_columns(&[rr.ax.db[0] * lc, rr.ax.db[1] * lc, V3::zeros()]);
        chain_work.gens[i] = (u, u * beyond + u_own * seg.mass);
        // advance the chain to B_{i+1} = B_i + L_i b_i
        chain.add(1, wb * len);
        chain.add(2, e2b * len);
        chain.set(k0, rr.ax.db[0] * len);
        chain.set(k0 + 1, rr.ax.db[1] * len);
        chain.set(k0 + 2, b);
        b_pos += b * len;
        b_rhodd0 += rr.bdd0 * len + rr.bdot * (2.0 * xd);
        b_rhod += rr.bdot * len + b * xd;
    }

    // ---- orbiter: O = B_{N+1} + T_o r_o(t) ----------------------------------
    let io = orbiter(nr);
    let or = EndAxes::new(angles3(q, io), angles3(qd, io));
    check_axis(or.cos2, "orbiter", q[io + 1])?;
    let att = or.point(&(p.orbiter.attach + p.orbiter.attach_rate * t), &p.orbiter.attach_rate);
    let off = att.pos;
    let opos = b_pos + off;
    let o_rhod = b_rhod + att.rhod;
    let o_rhodd0 = b_rhodd0 + att.rhodd0;
    let (c1, c2) = fr.phi_columns(&off);
    let e_orb = [(1, c1), (2, c2), (io, att.d[0]), (io + 1, att.d[1]), (io + 2, att.d[2])];
    let (ip, plin, pang, _) = end_body_terms(p, &p.orbiter, &fr, &or, &opos, &o_rhod, &o_rhodd0);
    let wcols = [(1, fr.w), (2, e2), (io, or.u[0]), (io + 1, or.u[1]), (io + 2, or.u[2])];
    add_cross_chain(mass, n, chain, io, &e_orb.map(|(_, v)| v), p.orbiter.mass);
    let g_o = M3::from_columns(&att.d);
    chain_work.gens[nr] = (M3::zeros(), g_o * p.orbiter.mass);
    add_gram(mass, n, &e_orb, p.orbiter.mass);
    add_sparse(mass, n, &wcols, &ip);
    add_dense_force(gen, chain, io, &plin);
    for (j, v) in &e_orb {
        gen[*j] += v.dot(&plin);
    }
    fold_upper(mass, n);
    for (j, w) in &wcols {
        gen[*j] += w.dot(&pang);
    }
    Ok(())
}

/// `r = g − M x` with M symmetric, its lower triangle stored row-major.
fn residual(m: &[f64], n: usize, x: &[f64], g: &[f64], r: &mut [f64]) {
    r[..n].copy_from_slice(&g[..n]);
    for k in 0..n {
        let row = &m[k * n..k * n + k];
        let (xk, mut acc) = (x[k], m[k * n + k] * x[k]);
        for (j, &v) in row.iter().enumerate() {
            acc += v * x[j];
            r[j] -= v * xk;
        }
        r[k] -= acc;
    }
}

/// `dy/dt = [q̇, q̈]` at (t, y) into `dydt` (length 2n). No allocation.
pub fn rhs_into(p: &Params, ws: &mut Workspace, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), ModelError> {
    let n = p.n_coords();
    if dydt.len() != 2 * n {
        return Err(ModelError::Length { what: "dydt", expected: 2 * n, got: dydt.len(), rule: "2n" });
    }
    assemble(p, ws, t, y)?;
    let solved = if p.n_rods() >= CHAIN_SOLVE_MIN_RODS {
        // the chain elimination, then one step of iterative refinement with the
        // residual of the assembled M (formulation.md §6: without it the
        // rounding of q̈ on badly scaled states defeats tight error control)
        let (g0, r) = ws.refine.split_at_mut(n);
        g0.copy_from_slice(&ws.gen);
        chain_solve::factor(&ws.mass, n, &mut ws.chain_work).map(|_| {
            chain_solve::solve_factored(&mut ws.chain_work, &mut ws.gen);
            residual(&ws.mass, n, &ws.gen, g0, &mut r[..n]);
            chain_solve::solve_factored(&mut ws.chain_work, &mut r[..n]);
            for (x, d) in ws.gen.iter_mut().zip(&r[..n]) {
                *x += d;
            }
        })
    } else {
        ldlt_factor_solve(&mut ws.mass, n, &mut ws.diag, &mut ws.gen)
    };
    if let Err(k) = solved {
        return Err(blame_state(p, t, y, ModelError::MassMatrix { label: state::coord_label(p.n_rods(), k) }));
    }
    dydt[..n].copy_from_slice(&y[n..]);
    dydt[n..].copy_from_slice(&ws.gen);
    if let Some(j) = ws.gen.iter().position(|v| !v.is_finite()) {
        let label = format!("{}_ddot", state::coord_label(p.n_rods(), j));
        return Err(blame_state(p, t, y, ModelError::NonFiniteResult { label }));
    }
    Ok(())
}

/// One body of the chain at a state (p components, SI), as [`walk_chain`]
/// visits them: the probe, the rods in order, the orbiter.
enum Link<'a> {
    /// Probe or orbiter: c.m. position `r` and velocity `v = ρ̇ + ω × R`.
    End { body: &'a EndBody, axes: &'a EndAxes, r: V3, v: V3 },
    /// Rod: base B_i, c.m. position and velocity, spring stretch x_i.
    Rod { seg: &'a Segment, rot: &'a RodRot, base: V3, cm: V3, cm_v: V3, x: f64 },
}

/// The chain's positions and velocities (formulation.md §1) for
/// [`energies`] and [`sample`]: one walk probe → rods → orbiter. `y` must
/// have passed [`check_state`].
fn walk_chain(p: &Params, t: f64, y: &[f64], fr: &Frame, mut visit: impl FnMut(Link<'_>)) {
    let n = p.n_coords();
    let (q, qd) = y.split_at(n);
    let rpos = V3::x() * q[0];
    let rhod = V3::x() * qd[0];
    let pr = EndAxes::new(angles3(q, 3), angles3(qd, 3));
    visit(Link::End { body: &p.probe, axes: &pr, r: rpos, v: fr.velocity(&rpos, &rhod) });
    let att = pr.point(&(p.probe.attach + p.probe.attach_rate * t), &p.probe.attach_rate);
    let mut b_pos = rpos + att.pos;
    let mut b_rhod = rhod + att.rhod;
    for (i, seg) in p.tether.segments.iter().enumerate() {
        let k0 = rod(i);
        let rr = RodRot::new(q[k0], q[k0 + 1], qd[k0], qd[k0 + 1]);
        let b = rr.ax.b;
        let lc = 0.5 * seg.length;
        let cm = b_pos + b * lc;
        let cm_v = fr.velocity(&cm, &(b_rhod + rr.bdot * lc));
        visit(Link::Rod { seg, rot: &rr, base: b_pos, cm, cm_v, x: q[k0 + 2] });
        let len = seg.length + seg.unstretched + q[k0 + 2];
        b_pos += b * len;
        b_rhod += rr.bdot * len + b * qd[k0 + 2];
    }
    let io = orbiter(p.n_rods());
    let or = EndAxes::new(angles3(q, io), angles3(qd, io));
    let att = or.point(&(p.orbiter.attach + p.orbiter.attach_rate * t), &p.orbiter.attach_rate);
    let opos = b_pos + att.pos;
    visit(Link::End { body: &p.orbiter, axes: &or, r: opos, v: fr.velocity(&opos, &(b_rhod + att.rhod)) });
}

fn frame_of(p: &Params, y: &[f64]) -> Frame {
    let n = p.n_coords();
    Frame::new(y[2], y[n + 1], y[n + 2], p.planet.rotation_rate)
}

/// Kinetic and potential energy `(T, V)` at (t, y) (formulation.md §4), J.
/// Velocities from `v = ρ̇ + ω × R` along the chain.
pub fn energies(p: &Params, t: f64, y: &[f64]) -> Result<(f64, f64), ModelError> {
    check_state(p, t, y)?;
    let mu = p.planet.mu;
    let fr = frame_of(p, y);
    let (mut tk, mut pe) = (0.0, 0.0);
    walk_chain(p, t, y, &fr, |link| match link {
        Link::End { body, axes, r, v } => {
            let om = fr.om + axes.om_rel;
            let ip = inertia_p(&axes.t, &body.inertia);
            tk += 0.5 * body.mass * v.norm_squared() + 0.5 * om.dot(&(ip * om));
            pe += gravity::potential(mu, body.mass, &r);
        }
        Link::Rod { seg, rot, base, cm_v, x, .. } => {
            let b = rot.ax.b;
            let om = fr.om + rot.om_rel;
            let jr = seg.mass * seg.length * seg.length / 12.0;
            let ob = om.dot(&b);
            tk += 0.5 * seg.mass * cm_v.norm_squared() + 0.5 * jr * (om.norm_squared() - ob * ob);
            for s in ROD_POINTS {
                pe += gravity::potential(mu, 0.5 * seg.mass, &(base + b * (s * seg.length)));
            }
            pe += springs::potential(seg, x);
        }
    });
    Ok((tk, pe))
}

/// What a sweep's summary of one state needs (formulation.md §1), SI:
/// distances from the planet centre of the probe and orbiter c.m., the
/// probe's dynamic pressure ½ρ|v_w|² (Pa; 0 in vacuum), and the system c.m.
/// position and velocity in **inertial** components (`T_e = Rz(φ1) Ry(φ2)`
/// applied to the p-frame values), for its osculating elements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub probe_radius: f64,
    pub orbiter_radius: f64,
    pub probe_q: f64,
    pub orbiter_q: f64,
    pub cm_r: V3,
    pub cm_v: V3,
}

/// [`Sample`] at (t, y), by the chain walk of [`energies`].
pub fn sample(p: &Params, t: f64, y: &[f64]) -> Result<Sample, ModelError> {
    check_state(p, t, y)?;
    let fr = frame_of(p, y);
    let (mut m_tot, mut mr, mut mv) = (0.0, V3::zeros(), V3::zeros());
    let mut ends = [(V3::zeros(), V3::zeros()); 2]; // (r, v) of the probe, then the orbiter
    let mut k = 0;
    walk_chain(p, t, y, &fr, |link| {
        let (m, r, v) = match link {
            Link::End { body, r, v, .. } => {
                ends[k] = (r, v);
                k += 1;
                (body.mass, r, v)
            }
            Link::Rod { seg, cm, cm_v, .. } => (seg.mass, cm, cm_v),
        };
        m_tot += m;
        mr += r * m;
        mv += v * m;
    });
    let [(r_probe, v_probe), (r_orbiter, v_orbiter)] = ends;
    let q_at = |r: &V3, v: &V3| if p.atmosphere.is_some() { 0.5 * density_of(p, r.norm()) * fr.wind(r, v).norm_squared() } else { 0.0 };
    let t_e = rz(y[1]) * ry(y[2]); // T_e = Rz(φ1) Ry(φ2)
    Ok(Sample {
        probe_radius: r_probe.norm(),
        orbiter_radius: r_orbiter.norm(),
        probe_q: q_at(&r_probe, &v_probe),
        orbiter_q: q_at(&r_orbiter, &v_orbiter),
        cm_r: t_e * (mr / m_tot),
        cm_v: t_e * (mv / m_tot),
    })
}

/// Total energy `T + V` (J).
pub fn energy(p: &Params, t: f64, y: &[f64]) -> Result<f64, ModelError> {
    energies(p, t, y).map(|(a, b)| a + b)
}

/// Spring tensions `k_i x_i + c_i ẋ_i` (N) into `out` (length N).
pub fn spring_tensions(p: &Params, y: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
    let n = p.n_coords();
    if y.len() != 2 * n {
        return Err(ModelError::Length { what: "y", expected: 2 * n, got: y.len(), rule: "2n" });
    }
    if out.len() != p.n_rods() {
        return Err(ModelError::Length { what: "tensions output", expected: p.n_rods(), got: out.len(), rule: "N" });
    }
    for (i, seg) in p.tether.segments.iter().enumerate() {
        let j = state::rod_x(i);
        out[i] = springs::tension(seg, y[j], y[n + j]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! Self-checks of Kane's form against finite differences of the energy,
    //! of the Lagrangian and of positions (formulation.md §2-4).
    use super::*;
    use crate::mass_matrix::{ldlt_in_place, ldlt_solve};
    use crate::params::testing::{all_features, conservative};

    /// xorshift64*: deterministic random numbers in [-1, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
            (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// A random state well away from the singularities.
    fn random_state(p: &Params, rng: &mut Rng) -> Vec<f64> {
        let n = p.n_coords();
        let nr = p.n_rods();
        let mut y = vec![0.0; 2 * n];
        for j in 0..n {
            y[j] = 3.0 * rng.next();
            y[n + j] = 0.4 * rng.next();
        }
        y[0] = 11.0 + rng.next();
        y[n] = 0.5 * rng.next();
        let mut second = vec![2, 4, orbiter(nr) + 1];
        for i in 0..nr {
            second.push(rod(i) + 1);
            y[rod(i) + 2] = 0.1 * rng.next();
            y[n + rod(i) + 2] = 0.2 * rng.next();
        }
        for j in second {
            y[j] = 1.2 * rng.next();
        }
        y
    }

    fn rhs(p: &Params, t: f64, y: &[f64]) -> Vec<f64> {
        let mut ws = Workspace::new(p);
        let mut f = vec![0.0; y.len()];
        rhs_into(p, &mut ws, t, y, &mut f).unwrap();
        f
    }

    /// (dE/dt by central differences along the flow, scale = Σ|∂E/∂y_j f_j|).
    fn energy_rate(p: &Params, t: f64, y: &[f64]) -> (f64, f64) {
        let f = rhs(p, t, y);
        let mut sum = 0.0;
        let mut scale = 0.0;
        for j in 0..y.len() {
            let h = 1e-5 * (1.0 + y[j].abs());
            let mut yp = y.to_vec();
            let mut ym = y.to_vec();
            yp[j] += h;
            ym[j] -= h;
            let g = (energy(p, t, &yp).unwrap() - energy(p, t, &ym).unwrap()) / (2.0 * h);
            sum += g * f[j];
            scale += (g * f[j]).abs();
        }
        (sum, scale)
    }

    /// Backward error of a solve: |M x − g| / (|M| |x| + |g|), Frobenius/2-norms.
    fn backward_error(m: &[f64], n: usize, x: &[f64], g: &[f64]) -> f64 {
        let at = |i: usize, j: usize| if i >= j { m[i * n + j] } else { m[j * n + i] };
        let (mut r2, mut m2, mut x2, mut g2) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let mut ri = -g[i];
            for j in 0..n {
                ri += at(i, j) * x[j];
                m2 += at(i, j) * at(i, j);
            }
            r2 += ri * ri;
            x2 += x[i] * x[i];
            g2 += g[i] * g[i];
        }
        r2.sqrt() / (m2.sqrt() * x2.sqrt() + g2.sqrt())
    }

    #[test]
    fn chain_solve_matches_the_dense_factorization() {
        // The O(N) elimination (chain_solve) and the dense L D Lᵀ solve the
        // same system: both to a backward error of a few ulps, and the
        // generators U_a, V_c reproduce every off-diagonal chain block of M.
        let mut rng = Rng(11);
        for nr in [1, 2, 3, 5, 6, 9, 14] {
            let p = all_features(nr);
            let n = p.n_coords();
            for _ in 0..4 {
                let y = random_state(&p, &mut rng);
                let mut ws = Workspace::new(&p);
                assemble(&p, &mut ws, 0.3, &y).unwrap();
                let m = ws.mass.clone();
                let g = ws.gen.clone();
                let at = |i: usize, j: usize| if i >= j { m[i * n + j] } else { m[j * n + i] };
                for a in 0..nr {
                    for c in a + 1..=nr {
                        let blk = ws.chain_work.gens[a].0.transpose() * ws.chain_work.gens[c].1;
                        let (sa, sc) = (6 + 3 * a, 6 + 3 * c);
                        for i in 0..3 {
                            for j in 0..3 {
                                let scale = (at(sa + i, sa + i) * at(sc + j, sc + j)).sqrt();
                                let d = (blk[(i, j)] - at(sa + i, sc + j)).abs();
                                assert!(d <= 1e-13 * scale, "N={nr} block ({a},{c}) [{i},{j}]: {d:e}");
                            }
                        }
                    }
                }
                let mut x1 = g.clone();
                chain_solve::solve(&m, n, &mut ws.chain_work, &mut x1).unwrap();
                let mut l = m.clone();
                let mut inv = vec![0.0; n];
                ldlt_in_place(&mut l, n, &mut inv).unwrap();
                let mut x2 = g.clone();
                ldlt_solve(&l, n, &inv, &mut x2);
                let (e1, e2) = (backward_error(&m, n, &x1, &g), backward_error(&m, n, &x2, &g));
                assert!(e1 < 1e-14 && e2 < 1e-14, "N={nr}: backward errors {e1:e} {e2:e}");
            }
        }
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let mut rng = Rng(7);
        for nr in [1, 3] {
            let p = all_features(nr);
            let n = p.n_coords();
            let y = random_state(&p, &mut rng);
            let mut ws = Workspace::new(&p);
            let mut m = vec![0.0; n * n];
            crate::mass_matrix::mass_matrix_into(&p, &mut ws, 0.7, &y, &mut m).unwrap();
            let m3 = nalgebra::DMatrix::from_row_slice(n, n, &m);
            assert!((&m3 - m3.transpose()).abs().max() == 0.0);
            let ev = m3.symmetric_eigen().eigenvalues;
            assert!(ev.min() > 0.0, "{ev}");
            // ½ q̇ᵀ M q̇ = T with fixed attachments
            let pc = conservative(nr);
            let mut m = vec![0.0; n * n];
            crate::mass_matrix::mass_matrix_into(&pc, &mut ws, 0.0, &y, &mut m).unwrap();
            let m3 = nalgebra::DMatrix::from_row_slice(n, n, &m);
            let qd = nalgebra::DVector::from_column_slice(&y[n..]);
            let t2 = 0.5 * qd.dot(&(&m3 * &qd));
            let (tk, _) = energies(&pc, 0.0, &y).unwrap();
            assert!((t2 - tk).abs() < 1e-12 * tk, "{t2} vs {tk}");
        }
    }

    #[test]
    fn energy_is_conserved_without_dampers_and_drag() {
        let mut rng = Rng(11);
        for nr in [1, 3] {
            let p = conservative(nr);
            for _ in 0..3 {
                let y = random_state(&p, &mut rng);
                let (rate, scale) = energy_rate(&p, 0.0, &y);
                assert!(rate.abs() < 1e-7 * scale, "N={nr}: dE/dt = {rate:e}, scale {scale:e}");
            }
        }
    }

    /// `inertia_across` against a brute-force minimum of uᵀ I u over unit
    /// vectors u across the arm, for a rotated non-diagonal inertia.
    #[test]
    fn inertia_across_is_the_smallest_moment_across_the_arm() {
        let diag = M3::from_diagonal(&V3::new(1.0, 2.0, 3.0));
        assert!((inertia_across(&diag, &V3::z()) - 1.0).abs() < 1e-15);
        assert!((inertia_across(&diag, &V3::x()) - 2.0).abs() < 1e-15);
        assert!((inertia_across(&diag, &V3::zeros()) - 1.0).abs() < 1e-12);
        let rot = crate::dcm::Rot321::new([0.3, -0.7, 1.1]).t;
        let inertia = rot * M3::from_diagonal(&V3::new(500.0, 800.0, 1300.0)) * rot.transpose();
        let arm = V3::new(0.4, -1.0, 2.5);
        let u = arm.normalize();
        let e1 = u.cross(&V3::z()).normalize();
        let e2 = u.cross(&e1);
        let brute = (0..200_000)
            .map(|k| {
                let th = std::f64::consts::PI * k as f64 / 200_000.0;
                let w = e1 * th.cos() + e2 * th.sin();
                w.dot(&(inertia * w))
            })
            .fold(f64::INFINITY, f64::min);
        let got = inertia_across(&inertia, &arm);
        assert!(got <= brute + 1e-9 && brute - got < 1e-6, "{got} vs {brute}");
    }

    #[test]
    fn dampers_dissipate_sum_c_xdot_squared() {
        let mut rng = Rng(13);
        for nr in [1, 3] {
            let mut p = all_features(nr);
            p.atmosphere = None;
            p.probe.attach_rate = V3::zeros();
            p.orbiter.attach_rate = V3::zeros();
            let n = p.n_coords();
            let y = random_state(&p, &mut rng);
            let (rate, scale) = energy_rate(&p, 0.0, &y);
            let want: f64 = (0..nr).map(|i| -p.tether.segments[i].damping * y[n + state::rod_x(i)].powi(2)).sum();
            assert!((rate - want).abs() < 1e-7 * scale, "N={nr}: {rate:e} vs {want:e}");
        }
    }

    /// Positions of the material points in p components, as functions of
    /// (t, q) only (SPEC §2), for velocities by finite differences.
    struct Pos {
        probe: V3,
        tp: M3,
        bases: Vec<V3>,
        axes: Vec<V3>,
        orbiter: V3,
        to: M3,
        te: M3,
    }

    fn positions(p: &Params, t: f64, q: &[f64]) -> Pos {
        let nr = p.n_rods();
        let te = rz(q[1]) * ry(q[2]);
        let tp = crate::dcm::Rot321::new(angles3(q, 3)).t;
        let probe = V3::x() * q[0];
        let mut b = probe + tp * (p.probe.attach + p.probe.attach_rate * t);
        let (mut bases, mut axes) = (vec![], vec![]);
        for (i, s) in p.tether.segments.iter().enumerate() {
            let ax = (rz(q[rod(i)]) * ry(q[rod(i) + 1])) * V3::x();
            bases.push(b);
            axes.push(ax);
            b += ax * (s.length + s.unstretched + q[rod(i) + 2]);
        }
        let to = crate::dcm::Rot321::new(angles3(q, orbiter(nr))).t;
        let orbiter = b + to * (p.orbiter.attach + p.orbiter.attach_rate * t);
        Pos { probe, tp, bases, axes, orbiter, to, te }
    }

    /// Inertial velocity (p components) of a point given by `f`, by central
    /// differences along the motion; and the angular velocity of a frame.
    fn fd_velocity(p: &Params, t: f64, y: &[f64], f: &dyn Fn(&Pos) -> V3) -> V3 {
        let n = p.n_coords();
        let h = 1e-6;
        let at = |s: f64| {
            let q: Vec<f64> = (0..n).map(|j| y[j] + s * y[n + j]).collect();
            let ps = positions(p, t + s, &q);
            ps.te * f(&ps)
        };
        let te = positions(p, t, &y[..n]).te;
        te.transpose() * ((at(h) - at(-h)) / (2.0 * h))
    }

    fn fd_omega(p: &Params, t: f64, y: &[f64], f: &dyn Fn(&Pos) -> M3) -> V3 {
        let n = p.n_coords();
        let h = 1e-6;
        let at = |s: f64| {
            let q: Vec<f64> = (0..n).map(|j| y[j] + s * y[n + j]).collect();
            let ps = positions(p, t + s, &q);
            ps.te * f(&ps)
        };
        let r = at(0.0);
        let w = ((at(h) - at(-h)) / (2.0 * h)) * r.transpose();
        let te = positions(p, t, &y[..n]).te;
        te.transpose() * V3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)])
    }

    #[test]
    fn kinetic_energy_matches_finite_difference_velocities() {
        // moving attachments on: v = J q̇ + v0 must be the true velocity
        let mut rng = Rng(17);
        for nr in [1, 3] {
            let p = all_features(nr);
            let y = random_state(&p, &mut rng);
            let t = 0.9;
            let (tk, _) = energies(&p, t, &y).unwrap();
            let rigid = |b: &EndBody, v: V3, om: V3, tb: M3| {
                0.5 * b.mass * v.norm_squared() + 0.5 * om.dot(&(tb * b.inertia * tb.transpose() * om))
            };
            let ps = positions(&p, t, &y[..p.n_coords()]);
            let mut want = rigid(&p.probe, fd_velocity(&p, t, &y, &|s| s.probe), fd_omega(&p, t, &y, &|s| s.tp), ps.tp);
            want += rigid(&p.orbiter, fd_velocity(&p, t, &y, &|s| s.orbiter), fd_omega(&p, t, &y, &|s| s.to), ps.to);
            for (i, s) in p.tether.segments.iter().enumerate() {
                for f in ROD_POINTS {
                    let l = f * s.length;
                    let v = fd_velocity(&p, t, &y, &|ps| ps.bases[i] + ps.axes[i] * l);
                    want += 0.25 * s.mass * v.norm_squared();
                }
            }
            assert!((tk - want).abs() < 1e-8 * want, "N={nr}: T = {tk} vs {want}");
        }
    }

    /// Drag power computed independently: forces from finite-difference
    /// velocities, rod drag by Simpson quadrature of the same approximations.
    fn drag_power(p: &Params, t: f64, y: &[f64]) -> f64 {
        let n = p.n_coords();
        let a = p.atmosphere.as_ref().unwrap();
        let ps = positions(p, t, &y[..n]);
        let om_pl = ps.te.transpose() * V3::z() * p.planet.rotation_rate;
        let wind = |r: &V3, v: &V3| v - om_pl.cross(r);
        let mut pw = 0.0;
        for (b, sel) in [(&p.probe, 0), (&p.orbiter, 1)] {
            let c = move |s: &Pos| if sel == 0 { s.probe } else { s.orbiter };
            let tb = move |s: &Pos| if sel == 0 { s.tp } else { s.to };
            let r = c(&ps);
            let v = fd_velocity(p, t, y, &c);
            let s = b.sphere.as_ref().unwrap();
            let f = drag::sphere(density_of(p, r.norm()), s.cd, s.area, &wind(&r, &v));
            pw += f.dot(&v);
            let pl = b.plate.as_ref().unwrap();
            let cp = |s: &Pos| c(s) + tb(s) * pl.center;
            let rcp = cp(&ps);
            let vcp = fd_velocity(p, t, y, &cp);
            let f = drag::plate(density_of(p, rcp.norm()), pl.area, &(tb(&ps) * pl.normal), &wind(&rcp, &vcp));
            pw += f.dot(&vcp);
        }
        for (i, s) in p.tether.segments.iter().enumerate() {
            let bb = ps.bases[i];
            let ax = ps.axes[i];
            let vb = fd_velocity(p, t, y, &|q| q.bases[i]);
            let bd = fd_velocity(p, t, y, &|q| q.axes[i]);
            let d1 = wind(&bb, &vb);
            let d2 = bd - om_pl.cross(&ax);
            let vref = d1 + d2 * (0.5 * s.length);
            let k = a.rho_ref * ((a.h_ref + p.planet.radius - bb.norm()) / a.scale_height).exp();
            let c = -0.5 * p.tether.cd * k * s.diameter * vref.cross(&ax).norm();
            let aa = ax.x / a.scale_height;
            let m = 2000;
            let h = s.length / m as f64;
            let mut acc = 0.0;
            for j in 0..=m {
                let xi = j as f64 * h;
                let w = if j == 0 || j == m { 1.0 } else if j % 2 == 1 { 4.0 } else { 2.0 };
                acc += w * (d1 + d2 * xi).dot(&(vb + bd * xi)) * (-aa * xi).exp();
            }
            pw += c * acc * h / 3.0;
        }
        pw
    }

    #[test]
    fn drag_power_matches_energy_rate() {
        let mut rng = Rng(19);
        for nr in [1, 3] {
            let mut p = all_features(nr);
            p.probe.attach_rate = V3::zeros();
            p.orbiter.attach_rate = V3::zeros();
            for s in &mut p.tether.segments {
                s.damping = 0.0;
            }
            for _ in 0..2 {
                let y = random_state(&p, &mut rng);
                let (rate, scale) = energy_rate(&p, 0.0, &y);
                let want = drag_power(&p, 0.0, &y);
                assert!(want.abs() > 1e-3 * scale, "drag too weak to test");
                assert!((rate - want).abs() < 1e-7 * scale, "N={nr}: dE/dt {rate:e} vs drag power {want:e} (scale {scale:e})");
            }
        }
    }

    #[test]
    fn lagrange_equations_hold_with_moving_attachments() {
        // d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = Q_damper, T and V from `energies`
        // (explicitly time dependent through r(t)); checks every row of M q̈ = Q − h.
        let mut rng = Rng(23);
        for nr in [1, 3] {
            let mut p = all_features(nr);
            p.atmosphere = None;
            let n = p.n_coords();
            let t0 = 0.4;
            let y = random_state(&p, &mut rng);
            let f = rhs(&p, t0, &y);
            let tk = |t: f64, y: &[f64]| energies(&p, t, y).unwrap().0;
            let vv = |t: f64, y: &[f64]| energies(&p, t, y).unwrap().1;
            let mom = |t: f64, y: &[f64], j: usize| {
                let h = 1e-2;
                let mut yp = y.to_vec();
                let mut ym = y.to_vec();
                yp[n + j] += h;
                ym[n + j] -= h;
                (tk(t, &yp) - tk(t, &ym)) / (2.0 * h)
            };
            // d/dt along the flow, Richardson-extrapolated central differences
            let along = |e: f64| -> (Vec<f64>, Vec<f64>) {
                ((0..2 * n).map(|k| y[k] + e * f[k]).collect(), (0..2 * n).map(|k| y[k] - e * f[k]).collect())
            };
            let e = 1e-4;
            let (yp, ym) = along(e);
            let (yp2, ym2) = along(2.0 * e);
            let mut rows = vec![];
            for j in 0..n {
                let d1 = (mom(t0 + e, &yp, j) - mom(t0 - e, &ym, j)) / (2.0 * e);
                let d2 = (mom(t0 + 2.0 * e, &yp2, j) - mom(t0 - 2.0 * e, &ym2, j)) / (4.0 * e);
                let dp = (4.0 * d1 - d2) / 3.0;
                let h = 1e-6 * (1.0 + y[j].abs());
                let mut qp = y.clone();
                let mut qm = y.clone();
                qp[j] += h;
                qm[j] -= h;
                let dt = (tk(t0, &qp) - tk(t0, &qm)) / (2.0 * h);
                let dv = (vv(t0, &qp) - vv(t0, &qm)) / (2.0 * h);
                let mut qnc = 0.0;
                for i in 0..nr {
                    if j == state::rod_x(i) {
                        qnc = -p.tether.segments[i].damping * y[n + j];
                    }
                }
                rows.push((dp - dt + dv - qnc, dp.abs() + dt.abs() + dv.abs() + qnc.abs()));
            }
            // rows whose terms all vanish (φ1 is cyclic) are judged on the global scale
            let global = rows.iter().map(|r| r.1).fold(0.0, f64::max);
            let mut worst: f64 = 0.0;
            for (j, (res, scale)) in rows.into_iter().enumerate() {
                let s = scale.max(1e-2 * global);
                worst = worst.max(res.abs() / s);
                assert!(res.abs() < 1e-6 * s, "N={nr} row {j} ({}): residual {res:e}, scale {scale:e}", state::coord_label(nr, j));
            }
            eprintln!("N={nr}: worst relative Lagrange residual {worst:e}");
        }
    }

    #[test]
    fn guards_raise_errors_not_nan() {
        let p = all_features(2);
        let n = p.n_coords();
        let mut ws = Workspace::new(&p);
        let mut f = vec![0.0; 2 * n];
        let y = random_state(&p, &mut Rng(3));
        let e = rhs_into(&p, &mut ws, 0.0, &y[..2 * n - 1], &mut f).unwrap_err();
        assert_eq!(e.to_string(), "y: expected length 2n = 30, got 29");
        let mut b = y.clone();
        b[7] = f64::NAN;
        assert!(rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err().to_string().starts_with("y[7] (alpha_1_2) is not finite"));
        let mut b = y.clone();
        b[2] = std::f64::consts::FRAC_PI_2;
        assert!(rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err().to_string().starts_with("probe over a pole"));
        let mut b = y.clone();
        b[rod(1) + 1] = -std::f64::consts::FRAC_PI_2;
        assert!(rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err().to_string().starts_with("rod 2:"));
        let mut b = y.clone();
        b[orbiter(2) + 1] = std::f64::consts::FRAC_PI_2 + 1e-8;
        assert!(rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err().to_string().starts_with("orbiter:"));
        let mut b = y.clone();
        b[4] = std::f64::consts::FRAC_PI_2;
        assert!(rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err().to_string().starts_with("probe:"));
        let mut b = y.clone();
        b[0] = 0.0;
        assert!(rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err().to_string().contains("R_p"));
        assert!(rhs_into(&p, &mut ws, f64::INFINITY, &y, &mut f).is_err());
        rhs_into(&p, &mut ws, 0.0, &y, &mut f).unwrap();
        assert!(f.iter().all(|v| v.is_finite()));
        assert_eq!(&f[..n], &y[n..]);
    }

    #[test]
    fn a_failure_at_an_absurd_entry_names_the_entry() {
        // R_p = 1e300 m: M's R_p rows hold m R_p² (overflow); R_p_dot = 1e300
        // m/s: the centripetal terms hold Ṙ_p² (overflow). Either way the
        // model fails, and the message must blame the entry, not M or q̈.
        let p = all_features(2);
        let n = p.n_coords();
        let mut ws = Workspace::new(&p);
        let mut f = vec![0.0; 2 * n];
        let y = random_state(&p, &mut Rng(5));
        let cases = [(0, "R_p", 1e300), (n, "R_p_dot", 1e300), (state::rod_x(1), "x_2", 1e300), (n + 1, "phi1_dot", f64::MAX), (0, "R_p", 1e-300)];
        // t = 1e300 s: the moving attachments (attach_rate ~0.02 m/s) are
        // 1e298 m out, M overflows; the time is named
        let e = rhs_into(&p, &mut ws, 1e300, &y, &mut f).unwrap_err();
        assert!(e.to_string().starts_with("t = 1e300 is far outside"), "{e}");
        for (j, label, v) in cases {
            let mut b = y.clone();
            b[j] = v;
            let e = rhs_into(&p, &mut ws, 0.0, &b, &mut f).unwrap_err();
            assert!(matches!(e, ModelError::StateOutOfRange { .. }), "{e}");
            assert!(e.to_string().starts_with(&format!("y[{j}] ({label}) = {v:e} is far outside")), "{e}");
        }
    }
}

#[cfg(test)]
mod timing {
    //! `cargo test --release --no-default-features -- --ignored --nocapture timing`
    use super::*;
    use crate::params::testing::all_features;
    use std::time::Instant;

    #[test]
    #[ignore]
    fn timing() {
        for nr in [1, 3, 10] {
            let p = all_features(nr);
            let n = p.n_coords();
            let mut y = vec![0.1; 2 * n];
            y[0] = 11.0;
            let mut ws = Workspace::new(&p);
            let mut f = vec![0.0; 2 * n];
            let k = 20_000;
            let (mut full, mut asm) = (f64::MAX, f64::MAX);
            for _ in 0..15 {
                let t0 = Instant::now();
                for _ in 0..k {
                    rhs_into(&p, &mut ws, 0.0, std::hint::black_box(&y), &mut f).unwrap();
                }
                full = full.min(t0.elapsed().as_secs_f64() / k as f64);
                let t0 = Instant::now();
                for _ in 0..k {
                    assemble(&p, &mut ws, 0.0, std::hint::black_box(&y)).unwrap();
                }
                asm = asm.min(t0.elapsed().as_secs_f64() / k as f64);
            }
            eprintln!("N={nr:2} n={n}: rhs_into {:.2} us, assemble {:.2} us", full * 1e6, asm * 1e6);
        }
    }
}
