//! What every symbol means, in one line each: the paper's equation label, units where there
//! are any, and docs/math.md's section. One place, so the editor, the results, the plots,
//! the block diagram and the lessons explain a symbol the same way.

/// The one-line explanation of `key` (a scenario field path such as `plant.A`, or a symbol
/// such as `lambda`, `cond_P`); empty when unknown.
pub fn help(key: &str) -> &'static str {
    match key {
        // The plant and the exosystem [eq:plant], docs/math.md §1.
        "plant.A" => {
            "A_p (n_p × n_p): plant dynamics x_p' = A_p x_p + B_p u + E_p w [eq:plant]; units 1/s"
        }
        "plant.B" => "B_p (n_p × m): how the control input u enters the plant [eq:plant]",
        "plant.E" => "E_p (n_p × q): how the exosystem (disturbance) w enters the plant [eq:plant]",
        "plant.C" => {
            "C_p (p × n_p): output y_p = C_p x_p, measured only at the sampling instants t_k [eq:plant]"
        }
        "plant.F" => {
            "F_p (p × q): reference y_w = F_p w; the regulated error is e_p = y_p − y_w [eq:plant]"
        }
        "exosystem.S" => {
            "S (q × q): exosystem w' = S w generating references and disturbances, eigenvalues on the imaginary axis [eq:2]; 1/s"
        }
        // The regulator [eq:int_model2], [eq:stab], docs/math.md §2, §4.
        "internal_model.G1" => {
            "G1 (n_z × n_z): internal model z' = G1 z + G2 ê_p, a copy of S's minimal polynomial per output [eq:int_model2]"
        }
        "internal_model.G2" => {
            "G2 (n_z × p): how the estimate ê_p drives the internal model; (G1, G2) controllable [eq:int_model2]"
        }
        "internal_model.K" => {
            "K (m_G × n_z): internal-model output u_G = K z fed to the stabilizer [eq:int_model2]"
        }
        "stabilizer.A" => "A_ζ (n_ζ × n_ζ): stabilizer ζ' = A_ζ ζ + B_ζ u_G [eq:stab]",
        "stabilizer.B" => "B_ζ (n_ζ × m_G): stabilizer input matrix [eq:stab]",
        "stabilizer.C" => "C_ζ (m × n_ζ): control u = C_ζ ζ + D_ζ u_G [eq:stab]",
        "stabilizer.D" => "D_ζ (m × m_G): stabilizer feedthrough [eq:stab]",
        // The observer [eq:h.o], [eq:eq45], docs/math.md §2, §3.
        "observer.Q" => {
            "Q (n × p): hybrid-observer gain, χ₁' = 𝔄_c χ₁ + Q χ₂, rows in the order x_p, ζ, z [eq:eq45]; found by LMI (23)"
        }
        "observer.W" => {
            "W (p × p): innovation dynamics χ₂' = W χ₂ between samples, χ₂⁺ = e_p(t_k) − ê_p at samples [eq:eq45]; 1/s"
        }
        "simulation.initial.x_p" => "x_p(0): initial plant state",
        "simulation.initial.w" => {
            "w(0): initial exosystem state (sets the reference's amplitude and phase)"
        }
        // Rates and margins.
        "lambda" => {
            "λ: mean sampling rate of the Poisson process [1/s]; gaps between samples are exponential with mean 1/λ [eq:exp]"
        }
        "gamma" => {
            "γ: mean-square decay rate asked of the estimation error: E‖χ̃(t)‖² ≤ c e^{−γt} ‖χ̃(0)‖² [eq:27a]; 1/s"
        }
        "epsilon" => {
            "ε: margin of LMI (23): the LMI must be ≤ −ε I, so a certified point survives rounding (docs/math.md §6)"
        }
        "beta_c" => "β_c: decay placed for A + B C_ζ (control part of the stabilizer, §4); 1/s",
        "beta_o" => "β_o: decay placed for A − B_ζ C (estimation part of the stabilizer, §4); 1/s",
        // Derived objects.
        "A_frak" => {
            "𝔄 (n × n): the extended open loop [[A_cl, B_cl], [0, G1]] (docs/math.md §3); max Re eig 𝔄 bounds every observer: λ ≥ γ + 2 max Re eig 𝔄 (§7)"
        }
        "A_frak_c" => {
            "𝔄_c = 𝔄 + 𝔅_c H2: the loop with a perfect observer; must be Hurwitz [prop:2]; its decay is β"
        }
        "chi_tilde" => {
            "χ̃ = (χ̃₁, χ̃₂): the observer's estimation error, χ̃' = M χ̃ between samples, χ̃⁺ = N χ̃ at samples [eq:19a]"
        }
        "e_p" => "e_p = y_p − y_w: the regulated error the regulator drives to zero [eq:plant]",
        "e_p_hat" => {
            "ê_p = H2 χ₁: the hybrid observer's estimate of e_p, predicted between samples and corrected by each sample's innovation [eq:h.o]"
        }
        "cond_P" => {
            "cond(P) = λ_max(P)/λ_min(P) of the LMI's P = diag(P1, P2): the constant of the certificate E‖χ̃‖² ≤ cond(P) e^{−γt} ‖χ̃(0)‖² [eq:27a]"
        }
        "exact_rate" => {
            "exact mean-square rate: −(largest real part of the second-moment generator's spectrum), from the moment equations, not from a simulation (docs/math.md §7); 1/s"
        }
        "certified" => {
            "certified: the solver's point was checked afterwards — LMI (23) ≤ −ε/2 and P ≻ 0 by eigenvalues — and the design's exact rate confirmed it"
        }
        "lambda_min" => {
            "λ_min(γ): the smallest sampling rate at which LMI (23) is certified for γ (bisection with a proven lower bound, §6); 1/s"
        }
        "gamma_max" => "γ_max(λ): the largest decay rate LMI (23) certifies at λ (§6); 1/s",
        "necessary_rate" => {
            "λ ≥ γ + 2 max Re eig 𝔄: no observer of this structure does with less, whatever Q and W (docs/math.md §7)"
        }
        "max_gap" => {
            "the longest interval between two samples over all paths: Poisson gaps are unbounded, so it grows with the horizon and the paths; s"
        }
        "late_rms" => {
            "√ of the mean of ‖e_p‖² over the paths and the second half of the horizon: how well the loop regulates once transients fade"
        }
        "zoh" => {
            "zero-order hold: the internal model is fed the last sample, held (no observer); a baseline the theory does not cover"
        }
        _ => "",
    }
}

