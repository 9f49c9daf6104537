//! Exact solution of the small zero-sum matrix games of eqs (16)–(23): the minimizer (UAV) picks
//! a row (m ≤ 3), the maximizer (target) a column (n ≤ 9).
//!
//! First the pure saddle test of eq. (21): if min_i max_j G_ij = max_j min_i G_ij, the pure
//! strategies of eqs (22)–(23) are an equilibrium. Otherwise each player's optimal mixed strategy
//! is found by vertex enumeration of its linear program: an optimal strategy of the row player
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
    // α·(G_c − G_d) = 0, α·(G_c − G_e) = 0, α·1 = 1, solved by Cramer's rule.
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
                                if let Some(x) = cramer3([r1, r2, [1.0; 3]], [0.0, 0.0, 1.0]) {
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

/// Solves the 3 × 3 system A x = b by Cramer's rule; None if A is singular (relative to its
/// scale).
fn cramer3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    if d == 0.0 || !d.is_finite() || d.abs() <= 1e-14 * scale.powi(2).max(f64::MIN_POSITIVE) {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, slot) in x.iter_mut().enumerate() {
        let mut ak = a;
        for r in 0..3 {
            ak[r][k] = b[r];
        }
        *slot = det(ak) / d;
    }
    Some(x)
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
