//! The Yakimovsky–Cunningham linear calibration as the seed gives it (eq. 9–20): linearise
//! with C_h = C·H, C_a = C·a, C_v = C·V, fix one component of a to 1, solve the I equations
//! by normal equations, normalise |a| = 1, solve the J equations, then C from eq. 20.
//!
//! Two departures from the printed text, neither changing the method's answer:
//! - The seed fixes a_x = 1. That divides every unknown by a_x, which is near zero for a
//!   camera looking down +Y (ours), so the system becomes singular exactly where we need it.
//!   We fix the LARGEST component of a instead, found from the homogeneous form of eq. 11.
//! - The equations are formed in Hartley-normalised coordinates (points and pixels centred
//!   and isotropically scaled). Every residual of eq. 11 and eq. 19 is then the original
//!   residual times one common constant, so the least-squares minimiser is the same; only
//!   the conditioning of KᵀK (eq. 17) improves, from ~1e13 to ~1e2.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x4, SymmetricEigen, Vector3};

use crate::points::{Correspondence, Normalisation, NormalisedPoint};
use crate::CalibrationError;

const SINGULAR: CalibrationError = CalibrationError::Singular {
    step: "Yakimovsky–Cunningham normal equations",
};

/// The projection matrix (world mm → pixels) by the seed's method.
pub(crate) fn solve_projection(
    points: &[Correspondence],
) -> Result<Matrix3x4<f64>, CalibrationError> {
    let norm = Normalisation::new(points);
    let data = norm.apply(points);
    let fixed = largest_axis_component(&data)?;
    solve_fixing(&norm, &data, fixed)
}

/// Eq. 12–20 with component `fixed` of a set to 1.
fn solve_fixing(
    norm: &Normalisation,
    data: &[NormalisedPoint],
    fixed: usize,
) -> Result<Matrix3x4<f64>, CalibrationError> {
    let others: Vec<usize> = (0..3).filter(|&k| k != fixed).collect();

    // seed eq. 12, with a_fixed = 1 instead of a_x = 1:
    // X·Hx + Y·Hy + Z·Hz − I·P_o1·a_o1 − I·P_o2·a_o2 − C_h + I·C_a = I·P_fixed
    // U = {Hx, Hy, Hz, a_o1, a_o2, C_h, C_a} (eq. 13)
    let n = data.len();
    let mut k = DMatrix::<f64>::zeros(n, 7);
    let mut r = DVector::<f64>::zeros(n);
    for (m, d) in data.iter().enumerate() {
        k[(m, 0)] = d.p.x;
        k[(m, 1)] = d.p.y;
        k[(m, 2)] = d.p.z;
        k[(m, 3)] = -d.i * d.p[others[0]];
        k[(m, 4)] = -d.i * d.p[others[1]];
        k[(m, 5)] = -1.0;
        k[(m, 6)] = d.i;
        r[m] = d.i * d.p[fixed];
    }
    // seed eq. 17: [K]ᵀ[K]{U} = [K]ᵀ{R}, by Gaussian elimination with partial pivoting.
    let u = solve_normal_equations(&k, &r)?;
    let mut h = Vector3::new(u[0], u[1], u[2]);
    let mut a = Vector3::zeros();
    a[fixed] = 1.0;
    a[others[0]] = u[3];
    a[others[1]] = u[4];
    let mut c_h = u[5];
    let mut c_a = u[6];

    // Normalise |a| = 1 (the seed divides every unknown by a_fixed/|a|). Eq. 11 is
    // homogeneous, so the sign is free: choose the one that puts the points in front of
    // the camera (D·a = P·a − C_a > 0).
    let mut scale = 1.0 / a.norm();
    let in_front = data.iter().filter(|d| d.p.dot(&a) - c_a > 0.0).count();
    if 2 * in_front < data.len() {
        scale = -scale;
    }
    h *= scale;
    a *= scale;
    c_h *= scale;
    c_a *= scale;

    // seed eq. 19, with a and C_a now known: X·Vx + Y·Vy + Z·Vz − C_v = J·(P·a − C_a)
    let mut kv = DMatrix::<f64>::zeros(n, 4);
    let mut rv = DVector::<f64>::zeros(n);
    for (m, d) in data.iter().enumerate() {
        kv[(m, 0)] = d.p.x;
        kv[(m, 1)] = d.p.y;
        kv[(m, 2)] = d.p.z;
        kv[(m, 3)] = -1.0;
        rv[m] = d.j * (d.p.dot(&a) - c_a);
    }
    let uv = solve_normal_equations(&kv, &rv)?;
    let v = Vector3::new(uv[0], uv[1], uv[2]);
    let c_v = uv[3];

    // seed eq. 20: C·a = C_a, C·H = C_h, C·V = C_v, by Gaussian elimination.
    let m = Matrix3::from_rows(&[a.transpose(), h.transpose(), v.transpose()]);
    let c = m
        .lu()
        .solve(&Vector3::new(c_a, c_h, c_v))
        .ok_or(CalibrationError::Singular {
            step: "Yakimovsky–Cunningham focal centre (eq. 20)",
        })?;

    let p_norm = Matrix3x4::new(
        h.x,
        h.y,
        h.z,
        -h.dot(&c),
        v.x,
        v.y,
        v.z,
        -v.dot(&c),
        a.x,
        a.y,
        a.z,
        -a.dot(&c),
    );
    Ok(norm.denormalise(&p_norm))
}

