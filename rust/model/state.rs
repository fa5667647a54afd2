//! The one definition of the state layout (docs/conventions.md §3).
//!
//! n = 9 + 3N generalized coordinates, paper order:
//!
//! ```text
//!   q = [R_p, phi1, phi2, alpha_p1, alpha_p2, alpha_p3,
//!        alpha_11, alpha_12, x_1, ..., alpha_N1, alpha_N2, x_N,
//!        alpha_o1, alpha_o2, alpha_o3]
//!   y = [q, q_dot]   (length 2n; m, rad, m/s, rad/s)
//! ```

/// Index of R_p.
pub const IDX_R: usize = 0;
/// Index of phi1 (phi2 is `IDX_PHI + 1`).
pub const IDX_PHI: usize = 1;
/// First index of the probe's angles alpha_p1..3.
pub const IDX_AP: usize = 3;
/// First index of the rods' block.
pub const IDX_RODS: usize = 6;

/// The coordinate singularities' guard (formulation.md §5): a state whose
/// |cos φ2| or |cos α_k2| (any body) is below this is refused, because the p
/// frame or that body's 3-2-1 angles are singular there.
pub const COS_MIN: f64 = 1e-6;

/// The three 3-2-1 angles of the body whose block starts at `i` (`IDX_AP`
/// for the probe, [`orbiter`] for the orbiter), from q or q̇.
#[inline]
pub fn angles3(q: &[f64], i: usize) -> [f64; 3] {
    [q[i], q[i + 1], q[i + 2]]
}

/// Number of generalized coordinates for `n_rods` rods.
#[inline]
pub const fn n_coords(n_rods: usize) -> usize {
    9 + 3 * n_rods
}

/// Length of the state vector `y = [q, q_dot]`.
#[inline]
pub const fn state_size(n_rods: usize) -> usize {
    2 * n_coords(n_rods)
}

/// First index of rod `i` (0-based): alpha_i1 at `rod(i)`, alpha_i2 at `rod(i)+1`, x_i at `rod(i)+2`.
#[inline]
pub const fn rod(i: usize) -> usize {
    IDX_RODS + 3 * i
}

/// Index of x_i (rod `i`, 0-based).
#[inline]
pub const fn rod_x(i: usize) -> usize {
    rod(i) + 2
}

/// First index of the orbiter's angles alpha_o1..3.
#[inline]
pub const fn orbiter(n_rods: usize) -> usize {
    IDX_RODS + 3 * n_rods
}

/// Label of coordinate `j` (0 <= j < n), e.g. "alpha_2_1" (1-based rod numbers).
pub fn coord_label(n_rods: usize, j: usize) -> String {
    const HEAD: [&str; 6] = ["R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3"];
    let io = orbiter(n_rods);
    if j < IDX_RODS {
        HEAD[j].to_string()
    } else if j < io {
        let k = (j - IDX_RODS) / 3 + 1;
        match (j - IDX_RODS) % 3 {
            0 => format!("alpha_{k}_1"),
            1 => format!("alpha_{k}_2"),
            _ => format!("x_{k}"),
        }
    } else {
        format!("alpha_o{}", j - io + 1)
    }
}

/// Label of state entry `j` (0 <= j < 2n): coordinate labels, then the same with "_dot".
pub fn state_label(n_rods: usize, j: usize) -> String {
    let n = n_coords(n_rods);
    if j < n {
        coord_label(n_rods, j)
    } else {
        format!("{}_dot", coord_label(n_rods, j - n))
    }
}

/// All 2n state labels, in order.
pub fn state_labels(n_rods: usize) -> Vec<String> {
    (0..state_size(n_rods)).map(|j| state_label(n_rods, j)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_follow_the_layout() {
        let l = state_labels(2);
        assert_eq!(l.len(), 30);
        assert_eq!(l[0], "R_p");
        assert_eq!(l[5], "alpha_p3");
        assert_eq!(l[6], "alpha_1_1");
        assert_eq!(l[8], "x_1");
        assert_eq!(l[11], "x_2");
        assert_eq!(l[12], "alpha_o1");
        assert_eq!(l[14], "alpha_o3");
        assert_eq!(l[15], "R_p_dot");
        assert_eq!(l[29], "alpha_o3_dot");
        assert_eq!(rod_x(1), 11);
        assert_eq!(orbiter(2), 12);
    }
}
