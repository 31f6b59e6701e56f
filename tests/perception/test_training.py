"""The solver YAML, its step learning rate, and training that actually learns."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from perception.classifier.backbones import Preprocessing
from perception.classifier.solver import SolverConfig
from perception.classifier.training import plot_curves, train_head, train_network
from perception.errors import ClassifierError

SOLVERS = Path(__file__).resolve().parents[2] / "perception" / "classifier" / "solvers"


def test_the_papers_solver_file_holds_the_papers_numbers() -> None:
    s = SolverConfig.from_yaml(SOLVERS / "paper.yaml")
    assert (s.base_lr, s.lr_policy, s.gamma, s.momentum, s.weight_decay, s.test_interval) == (
        1e-4,
        "step",
        0.1,
        0.9,
        5e-4,
        500,
    )


def test_a_solver_file_may_write_its_rates_as_caffe_does(tmp_path: Path) -> None:
    path = tmp_path / "solver.yaml"
    path.write_text("base_lr: 1e-3\nweight_decay: 5e-4\n")  # no dot: YAML 1.1 strings
    s = SolverConfig.from_yaml(path)
    assert (s.base_lr, s.weight_decay) == (0.001, 0.0005)


def test_step_policy_divides_by_ten_every_stepsize() -> None:
    s = SolverConfig(base_lr=0.01, stepsize=100)
    assert s.learning_rate(0) == 0.01 and s.learning_rate(99) == 0.01
    assert s.learning_rate(100) == pytest.approx(0.001)
    assert s.learning_rate(250) == pytest.approx(0.0001)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("base_lr: -1\n", "base_lr=-1"),
        ("lr_policy: poly\n", "lr_policy 'poly'"),
        ("stepsize: 1.5\n", "stepsize=1.5 must be an integer"),
        ("learning_rate: 0.1\n", "unknown keys \\['learning_rate'\\]"),
        ("base_lr: [\n", "unreadable"),
        ("- 1\n", "must hold a mapping"),
        ("clip_gradients: -1\n", "clip_gradients=-1 must be >= 0"),
        ("\udcff\udcfe binary", "unreadable"),
    ],
)
def test_bad_solver_files_are_named(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "solver.yaml"
    path.write_bytes(text.encode("utf-8", errors="surrogateescape"))  # \udcff: the byte 0xff
    with pytest.raises(ClassifierError, match=message):
        SolverConfig.from_yaml(path)


def test_head_training_separates_clusters_and_records_curves(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    centres = rng.normal(0.0, 1.0, (8, 32))
    labels = np.repeat(np.arange(8), 40)
    feats = (centres[labels] + rng.normal(0.0, 0.3, (len(labels), 32))).astype(np.float32)
    test_labels = np.repeat(np.arange(8), 10)
    test = (centres[test_labels] + rng.normal(0.0, 0.3, (80, 32))).astype(np.float32)
    torch.manual_seed(0)
    head = torch.nn.Linear(32, 8)

    def accuracy(model: torch.nn.Module) -> float:
        with torch.no_grad():
            pred = model(torch.from_numpy(test)).argmax(1).numpy()
        return float((pred == test_labels).mean())

    solver = SolverConfig(base_lr=0.05, stepsize=300, max_iter=400, test_interval=100)
    curves = train_head(head, feats, labels, solver, rng, evaluate=accuracy)
    assert curves.test_iterations == [100, 200, 300, 400]
    assert curves.test_accuracy[-1] >= 0.95
    assert np.mean(curves.loss[-20:]) < np.mean(curves.loss[:20])
    plot_curves(curves, str(tmp_path / "curves.png"))
    assert (tmp_path / "curves.png").stat().st_size > 1000


def test_clip_gradients_bounds_each_step() -> None:
    rng = np.random.default_rng(0)
    feats = rng.normal(0.0, 50.0, (64, 16)).astype(np.float32)  # long gradients
    labels = np.arange(64) % 8
    steps = []
    for clip in (0.0, 0.01):
        torch.manual_seed(0)
        head = torch.nn.Linear(16, 8)
        before = torch.cat([p.detach().flatten().clone() for p in head.parameters()])
        solver = SolverConfig(
            base_lr=1.0,
            lr_policy="fixed",
            momentum=0.0,
            weight_decay=0.0,
            max_iter=1,
            test_interval=1,
            batch_size=64,
            clip_gradients=clip,
        )
        train_head(head, feats, labels, solver, np.random.default_rng(0))
        after = torch.cat([p.detach().flatten() for p in head.parameters()])
        steps.append(float((after - before).norm()))
    assert steps[0] > 1.0  # unclipped: lr · |gradient|
    assert steps[1] == pytest.approx(0.01, rel=1e-3)  # clipped to lr · 0.01


def test_network_training_runs_on_images_with_augmentation() -> None:
    rng = np.random.default_rng(1)
    images = [np.full((60, 80, 3), 40 + 50 * (i % 2), np.uint8) for i in range(8)]
    labels = np.array([i % 2 for i in range(8)])
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Flatten(), torch.nn.Linear(3 * 32 * 32, 2))
    prep = Preprocessing(32, (0.5,) * 3, (0.5,) * 3)
    solver = SolverConfig(base_lr=0.01, max_iter=3, batch_size=4, test_interval=3)
    curves = train_network(net, images, labels, prep, solver, rng, evaluate=lambda m: 0.5)
    assert len(curves.loss) == 3 and curves.test_accuracy == [0.5]


def test_labels_must_match_samples() -> None:
    with pytest.raises(ClassifierError, match="3 labels for 4 samples"):
        train_head(
            torch.nn.Linear(2, 8),
            np.zeros((4, 2)),
            np.zeros(3, int),
            SolverConfig(),
            np.random.default_rng(0),
        )


def test_pooled_head_learns_what_only_one_view_shows() -> None:
    """Class k places have one view (of 8, at a random position) with feature k raised and
    seven alike: the max over views keeps it, so the pooled head names every place."""
    from perception.classifier.feature_cache import fit_pooled_head, place_log_probabilities

    rng = np.random.default_rng(1)

    def places(n_per_class: int) -> tuple[np.ndarray, np.ndarray]:
        labels = np.repeat(np.arange(8), n_per_class)
        feats = rng.uniform(0.0, 1.0, (labels.size, 8, 16)).astype(np.float32)
        feats[np.arange(labels.size), rng.integers(0, 8, labels.size), labels] += 3.0
        return feats, labels

    train, train_labels = places(30)
    test, test_labels = places(10)
    solver = SolverConfig(base_lr=0.05, stepsize=300, max_iter=400, test_interval=400)
    head, curves = fit_pooled_head(train[None], train_labels, solver, rng)
    pred = place_log_probabilities(head, test, "views_pooled").argmax(axis=1)
    assert float((pred == test_labels).mean()) >= 0.95
    # standardisation is stored in the head: pooled training features have mean 0, std 1
    pooled = head.pool(torch.from_numpy(train))
    z = ((pooled - head.centre) / head.scale).numpy()
    np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=1e-4)
    np.testing.assert_allclose(z.std(axis=0), 1.0, atol=1e-3)
    with pytest.raises(ClassifierError, match="labels for"):
        fit_pooled_head(train[None], train_labels[:-1], solver, rng)


def test_efficientnet_split_at_any_block_is_the_whole_network() -> None:
    from perception.classifier.backbones import Backbone

    torch.manual_seed(0)
    backbone = Backbone("efficientnet_lite0", pretrained=False).eval()
    x = torch.randn(2, 3, 224, 224)
    with torch.inference_mode():
        whole = backbone(x)
        for block in (0, 13, 16):
            split = backbone.features_from(backbone.activations_before(x, block), block)
            assert torch.allclose(split, whole, atol=1e-5), block
    assert backbone.activations_before(x, 13).shape == (2, 192, 7, 7)
    with pytest.raises(ClassifierError, match="mobilenet_v2 cannot be split"):
        Backbone("mobilenet_v2", pretrained=False).activations_before(x, 3)


def test_top_training_moves_only_the_top_and_keeps_batch_norm_statistics() -> None:
    from perception.classifier.backbones import PlaceNet
    from perception.classifier.training import FusedTop, train_top

    torch.manual_seed(0)
    net = PlaceNet("efficientnet_lite0", 8, pretrained=False).eval()
    before = {k: v.clone() for k, v in net.state_dict().items()}
    rng = np.random.default_rng(0)
    images = torch.randn(2 * 8 * 4, 3, 224, 224)  # 8 places of 4 views, two copies each
    with torch.inference_mode():
        acts = net.backbone.activations_before(images, 14).numpy()
    acts = acts.reshape(2, 8, 4, *acts.shape[1:]).astype(np.float16)
    labels = np.arange(8)
    solver = SolverConfig(base_lr=0.05, lr_policy="fixed", max_iter=6, test_interval=3)
    curves = train_top(net, acts, labels, 14, solver, rng, evaluate=lambda m: 0.5)
    assert len(curves.loss) == 6 and curves.test_accuracy == [0.5, 0.5]
    after = net.state_dict()
    moved = {k for k in after if not torch.equal(after[k], before[k])}
    assert any(k.startswith("backbone.body.net._blocks.15.") for k in moved)
    assert any(k.startswith("head.") for k in moved)
    assert not any(
        k.startswith(("backbone.body.net._blocks.13.", "backbone.body.net._conv_stem"))
        for k in moved
    )
    assert not any("running_" in k for k in moved)  # ImageNet statistics kept
    top = FusedTop(net, 14).train()
    log_p = top(torch.from_numpy(acts[0, :2].astype(np.float32)))
    assert log_p.shape == (2, 8)
    assert all(not m.training for m in top.modules() if isinstance(m, torch.nn.BatchNorm2d))
