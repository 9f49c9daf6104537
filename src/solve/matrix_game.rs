//! Exact solution of the small zero-sum matrix games of eqs (16)–(23): the minimizer (UAV) picks
//! a row (m ≤ 3), the maximizer (target) a column (n ≤ 9).
//!
//! First the pure saddle test of eq. (21): if min_i max_j G_ij = max_j min_i G_ij, the pure
//! strategies of eqs (22)–(23) are an equilibrium. Otherwise the game's linear program is solved
//! by the simplex method on a dense tableau ([`simplex`]): the maximizer of G is the minimizer of
//! A = (max G − G)/span + 1, whose entries lie in [1, 2], and for the column player of such an A
//! the program max Σy s.t. Ay ≤ 1, y ≥ 0 gives the strategy β = y*/Σy* (its value is 1/Σy*),
//! and its dual prices, scaled the same way, the row player's α. Bland's rule
//! (smallest index enters, smallest basic index leaves on ties) makes it terminate on the
//! degenerate games as well; with m ≤ 3 constraints it takes a handful of pivots. Should it ever
//! stop without an optimal tableau (a pivot limit guards against rounding), each player's optimal
//! strategy is found instead by vertex enumeration of its linear program ([`row_player`]): an
//! optimal strategy of the row player of min_α max_j (αᵀG)_j exists with a support S of size
//! s ≤ min(m, n, 3) that equalizes s columns C, so every (S, C) pair with |S| = |C| = s gives a
//! candidate (solve s equations), feasible candidates are scored by the true objective, and the
//! best wins (first in enumeration order on exact ties). The column player is the row player of
//! −Gᵀ. Both methods are exact up to rounding.

use crate::parallel::map_indices;
use crate::{Error, Result};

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

/// The solutions of a batch of B games of one shape m × n, one entry (or row) per game.
#[derive(Debug, Clone, PartialEq)]
pub struct GameBatch {
    /// (B,): the values [`GameSolution::value`].
    pub value: Vec<f64>,
    /// (B,): the values [`GameSolution::lower_value`].
    pub lower_value: Vec<f64>,
    /// (B, m) row-major: the minimizer's strategies.
    pub row: Vec<f64>,
    /// (B, n) row-major: the maximizer's strategies.
    pub col: Vec<f64>,
    /// (B,): whether each game has a pure saddle point.
    pub pure: Vec<bool>,
}

/// Solves B games of one shape in parallel: `games` holds them one after the other (game k at
/// `games[k·m·n .. (k+1)·m·n]`, each row-major), `shape` is (B, m, n) with 1 ≤ m ≤
/// [`MAX_ROWS`], 1 ≤ n ≤ [`MAX_COLS`], and every payoff must be finite.
pub fn solve_batch(games: &[f64], shape: [usize; 3]) -> Result<GameBatch> {
    let [b, m, n] = shape;
    if !(1..=MAX_ROWS).contains(&m) || !(1..=MAX_COLS).contains(&n) {
        return Err(Error::ArrayShape {
            name: "games".into(),
            shape: shape.to_vec(),
            expected: format!("(B, m, n) with 1 <= m <= {MAX_ROWS}, 1 <= n <= {MAX_COLS}"),
        });
    }
    if games.len() != b * m * n {
        return Err(Error::Shape(format!(
            "games: {} payoffs for shape {shape:?}",
            games.len()
        )));
    }
    if games.iter().any(|x| !x.is_finite()) {
        return Err(Error::NotFinite {
            name: "games".into(),
            expected: "finite payoffs".into(),
        });
    }
    let sols = map_indices(b, |k| solve(&games[k * m * n..(k + 1) * m * n], m, n));
    Ok(GameBatch {
        value: sols.iter().map(|s| s.value).collect(),
        lower_value: sols.iter().map(|s| s.lower_value).collect(),
        row: sols.iter().flat_map(|s| s.row[..m].to_vec()).collect(),
        col: sols.iter().flat_map(|s| s.col[..n].to_vec()).collect(),
        pure: sols.iter().map(|s| s.pure).collect(),
    })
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
    if let Some((alpha, beta)) = simplex(g, m, n) {
        return mixed_solution(g, m, n, &alpha, &beta);
    }
    fallback(g, m, n)
}

