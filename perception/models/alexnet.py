"""The paper's AlexNet-like CNN (Caffe's CaffeNet layout), trained from scratch.

5 convolutions (96×11×11 stride 4, 256×5×5, 384×3×3, 384×3×3, 256×3×3) with LRN after the
first two and grouped (2 groups) conv2, conv4 and conv5; max-pooling after conv1, conv2 and
conv5; 3 fully connected layers (4096, 4096, N) with ReLU and dropout. Input (B, 3, 227, 227).
"""

from __future__ import annotations

import torch
from torch import nn

INPUT_SIZE = 227
"""Side of the square input image [px]."""


class AlexNet(nn.Module):
    """AlexNet as in the paper's Fig. 1; `forward` returns logits (B, num_classes)."""

    def __init__(self, num_classes: int = 8, dropout: float = 0.5) -> None:
        super().__init__()
        self.features = nn.Sequential(
            nn.Conv2d(3, 96, kernel_size=11, stride=4),
            nn.ReLU(inplace=True),
            nn.LocalResponseNorm(5, alpha=1e-4, beta=0.75, k=1.0),
            nn.MaxPool2d(kernel_size=3, stride=2),
            nn.Conv2d(96, 256, kernel_size=5, padding=2, groups=2),
            nn.ReLU(inplace=True),
            nn.LocalResponseNorm(5, alpha=1e-4, beta=0.75, k=1.0),
            nn.MaxPool2d(kernel_size=3, stride=2),
            nn.Conv2d(256, 384, kernel_size=3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(384, 384, kernel_size=3, padding=1, groups=2),
            nn.ReLU(inplace=True),
            nn.Conv2d(384, 256, kernel_size=3, padding=1, groups=2),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(kernel_size=3, stride=2),
        )
        self.classifier = nn.Sequential(
            nn.Flatten(),
            nn.Linear(256 * 6 * 6, 4096),
            nn.ReLU(inplace=True),
            nn.Dropout(dropout),
            nn.Linear(4096, 4096),
            nn.ReLU(inplace=True),
            nn.Dropout(dropout),
            nn.Linear(4096, num_classes),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, 3, 227, 227) float → logits (B, num_classes)."""
        return self.classifier(self.features(x))
