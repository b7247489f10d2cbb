//! A small Nelder–Mead maximiser for the local refinement of sampled suprema.

/// Maximise `f` from `x0` with an initial simplex of edge `step`, for at most `iters` iterations.
/// Non-finite values count as `-∞`. Returns the best point and value.
pub fn maximize(f: &dyn Fn(&[f64]) -> f64, x0: &[f64], step: f64, iters: usize) -> (Vec<f64>, f64) {
    let n = x0.len();
    let val = |x: &[f64]| {
        let y = f(x);
        if y.is_finite() { y } else { f64::NEG_INFINITY }
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.to_vec(), val(x0)));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        let y = val(&x);
        simplex.push((x, y));
    }
    let blend = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(p, q)| p + t * (q - p)).collect()
    };
    for _ in 0..iters {
        // Best first.
        simplex.sort_by(|a, b| b.1.total_cmp(&a.1));
        let spread = simplex[0].1 - simplex[n].1;
        if spread.abs() <= 1e-13 * (1.0 + simplex[0].1.abs()) && spread.is_finite() {
            break;
        }
        let mut centroid = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for (c, xi) in centroid.iter_mut().zip(x) {
                *c += xi / n as f64;
            }
        }
        let worst = simplex[n].clone();
        let refl = blend(&centroid, &worst.0, -1.0);
        let fr = val(&refl);
        if fr > simplex[0].1 {
            let exp = blend(&centroid, &worst.0, -2.0);
            let fe = val(&exp);
            simplex[n] = if fe > fr { (exp, fe) } else { (refl, fr) };
        } else if fr > simplex[n - 1].1 {
            simplex[n] = (refl, fr);
        } else {
            let con = blend(&centroid, &worst.0, 0.5);
            let fc = val(&con);
            if fc > worst.1 {
                simplex[n] = (con, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    s.0 = blend(&best, &s.0, 0.5);
                    s.1 = val(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| b.1.total_cmp(&a.1));
    simplex.swap_remove(0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn finds_the_maximum_of_a_quadratic() {
        let f = |x: &[f64]| -(x[0] - 1.0).powi(2) - 2.0 * (x[1] + 0.5).powi(2);
        let (x, y) = super::maximize(&f, &[0.0, 0.0], 0.3, 500);
        assert!(
            (x[0] - 1.0).abs() < 1e-5 && (x[1] + 0.5).abs() < 1e-5,
            "{x:?}"
        );
        assert!(y > -1e-9);
    }
}
