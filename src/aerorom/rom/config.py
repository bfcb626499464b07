"""Schema of ``conf/model/*.yaml``: the PI-ROM's architecture and training settings."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from aerorom.config import require
from aerorom.rom.features import ACTIVATION_NAMES, BASE_INPUTS, FLAP_INPUT, INPUT_CHOICES, RE_COUPLINGS

SELECTIONS = ("best", "smoothed", "fixed")
LOSSES = ("mse", "huber")
DTYPES = ("float64", "float32")


@dataclass
class ModelConfig:
    """Schema of ``conf/model/*.yaml`` (validated with ``aerorom.config.validate``)."""

    name: str = "iteration2"
    residual: bool = True  # False: physics-only model (the floor to beat)
    # network inputs: alpha_deg, the shape (camber for a NACA family, flap_deg for a flapped section's dataset), log_re
    inputs: list[str] = field(default_factory=lambda: list(BASE_INPUTS))
    # "input": ln Re is a hidden-layer input; "linear": the residual is affine in ln Re (f + ln Re * g), so it
    # extrapolates beyond the training Re as a straight line in ln Re.
    re_coupling: str = "input"
    lift_input: bool = True  # feed the physics CL to the drag residual branch (iteration 2)
    lift_cl_phys: bool = False  # feed the physics CL to the lift residual branch too
    positive_drag: bool = True  # drag residual as a multiplicative factor exp(r): CD > 0 by construction
    width: int = 32
    depth: int = 2  # hidden layers with `activation`
    activation: str = "tanh"
    linear_layers: int = 0  # extra identity-activation layers after the activated ones (source design: 3)
    lr: float = 3e-3
    lr_final: float = 3e-5  # cosine decay of the learning rate to this value
    weight_decay: float = 1e-6
    epochs: int = 3000
    # L-BFGS iterations (full batch, strong-Wolfe line search) after Adam, on the same loss plus the L2 penalty
    # Adam's weight_decay stands for; counted as epochs epochs+1.. in the history. 0 = Adam only.
    lbfgs_steps: int = 0
    # The L-BFGS phase ends early once the objective fell by less than this (relative) over the last `eval_every`
    # iterations: converged, further steps only chase the post-stall scatter. 0 = always run all `lbfgs_steps`.
    lbfgs_tolerance: float = 0.0
    # Floating-point type of the Adam phase ("float64" or "float32"; the saved weights are float64).
    # Adam's steps are noisier than float32's rounding, and a float32 step costs about half a float64 one.
    dtype: str = "float64"
    lbfgs_dtype: str = "float64"  # the same for the L-BFGS phase
    batch_size: int = 0  # 0 = full batch
    cl_loss_weight: float = 1.0
    cd_loss_weight: float = 1.0
    # "mse" on the standardised residuals, or "huber": quadratic (the same as mse) below `huber_delta` standardised
    # units, linear above. XFOIL's post-stall points scatter from polar to polar far more than the attached ones
    # (heavy tails); a linear tail keeps a few of them from pulling the fit everywhere else, and MAE is the score.
    loss: str = "mse"
    huber_delta: float = 0.05
    eval_every: int = 10  # epochs between validation checks (best-on-validation state is kept)
    attached_alpha_min_deg: float = -5.0  # alpha range used for the physics least-squares fit
    attached_alpha_max_deg: float = 10.0
    # Rows below separated_below_deg [deg] weigh separated_weight in the loss (1: as any other). A flapped section's
    # separated band: there XFOIL jumps between solutions from one flap angle to the next, so the fit must not
    # chase those points at the attached range's cost (issue 26).
    separated_below_deg: float = -90.0
    separated_weight: float = 1.0
    refit_with_val: bool = False  # after selection on val, retrain on train+val for the selected epochs
    # How the kept state is chosen (model selection must not hinge on last-bit kernel differences between CPUs):
    #   "best":     the lowest validation loss of the run (the paper models; one-check noise can move it far)
    #   "smoothed": the first check whose validation loss, smoothed over `selection_window` checks, is within
    #               `selection_tolerance` (relative) of the smoothed minimum: a flat plateau gives the same epoch
    #   "fixed":    the last state of the fixed-length schedule (`epochs`, chosen by the sweep on val): deterministic
    selection: str = "best"
    # > 1: deploy a seed ensemble (rom.ensemble.PIROMEnsemble) of this many members, seeds seed, seed+1, ...
    ensemble_size: int = 1
    # processes training the members (in stacked pairs, each process on one thread; the same weights whatever the
    # number); 0 = one per task (held-out member, pairs), even beyond the cores: see rom.train.fit_ensemble
    ensemble_workers: int = 1
    selection_window: int = 5
    selection_tolerance: float = 0.02
    # With validation and selection "best"/"smoothed": the run ends once this many epochs passed without a new
    # minimum of the curve the selection reads (raw or smoothed), and the selection sees the curve up to there. The
    # schedule (cosine over `epochs`) is unchanged, so a run whose minimum lies before the stop selects exactly the
    # epoch the whole schedule would have. 0 = always run the whole schedule.
    patience: int = 0

    def __post_init__(self):
        require(bool(self.name) and "/" not in self.name, f"model.name must be a plain folder name, got '{self.name}'")
        unknown = [x for x in self.inputs if x not in INPUT_CHOICES]
        require(not unknown, f"model.inputs has unknown names {unknown}; choose from {list(INPUT_CHOICES)}")
        require(
            not {"camber", FLAP_INPUT} <= set(self.inputs),
            "model.inputs has both camber and flap_deg: a model's shape is one of them (its dataset's)",
        )
        require(
            len(set(self.inputs)) == len(self.inputs) and bool(self.inputs),
            f"model.inputs must be non-empty and unique, got {self.inputs}",
        )
        require(
            self.re_coupling in RE_COUPLINGS,
            f"model.re_coupling '{self.re_coupling}' unknown; choose from {list(RE_COUPLINGS)}",
        )
        require(
            self.re_coupling != "linear" or "log_re" in self.inputs,
            "model.re_coupling 'linear' needs 'log_re' in model.inputs",
        )
        require(self.width >= 1, f"model.width must be >= 1, got {self.width}")
        require(self.loss in LOSSES, f"model.loss must be one of {list(LOSSES)}, got '{self.loss}'")
        require(self.huber_delta > 0, f"model.huber_delta must be > 0, got {self.huber_delta}")
        require(0 <= self.depth <= 8, f"model.depth must be in [0, 8], got {self.depth}")
        require(0 <= self.linear_layers <= 8, f"model.linear_layers must be in [0, 8], got {self.linear_layers}")
        require(
            self.activation in ACTIVATION_NAMES,
            f"model.activation '{self.activation}' unknown; choose from {sorted(ACTIVATION_NAMES)}",
        )
        require(
            self.lr > 0 and 0 < self.lr_final <= self.lr,
            f"need 0 < model.lr_final <= model.lr, got lr={self.lr}, lr_final={self.lr_final}",
        )
        require(self.weight_decay >= 0, f"model.weight_decay must be >= 0, got {self.weight_decay}")
        require(self.epochs >= 1, f"model.epochs must be >= 1, got {self.epochs}")
        require(self.lbfgs_steps >= 0, f"model.lbfgs_steps must be >= 0, got {self.lbfgs_steps}")
        require(self.lbfgs_tolerance >= 0, f"model.lbfgs_tolerance must be >= 0, got {self.lbfgs_tolerance}")
        require(self.dtype in DTYPES, f"model.dtype '{self.dtype}' unknown; choose from {list(DTYPES)}")
        require(
            self.lbfgs_dtype in DTYPES, f"model.lbfgs_dtype '{self.lbfgs_dtype}' unknown; choose from {list(DTYPES)}"
        )
        require(self.batch_size >= 0, f"model.batch_size must be >= 0 (0 = full batch), got {self.batch_size}")
        require(
            self.cl_loss_weight >= 0 and self.cd_loss_weight >= 0 and self.cl_loss_weight + self.cd_loss_weight > 0,
            "model.cl_loss_weight and model.cd_loss_weight must be >= 0 and not both 0",
        )
        require(
            self.selection in SELECTIONS,
            f"model.selection '{self.selection}' unknown; choose from {list(SELECTIONS)}",
        )
        require(1 <= self.ensemble_size <= 32, f"model.ensemble_size must be in [1, 32], got {self.ensemble_size}")
        require(
            self.ensemble_size == 1 or self.selection == "fixed",
            "model.ensemble_size > 1 needs model.selection 'fixed' (a seed ensemble keeps each member's last state)",
        )
        require(self.ensemble_workers >= 0, f"model.ensemble_workers must be >= 0, got {self.ensemble_workers}")
        require(self.selection_window >= 1, f"model.selection_window must be >= 1, got {self.selection_window}")
        require(
            self.selection_tolerance >= 0, f"model.selection_tolerance must be >= 0, got {self.selection_tolerance}"
        )
        require(self.patience >= 0, f"model.patience must be >= 0 (0 = off), got {self.patience}")
        require(
            0 < self.separated_weight <= 1, f"model.separated_weight must be in (0, 1], got {self.separated_weight}"
        )
        require(self.eval_every >= 1, f"model.eval_every must be >= 1, got {self.eval_every}")
        require(
            self.attached_alpha_min_deg < self.attached_alpha_max_deg,
            "model.attached_alpha_min_deg must be below model.attached_alpha_max_deg",
        )


def as_model_config(model_cfg: Any) -> ModelConfig:
    if isinstance(model_cfg, ModelConfig):
        return model_cfg
    from aerorom.config import to_schema

    return to_schema(model_cfg, ModelConfig, "model")
