"""The place classifier: backbones with an 8-way head, preprocessing, checkpoints, inference."""
