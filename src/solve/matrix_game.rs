//! Exact solution of the small zero-sum matrix games of eqs (16)–(23): the minimizer (UAV) picks
//! a row (m ≤ 3), the maximizer (target) a column (n ≤ 9).
//!
//! First the pure saddle test of eq. (21): if min_i max_j G_ij = max_j min_i G_ij, the pure
//! strategies of eqs (22)–(23) are an equilibrium. Otherwise support enumeration: for supports
//! S (rows) and C (columns) of equal size s = 2, 3, the equalizing strategies on S and C are an
//! equilibrium when both are non-negative and no pure reply does better; the first such pair in
//! enumeration order is taken. Degenerate games can lack an equal-size equilibrium; then each
//! player's optimal mixed strategy is found by vertex enumeration of its linear program: an optimal strategy of the row player
//! of min_α max_j (αᵀG)_j exists with a support S of size s ≤ min(m, n, 3) that equalizes s
//! columns C, so every (S, C) pair with |S| = |C| = s gives a candidate (solve s equations),
//! feasible candidates are scored by the true objective, and the best wins (first in enumeration
//! order on exact ties). The column player is the row player of −Gᵀ. With m ≤ 3 this is exact up
//! to rounding and costs a few hundred tiny candidates per game.

/// Most rows (minimizer actions) of a game: |U(φ)| ≤ 3.
pub const MAX_ROWS: usize = 3;
/// Most columns (maximizer actions) of a game: |D(v)| ≤ 9.
pub const MAX_COLS: usize = 9;

/// The solution of one game.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GameSolution {
    /// The value guaranteed by the minimizer's strategy, max_j (αᵀG)_j.
    pub value: f64,
    /// The value guaranteed by the maximizer's strategy, min_i (Gβ)_i (equal up to rounding).
    pub lower_value: f64,
    /// The minimizer's mixed strategy α (first m entries).
    pub row: [f64; MAX_ROWS],
    /// The maximizer's mixed strategy β (first n entries).
    pub col: [f64; MAX_COLS],
    /// Whether eq. (21) holds (a pure saddle point).
    pub pure: bool,
}

/// Solves the m × n game `g` (row-major, `g[i * n + j]`), minimizer on rows.
///
/// Panics if m or n is 0 or above [`MAX_ROWS`] / [`MAX_COLS`], or `g` is shorter than m·n
/// (a caller bug: the action sets bound them).
pub fn solve(g: &[f64], m: usize, n: usize) -> GameSolution {
    assert!((1..=MAX_ROWS).contains(&m) && (1..=MAX_COLS).contains(&n) && g.len() >= m * n);
    // Eq. (21): upper and lower pure values; first index on ties.
    let mut upper = f64::INFINITY;
    let mut i_star = 0;
    for i in 0..m {
        let worst = (0..n)
            .map(|j| g[i * n + j])
            .fold(f64::NEG_INFINITY, f64::max);
        if worst < upper {
            upper = worst;
            i_star = i;
        }
    }
    let mut lower = f64::NEG_INFINITY;
    let mut j_star = 0;
    for j in 0..n {
        let worst = (0..m).map(|i| g[i * n + j]).fold(f64::INFINITY, f64::min);
        if worst > lower {
            lower = worst;
            j_star = j;
        }
    }
    let mut row = [0.0; MAX_ROWS];
    let mut col = [0.0; MAX_COLS];
    if upper == lower {
        // Eqs (22)–(23).
        row[i_star] = 1.0;
        col[j_star] = 1.0;
        return GameSolution {
            value: upper,
            lower_value: lower,
            row,
            col,
            pure: true,
        };
    }
    if let Some((alpha, beta)) = support_enumeration(g, m, n) {
        row[..m].copy_from_slice(&alpha[..m]);
        col[..n].copy_from_slice(&beta[..n]);
        let mut a9 = [0.0; MAX_COLS];
        a9[..m].copy_from_slice(&alpha[..m]);
        let value = objective(g, m, n, &a9);
        let lower = (0..m)
            .map(|i| (0..n).map(|j| g[i * n + j] * beta[j]).sum::<f64>())
            .fold(f64::INFINITY, f64::min);
        return GameSolution {
            value,
            lower_value: lower,
            row,
            col,
            pure: false,
        };
    }
    let mut h = [0.0; MAX_ROWS * MAX_COLS];
    let (alpha, value) = row_player(g, m, n);
    // The maximizer of min_i (Gβ)_i is the row player of H = −Gᵀ (n × m).
    for i in 0..m {
        for j in 0..n {
            h[j * m + i] = -g[i * n + j];
        }
    }
    let (beta, neg_lower) = row_player(&h, n, m);
    row[..m].copy_from_slice(&alpha[..m]);
    col[..n].copy_from_slice(&beta[..n]);
    GameSolution {
        value,
        lower_value: -neg_lower,
        row,
        col,
        pure: false,
    }
}

