"""The paper's step learning-rate schedule, per parameter group.

    lr = alpha * lr_init * omega ** floor(epoch / gamma)

with lr_init = 5e-4 and omega = 0.5 (the paper; it trains 2,000 epochs with gamma = 500, so
the rate halves three times and the last quarter runs at 1/8 of the first). Our stages are far
shorter, so gamma is scaled to the stage the same way: ``gamma = ceil(epochs / 4)``.

alpha per group and stage (``STAGE_ALPHAS``): the paper trains encoder and decoder end to end
from scratch with alpha = 1 for the encoder and 0.1 for the decoder. Our ``finetune`` stage is
that training but starts from trained networks: it keeps the decoder's 0.1 and gives the encoder
0.2 (1e-4, about where the encoder stage's rate ends). At the paper's alpha = 1 Adam's first
steps move every encoder weight by 5e-4 at once; measured on 1,000 garments, that threw the
clamped L1 from the 0.013-0.016 the encoder stage had left to 0.078 within 10 steps, and one
epoch of fine-tuning ended worse on the test split than it began (0.0215 against 0.0133). The
auto-decoder stage fits a decoder from scratch together with one free code per garment, which
the paper's decoder rate of 5e-5 cannot do in a few dozen epochs: it uses alpha = 2 for the
decoder (1e-3, the DeepSDF rate) and alpha = 20 for the codes (1e-2). A code gets a gradient
only when its garment is in the batch, once per epoch, and needs the larger rate to move at all.
Measured on 1,000 garments over 6 epochs: with the codes at alpha = 2 they hardly leave their
initialisation (spread per dimension 0.014, against 0.01 at the start), so the decoder must tell
near-random codes apart and the encoder would be left to learn random targets; at alpha = 20
they spread to 0.097, similar garments can get similar codes, and the fit is a little better too
(clamped L1 0.0103 against 0.0107). The encoder stage regresses the codes from scratch and uses
alpha = 2.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch

LR_INIT = 5e-4
OMEGA = 0.5
STEPS_PER_STAGE = 4
"""The paper's 2,000 / 500: how many rate levels a stage goes through."""

STAGE_ALPHAS: dict[str, dict[str, float]] = {
    "decoder": {"decoder": 2.0, "codes": 20.0},
    "encoder": {"encoder": 2.0},
    "finetune": {"encoder": 0.2, "decoder": 0.1},
}
"""alpha of each parameter group, per training stage."""


class ScheduleError(ValueError):
    """Bad schedule settings, or an optimizer group the schedule does not know."""


def step_lr(alpha: float, epoch: int, gamma: int, lr_init: float = LR_INIT,
            omega: float = OMEGA) -> float:
    """alpha * lr_init * omega ** floor(epoch / gamma) (epochs count from 0)."""
    if gamma < 1 or epoch < 0:
        raise ScheduleError(f"need gamma >= 1 and epoch >= 0, got gamma={gamma}, epoch={epoch}")
    return alpha * lr_init * omega ** (epoch // gamma)


def stage_gamma(epochs: int) -> int:
    """gamma for a stage of ``epochs`` epochs: the paper's 500 of 2,000, scaled."""
    return max(1, math.ceil(epochs / STEPS_PER_STAGE))


@dataclass(frozen=True)
class StepSchedule:
    """The schedule of one stage: alpha per named optimizer group, gamma, lr_init, omega."""

    alphas: dict[str, float]
    gamma: int
    lr_init: float = LR_INIT
    omega: float = OMEGA

    @classmethod
    def for_stage(cls, stage: str, epochs: int) -> StepSchedule:
        """The schedule ``STAGE_ALPHAS`` and ``stage_gamma`` give a stage of ``epochs``."""
        if stage not in STAGE_ALPHAS:
            raise ScheduleError(f"unknown stage {stage!r}; stages are {sorted(STAGE_ALPHAS)}")
        return cls(dict(STAGE_ALPHAS[stage]), stage_gamma(epochs))

    def lr(self, group: str, epoch: int) -> float:
        """The learning rate of a named group at an epoch."""
        if group not in self.alphas:
            raise ScheduleError(f"no alpha for optimizer group {group!r}")
        return step_lr(self.alphas[group], epoch, self.gamma, self.lr_init, self.omega)

    def apply(self, optimizer: torch.optim.Optimizer, epoch: int) -> dict[str, float]:
        """Set every group's rate for ``epoch`` (groups carry a "name"); returns the rates."""
        rates = {}
        for group in optimizer.param_groups:
            group["lr"] = rates[group["name"]] = self.lr(group["name"], epoch)
        return rates

    def to_dict(self) -> dict:
        """Plain dict for a checkpoint."""
        return asdict(self)
