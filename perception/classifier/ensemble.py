"""Several `--train-blocks` models on one pretrained EfficientNet-Lite0, run as one network.

Each member trained the last few MBConv blocks and a head of its own; everything below the
lowest trained block is the package's ImageNet backbone, the same for all, so it runs once per
image and only the members' tops run once each (about 8 % of the network's time for three
blocks). The output is the mean of the members' per-view log-probabilities: their product
of experts, which `views` fusion then multiplies over the 8 views. A pooled ensemble
(`views_pooled`) instead concatenates the members' features of each view and pools them over
the place's views into one `PooledHead` (MVCNN-style view pooling), fitted afterwards on a
data set the members did not train on (perception.classifier.pooled_ensemble).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import torch
from torch import nn

from perception.classifier.backbones import PlaceNet, PooledHead
from perception.errors import ClassifierError


class PlaceEnsemble(nn.Module):
    """`forward(x)`: (B, 3, S, S) → (B, num_classes) mean log-probabilities of the members;
    with `pooled`, the B images are one place's views and its `pooled_head` gives (1,
    num_classes) logits from the members' features (M · D per view) pooled over the views.

    member_blocks: how many last blocks each member trained (its `ModelInfo.trained_blocks`).
    """

    pooled_head: PooledHead | None

    def __init__(
        self, arch: str, num_classes: int, member_blocks: Sequence[int], pooled: bool = False
    ) -> None:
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
        feature_dim = len(self.member_blocks) * self.nets[0].backbone.feature_dim
        self.pooled_head = PooledHead(feature_dim, num_classes) if pooled else None

    @property
    def nets(self) -> list[PlaceNet]:
        """The members, typed."""
        return [cast(PlaceNet, net) for net in self.members]

    def stored_prefixes(self) -> tuple[str, ...]:
        """State-dict key prefixes of what the members trained (`members.<i>.` + theirs) and
        of the pooled head when there is one."""
        members = tuple(
            f"members.{i}.{p}"
            for i, (net, k) in enumerate(zip(self.nets, self.member_blocks, strict=True))
            for p in net.trained_prefixes(k)
        )
        return (*members, "pooled_head.") if self.pooled_head is not None else members

    def member_features(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 3, S, S) → (B, M, D): each member's features of each image."""
        nets = self.nets
        h = nets[0].backbone.activations_before(x, self.first_block)
        return torch.stack([net.backbone.features_from(h, self.first_block) for net in nets], 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        features = self.member_features(x)
        if self.pooled_head is not None:
            return self.pooled_head(features.flatten(1)[None])
        log_p = [
            torch.log_softmax(net.head(features[:, i]), dim=1) for i, net in enumerate(self.nets)
        ]
        return torch.stack(log_p).mean(dim=0)
