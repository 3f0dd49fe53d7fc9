import numpy as np
import torch

from tests.common import furnished_room, l_room, rectangle_loop
from w2m_core.baseline.pix2pix import (
    P2P_DOOR,
    P2P_FURN,
    P2P_WALL,
    pix2pix_decode,
    pix2pix_method,
    pix2pix_targets,
)
from w2m_core.nn import UNet
from w2m_core.params import GridParams
from w2m_core.pipeline import prepare_walk


def test_targets_of_furnished_room() -> None:
    g = furnished_room()  # 12 x 16 cells, a 4-segment door in the bottom wall, a 4 x 4 block inside
    t = pix2pix_targets(g)
    assert (t == P2P_DOOR).sum() == 4
    assert (
        t == P2P_WALL
    ).sum() == 2 * 12 + 2 * 16 - 4 - 4  # the boundary ring less corners counted once, less door
    assert (t == P2P_FURN).sum() == 16


def test_decoding_the_targets_gives_the_room_back() -> None:
    for g in (furnished_room(), l_room()):
        d = pix2pix_decode(pix2pix_targets(g))
        assert np.array_equal(d.interior, g.interior)
        assert np.array_equal(d.seg_h, g.seg_h) and np.array_equal(d.seg_v, g.seg_v)
        assert np.array_equal(d.furniture, g.furniture)


def test_decoding_nothing_gives_an_empty_plan() -> None:
    assert not pix2pix_decode(np.zeros((16, 16), np.int64)).interior.any()


def test_method_runs_on_a_batch() -> None:
    torch.manual_seed(0)
    method = pix2pix_method(UNet(1, 5, width=4))
    out = method([prepare_walk(rectangle_loop()), prepare_walk(rectangle_loop(5, 2))], GridParams())
    assert len(out) == 2 and all(conf is None for _, conf in out)
