//! Hartley-normalised direct linear transform: the projection matrix as the null vector of
//! the 2N×12 system A·p = 0, found by SVD.

use nalgebra::{DMatrix, Matrix3x4};

use crate::points::{Correspondence, Normalisation};
use crate::CalibrationError;

/// The projection matrix (world mm → pixels, up to scale) best fitting `points` in the
/// algebraic sense. The caller has already refused degenerate inputs.
pub(crate) fn solve_projection(
    points: &[Correspondence],
) -> Result<Matrix3x4<f64>, CalibrationError> {
    let norm = Normalisation::new(points);
    let data = norm.apply(points);
    // Each point gives two rows: [X̃ᵀ 0 −I·X̃ᵀ] and [0 X̃ᵀ −J·X̃ᵀ]. nalgebra's SVD is thin:
    // with fewer than 12 rows V would lack the null vector, so pad with zero rows (which
    // change nothing about the solution).
    let rows = (2 * data.len()).max(12);
    let mut a = DMatrix::<f64>::zeros(rows, 12);
    for (m, d) in data.iter().enumerate() {
        let x = [d.p.x, d.p.y, d.p.z, 1.0];
        for k in 0..4 {
            a[(2 * m, k)] = x[k];
            a[(2 * m, 8 + k)] = -d.i * x[k];
            a[(2 * m + 1, 4 + k)] = x[k];
            a[(2 * m + 1, 8 + k)] = -d.j * x[k];
        }
    }
    let svd = a.svd(false, true);
    let v_t = svd.v_t.ok_or(CalibrationError::Singular {
        step: "DLT singular value decomposition",
    })?;
    let (min_index, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .ok_or(CalibrationError::Singular {
            step: "DLT singular value decomposition",
        })?;
    // The null space must be one-dimensional; a second tiny singular value means the
    // points do not pin the camera down.
    let mut sorted: Vec<f64> = svd.singular_values.iter().copied().collect();
    sorted.sort_by(|x, y| x.total_cmp(y));
    if !(sorted[1] > 1e-10 * sorted[11]) {
        return Err(CalibrationError::Singular {
            step: "DLT null space is not one-dimensional",
        });
    }
    let p_vec = v_t.row(min_index);
    let p_norm = Matrix3x4::from_row_slice(&p_vec.iter().copied().collect::<Vec<_>>());
    Ok(norm.denormalise(&p_norm))
}
