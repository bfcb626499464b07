"""The residual network (torch, used for training only; inference runs on ``forward.NumpyForward``).

Two branches with the source design (``depth`` hidden layers with a smooth activation, then ``linear_layers``
identity layers, then one output): one predicts the CL residual, the other the CD residual. They are separate
so that the ``lift_input`` switch can feed the physics CL to the drag branch only (``lift_cl_phys`` gives it
to the lift branch too). Both read the same standardised
feature vector; each branch's ``columns`` says which features it sees.
"""

from __future__ import annotations

import torch
from torch import nn

ACTIVATIONS = {
    "tanh": nn.Tanh,
    "sigmoid": nn.Sigmoid,
    "silu": nn.SiLU,
    "softplus": nn.Softplus,
    "relu": nn.ReLU,
}  # one per features.ACTIVATION_NAMES (inference implements each too)


def make_branch(
    n_inputs: int, width: int, depth: int, activation: str, linear_layers: int, n_outputs: int = 1
) -> nn.Sequential:
    """Linear+activation ``depth`` times, ``linear_layers`` plain Linear layers, one Linear output layer."""
    if activation not in ACTIVATIONS:
        raise ValueError(f"unknown activation '{activation}'; choose from {sorted(ACTIVATIONS)}")
    layers: list[nn.Module] = []
    size = n_inputs
    for _ in range(depth):
        layers += [nn.Linear(size, width), ACTIVATIONS[activation]()]
        size = width
    for _ in range(linear_layers):
        layers.append(nn.Linear(size, width))
        size = width
    layers.append(nn.Linear(size, n_outputs))
    return nn.Sequential(*layers)


class ResidualNetwork(nn.Module):
    """Maps standardised features (N, F) to standardised (CL, CD) residuals (N, 2).

    With ``re_column`` set (``re_coupling: linear``), each branch sees no Reynolds number in its hidden layers and
    outputs two values ``(f, g)``; the residual is ``f + z*g`` with ``z`` the standardised ln Re: affine in ln Re,
    so the extrapolation beyond the training Re is a straight line in ln Re, as in the drag polar's ``g2*ln(Re)``.
    """

    def __init__(
        self,
        lift_columns: list[int],
        drag_columns: list[int],
        width: int,
        depth: int,
        activation: str,
        linear_layers: int = 0,
        re_column: int | None = None,
    ):
        super().__init__()
        self.re_column = re_column
        n_out = 1 if re_column is None else 2
        # plain attributes, not buffers: the saved state holds weights only (the config rebuilds the columns)
        self.lift_columns = torch.tensor(lift_columns, dtype=torch.long)
        self.drag_columns = torch.tensor(drag_columns, dtype=torch.long)
        self.lift = make_branch(len(lift_columns), width, depth, activation, linear_layers, n_out)
        self.drag = make_branch(len(drag_columns), width, depth, activation, linear_layers, n_out)

    def _branch(self, branch: nn.Sequential, columns: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        out = branch(features.index_select(1, columns))
        if self.re_column is not None:
            z = features[:, self.re_column : self.re_column + 1]
            out = out[:, :1] + z * out[:, 1:]
        return out

    def lift_residual(self, features: torch.Tensor) -> torch.Tensor:
        """The standardised CL residual alone (N, 1): the lift branch, without evaluating the drag one."""
        return self._branch(self.lift, self.lift_columns, features)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        lift = self._branch(self.lift, self.lift_columns, features)
        drag = self._branch(self.drag, self.drag_columns, features)
        return torch.cat([lift, drag], dim=1)