/// Equal-size support enumeration (s = 2, 3): the first (S, C) whose equalizing strategies are
/// non-negative and best replies to each other. None when no such pair exists (degenerate).
fn support_enumeration(
    g: &[f64],
    m: usize,
    n: usize,
) -> Option<([f64; MAX_ROWS], [f64; MAX_COLS])> {
    let at = |i: usize, j: usize| g[i * n + j];
    let scale = g[..m * n]
        .iter()
        .fold(0.0f64, |s, x| s.max(x.abs()))
        .max(1.0);
    let tol = 1e-12 * scale;
    // No pure reply beats v: every column against α, every row against β (on its support).
    let check = |alpha: &[f64; MAX_ROWS], cols: &[usize], beta: &[f64], v: f64| {
        (0..n).all(|j| (0..m).map(|i| alpha[i] * at(i, j)).sum::<f64>() <= v + tol)
            && (0..m).all(|i| {
                cols.iter()
                    .zip(beta)
                    .map(|(&j, &b)| at(i, j) * b)
                    .sum::<f64>()
                    >= v - tol
            })
    };
    if m >= 2 && n >= 2 {
        for i in 0..m {
            for k in i + 1..m {
                // β on {c, d} equalizes rows i and k only if δ_c = G_ic − G_kc and δ_d have
                // opposite signs (t ∈ [0, 1] below), so only those pairs are tried.
                let delta: [f64; MAX_COLS] =
                    std::array::from_fn(|j| if j < n { at(i, j) - at(k, j) } else { 0.0 });
                for c in 0..n {
                    for d in c + 1..n {
                        if delta[c] * delta[d] > 0.0 {
                            continue;
                        }
                        let den = delta[c] - delta[d];
                        if den == 0.0 {
                            continue;
                        }
                        // β_c = t equalizes rows i and k; α_i = u equalizes columns c and d.
                        let t = -delta[d] / den;
                        let u = (at(k, d) - at(k, c)) / den;
                        if !(0.0..=1.0).contains(&t) || !(0.0..=1.0).contains(&u) {
                            continue;
                        }
                        let mut alpha = [0.0; MAX_ROWS];
                        alpha[i] = u;
                        alpha[k] = 1.0 - u;
                        let v = u * at(i, c) + (1.0 - u) * at(k, c);
                        if check(&alpha, &[c, d], &[t, 1.0 - t], v) {
                            let mut beta = [0.0; MAX_COLS];
                            beta[c] = t;
                            beta[d] = 1.0 - t;
                            return Some((alpha, beta));
                        }
                    }
                }
            }
        }
    }
    if m == 3 && n >= 3 {
        for c in 0..n {
            for d in c + 1..n {
                for e in d + 1..n {
                    let cols = [c, d, e];
                    // α·(G_c − G_d) = 0, α·(G_c − G_e) = 0, Σα = 1.
                    let r1 = [0, 1, 2].map(|r| at(r, c) - at(r, d));
                    let r2 = [0, 1, 2].map(|r| at(r, c) - at(r, e));
                    let Some(a) = orthogonal_sum_one(r1, r2) else {
                        continue;
                    };
                    if a.iter().any(|&x| !(0.0..=1.0).contains(&x)) {
                        continue;
                    }
                    // (Gβ)_0 = (Gβ)_1 = (Gβ)_2 on the support, Σβ = 1.
                    let q1 = cols.map(|j| at(0, j) - at(1, j));
                    let q2 = cols.map(|j| at(0, j) - at(2, j));
                    let Some(b) = orthogonal_sum_one(q1, q2) else {
                        continue;
                    };
                    if b.iter().any(|&x| !(0.0..=1.0).contains(&x)) {
                        continue;
                    }
                    let v = (0..3).map(|r| a[r] * at(r, c)).sum::<f64>();
                    if check(&a, &cols, &b, v) {
                        let mut beta = [0.0; MAX_COLS];
                        for (slot, &j) in cols.iter().enumerate() {
                            beta[j] = b[slot];
                        }
                        return Some((a, beta));
                    }
                }
            }
        }
    }
    None
}

/// max_j (αᵀ g)_j for a row strategy α.
fn objective(g: &[f64], m: usize, n: usize, alpha: &[f64; MAX_COLS]) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for j in 0..n {
        let mut s = 0.0;
        for i in 0..m {
            if alpha[i] != 0.0 {
                s += alpha[i] * g[i * n + j];
            }
        }
        worst = worst.max(s);
    }
    worst
}

/// Tolerance below which a candidate's weight counts as a zero (and is clamped).
const WEIGHT_TOL: f64 = 1e-12;

/// Clamps tiny negative weights, renormalizes; None if a weight is clearly negative.
fn feasible(w: &mut [f64], support: &[usize]) -> Option<()> {
    let mut sum = 0.0;
    for &k in support {
        if !w[k].is_finite() || w[k] < -WEIGHT_TOL {
            return None;
        }
        w[k] = w[k].max(0.0);
        sum += w[k];
    }
    if sum <= 0.0 {
        return None;
    }
    for &k in support {
        w[k] /= sum;
    }
    Some(())
}

