//! Spearman's ρ against scipy.stats.spearmanr on data with many ties (costs come in few distinct values).

use std::process::Command;

use farsight_courses::agreement::spearman;

#[test]
fn spearman_equals_scipy() {
    // A small LCG: the data only has to be irregular, and the same on every run.
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as f64 / (1u64 << 31) as f64
    };
    let a: Vec<f64> = (0..500).map(|_| (next() * 8.0).floor() / 8.0).collect();
    let b: Vec<f64> = a.iter().map(|x| x + 0.3 * next()).collect();
    let ours = spearman(&a, &b).unwrap();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(",")
    };
    let script = format!(
        "import scipy.stats as s; print(repr(float(s.spearmanr([{}], [{}]).statistic)))",
        list(&a),
        list(&b)
    );
    let out =
        farsight_testkit::run_ok(Command::new(farsight_testkit::python()).args(["-c", &script]));
    let theirs: f64 = String::from_utf8(out.stdout)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!((ours - theirs).abs() < 1e-12, "ours {ours}, scipy {theirs}");
    assert!(ours > 0.5 && ours < 1.0);
}
