import pytest
import torch
from torch.nn import functional

from w2m_core.errors import InvalidInputError
from w2m_core.nn import ADAM_BETAS, UNet, make_optimiser, masked_cross_entropy, unet_train_step


@pytest.mark.parametrize(("width", "levels"), [(4, 1), (4, 2), (8, 3), (16, 3), (4, 4)])
def test_output_shape_for_widths_and_levels(width: int, levels: int) -> None:
    net = UNet(3, 2, width=width, levels=levels).eval()
    with torch.no_grad():
        out = net(torch.randn(2, 3, 64, 64))
    assert out.shape == (2, 2, 64, 64)


def test_non_square_input_and_small_grid() -> None:
    net = UNet(1, 5, width=4).eval()
    with torch.no_grad():
        assert net(torch.randn(1, 1, 8, 12)).shape == (1, 5, 8, 12)


def test_runs_on_rotated_and_flipped_inputs() -> None:
    torch.manual_seed(0)
    net = UNet(1, 2, width=4).eval()
    x = torch.randn(1, 1, 32, 64)
    with torch.no_grad():
        for xr in (torch.rot90(x, 1, (2, 3)), torch.flip(x, (2,)), torch.flip(x, (3,))):
            out = net(xr)
            assert out.shape == (1, 2, *xr.shape[2:])
            assert torch.isfinite(out).all()


@pytest.mark.parametrize("shape", [(1, 1, 63, 64), (1, 1, 64, 62), (1, 2, 64, 64), (1, 64, 64)])
def test_bad_input_shape_raises(shape: tuple[int, ...]) -> None:
    net = UNet(1, 2, width=4, levels=3)
    with pytest.raises(InvalidInputError, match="UNet input"):
        net(torch.zeros(shape))


def test_bad_construction_raises() -> None:
    with pytest.raises(InvalidInputError, match="levels"):
        UNet(1, 2, levels=0)
    with pytest.raises(InvalidInputError, match="width"):
        UNet(1, 2, width=0)


def test_size_multiple_message_names_the_multiple() -> None:
    with pytest.raises(InvalidInputError, match="multiples of 4"):
        UNet(1, 2, width=4, levels=3)(torch.zeros(1, 1, 10, 8))


def test_unmasked_loss_equals_cross_entropy() -> None:
    torch.manual_seed(1)
    z = torch.randn(2, 3, 4, 5)
    y = torch.randint(0, 3, (2, 4, 5))
    w = torch.tensor([1.0, 2.0, 0.5])
    assert torch.allclose(masked_cross_entropy(z, y), functional.cross_entropy(z, y))
    assert torch.allclose(masked_cross_entropy(z, y, weight=w), functional.cross_entropy(z, y, weight=w))


def test_mask_removes_masked_cells_from_loss_and_gradient() -> None:
    torch.manual_seed(2)
    z = torch.randn(2, 2, 6, 6, requires_grad=True)
    y = torch.randint(0, 2, (2, 6, 6))
    mask = torch.zeros(2, 6, 6, dtype=torch.bool)
    mask[:, 1:4, 2:5] = True
    y_masked = torch.where(mask, y, torch.full_like(y, 7))  # garbage where masked: must not be read
    loss = masked_cross_entropy(z, y_masked, mask=mask)
    # Known answer: the plain cross entropy of the unmasked cells only.
    z_sel = z.permute(0, 2, 3, 1)[mask]  # (n_sel, 2)
    expected = functional.cross_entropy(z_sel, y[mask])
    assert torch.allclose(loss, expected)
    loss.backward()  # type: ignore[no-untyped-call]
    assert z.grad is not None
    assert torch.all(z.grad.permute(0, 2, 3, 1)[~mask] == 0)
    assert torch.all(z.grad.permute(0, 2, 3, 1)[mask].abs().sum(-1) > 0)


def test_weighted_mask_known_value() -> None:
    z = torch.zeros(1, 2, 1, 3)
    y = torch.tensor([[[0, 1, 1]]])
    mask = torch.tensor([[[True, True, False]]])
    # Uniform logits: every cell costs log 2 whatever the weights.
    loss = masked_cross_entropy(z, y, mask=mask, weight=torch.tensor([1.0, 3.0]))
    assert loss.item() == pytest.approx(float(torch.log(torch.tensor(2.0))))


def test_empty_mask_gives_zero_with_zero_gradient() -> None:
    z = torch.randn(1, 2, 3, 3, requires_grad=True)
    loss = masked_cross_entropy(
        z, torch.zeros(1, 3, 3, dtype=torch.long), mask=torch.zeros(1, 3, 3, dtype=torch.bool)
    )
    assert loss.item() == 0.0
    loss.backward()  # type: ignore[no-untyped-call]
    assert z.grad is not None
    assert torch.all(z.grad == 0)


def test_loss_bad_inputs_raise() -> None:
    z = torch.zeros(1, 2, 3, 3)
    with pytest.raises(InvalidInputError, match="target has shape"):
        masked_cross_entropy(z, torch.zeros(1, 3, 4, dtype=torch.long))
    with pytest.raises(InvalidInputError, match="dtype"):
        masked_cross_entropy(z, torch.zeros(1, 3, 3))
    with pytest.raises(InvalidInputError, match="outside"):
        masked_cross_entropy(z, torch.full((1, 3, 3), 2))
    with pytest.raises(InvalidInputError, match="mask has shape"):
        masked_cross_entropy(
            z, torch.zeros(1, 3, 3, dtype=torch.long), mask=torch.ones(3, 3, dtype=torch.bool)
        )


def test_make_optimiser_uses_paper_betas() -> None:
    opt = make_optimiser(UNet(1, 2, width=4), lr=1e-3)
    assert isinstance(opt, torch.optim.Adam)
    assert opt.param_groups[0]["betas"] == ADAM_BETAS == (0.5, 0.999)
    assert opt.param_groups[0]["lr"] == 1e-3
    with pytest.raises(InvalidInputError):
        make_optimiser(UNet(1, 2, width=4), lr=0.0)


def test_training_overfits_four_samples() -> None:
    torch.manual_seed(0)
    net = UNet(1, 2, width=8, levels=3)
    opt = make_optimiser(net, lr=5e-3)
    x = torch.rand(4, 1, 16, 16)
    y = (x[:, 0] > 0.5).long()  # a per-cell rule the network can learn
    mask = torch.ones(4, 16, 16, dtype=torch.bool)
    mask[:, :, :4] = False
    losses = [unet_train_step(net, opt, x, y, mask) for _ in range(30)]
    assert all(isinstance(v, float) for v in losses)
    assert losses[-1] < 0.5 * losses[0]
    net.eval()
    with torch.no_grad():
        acc = (net(x).argmax(1) == y)[mask].float().mean().item()
    assert acc > 0.9


def test_parameter_count_matches_docstring() -> None:
    assert UNet(1, 2, width=16).n_parameters() == 117_090
