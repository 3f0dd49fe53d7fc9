"""The models that ship in the repository: their card, their checksums, a room planned end to end."""

import numpy as np

from storage.models import DEFAULT_MODEL_DIR, load_cascade, load_pix2pix, read_card
from w2m_core.cascade import cascade_method
from w2m_core.metrics import score_plan
from w2m_core.pipeline import plan_many
from w2m_core.synth.dataset import SampleSpec, make_sample


def test_card_records_data_seeds_widths_epochs_metrics_and_checksums() -> None:
    card = read_card()
    for key in ("version", "architecture", "budget", "history", "calibration_ece_val", "data", "sha256"):
        assert key in card
    assert set(card["sha256"]) >= {"footprint.pt", "doors.pt", "furniture.pt"}
    assert card["budget"]["seed"] == 0


def _mean_iou(samples: list, plans: list) -> float:  # type: ignore[type-arg]
    ious = []
    for s, p in zip(samples, plans, strict=True):
        t = s.grid
        sc = score_plan(p, t)
        ious.append(sc.footprint_iou)
    return float(np.mean(ious))


def test_shipped_cascade_plans_generated_rooms_end_to_end() -> None:
    models = load_cascade()
    # rooms that no shipped data set contains (a seed those sets do not use)
    samples = [make_sample(k, SampleSpec(family="complex", seed=424242)) for k in range(12)]
    walks = [[s.walks[0]] for s in samples]
    plans = plan_many(walks, cascade_method(models), models.version)
    for p in plans:
        assert p.model_version == models.version
        assert p.confidence is not None
        assert 0.0 <= p.footprint_confidence <= 1.0
    # the learned footprint beats the heuristic one on the same rooms (test split: IoU 0.61 vs 0.52)
    assert _mean_iou(samples, plans) > _mean_iou(samples, plan_many(walks)) + 0.03


def test_shipped_pix2pix_loads() -> None:
    net = load_pix2pix(DEFAULT_MODEL_DIR)
    assert sum(p.numel() for p in net.parameters()) > 0
