//! Every worked case of `sample_complexity_cases.json` (docs/theory-notes.md §3): reals to relative 1e-12
//! (read from the exact C99 hex literals), integers T exactly, errors with the recorded message.

use gomdp_analysis::{
    Constants, DominantTerm, PolicyRule, alpha, azar_hard_p, azar_lower_bound, c_of_gamma, eps_gap, eps_max_alternative,
    policy_bound, policy_bound_known_distribution, pomdp_bound, q_function_bound, q_function_bound_known_distribution, q_star,
    value_function_bound, value_function_bound_known_distribution, visit_threshold, xi_sa, zeta,
};
use serde_json::Value;

fn cases() -> Vec<Value> {
    let text = include_str!("data/sample_complexity_cases.json");
    let doc: Value = serde_json::from_str(text).unwrap();
    doc["cases"].as_array().unwrap().clone()
}

/// Parses a C99 hex float literal such as `0x1.8e5d78528c110p+11`.
fn hex_float(s: &str) -> f64 {
    let (neg, s) = s.strip_prefix('-').map_or((false, s), |r| (true, r));
    let s = s.strip_prefix("0x").unwrap();
    let (mant, exp) = s.split_once('p').unwrap();
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    let mut v = u64::from_str_radix(int, 16).unwrap() as f64;
    let mut scale = 1.0 / 16.0;
    for c in frac.chars() {
        v += c.to_digit(16).unwrap() as f64 * scale;
        scale /= 16.0;
    }
    let e: i32 = exp.parse().unwrap();
    let v = v * 2f64.powi(e);
    if neg { -v } else { v }
}

fn expect_real(got: f64, want: &Value, what: &str) {
    let want = hex_float(want.as_str().unwrap_or_else(|| panic!("{what}: not a hex string: {want}")));
    let tol = 1e-12 * want.abs().max(1e-300);
    assert!((got - want).abs() <= tol, "{what}: got {got:e}, want {want:e}");
}

fn expect_reals(got: &[f64], want: &Value, what: &str) {
    let want = want.as_array().unwrap();
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        expect_real(*g, w, &format!("{what}[{i}]"));
    }
}

fn expect_optional(got: &[Option<f64>], want: &Value, what: &str) {
    let want = want.as_array().unwrap();
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        match (g, w) {
            (None, Value::Null) => {}
            (Some(g), w) if !w.is_null() => expect_real(*g, w, &format!("{what}[{i}]")),
            _ => panic!("{what}[{i}]: got {g:?}, want {w}"),
        }
    }
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect()
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("missing input {key}"))
}

fn rule(v: &Value) -> PolicyRule {
    match v["rule"].as_str() {
        Some("next_best") => PolicyRule::NextBest,
        _ => PolicyRule::Min,
    }
}

const VARIANTS: [(&str, Constants); 2] = [("corrected", Constants::Corrected), ("thesis_printed", Constants::ThesisPrinted)];

