"""Saliency metrics against hand-computed values on small maps (pysaliency's definitions)."""

import numpy as np
import pytest

from hpt4m.metrics.saliency import (auc_borji, auc_judd, centre_prior, distribution_scores, fixation_density, kl, nss,
                                    saliency_scores)

RAMP = np.arange(9, dtype=np.float64).reshape(3, 3)  # values 0..8, row-major


def test_auc_judd_and_borji_by_hand():
    # the hottest pixel fixated: every threshold at it catches the fixation and no unfixated pixel
    assert auc_judd(RAMP, [2], [2], jitter=False) == pytest.approx(1.0)
    # Borji: every pixel a negative, ties half: 8 below, itself half -> 8.5 / 9
    assert auc_borji(RAMP, [2], [2]) == pytest.approx(8.5 / 9)
    # the middle value (4) fixated: the curve (0, 0) -> (0.5, 1) -> (1, 1), area 0.25 + 0.5
    assert auc_judd(RAMP, [1], [1], jitter=False) == pytest.approx(0.75)
    assert auc_borji(RAMP, [1], [1]) == pytest.approx(4.5 / 9)
    # the jitter (1e-7, seeded) moves a value by far less than the test's tolerance
    assert auc_judd(RAMP, [1], [1]) == pytest.approx(0.75, abs=1e-6)


def test_nss_by_hand():
    std = np.sqrt(60 / 9)  # population std of 0..8
    assert nss(RAMP, [2], [2]) == pytest.approx(4 / std)
    assert nss(RAMP, [1], [1]) == pytest.approx(0.0)
    assert nss(RAMP, [2, 0], [2, 0]) == pytest.approx(0.0)  # +4 and -4 over std, averaged


def test_a_map_equal_to_the_truth_scores_perfectly():
    d = fixation_density((12, 16), [5.0], [4.0], 1.5)
    s = saliency_scores(d, [5], [4], d)
    assert s["CC"] == pytest.approx(1.0) and s["SIM"] == pytest.approx(1.0) and s["KL"] == pytest.approx(0.0, abs=1e-9)
    assert s["AUC_Judd"] == pytest.approx(1.0) and s["AUC_Borji"] == pytest.approx(1 - 0.5 / (12 * 16))
    assert s["NSS"] > 5


def test_the_centre_prior_by_hand_and_as_a_map():
    c = centre_prior((4, 4))
    assert c[2, 2] == pytest.approx(1.0)  # pysaliency puts the centre at x = y = 0.5 of the size: pixel 2 of 4
    assert c[0, 0] == pytest.approx(np.exp(-1.0))  # r^2 = 0.5, sigma^2 = 0.25: exp(-0.5 * 0.5 / 0.25)
    big = centre_prior((30, 40))
    s_centre = saliency_scores(big, [20], [15], fixation_density(big.shape, [20.0], [15.0], 2.0))
    s_corner = saliency_scores(big, [1], [1], fixation_density(big.shape, [1.0], [1.0], 2.0))
    assert s_centre["NSS"] > 1 > 0 > s_corner["NSS"]
    assert s_centre["AUC_Judd"] > 0.95 and s_corner["AUC_Borji"] < 0.05
    # Judd's curve has one step per fixation: (0, 0) -> (fp, 1) -> (1, 1), so one fixation scores 1 - fp / 2 >= 0.5
    fp = np.mean(np.delete(big.ravel(), 1 * 40 + 1) >= big[1, 1])
    assert auc_judd(big, [1], [1], jitter=False) == pytest.approx(1 - fp / 2)  # ties (mirror pixels) count as above
    assert s_corner["AUC_Judd"] == pytest.approx(1 - fp / 2, abs=0.01)  # the jitter breaks those ties at random
    # the truth equal to the centre prior: the prior is then a perfect map
    assert saliency_scores(big, [20], [15], big / big.sum())["CC"] == pytest.approx(1.0)


def test_kl_and_sim_by_hand():
    # a uniform map against all mass on one pixel: KL = 1 * log(1 / 0.5) (the benchmark's eps is negligible)
    assert kl(np.array([[0.5, 0.5]]), np.array([[1.0, 0.0]])) == pytest.approx(np.log(2.0))
    assert kl(np.array([[1.0, 3.0]]), np.array([[1.0, 3.0]])) == pytest.approx(0.0, abs=1e-12)
    d = distribution_scores([1.0, 0.0, 0.0], [0.5, 0.5, 0.0])
    assert d["SIM"] == pytest.approx(0.5)  # sum of the smaller share per item
    assert d["CC"] == pytest.approx(np.corrcoef([1, 0, 0], [0.5, 0.5, 0])[0, 1])


def test_fixation_density_is_normalised_and_centred():
    d = fixation_density((20, 30), [10.0, 20.0], [5.0, 15.0], [1.0, 2.0])
    assert d.sum() == pytest.approx(1.0)
    assert d[5, 10] > d[5, 12] and d[15, 20] > d[15, 23]
    assert fixation_density((4, 4), [], [], 1.0).sum() == 0.0


def test_bad_input_says_what_is_wrong():
    with pytest.raises(ValueError, match="outside the 3x3 map"):
        nss(RAMP, [3], [0])
    with pytest.raises(ValueError, match="differ in shape"):
        saliency_scores(RAMP, [0], [0], np.ones((2, 2)))
    assert auc_judd(RAMP, [], []) is None and nss(RAMP, [], []) is None  # no fixations: empty, not zero
