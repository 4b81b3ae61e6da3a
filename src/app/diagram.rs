//! The blocks of the paper's Figure 1 and the signals shown on them: what each block is, its
//! equation, what it does and which matrix field belongs to it. Data only — `diagram_ui` draws
//! it and `commands` refers to a block without depending on the drawing code.

/// The blocks of Figure 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Block {
    Exosystem,
    Plant,
    Sampler,
    Observer,
    InternalModel,
    Stabilizer,
}

impl Block {
    pub const ALL: [Block; 6] = [
        Block::Exosystem,
        Block::Plant,
        Block::Sampler,
        Block::Observer,
        Block::InternalModel,
        Block::Stabilizer,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Block::Exosystem => "Exosystem",
            Block::Plant => "Plant",
            Block::Sampler => "Sporadic sampler",
            Block::Observer => "Hybrid observer",
            Block::InternalModel => "Internal model",
            Block::Stabilizer => "Stabilizer",
        }
    }

    pub(crate) fn equation(self) -> &'static str {
        match self {
            Block::Exosystem => "w' = S w",
            Block::Plant => "x_p' = A x_p + B u + E w",
            Block::Sampler => "t_k: Poisson, rate λ",
            Block::Observer => "χ' = Tχ;  χ⁺ = L1χ + L2 e_p",
            Block::InternalModel => "z' = G1 z + G2 ê_p",
            Block::Stabilizer => "ζ' = A_ζ ζ + B_ζ u_G",
        }
    }

    /// What it does, for the line under the diagram.
    pub fn explanation(self) -> &'static str {
        match self {
            Block::Exosystem => {
                "Generates the reference and the disturbances: w' = S w, y_w = F_p w [eq:2]. \
                 The regulator knows S, not w."
            }
            Block::Plant => {
                "The system to control: x_p' = A_p x_p + B_p u + E_p w, output y_p = C_p x_p \
                 [eq:plant]. Its output is never measured between samples."
            }
            Block::Sampler => {
                "Measures e_p = y_p − y_w only at the instants t_k of a Poisson process of rate \
                 λ: the gaps are exponential and unbounded [eq:exp]."
            }
            Block::Observer => {
                "Predicts e_p between samples with its own model, χ' = T χ, and at each sample \
                 resets the innovation χ₂ to e_p(t_k) − ê_p; it outputs ê_p = H χ [eq:h.o]. \
                 Its gains Q, W come from LMI (23)."
            }
            Block::InternalModel => {
                "A copy of the exosystem's modes driven by ê_p, z' = G1 z + G2 ê_p \
                 [eq:int_model2]: what lets the loop reject w without measuring it."
            }
            Block::Stabilizer => {
                "ζ' = A_ζ ζ + B_ζ u_G, u = C_ζ ζ + D_ζ u_G [eq:stab]: makes the cascade of plant \
                 and internal model stable (𝔄_c Hurwitz, Property 2)."
            }
        }
    }

    /// The matrix field the editor shows for this block, if the scenario gives one.
    pub fn field(self) -> &'static str {
        match self {
            Block::Exosystem => "exosystem.S",
            Block::Plant => "plant.A",
            Block::Sampler => "sampling.rate",
            Block::Observer => "observer.Q",
            Block::InternalModel => "internal_model.G1",
            Block::Stabilizer => "stabilizer.A",
        }
    }
}

/// The signals at the cursor, each `None` when there is no path to read them from.
#[derive(Clone, Debug, Default)]
pub struct Signals {
    pub time: Option<f64>,
    pub y_w: Option<f64>,
    pub y_p: Option<f64>,
    pub e_p: Option<f64>,
    pub e_p_hat: Option<f64>,
    pub u: Option<f64>,
    /// The last sample at or before the cursor: (t_k, e_p(t_k)).
    pub last_sample: Option<(f64, f64)>,
    /// The cursor is within a flash of a sample.
    pub flash: bool,
}
