//! A face whose control volume a disk's boundary crosses, in the projection (docs/method.md,
//! "The rim in the projection: a laminate").
//!
//! At the scale of one cell the boundary is straight: the control volume is a laminate of
//! solid (fraction α, solid mass m = Σ α σ per unit volume) and fluid of density ρ̄
//! (`face_fluid_density`). Across the layers the velocity is continuous and the
//! pressure gradient splits between them, so the face sees the arithmetic mean density
//! m + (1 − α) ρ̄; along them the pressure gradient is shared and each layer accelerates
//! by its own 1/density, so the face sees α/σ + (1 − α)/ρ̄ (the harmonic mean). A face
//! mixes the two by n², the square of its direction's share along the boundary's normal,
//! and by the liquid share of its fluid (`along_share`).
//! The arithmetic mean in both directions holds the liquid beside the boundary to the
//! solid as if it were part of it, and the added mass grows by a layer of about half a
//! cell.

/// The fluid density ρ̄ of a face's control volume: its two half-cells' fluid, each
/// weighted by its open part 1 − α (the plain mean where both are covered). A cell that a
/// solid almost fills holds little fluid, and its φ = ψ/(1 − α) is the least certain.
#[inline]
pub fn face_fluid_density(rho: [f64; 2], solid: [f64; 2]) -> f64 {
    let open = [1.0 - solid[0], 1.0 - solid[1]];
    let total = open[0] + open[1];
    if total > 0.0 {
        (open[0] * rho[0] + open[1] * rho[1]) / total
    } else {
        0.5 * (rho[0] + rho[1])
    }
}

/// The share of a face's flux that runs along the layers: 1 − n², times the liquid share
/// of its fluid, (ρ̄ − ρ_g)/(ρ_l − ρ_g) with `phases` = [ρ_l, ρ_g]. The laminate's
/// correction is the liquid's added mass; a sliver of gas left free to slip along a solid
/// drives gas currents that heave a floating disk and cost the pressure solve iterations
/// (docs/method.md), so where the fluid is gas the face keeps the arithmetic mean.
#[inline]
pub fn along_share(normal: f64, fluid: f64, phases: [f64; 2]) -> f64 {
    let [liquid, gas] = phases;
    let liquid_share = if liquid > gas {
        ((fluid - gas) / (liquid - gas)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    (1.0 - normal) * liquid_share
}

/// The fluid density ρ̄ of the face between cells `lo` and `hi` (`face_fluid_density`,
/// from the cells' fluid density `rho` and solid fraction `alpha`) and the share of its
/// flux along the layers (`along_share`, `normal` = n²): what each layer's mobility reads.
#[inline]
pub fn cut_face(
    rho: &[f64],
    alpha: &[f64],
    lo: usize,
    hi: usize,
    normal: f64,
    phases: [f64; 2],
) -> (f64, f64) {
    let fluid = face_fluid_density([rho[lo], rho[hi]], [alpha[lo], alpha[hi]]);
    (fluid, along_share(normal, fluid, phases))
}

/// 1/ρ_f of a face: what the projection's operator and its correction use; `along` is
/// the share of its flux along the layers (`along_share`).
#[inline]
pub fn face_mobility(alpha: f64, mass: f64, fluid: f64, along: f64) -> f64 {
    let across = 1.0 / (mass + (1.0 - alpha) * fluid);
    if mass <= 0.0 {
        return across;
    }
    let harmonic = alpha * alpha / mass + (1.0 - alpha) / fluid;
    (1.0 - along) * across + along * harmonic
}

/// What the solid part of the same face (density σ) takes of the pressure gradient: the
/// face's acceleration across the layers, its own 1/σ along them (Eq. 4 on that face).
#[inline]
pub fn solid_mobility(alpha: f64, mass: f64, fluid: f64, along: f64, sigma: f64) -> f64 {
    (1.0 - along) / (mass + (1.0 - alpha) * fluid) + along / sigma
}

/// What the fluid layer of the same face (density ρ̄) takes of the pressure gradient: the
/// face's acceleration across the layers, its own 1/ρ̄ along them. With `solid_mobility`,
/// α times that plus 1 − α times this is `face_mobility`: the layers' momenta add up to the face's.
#[inline]
pub fn fluid_mobility(alpha: f64, mass: f64, fluid: f64, along: f64) -> f64 {
    (1.0 - along) / (mass + (1.0 - alpha) * fluid) + along / fluid
}

/// n² of a face whose centre is `along` (in its own direction) and `across` from a disk's
/// centre: the share of the face's direction along the disk's normal there.
#[inline]
pub fn normal_share(along: f64, across: f64) -> f64 {
    let d2 = along * along + across * across;
    if d2 > 0.0 {
        along * along / d2
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_face_is_the_solid_and_an_open_face_the_fluid() {
        for along in [0.0, 0.3, 1.0] {
            assert_eq!(face_mobility(0.0, 0.0, 1000.0, along), 1.0 / 1000.0);
            assert!((face_mobility(1.0, 2000.0, 1.0, along) - 1.0 / 2000.0).abs() < 1e-18);
            assert!((solid_mobility(1.0, 2000.0, 1.0, along, 2000.0) - 1.0 / 2000.0).abs() < 1e-18);
        }
    }

    #[test]
    fn the_flux_along_the_layers_is_the_liquid_share_of_the_tangential_part() {
        let phases = [1000.0, 1.0];
        assert_eq!(along_share(0.0, 1000.0, phases), 1.0); // liquid, tangential face
        assert_eq!(along_share(1.0, 1000.0, phases), 0.0); // liquid, normal face
        assert_eq!(along_share(0.0, 1.0, phases), 0.0); // gas
        assert!((along_share(0.5, 500.5, phases) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn across_the_layers_the_mean_density_along_them_the_mean_mobility() {
        let (alpha, sigma, rho) = (0.3, 2000.0, 1000.0);
        let m = alpha * sigma;
        let arithmetic = 1.0 / (m + (1.0 - alpha) * rho);
        let harmonic = alpha / sigma + (1.0 - alpha) / rho;
        assert!((face_mobility(alpha, m, rho, 0.0) - arithmetic).abs() < 1e-18);
        assert!((face_mobility(alpha, m, rho, 1.0) - harmonic).abs() < 1e-18);
        // along the layers the solid keeps its own 1/σ, across them it moves with the face
        assert!((solid_mobility(alpha, m, rho, 1.0, sigma) - 1.0 / sigma).abs() < 1e-18);
        assert!((solid_mobility(alpha, m, rho, 0.0, sigma) - arithmetic).abs() < 1e-18);
        // the layers' mobilities, weighted by their fractions, are the face's
        for along in [0.0, 0.4, 1.0] {
            let layers = alpha * solid_mobility(alpha, m, rho, along, sigma)
                + (1.0 - alpha) * fluid_mobility(alpha, m, rho, along);
            assert!((layers - face_mobility(alpha, m, rho, along)).abs() < 1e-18);
        }
        // a uniform medium is the same either way
        assert!((face_mobility(alpha, alpha * rho, rho, 0.4) - 1.0 / rho).abs() < 1e-18);
    }
}