/// The row player's optimal strategy of min_α max_j (αᵀ g)_j (g is m × n, m ≤ 9, n ≤ 9, and
/// min(m, n) ≤ 3), by enumeration of the equalizing supports. Returns (α, value).
fn row_player(g: &[f64], m: usize, n: usize) -> ([f64; MAX_COLS], f64) {
    let mut best = [0.0; MAX_COLS];
    let mut best_value = f64::INFINITY;
    let mut consider = |alpha: [f64; MAX_COLS]| {
        let v = objective(g, m, n, &alpha);
        if v < best_value {
            best_value = v;
            best = alpha;
        }
    };
    let at = |i: usize, j: usize| g[i * n + j];
    // s = 1: pure rows.
    for i in 0..m {
        let mut a = [0.0; MAX_COLS];
        a[i] = 1.0;
        consider(a);
    }
    let smax = m.min(n).min(3);
    // s = 2: rows {i, k} equalizing columns {c, d}: t·(G_ic − G_id) + (1 − t)·(G_kc − G_kd) = 0.
    if smax >= 2 {
        for i in 0..m {
            for k in i + 1..m {
                for c in 0..n {
                    for d in c + 1..n {
                        let p = at(i, c) - at(i, d);
                        let q = at(k, c) - at(k, d);
                        let den = p - q;
                        if den == 0.0 {
                            continue;
                        }
                        let t = -q / den;
                        let mut a = [0.0; MAX_COLS];
                        a[i] = t;
                        a[k] = 1.0 - t;
                        if feasible(&mut a, &[i, k]).is_some() {
                            consider(a);
                        }
                    }
                }
            }
        }
    }
    // s = 3: rows {i, k, l} equalizing columns {c, d, e}:
    // α·(G_c − G_d) = 0, α·(G_c − G_e) = 0, α·1 = 1.
    if smax >= 3 {
        for i in 0..m {
            for k in i + 1..m {
                for l in k + 1..m {
                    let rows = [i, k, l];
                    for c in 0..n {
                        for d in c + 1..n {
                            for e in d + 1..n {
                                let r1 = rows.map(|r| at(r, c) - at(r, d));
                                let r2 = rows.map(|r| at(r, c) - at(r, e));
                                if let Some(x) = orthogonal_sum_one(r1, r2) {
                                    let mut a = [0.0; MAX_COLS];
                                    for (slot, &r) in rows.iter().enumerate() {
                                        a[r] = x[slot];
                                    }
                                    if feasible(&mut a, &rows).is_some() {
                                        consider(a);
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    (best, best_value)
}

/// The x with r1·x = 0, r2·x = 0 and Σx = 1 (the 3 × 3 systems of the 3-supports): x is the
/// cross product r1 × r2 scaled to sum 1 (Cramer's rule for this right-hand side). None when the
/// system is singular relative to its scale.
fn orthogonal_sum_one(r1: [f64; 3], r2: [f64; 3]) -> Option<[f64; 3]> {
    let x = [
        r1[1] * r2[2] - r1[2] * r2[1],
        r1[2] * r2[0] - r1[0] * r2[2],
        r1[0] * r2[1] - r1[1] * r2[0],
    ];
    let sum = x[0] + x[1] + x[2];
    let scale = x[0].abs() + x[1].abs() + x[2].abs();
    if sum == 0.0 || !sum.is_finite() || sum.abs() <= 1e-12 * scale {
        return None;
    }
    Some(x.map(|v| v / sum))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matching_pennies_is_half_half() {
        let s = solve(&[1.0, -1.0, -1.0, 1.0], 2, 2);
        assert!(!s.pure);
        assert!((s.value).abs() < 1e-15 && s.lower_value.abs() < 1e-15);
        assert!((s.row[0] - 0.5).abs() < 1e-15 && (s.col[0] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn saddle_is_pure() {
        // Row 1 guarantees 2; column 0 guarantees 2.
        let s = solve(&[3.0, 4.0, 2.0, 1.0], 2, 2);
        assert!(s.pure);
        assert_eq!(
            (s.value, s.row, &s.col[..2]),
            (2.0, [0.0, 1.0, 0.0], &[1.0, 0.0][..])
        );
    }

    #[test]
    fn rock_paper_scissors() {
        let g = [0.0, 1.0, -1.0, -1.0, 0.0, 1.0, 1.0, -1.0, 0.0];
        let s = solve(&g, 3, 3);
        for k in 0..3 {
            assert!((s.row[k] - 1.0 / 3.0).abs() < 1e-12);
            assert!((s.col[k] - 1.0 / 3.0).abs() < 1e-12);
        }
        assert!(s.value.abs() < 1e-12);
    }

    #[test]
    fn all_equal_matrix() {
        let s = solve(&[5.0; 27], 3, 9);
        assert!(s.pure && s.value == 5.0);
    }
}