#[test]
fn every_reference_case() {
    let cases = cases();
    assert_eq!(cases.len(), 42);
    let mut checked = 0;
    for case in &cases {
        let id = case["id"].as_str().unwrap();
        let inp = &case["inputs"];
        let hex = &case["expected_hex"];
        let function = case["function"].as_str().unwrap();
        if let Some(msg) = case.get("error_message").and_then(Value::as_str) {
            let err = match function {
                "azar_lower_bound" => azar_lower_bound(inp["N"].as_u64().unwrap(), f(inp, "gamma"), f(inp, "eps"), f(inp, "delta")).map(|_| ()),
                "xi_sa" => xi_sa(f(inp, "p"), f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), Constants::Corrected).map(|_| ()),
                "policy_bound" => policy_bound(&matrix(&inp["P"]), f(inp, "gamma"), f(inp, "delta"), rule(inp), Constants::Corrected).map(|_| ()),
                other => panic!("{id}: no error dispatch for {other}"),
            }
            .expect_err(id);
            assert!(matches!(err, gomdp_analysis::Error::Domain(_)), "{id}: {err:?}");
            assert_eq!(err.to_string(), msg, "{id}");
            checked += 1;
            continue;
        }
        match function {
            "azar_lower_bound" => {
                let got = azar_lower_bound(inp["N"].as_u64().unwrap(), f(inp, "gamma"), f(inp, "eps"), f(inp, "delta")).unwrap();
                expect_real(got.real, &hex["real"], id);
                assert_eq!(got.t, hex["T"].as_u64().unwrap(), "{id}");
            }
            "helpers" => {
                expect_real(c_of_gamma(0.4).unwrap(), &hex["c_of_gamma_0.4"], id);
                expect_real(c_of_gamma(0.9).unwrap(), &hex["c_of_gamma_0.9"], id);
                expect_real(azar_hard_p(0.9).unwrap(), &hex["azar_hard_p_0.9"], id);
                expect_real(q_star(0.9, 0.9).unwrap(), &hex["q_star_p0.9_g0.9"], id);
                expect_real(alpha(0.9, 0.9, 0.1), &hex["alpha_p0.9_g0.9_e0.1"], id);
                expect_real(eps_gap(0.9, 0.8, 0.9), &hex["eps_gap_0.9_0.8_g0.9"], id);
                expect_real(eps_max_alternative(0.9, 0.9).unwrap(), &hex["eps_max_alternative_p0.9_g0.9"], id);
            }
            "xi_sa" => {
                for (name, c) in VARIANTS {
                    let got = xi_sa(f(inp, "p"), f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), c).unwrap();
                    expect_real(got, &hex[name]["xi_sa"], &format!("{id}/{name}"));
                }
            }
            "q_function_bound" => {
                for (name, c) in VARIANTS {
                    let got = q_function_bound(&matrix(&inp["P"]), f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), c, None).unwrap();
                    let w = &hex[name];
                    assert_eq!(got.n, w["N"].as_u64().unwrap(), "{id}");
                    expect_real(got.xi_m, &w["xi_M"], &format!("{id}/{name}/xi_M"));
                    expect_real(got.total.real, &w["real"], &format!("{id}/{name}/real"));
                    assert_eq!(got.total.t, w["T"].as_u64().unwrap(), "{id}/{name}");
                }
            }
            "visit_threshold" => {
                let got = visit_threshold(f(inp, "P_s"), f(inp, "X"), f(inp, "delta_prime")).unwrap();
                expect_real(got, &hex["xi_P"], id);
            }
            "q_function_bound_known_distribution" | "value_function_bound_known_distribution" | "policy_bound_known_distribution" => {
                for (name, c) in VARIANTS {
                    let (p, init) = (matrix(&inp["P"]), vector(&inp["init"]));
                    let got = match function {
                        "q_function_bound_known_distribution" => {
                            q_function_bound_known_distribution(&p, &init, f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), f(inp, "eta"), c)
                        }
                        "value_function_bound_known_distribution" => {
                            value_function_bound_known_distribution(&p, &init, f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), f(inp, "eta"), c)
                        }
                        _ => policy_bound_known_distribution(&p, &init, f(inp, "gamma"), f(inp, "delta"), f(inp, "eta"), rule(inp), c),
                    }
                    .unwrap();
                    let w = &hex[name];
                    let (ps, ts) = match function {
                        "q_function_bound_known_distribution" => ("xi_s", "xi_P_s"),
                        "value_function_bound_known_distribution" => ("xi_prime_s", "xi_prime_P_s"),
                        _ => ("xi_pp_s", "xi_pp_P_s"),
                    };
                    expect_reals(&got.per_state, &w[ps], &format!("{id}/{name}/{ps}"));
                    expect_optional(&got.thresholds, &w[ts], &format!("{id}/{name}/{ts}"));
                    expect_real(got.total.real, &w["real"], &format!("{id}/{name}/real"));
                    assert_eq!(got.total.t, w["T"].as_u64().unwrap(), "{id}/{name}");
                }
            }
            "value_function_bound" => {
                for (name, c) in VARIANTS {
                    let got = value_function_bound(&matrix(&inp["P"]), f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), c).unwrap();
                    let w = &hex[name];
                    for (s, row) in got.eps_gaps.iter().enumerate() {
                        expect_optional(row, &w["eps_gaps"][s], &format!("{id}/{name}/eps_gaps[{s}]"));
                    }
                    expect_reals(&got.xi_prime_s, &w["xi_prime_s"], &format!("{id}/{name}/xi_prime_s"));
                    expect_real(got.xi_prime_m, &w["xi_prime_M"], &format!("{id}/{name}/xi_prime_M"));
                    expect_real(got.total.real, &w["real"], &format!("{id}/{name}/real"));
                    assert_eq!(got.total.t, w["T"].as_u64().unwrap(), "{id}/{name}");
                }
            }
            "policy_bound" => {
                for (name, c) in VARIANTS {
                    let got = policy_bound(&matrix(&inp["P"]), f(inp, "gamma"), f(inp, "delta"), rule(inp), c).unwrap();
                    let w = &hex[name];
                    expect_reals(&got.eps_policy_s, &w["eps_policy_s"], &format!("{id}/{name}/eps_policy_s"));
                    expect_reals(&got.xi_pp_s, &w["xi_pp_s"], &format!("{id}/{name}/xi_pp_s"));
                    expect_real(got.xi_pp_m, &w["xi_pp_M"], &format!("{id}/{name}/xi_pp_M"));
                    expect_real(got.total.real, &w["real"], &format!("{id}/{name}/real"));
                    assert_eq!(got.total.t, w["T"].as_u64().unwrap(), "{id}/{name}");
                }
            }
            "pomdp_bound" => {
                for (name, c) in VARIANTS {
                    let a = inp["a"].as_u64().unwrap() as usize;
                    let got = pomdp_bound(&vector(&inp["rho"]), &matrix(&inp["P"]), a, f(inp, "gamma"), f(inp, "eps"), f(inp, "delta"), c).unwrap();
                    let w = &hex[name];
                    let tag = format!("{id}/{name}");
                    expect_real(got.p_rho, &w["p_rho"], &tag);
                    expect_real(got.xi_model, &w["xi_model"], &format!("{tag}/xi_model"));
                    expect_real(got.zeta, &w["zeta"], &format!("{tag}/zeta"));
                    expect_real(got.xi_prime, &w["xi_prime"], &format!("{tag}/xi_prime"));
                    expect_real(got.m, &w["m"], &format!("{tag}/m"));
                    expect_real(got.m_star, &w["m_star"], &format!("{tag}/m_star"));
                    expect_real(got.q_star_belief, &w["q_star_belief"], &format!("{tag}/q_belief"));
                    expect_real(got.q_star_effective, &w["q_star_effective"], &format!("{tag}/q_eff"));
                    let dominant = if w["dominant"] == "model" { DominantTerm::Model } else { DominantTerm::Belief };
                    assert_eq!(got.dominant, dominant, "{tag}");
                    assert_eq!(got.dominant == DominantTerm::Model, got.m <= got.m_star, "{tag}: (3.45) exact form");
                }
            }
            "zeta" => {
                let got = zeta(&vector(&inp["rho"]), f(inp, "eps"), f(inp, "delta")).unwrap();
                expect_real(got, &hex["zeta"], id);
            }
            other => panic!("{id}: unknown function {other}"),
        }
        checked += 1;
    }
    assert_eq!(checked, 42);
}

