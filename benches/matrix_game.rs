//! Per-game time of the exact matrix-game solver on random 3 × 9 games without a pure saddle,
//! one thread: `cargo bench --bench matrix_game`.

use rand::{Rng, SeedableRng};
use std::time::Instant;
use uavtrack::solve::matrix_game::solve;

fn main() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let games: Vec<[f64; 27]> = (0..200_000)
        .map(|_| std::array::from_fn(|_| rng.random_range(0.0..100.0)))
        .filter(|g: &[f64; 27]| !solve(g, 3, 9).pure)
        .take(20_000)
        .collect();
    let t = Instant::now();
    let mut acc = 0.0;
    for g in &games {
        acc += solve(g, 3, 9).value;
    }
    let per = t.elapsed().as_secs_f64() / games.len() as f64;
    println!(
        "3×9 mixed games: {:.3} µs/game on one thread ({} games; checksum {acc:.3})",
        per * 1e6,
        games.len()
    );
}
