import numpy as np
import pytest
import torch

from w2m_core.errors import InvalidInputError
from w2m_core.nn import UNet
from w2m_core.training import (
    TrainParams,
    expected_calibration_error,
    fit_temperature,
    train_unet,
    unet_logits,
)


def test_fit_temperature_recovers_a_known_temperature() -> None:
    # Every item has logits (0, 4); a fraction sigmoid(2) of them is positive. The NLL is minimised
    # where sigmoid(4 / T) = sigmoid(2), i.e. T = 2.
    n = 10_000
    n_pos = round(n / (1 + np.exp(-2.0)))
    logits = torch.tensor([[0.0, 4.0]]).repeat(n, 1)
    y = torch.zeros(n, dtype=torch.long)
    y[:n_pos] = 1
    assert fit_temperature(logits, y) == pytest.approx(2.0, rel=1e-3)


def test_fit_temperature_rejects_mismatch() -> None:
    with pytest.raises(InvalidInputError):
        fit_temperature(torch.zeros(3, 2), torch.zeros(2, dtype=torch.long))


def test_ece_known_values() -> None:
    assert expected_calibration_error(np.array([1.0, 0.0]), np.array([1, 0])) == pytest.approx(0.0)
    assert expected_calibration_error(np.array([0.8] * 5), np.array([1, 1, 1, 1, 0])) == pytest.approx(0.0)
    assert expected_calibration_error(np.array([0.7] * 2), np.array([0, 0])) == pytest.approx(0.7)


def test_train_unet_keeps_the_best_validation_epoch() -> None:
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    y = np.zeros((8, 16, 16), np.int64)
    y[:, 4:12, 4:12] = 1
    x = (y[:, None] + 0.3 * rng.standard_normal((8, 1, 16, 16))).astype(np.float32)
    model = UNet(1, 2, width=4)
    hist = train_unet(model, x, y, x[:4], y[:4], TrainParams(epochs=4, lr=5e-3, batch_size=4, augment=True))
    assert len(hist) == 4
    pred = unet_logits(model, x[:4]).argmax(1).numpy().astype(bool)
    truth = y[:4].astype(bool)
    tp = (pred & truth).sum()
    f1 = 2 * tp / (pred.sum() + truth.sum())
    assert f1 == pytest.approx(max(h["val_f1"] for h in hist), abs=1e-9)
    assert hist[-1]["train_loss"] < hist[0]["train_loss"]


class _MemoryCheckpoint:
    """A checkpoint kept in memory; ``stop_after`` epochs saved, the run is cut (KeyboardInterrupt)."""

    def __init__(self, stop_after: int | None = None) -> None:
        self.state: dict[str, object] | None = None
        self.stop_after = stop_after

    def load(self) -> dict[str, object] | None:
        return self.state

    def save(self, state: dict[str, object]) -> None:
        import copy

        self.state = copy.deepcopy(state)
        if self.stop_after is not None and state["epoch"] == self.stop_after:
            raise KeyboardInterrupt


def test_an_interrupted_run_resumes_to_the_same_weights() -> None:
    """Three epochs straight through, or one epoch, a crash, and a resumed run: the same weights and history."""
    torch.set_num_threads(1)
    rng = np.random.default_rng(1)
    y = np.zeros((8, 16, 16), np.int64)
    y[:, 3:11, 5:13] = 1
    x = (y[:, None] + 0.3 * rng.standard_normal((8, 1, 16, 16))).astype(np.float32)
    params = TrainParams(epochs=3, lr=5e-3, batch_size=4, seed=3)

    torch.manual_seed(0)
    straight = UNet(1, 2, width=4)
    h_straight = train_unet(straight, x, y, x[:4], y[:4], params)

    torch.manual_seed(0)
    cut = UNet(1, 2, width=4)
    ck = _MemoryCheckpoint(stop_after=1)
    with pytest.raises(KeyboardInterrupt):
        train_unet(cut, x, y, x[:4], y[:4], params, checkpoint=ck)
    ck.stop_after = None
    torch.manual_seed(0)
    resumed = UNet(1, 2, width=4)  # a fresh process: new weights, then the checkpoint
    h_resumed = train_unet(resumed, x, y, x[:4], y[:4], params, checkpoint=ck)
    assert h_resumed == h_straight
    for (k, a), b in zip(straight.state_dict().items(), resumed.state_dict().values(), strict=True):
        assert torch.equal(a, b), k
