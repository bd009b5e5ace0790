//! Quadrature accuracy study: `cargo run --release -p gomdp-nav --example quadrature`.
use gomdp_nav::*;
use rand::SeedableRng;
fn main() {
    let config = NavConfig::thesis();
    let fine = DiscRule { rings: 8, spokes: 24 };
    for rule in [DiscRule { rings: 1, spokes: 3 }, DiscRule { rings: 1, spokes: 4 }, DiscRule::standard(), DiscRule { rings: 2, spokes: 6 }, DiscRule { rings: 3, spokes: 8 }] {
        let (mut sum, mut mx, mut n, mut agree, mut tot) = (0.0, 0.0f64, 0, 0, 0); let (mut regret, mut mreg) = (0.0, 0.0f64);
        for seed in 0..3u64 {
            let scn = Scenario::sample(&config, seed, 10).unwrap();
            let cfg = NavigatorConfig { growth: 0.3, w_max: 0.4, rule, interpolation: Interpolation::Bilinear };
            let nav = Navigator::new(&scn, cfg);
            let fnav = Navigator::new(&scn, NavigatorConfig { rule: fine, ..cfg });
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let beliefs: Vec<Belief> = (0..6).map(|i| { let p = scn.sample_start(&mut rng).unwrap(); let mut b = nav.initial_belief(p, [0.2, -0.1]); b.sigma_p = 0.1 * (i % 4) as f64; b.sigma_w = 0.1 * (i % 3) as f64; b }).collect();
            let (m, x) = quadrature_error(&scn, cfg, fine, &beliefs);
            sum += m; mx = mx.max(x); n += 1;
            let mut q = vec![0.0; 96];
            for b in &beliefs { tot += 1; let (a1, _) = nav.best_move(b); let (a2, q2) = fnav.best_move(b); if a1 == a2 { agree += 1; } fnav.q_values(b, &mut q); regret += q2 - q[a1]; mreg = mreg.max(q2 - q[a1]); }
        }
        println!("rule {}x{}: mean |dQ| {:.4} max {:.3} same best action {agree}/{tot} regret mean {:.4} max {:.4}", rule.rings, rule.spokes, sum / n as f64, mx, regret / tot as f64, mreg);
    }
}
