"""The residual network (torch, for training only; inference runs on ``forward.Network``).

Two branches of the source design (``depth`` hidden layers with an activation, ``linear_layers`` identity layers,
one output), one for the CL residual and one for the CD residual, separate so that the physics CL can feed the drag
branch only (``lift_input``; ``lift_cl_phys`` feeds the lift branch too). Each branch's ``columns`` say which of the
standardised features it sees.
"""

from __future__ import annotations

import torch
from torch import nn

# one per features.ACTIVATION_NAMES (inference implements each too)
ACTIVATIONS = {"tanh": nn.Tanh, "sigmoid": nn.Sigmoid, "silu": nn.SiLU, "softplus": nn.Softplus, "relu": nn.ReLU}


def make_branch(
    n_inputs: int, width: int, depth: int, activation: str, linear_layers: int, n_outputs: int = 1
) -> nn.Sequential:
    """Linear+activation ``depth`` times, ``linear_layers`` plain Linear layers, one Linear output layer."""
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

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        lift = self._branch(self.lift, self.lift_columns, features)
        drag = self._branch(self.drag, self.drag_columns, features)
        return torch.cat([lift, drag], dim=1)


class StackedNetworks(nn.Module):
    """``E`` residual networks of one architecture as stacked weights, evaluated in one batched product per layer.

    Training an ensemble member by member spends most of its time in per-operation overhead at these sizes (a
    layer is a (128 x 64) @ (64 x 64) product); stacked, one ``torch.baddbmm`` runs every member's layer at once.
    Each member keeps its own weights, gradients and (with element-wise Adam) its own optimiser trajectory: the
    members do not interact. Built from, and written back to, :class:`ResidualNetwork` instances, so a member's
    slice is exactly that network's state dict (same keys and shapes).

    ``forward`` maps features (E, N, F), one row set per member, to standardised residuals (E, N, 2).
    """

    def __init__(self, members: list[ResidualNetwork]):
        super().__init__()
        first = members[0]
        self.size = len(members)
        self.re_column = first.re_column
        self.lift_columns, self.drag_columns = first.lift_columns, first.drag_columns
        self.branches: dict[str, nn.ParameterList] = {}  # per branch: weight (E, in, out), bias (E, 1, out), ...
        self.layouts: dict[str, list[tuple[int, nn.Module | None]]] = {}
        for name in ("lift", "drag"):
            branch = getattr(first, name)
            params = nn.ParameterList()
            layout: list[tuple[int, nn.Module | None]] = []  # (module index in the Sequential, activation after it)
            for i, module in enumerate(branch):
                if isinstance(module, nn.Linear):
                    w = torch.stack([getattr(m, name)[i].weight.detach().t() for m in members])  # (E, in, out)
                    b = torch.stack([getattr(m, name)[i].bias.detach().unsqueeze(0) for m in members])  # (E, 1, out)
                    params.extend([nn.Parameter(w.clone()), nn.Parameter(b.clone())])
                    layout.append((i, None))
                else:
                    layout[-1] = (layout[-1][0], module)
            self.add_module(f"{name}_params", params)
            self.branches[name] = params
            self.layouts[name] = layout

    def _branch(self, name: str, columns: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        h = features.index_select(2, columns)
        params = self.branches[name]
        for k, (_, activation) in enumerate(self.layouts[name]):
            h = torch.baddbmm(params[2 * k + 1], h, params[2 * k])
            if activation is not None:
                h = activation(h)
        if self.re_column is not None:
            z = features[:, :, self.re_column : self.re_column + 1]
            h = h[:, :, :1] + z * h[:, :, 1:]
        return h

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        lift = self._branch("lift", self.lift_columns, features)
        drag = self._branch("drag", self.drag_columns, features)
        return torch.cat([lift, drag], dim=2)

    def write_to(self, members: list[ResidualNetwork]) -> None:
        """Copy each member's slice back into its network (float64, the dtype inference reads)."""
        with torch.no_grad():
            for name, params in self.branches.items():
                for k, (i, _) in enumerate(self.layouts[name]):
                    for e, member in enumerate(members):
                        layer = getattr(member, name)[i]
                        layer.weight.copy_(params[2 * k][e].t())
                        layer.bias.copy_(params[2 * k + 1][e, 0])