/// Every key [`help`] knows (tests check each has a line).
pub const KEYS: &[&str] = &[
    "plant.A",
    "plant.B",
    "plant.E",
    "plant.C",
    "plant.F",
    "exosystem.S",
    "internal_model.G1",
    "internal_model.G2",
    "internal_model.K",
    "stabilizer.A",
    "stabilizer.B",
    "stabilizer.C",
    "stabilizer.D",
    "observer.Q",
    "observer.W",
    "simulation.initial.x_p",
    "simulation.initial.w",
    "lambda",
    "gamma",
    "epsilon",
    "beta_c",
    "beta_o",
    "A_frak",
    "A_frak_c",
    "chi_tilde",
    "e_p",
    "e_p_hat",
    "cond_P",
    "exact_rate",
    "certified",
    "lambda_min",
    "gamma_max",
    "necessary_rate",
    "max_gap",
    "late_rms",
    "zoh",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_symbol_has_one_line_with_a_reference() {
        for key in KEYS {
            let h = help(key);
            assert!(!h.is_empty(), "{key}");
            assert!(!h.contains('\n'), "{key}: one line");
            assert!(
                h.contains("[eq:") || h.contains("[prop:") || h.contains('§') || h.contains(':'),
                "{key}: {h}"
            );
        }
    }
}
