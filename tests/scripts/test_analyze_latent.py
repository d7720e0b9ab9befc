"""analyze_latent.py end to end on the CPU: 18 skills, t-SNE and DTW heatmap PNGs, the DTW matrix as CSV."""

import csv

import numpy as np
import pytest

from legged_gait.analysis.smoke import write_random_checkpoint
from legged_gait.scripts import analyze_latent

imageio = pytest.importorskip("imageio.v2")  # the viz extra (.[viz] / .[dev]); skipped on a core install
pytest.importorskip("matplotlib")
pytest.importorskip("sklearn")


GAITS = ("Walking", "Trotting", "Pacing", "Pronking", "Bounding")
SKILLS = [f"{g} {f}Hz" for g in GAITS for f in (2, 3, 4)] + ["Standing", "AG (sprinting)", "AG (climbing stairs)"]


@pytest.fixture(scope="session")
def random_checkpoint(tmp_path_factory):
    return write_random_checkpoint(tmp_path_factory.getbasetemp() / "random_checkpoint")


def test_latent_analysis_writes_tsne_dtw_and_matrix(random_checkpoint, tmp_path):
    files = analyze_latent.main(
        ["--checkpoint", str(random_checkpoint), "--out", str(tmp_path)]
        + "--device cpu --duration_s 0.3 --warmup_s 0.06".split()
    )
    for key in ("tsne", "dtw_png"):
        img = imageio.imread(files[key])
        assert img.ndim == 3 and min(img.shape[:2]) > 200
    lat = np.load(files["latents"])
    assert list(lat["labels"]) == SKILLS and lat["z"].shape == (18, 15, 16)
    np.testing.assert_allclose(np.linalg.norm(lat["z"], axis=-1), 1.0, atol=1e-5)
    # standing and the encoder gaits: z depends only on g_t, so two runs of the clock would agree; here check the
    # encoder latent of a stepping gait moves with the phase while standing (f = 0) moves only with h_b
    assert np.linalg.norm(lat["z"][0, 0] - lat["z"][0, 7]) > 1e-4
    with open(files["dtw_csv"]) as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["skill", *SKILLS] and [r[0] for r in rows[1:]] == SKILLS
    d = np.array([[float(x) for x in r[1:]] for r in rows[1:]])
    assert d.shape == (18, 18) and np.isfinite(d).all()
    assert np.allclose(d, d.T, rtol=1e-5) and np.all(np.diag(d) == 0.0) and np.all(d[~np.eye(18, dtype=bool)] > 0)