/// Which component of a to fix: the largest one of the homogeneous least-squares solution
/// of eq. 11 (8 unknowns H, a, C_h, C_a; the eigenvector of KᵀK with the least eigenvalue).
/// Only the index is used, so the squared conditioning of the normal matrix is harmless.
fn largest_axis_component(data: &[NormalisedPoint]) -> Result<usize, CalibrationError> {
    let mut k = DMatrix::<f64>::zeros(data.len(), 8);
    for (m, d) in data.iter().enumerate() {
        k[(m, 0)] = d.p.x;
        k[(m, 1)] = d.p.y;
        k[(m, 2)] = d.p.z;
        k[(m, 3)] = -d.i * d.p.x;
        k[(m, 4)] = -d.i * d.p.y;
        k[(m, 5)] = -d.i * d.p.z;
        k[(m, 6)] = -1.0;
        k[(m, 7)] = d.i;
    }
    let eig = SymmetricEigen::new(k.transpose() * &k);
    let (min_index, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))
        .ok_or(SINGULAR)?;
    let axis = eig.eigenvectors.column(min_index);
    let comps = [axis[3].abs(), axis[4].abs(), axis[5].abs()];
    if !comps.iter().all(|c| c.is_finite()) {
        return Err(SINGULAR);
    }
    let mut best = 0;
    for i in 1..3 {
        if comps[i] > comps[best] {
            best = i;
        }
    }
    Ok(best)
}

fn solve_normal_equations(
    k: &DMatrix<f64>,
    r: &DVector<f64>,
) -> Result<DVector<f64>, CalibrationError> {
    let ktk = k.transpose() * k;
    let ktr = k.transpose() * r;
    let u = ktk.clone().lu().solve(&ktr).ok_or(SINGULAR)?;
    if !u.iter().all(|x| x.is_finite()) {
        return Err(SINGULAR);
    }
    // LU "succeeds" on a numerically singular matrix; check the solve actually holds.
    let resid = (&ktk * &u - &ktr).norm();
    if !(resid <= 1e-6 * (ktr.norm() + ktk.norm() * u.norm())) {
        return Err(SINGULAR);
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::synthetic::{observe, PaperRig};
    use crate::KakCamera;
    use rand::SeedableRng;

    /// The reason for fixing the largest component: our cameras look along +Y with a_x = 0
    /// exactly, and the printed a_x = 1 cannot represent that camera at all.
    #[test]
    fn fixing_a_x_fails_for_a_forward_camera_and_the_largest_component_does_not() {
        let rig = PaperRig::new();
        assert!(rig.left.model.a.x.abs() < 1e-12 && rig.left.model.a.y > 0.9);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let world = rig.points_in_view(&mut rng, 20, (1500.0, 7000.0), 10.0);
        let points = observe(&rig.left, &world, 0.0, &mut rng);
        let norm = Normalisation::new(&points);
        let data = norm.apply(&points);
        assert_eq!(largest_axis_component(&data).unwrap(), 1);
        let good =
            KakCamera::from_projection_matrix(&solve_fixing(&norm, &data, 1).unwrap()).unwrap();
        assert!((good.c - rig.left.model.c).norm() < 1e-6);
        let as_printed = solve_fixing(&norm, &data, 0)
            .ok()
            .and_then(|p| KakCamera::from_projection_matrix(&p).ok());
        if let Some(cam) = as_printed {
            assert!(
                (cam.c - rig.left.model.c).norm() > 1.0,
                "a_x = 1 should not recover this camera"
            );
        }
    }
}