/// The solution for the strategies `alpha` and `beta`: the value each guarantees, computed from
/// G itself.
fn mixed_solution(
    g: &[f64],
    m: usize,
    n: usize,
    alpha: &[f64; MAX_ROWS],
    beta: &[f64; MAX_COLS],
) -> GameSolution {
    let mut a9 = [0.0; MAX_COLS];
    a9[..m].copy_from_slice(&alpha[..m]);
    let lower = (0..m)
        .map(|i| (0..n).map(|j| g[i * n + j] * beta[j]).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    GameSolution {
        value: objective(g, m, n, &a9),
        lower_value: lower,
        row: *alpha,
        col: *beta,
        pure: false,
    }
}

/// Vertex enumeration of both players' programs (see the module documentation).
fn fallback(g: &[f64], m: usize, n: usize) -> GameSolution {
    let mut row = [0.0; MAX_ROWS];
    let mut col = [0.0; MAX_COLS];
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

/// Largest number of simplex pivots before [`fallback`] takes over. In exact arithmetic Bland's
/// rule visits no basis twice and there are at most C(12, 3) = 220, so only rounding can reach
/// this.
const MAX_PIVOTS: usize = 256;
/// Reduced costs and pivot elements within this of zero count as zero (tableau entries are of
/// order one: A is scaled to [1, 2]).
const PIVOT_TOL: f64 = 1e-12;

/// The mixed equilibrium by the simplex method (see the module documentation). None if the
/// pivot limit is reached or the result is not a pair of strategies (rounding trouble).
fn simplex(g: &[f64], m: usize, n: usize) -> Option<([f64; MAX_ROWS], [f64; MAX_COLS])> {
    const W: usize = MAX_COLS + MAX_ROWS + 1;
    let (lo, hi) = g[..m * n]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let span = hi - lo;
    if !(span > 0.0 && span.is_finite()) {
        return None;
    }
    // Columns: y_0..y_{n−1}, slacks s_0..s_{m−1}, right-hand side. Rows: m constraints, then the
    // objective row (reduced costs; its right-hand side is Σy).
    let rhs = n + m;
    let mut t = [[0.0f64; W]; MAX_ROWS + 1];
    for i in 0..m {
        for j in 0..n {
            t[i][j] = (hi - g[i * n + j]) / span + 1.0;
        }
        t[i][n + i] = 1.0;
        t[i][rhs] = 1.0;
    }
    t[m][..n].fill(-1.0);
    let mut basis = [0usize; MAX_ROWS];
    for (i, b) in basis.iter_mut().enumerate().take(m) {
        *b = n + i;
    }
    let mut optimal = false;
    for _ in 0..MAX_PIVOTS {
        let Some(e) = (0..rhs).find(|&j| t[m][j] < -PIVOT_TOL) else {
            optimal = true;
            break;
        };
        let mut leave: Option<(usize, f64)> = None;
        for i in 0..m {
            if t[i][e] > PIVOT_TOL {
                let ratio = t[i][rhs] / t[i][e];
                let better = match leave {
                    None => true,
                    Some((r, best)) => ratio < best || (ratio == best && basis[i] < basis[r]),
                };
                if better {
                    leave = Some((i, ratio));
                }
            }
        }
        // The program is bounded (every entry of A is at least 1), so a leaving row exists
        // unless rounding says otherwise.
        let (r, _) = leave?;
        let p = t[r][e];
        for x in t[r][..=rhs].iter_mut() {
            *x /= p;
        }
        let pivot_row = t[r];
        for (i, row) in t.iter_mut().enumerate().take(m + 1) {
            let f = row[e];
            if i != r && f != 0.0 {
                for (x, &y) in row[..=rhs].iter_mut().zip(&pivot_row[..=rhs]) {
                    *x -= f * y;
                }
            }
        }
        basis[r] = e;
    }
    let z = t[m][rhs];
    if !(optimal && z > 0.0 && z.is_finite()) {
        return None;
    }
    let mut beta = [0.0; MAX_COLS];
    for i in 0..m {
        if basis[i] < n {
            beta[basis[i]] = t[i][rhs];
        }
    }
    let mut alpha = [0.0; MAX_ROWS];
    alpha[..m].copy_from_slice(&t[m][n..n + m]);
    let index: [usize; MAX_COLS] = std::array::from_fn(|k| k);
    feasible(&mut alpha, &index[..m])?;
    feasible(&mut beta, &index[..n])?;
    Some((alpha, beta))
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

    /// The largest gain of a pure deviation from (α, β) for either player.
    fn saddle_gap(g: &[f64], m: usize, n: usize, s: &GameSolution) -> f64 {
        let up = (0..n)
            .map(|j| (0..m).map(|i| s.row[i] * g[i * n + j]).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max);
        let down = (0..m)
            .map(|i| (0..n).map(|j| g[i * n + j] * s.col[j]).sum::<f64>())
            .fold(f64::INFINITY, f64::min);
        up - down
    }

    #[test]
    fn simplex_agrees_with_vertex_enumeration() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut mixed = 0;
        for trial in 0..6000 {
            let (m, n) = [(3, 9), (2, 9), (3, 3), (2, 2), (3, 5)][trial % 5];
            let g: Vec<f64> = (0..m * n)
                .map(|_| match trial % 3 {
                    0 => rng.random_range(0.0..100.0),
                    // Few distinct payoffs: ties and degenerate programs.
                    1 => rng.random_range(0..4) as f64,
                    _ => rng.random_range(-1e6..1e6),
                })
                .collect();
            let s = solve(&g, m, n);
            if s.pure {
                continue;
            }
            mixed += 1;
            assert!(simplex(&g, m, n).is_some(), "simplex gave up on {g:?}");
            let f = fallback(&g, m, n);
            let scale = g.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            assert!((s.value - f.value).abs() <= 1e-12 * scale, "{g:?}");
            assert!((s.lower_value - s.value).abs() <= 1e-12 * scale, "{g:?}");
            assert!(saddle_gap(&g, m, n, &s) <= 1e-12 * scale, "{g:?}");
            for w in s.row[..m].iter().chain(&s.col[..n]) {
                assert!(*w >= 0.0);
            }
            assert!((s.row[..m].iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!((s.col[..n].iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
        assert!(mixed > 1000, "{mixed} mixed games");
    }

    #[test]
    fn all_equal_matrix() {
        let s = solve(&[5.0; 27], 3, 9);
        assert!(s.pure && s.value == 5.0);
    }

    #[test]
    fn batches_solve_each_game_and_check_their_input() {
        let games = [1.0, -1.0, -1.0, 1.0, 2.0, 3.0, 0.0, 1.0];
        let b = solve_batch(&games, [2, 2, 2]).unwrap();
        for k in 0..2 {
            let s = solve(&games[4 * k..4 * (k + 1)], 2, 2);
            assert_eq!(b.value[k], s.value);
            assert_eq!(b.lower_value[k], s.lower_value);
            assert_eq!(b.row[2 * k..2 * k + 2], s.row[..2]);
            assert_eq!(b.col[2 * k..2 * k + 2], s.col[..2]);
            assert_eq!(b.pure[k], s.pure);
        }
        assert!(solve_batch(&[], [0, 3, 9]).unwrap().value.is_empty());
        assert_eq!(
            solve_batch(&[0.0; 24], [2, 4, 3]).unwrap_err().to_string(),
            "games: shape [2, 4, 3]; expected (B, m, n) with 1 <= m <= 3, 1 <= n <= 9"
        );
        assert_eq!(
            solve_batch(&[f64::NAN; 4], [1, 2, 2])
                .unwrap_err()
                .to_string(),
            "games: NaN or infinity; expected finite payoffs"
        );
    }
}
