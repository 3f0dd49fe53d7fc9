"""The U-Net of the footprint and furniture stages (paper Sec. 4.1, 4.3 and 6).

References
----------
Mura et al., "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories", Eurographics 2021,
Sec. 4.1 (footprint), 4.3 (furniture, masked loss) and 6 (3 levels, first layer 128 wide, Adam with
beta_1 = 0.5, beta_2 = 0.999).

Ronneberger, Fischer and Brox, "U-Net: Convolutional Networks for Biomedical Image Segmentation",
MICCAI 2015.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn
from torch.nn import functional

from w2m_core.errors import InvalidInputError

ADAM_BETAS = (0.5, 0.999)
"""Adam decay rates (beta_1, beta_2) used for every U-Net in the paper (Sec. 6)."""


class _DoubleConv(nn.Module):
    """(3x3 conv, batch norm, ReLU) twice, padding 1: keeps H and W."""

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(in_channels, out_channels, kernel_size=3, padding=1, bias=False),
            nn.BatchNorm2d(out_channels),
            nn.ReLU(inplace=True),
            nn.Conv2d(out_channels, out_channels, kernel_size=3, padding=1, bias=False),
            nn.BatchNorm2d(out_channels),
            nn.ReLU(inplace=True),
        )

    def forward(self, x: Tensor) -> Tensor:
        out: Tensor = self.body(x)
        return out


class UNet(nn.Module):
    r"""A U-Net with ``levels`` resolution levels, skip connections and transposed-conv up-sampling.

    Level ``l`` (0-based) works at resolution ``H / 2**l`` with ``width * 2**l`` channels. The
    contracting path is a double convolution (3x3 conv, batch norm, ReLU, twice) per level with 2x2
    max pooling between levels; the expanding path up-samples with a 2x2 transposed convolution of
    stride 2, concatenates the skip connection of the same level and applies a double convolution.
    A final 1x1 convolution gives per-cell class logits (no softmax).

    The paper uses ``levels=3`` and ``width=128``; ``width=16`` is the CPU-friendly default.

    Parameters
    ----------
    in_channels : input maps (1 for the footprint stage: the walk's inverse-distance map; 4 for the
        furniture stage: inverse distance, interior, horizontal and vertical door maps).
    out_channels : classes (2 for both stages).
    width : channels of the first level.
    levels : resolution levels (>= 1); ``levels - 1`` poolings.

    Shape:
        - Input: :math:`(B, C_{in}, H, W)`, float, H and W divisible by ``2**(levels - 1)``.
        - Output: :math:`(B, C_{out}, H, W)`, logits.

    Notes
    -----
    Measured parameter counts (``in_channels=1, out_channels=2, levels=3``): 117 090 for
    ``width=16``, 7 445 250 for ``width=128`` (``UNet.n_parameters()``).

    Examples
    --------
    >>> net = UNet(1, 2, width=8)
    >>> net(torch.zeros(2, 1, 64, 64)).shape
    torch.Size([2, 2, 64, 64])
    """

    def __init__(self, in_channels: int, out_channels: int, width: int = 16, levels: int = 3) -> None:
        super().__init__()
        for name, value in (("in_channels", in_channels), ("out_channels", out_channels), ("width", width)):
            if value < 1:
                raise InvalidInputError(f"{name} is {value}; it must be a positive integer")
        if levels < 1:
            raise InvalidInputError(f"levels is {levels}; a U-Net needs at least one level")
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.width = width
        self.levels = levels
        widths = [width * 2**level for level in range(levels)]
        self.down = nn.ModuleList()
        c_prev = in_channels
        for w in widths:
            self.down.append(_DoubleConv(c_prev, w))
            c_prev = w
        self.up = nn.ModuleList()
        self.up_conv = nn.ModuleList()
        for level in range(levels - 2, -1, -1):
            w = widths[level]
            self.up.append(nn.ConvTranspose2d(widths[level + 1], w, kernel_size=2, stride=2))
            self.up_conv.append(_DoubleConv(2 * w, w))
        self.head = nn.Conv2d(widths[0], out_channels, kernel_size=1)

    @property
    def size_multiple(self) -> int:
        """H and W of an input must be multiples of this (``2**(levels - 1)``)."""
        return int(2 ** (self.levels - 1))

    def n_parameters(self) -> int:
        """Number of trainable parameters."""
        return sum(p.numel() for p in self.parameters() if p.requires_grad)

    def forward(self, x: Tensor) -> Tensor:
        """Per-cell class logits.

        Parameters
        ----------
        x : (B, C_in, H, W) input maps.

        Returns
        -------
        (B, C_out, H, W) logits.

        Raises
        ------
        InvalidInputError
            If ``x`` is not 4-D, has the wrong number of channels, or H or W is not a multiple of
            ``2**(levels - 1)``.
        """
        self._check_input(x)
        skips: list[Tensor] = []
        h = x
        for level, block in enumerate(self.down):
            if level > 0:
                h = functional.max_pool2d(h, kernel_size=2)
            h = block(h)
            skips.append(h)
        skips.pop()  # the bottom level has no skip connection
        for up, conv in zip(self.up, self.up_conv, strict=True):
            h = conv(torch.cat([skips.pop(), up(h)], dim=1))
        out: Tensor = self.head(h)
        return out

    def _check_input(self, x: Tensor) -> None:
        if x.ndim != 4:
            raise InvalidInputError(
                f"UNet input has shape {tuple(x.shape)}, expected (B, {self.in_channels}, H, W)"
            )
        if x.shape[1] != self.in_channels:
            raise InvalidInputError(
                f"UNet input has {x.shape[1]} channels, the network was built for {self.in_channels}"
            )
        k = self.size_multiple
        h, w = int(x.shape[2]), int(x.shape[3])
        if h % k or w % k:
            raise InvalidInputError(
                f"UNet input is {h} x {w} cells; with levels={self.levels} H and W must be multiples "
                f"of {k}: pad or crop the grid"
            )


def masked_cross_entropy(
    logits: Tensor,
    target: Tensor,
    mask: Tensor | None = None,
    weight: Tensor | None = None,
) -> Tensor:
    r"""Per-cell cross entropy averaged over the cells where ``mask`` is true.

    .. math:: L = \frac{\sum_{p \in M} w_{y_p} \, (-\log \mathrm{softmax}(z_p)_{y_p})}
                       {\sum_{p \in M} w_{y_p}}

    With ``mask=None`` and ``weight=None`` this equals ``torch.nn.functional.cross_entropy(logits, target)``. Masked
    cells contribute nothing to the loss and get exactly zero gradient; their target may hold any
    value (it is not read), so the furniture stage can keep OUT labels there. When no cell is
    selected the loss is a zero that still back-propagates (zero gradients).

    Parameters
    ----------
    logits : (B, K, H, W) float, class logits.
    target : (B, H, W) integer, class of every cell in ``0..K-1`` (only read where ``mask``).
    mask : (B, H, W) bool, cells that count (the interior for the furniture stage); None: all.
    weight : (K,) float, per-class weight (as ``torch.nn.functional.cross_entropy``'s ``weight``); None: all 1.

    Returns
    -------
    Scalar tensor.

    Shape:
        - logits: :math:`(B, K, H, W)`; target, mask: :math:`(B, H, W)`; weight: :math:`(K,)`.
        - Output: :math:`()`.

    Raises
    ------
    InvalidInputError
        On shape mismatches or a target value outside ``0..K-1`` on a counted cell.

    Examples
    --------
    >>> z = torch.zeros(1, 2, 1, 2)
    >>> y = torch.tensor([[[0, 1]]])
    >>> round(float(masked_cross_entropy(z, y, mask=torch.tensor([[[True, False]]]))), 4)
    0.6931
    """
    if logits.ndim != 4:
        raise InvalidInputError(f"logits have shape {tuple(logits.shape)}, expected (B, K, H, W)")
    b, k, h, w = (int(s) for s in logits.shape)
    if tuple(target.shape) != (b, h, w):
        raise InvalidInputError(f"target has shape {tuple(target.shape)}, expected {(b, h, w)}")
    if target.dtype.is_floating_point or target.dtype == torch.bool:
        raise InvalidInputError(f"target has dtype {target.dtype}, expected an integer class index")
    if mask is None:
        mask_b = torch.ones_like(target, dtype=torch.bool)
    else:
        if tuple(mask.shape) != (b, h, w):
            raise InvalidInputError(f"mask has shape {tuple(mask.shape)}, expected {(b, h, w)}")
        mask_b = mask.to(torch.bool)
    if weight is not None and tuple(weight.shape) != (k,):
        raise InvalidInputError(f"weight has shape {tuple(weight.shape)}, expected ({k},)")
    t = torch.where(mask_b, target.long(), torch.zeros_like(target, dtype=torch.long))
    if t.numel() and (int(t.min()) < 0 or int(t.max()) >= k):
        raise InvalidInputError(f"target holds classes outside 0..{k - 1} on counted cells")
    per_cell = functional.cross_entropy(logits, t, reduction="none")  # (B, H, W)
    w_cell = mask_b.to(logits.dtype)
    if weight is not None:
        w_cell = w_cell * weight.to(logits.dtype)[t]
    total = w_cell.sum()
    # Masked cells enter as 0 * finite value: zero loss and zero gradient.
    return (per_cell * w_cell).sum() / total.clamp_min(torch.finfo(logits.dtype).tiny)


def make_optimiser(model: nn.Module, lr: float) -> torch.optim.Adam:
    """Adam with the paper's decay rates ``betas=(0.5, 0.999)`` (Sec. 6).

    The paper's learning rates: footprint 0.005 (LIFULL pre-training) then 0.0001 (Matterport3D);
    furniture 0.001.

    Parameters
    ----------
    model : the network whose parameters are optimised.
    lr : learning rate.
    """
    if not lr > 0:
        raise InvalidInputError(f"lr is {lr}; the learning rate must be positive")
    return torch.optim.Adam(model.parameters(), lr=lr, betas=ADAM_BETAS)


def unet_train_step(
    model: nn.Module,
    optimiser: torch.optim.Optimizer,
    x: Tensor,
    y: Tensor,
    mask: Tensor | None = None,
    *,
    weight: Tensor | None = None,
) -> float:
    """One optimisation step of a segmentation network on one batch.

    Puts ``model`` in training mode, computes :func:`masked_cross_entropy` of ``model(x)`` against
    ``y``, back-propagates and steps ``optimiser``.

    Parameters
    ----------
    model : maps (B, C, H, W) to (B, K, H, W) logits, e.g. :class:`UNet`.
    optimiser : optimiser over ``model``'s parameters (see :func:`make_optimiser`).
    x : (B, C, H, W) float input maps.
    y : (B, H, W) integer target classes.
    mask : (B, H, W) bool, cells that count in the loss; None: all.
    weight : (K,) optional class weights.

    Returns
    -------
    The batch loss before the step.
    """
    model.train()
    optimiser.zero_grad(set_to_none=True)
    loss = masked_cross_entropy(model(x), y, mask=mask, weight=weight)
    loss.backward()  # type: ignore[no-untyped-call]
    optimiser.step()
    return float(loss.detach())
