"""A trained run's actor as a PyTorch module (Debian's python3-torch): the network of the
checkpoint (hrc_twin._core.export_network) as torch layers, acting as hrc_eval acts: the first
largest logit among the valid actions."""

from __future__ import annotations

from typing import List

import numpy as np
import torch


class Dense(torch.nn.Module):
    """y = W x + b, then the network's activation (0: none, 1: tanh, 2: relu)."""

    def __init__(self, weight: np.ndarray, bias: np.ndarray, activation: int):
        super().__init__()
        self.linear = torch.nn.Linear(weight.shape[1], weight.shape[0])
        with torch.no_grad():
            self.linear.weight.copy_(torch.from_numpy(np.ascontiguousarray(weight)))
            self.linear.bias.copy_(torch.from_numpy(np.ascontiguousarray(bias)))
        self.activation = activation

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.linear(x)
        if self.activation == 1:
            y = torch.tanh(y)
        elif self.activation == 2:
            y = torch.relu(y)
        return y


class Actor(torch.nn.Module):
    """The actor of a trained run. forward(obs [B, obs_dim], mask [B, num_actions] bool) returns
    the actions [B] (int64); logits(obs) the raw logits."""

    def __init__(self, net: dict, action_names: List[str]):
        super().__init__()
        activation = {"tanh": 1, "relu": 2}[net["activation"]]
        head = net["actor"]
        layers = []
        for layer in head["layers"]:
            layers.append(Dense(layer["weight"], layer["bias"],
                                activation if layer["activated"] else 0))
        self.layers = torch.nn.Sequential(*layers)
        columns = head["columns"]
        self.select = len(columns) > 0
        self.register_buffer("columns", torch.tensor(columns if columns else [0],
                                                     dtype=torch.int64))
        self.obs_dim: int = int(net["obs_dim"])
        self.num_actions: int = int(net["num_actions"])
        self.layout: str = net["layout"]
        self.cell: str = net["cell"]
        self.action_names: List[str] = list(action_names)

    def logits(self, obs: torch.Tensor) -> torch.Tensor:
        x = obs.index_select(1, self.columns) if self.select else obs
        return self.layers(x)

    def forward(self, obs: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        logits = self.logits(obs).masked_fill(~mask, float("-inf"))
        return torch.argmax(logits, dim=1)


def build_module(net: dict, action_names: List[str]) -> Actor:
    return Actor(net, action_names).eval()


def save_scripted(module: Actor, path: str) -> str:
    scripted = torch.jit.script(module)
    scripted.save(path)
    return path