#[test]
fn domain_errors_name_the_violated_condition() {
    let p = vec![vec![0.9, 0.8]];
    let check = |r: gomdp_analysis::Result<f64>, needle: &str| {
        let msg = r.expect_err(needle).to_string();
        assert!(msg.contains(needle), "{msg} should contain {needle}");
    };
    check(xi_sa(0.4, 0.9, 0.1, 0.01, Constants::Corrected), "p must lie in (0.5, 1), got 0.4");
    check(xi_sa(0.9, 1.0, 0.1, 0.01, Constants::Corrected), "gamma must lie in (0, 1), got 1");
    check(xi_sa(0.9, 0.9, 0.0, 0.01, Constants::Corrected), "eps must be > 0, got 0");
    check(xi_sa(0.9, 0.9, 0.1, 1.0, Constants::Corrected), "delta must lie in (0, 1), got 1");
    check(xi_sa(f64::NAN, 0.9, 0.1, 0.01, Constants::Corrected), "p must lie in (0.5, 1), got NaN");
    check(visit_threshold(0.0, 1.0, 0.1), "P_s in (0, 1], got 0");
    check(q_function_bound(&[vec![0.9], vec![0.8, 0.7]], 0.9, 0.1, 0.1, Constants::Corrected, None).map(|b| b.xi_m), "ragged");
    check(q_function_bound_known_distribution(&p, &[0.5], 0.9, 0.1, 0.1, 1.0, Constants::Corrected).map(|b| b.total.real), "must sum to 1");
    check(q_function_bound_known_distribution(&p, &[1.0], 0.9, 0.1, 0.1, -1.0, Constants::Corrected).map(|b| b.total.real), "eta must be >= 0");
    check(azar_lower_bound(0, 0.9, 0.1, 0.01).map(|b| b.real), "N >= 1");
    check(zeta(&[0.5, 0.6], 0.1, 0.1), "must sum to 1");
    check(pomdp_bound(&[1.0], &p, 3, 0.9, 0.1, 0.1, Constants::Corrected).map(|b| b.xi_prime), "action 3 out of range");
}

#[test]
fn corrected_xi_at_azar_p_equals_the_theorem_form() {
    // (3.9): at p = (4γ−1)/(3γ) the corrected ξ equals log(1/(6δ)) / (c(γ)(1−γ)³ε²).
    for gamma in [0.5, 0.7, 0.9, 0.99] {
        let p = azar_hard_p(gamma).unwrap();
        let (eps, delta) = (0.05, 0.001);
        let lhs = xi_sa(p, gamma, eps, delta, Constants::Corrected).unwrap();
        let rhs = (1.0 / (6.0 * delta)).ln() / (c_of_gamma(gamma).unwrap() * (1.0 - gamma).powi(3) * eps * eps);
        assert!((lhs - rhs).abs() <= 1e-10 * rhs, "gamma {gamma}: {lhs} vs {rhs}");
        // The printed constants are 256/9 times smaller.
        let printed = xi_sa(p, gamma, eps, delta, Constants::ThesisPrinted).unwrap();
        assert!((lhs / printed - 256.0 / 9.0).abs() < 1e-9);
    }
}

#[test]
fn visit_threshold_is_the_hoeffding_root() {
    // 2(tP − X)² = t log(1/δ′) at t₊, and t₊ P ≥ X (the Hoeffding precondition).
    for (p, x, d) in [(0.5, 100.0, 0.01), (0.2, 50.0, 0.05), (0.9, 1000.0, 0.001)] {
        let t = visit_threshold(p, x, d).unwrap();
        let lhs = 2.0 * (t * p - x).powi(2);
        let rhs = t * (1.0 / d).ln();
        assert!((lhs - rhs).abs() < 1e-8 * rhs);
        assert!(t * p >= x);
    }
}
