"""Several `--train-blocks` models on one pretrained EfficientNet-Lite0, run as one network.

Each member trained the last few MBConv blocks and a head of its own; everything below the
lowest trained block is the package's ImageNet backbone, the same for all, so it runs once per
image and only the members' tops run once each (about 8 % of the network's time for three
blocks). The output is the mean of the members' per-view log-probabilities: their product
of experts, which `views` fusion then multiplies over the 8 views.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import torch
from torch import nn

from perception.classifier.backbones import PlaceNet
from perception.errors import ClassifierError


class PlaceEnsemble(nn.Module):
    """`forward(x)`: (B, 3, S, S) → (B, num_classes) mean log-probabilities of the members.

    member_blocks: how many last blocks each member trained (its `ModelInfo.trained_blocks`).
    """

    def __init__(self, arch: str, num_classes: int, member_blocks: Sequence[int]) -> None:
        super().__init__()
        if len(member_blocks) < 2:
            raise ClassifierError(f"an ensemble needs 2 or more members, got {len(member_blocks)}")
        self.members = nn.ModuleList(
            PlaceNet(arch, num_classes, pretrained=True) for _ in member_blocks
        )
        self.member_blocks = tuple(int(k) for k in member_blocks)
        n = self.nets[0].backbone.num_blocks
        if not all(1 <= k <= n for k in self.member_blocks):
            raise ClassifierError(
                f"ensemble member blocks {list(self.member_blocks)} must each be in 1..{n}"
            )
        self.first_block = n - max(self.member_blocks)
        """Below this block every member has the pretrained weights: run once, shared."""

    @property
    def nets(self) -> list[PlaceNet]:
        """The members, typed."""
        return [cast(PlaceNet, net) for net in self.members]

    def stored_prefixes(self) -> tuple[str, ...]:
        """State-dict key prefixes of what the members trained (`members.<i>.` + theirs)."""
        return tuple(
            f"members.{i}.{p}"
            for i, (net, k) in enumerate(zip(self.nets, self.member_blocks, strict=True))
            for p in net.trained_prefixes(k)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        nets = self.nets
        h = nets[0].backbone.activations_before(x, self.first_block)
        log_p = [
            torch.log_softmax(net.head(net.backbone.features_from(h, self.first_block)), dim=1)
            for net in nets
        ]
        return torch.stack(log_p).mean(dim=0)
