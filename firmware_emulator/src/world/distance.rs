//! The distance from every cell centre to the nearest wall-cell centre (an exact Euclidean
//! distance transform: row sweeps, then Felzenszwalb–Huttenlocher lower envelopes per column).
//! Collision tests use it to skip the cells that cannot matter.

/// Distances, in cells (mm), row-major over a `stride` × `rows` grid; `cells[i] != 0` is a wall.
/// A grid without walls gets `stride + rows` everywhere.
pub fn wall_distances(cells: &[u8], stride: usize, rows: usize) -> Vec<f32> {
    let big = (stride + rows) as f64;
    let mut g = vec![big; stride * rows];
    for r in 0..rows {
        let row = &cells[r * stride..(r + 1) * stride];
        let out = &mut g[r * stride..(r + 1) * stride];
        let mut last: Option<usize> = None;
        for c in 0..stride {
            if row[c] != 0 {
                last = Some(c);
            }
            if let Some(l) = last {
                out[c] = (c - l) as f64;
            }
        }
        let mut next: Option<usize> = None;
        for c in (0..stride).rev() {
            if row[c] != 0 {
                next = Some(c);
            }
            if let Some(n) = next {
                out[c] = out[c].min((n - c) as f64);
            }
        }
    }
    let mut result = vec![0f32; stride * rows];
    let mut f = vec![0f64; rows];
    let mut v = vec![0usize; rows];
    let mut z = vec![0f64; rows + 1];
    for c in 0..stride {
        for r in 0..rows {
            f[r] = g[r * stride + c].powi(2);
        }
        let mut k = 0usize;
        v[0] = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        let cross = |q: usize, p: usize, f: &[f64]| {
            ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
        };
        for q in 1..rows {
            let mut s = cross(q, v[k], &f);
            while s <= z[k] {
                k -= 1;
                s = cross(q, v[k], &f);
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        k = 0;
        for q in 0..rows {
            while z[k + 1] < q as f64 {
                k += 1;
            }
            let dq = q as f64 - v[k] as f64;
            result[q * stride + c] = (dq * dq + f[v[k]]).sqrt() as f32;
        }
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let (w, h) = (23usize, 17usize);
        let mut cells = vec![0u8; w * h];
        for &(r, c) in &[(0usize, 0usize), (5, 9), (16, 22), (8, 3), (8, 4), (12, 15)] {
            cells[r * w + c] = 1;
        }
        let d = wall_distances(&cells, w, h);
        for r in 0..h {
            for c in 0..w {
                let mut best = f64::INFINITY;
                for rr in 0..h {
                    for cc in 0..w {
                        if cells[rr * w + cc] != 0 {
                            let dd = ((r as f64 - rr as f64).powi(2)
                                + (c as f64 - cc as f64).powi(2))
                            .sqrt();
                            best = best.min(dd);
                        }
                    }
                }
                assert!((f64::from(d[r * w + c]) - best).abs() < 1e-4, "({r}, {c})");
            }
        }
        assert!(wall_distances(&[0; 12], 4, 3).iter().all(|&x| x == 7.0));
    }
}
