//! A compass (pattern) search: derivative-free, bounded, deterministic.
//!
//! Each parameter is tried one step up and one step down; a move that lowers
//! the objective is kept, and a parameter whose two moves both fail has its
//! step halved. It needs no gradient, which a batch of simulated trials does
//! not have (the objective is piecewise constant in the parameters for fixed
//! seeds), and it spends its evaluations near the best point found so far.

use std::collections::HashMap;

/// One fitted parameter: its key, bounds and first step.
#[derive(Debug, Clone)]
pub struct Dimension {
    pub key: &'static str,
    pub lo: f64,
    pub hi: f64,
    pub step: f64,
    /// The search stops refining this parameter below this step.
    pub min_step: f64,
}

/// One evaluation, in the order they were made.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Evaluation {
    pub x: Vec<f64>,
    pub loss: f64,
}

/// Minimise `f` from `x0` within the bounds, with at most `max_evals`
/// evaluations; `f` may fail, which ends the search with the error.
pub fn compass_search<E>(
    dims: &[Dimension],
    x0: &[f64],
    max_evals: usize,
    mut f: impl FnMut(&[f64]) -> Result<f64, E>,
) -> Result<(Vec<f64>, f64, Vec<Evaluation>), E> {
    let clamp = |i: usize, v: f64| v.clamp(dims[i].lo, dims[i].hi);
    let mut x: Vec<f64> = x0.iter().enumerate().map(|(i, &v)| clamp(i, v)).collect();
    let mut steps: Vec<f64> = dims.iter().map(|d| d.step).collect();
    // Bit patterns of points already evaluated: a step that lands on a
    // bound twice costs nothing the second time.
    let mut seen: HashMap<Vec<u64>, f64> = HashMap::new();
    let mut log = Vec::new();
    let mut eval = |x: &[f64], log: &mut Vec<Evaluation>| -> Result<Option<f64>, E> {
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        if let Some(&l) = seen.get(&key) {
            return Ok(Some(l));
        }
        if log.len() >= max_evals {
            return Ok(None);
        }
        let l = f(x)?;
        seen.insert(key, l);
        log.push(Evaluation {
            x: x.to_vec(),
            loss: l,
        });
        Ok(Some(l))
    };
    let Some(mut best) = eval(&x, &mut log)? else {
        return Ok((x, f64::INFINITY, log));
    };
    'search: loop {
        let mut refined = false;
        for i in 0..dims.len() {
            if steps[i] < dims[i].min_step {
                continue;
            }
            refined = true;
            let mut moved = false;
            for sign in [1.0, -1.0] {
                let mut y = x.clone();
                y[i] = clamp(i, x[i] + sign * steps[i]);
                if y[i] == x[i] {
                    continue;
                }
                match eval(&y, &mut log)? {
                    None => break 'search,
                    Some(l) if l < best => {
                        x = y;
                        best = l;
                        moved = true;
                        break;
                    }
                    Some(_) => {}
                }
            }
            if !moved {
                steps[i] /= 2.0;
            }
        }
        if !refined {
            break;
        }
    }
    Ok((x, best, log))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_minimum_of_a_bowl_within_its_bounds() {
        let dims = [
            Dimension {
                key: "a",
                lo: 0.0,
                hi: 10.0,
                step: 2.0,
                min_step: 0.01,
            },
            Dimension {
                key: "b",
                lo: 0.0,
                hi: 1.0,
                step: 0.25,
                min_step: 0.001,
            },
        ];
        // The unconstrained minimum of b is outside its bounds: the search stops at 1.
        let f = |x: &[f64]| Ok::<f64, ()>((x[0] - 3.3).powi(2) + (x[1] - 1.7).powi(2));
        let (x, loss, log) = compass_search(&dims, &[9.0, 0.0], 500, f).unwrap();
        assert!((x[0] - 3.3).abs() < 0.02, "{x:?}");
        assert_eq!(x[1], 1.0);
        assert!((loss - 0.49).abs() < 1e-3, "{loss}");
        assert!(log.len() < 500);
        // The budget is a hard limit.
        let (_, _, log) = compass_search(&dims, &[9.0, 0.0], 7, f).unwrap();
        assert_eq!(log.len(), 7);
    }
}
