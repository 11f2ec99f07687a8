"""EfficientNet-Lite0 with the ImageNet weights of its PyPI wheel: the weights land where they belong."""
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")
cv2 = pytest.importorskip("cv2")

from handoverkit.perception.encoders import FEATURE_CHANNELS, build_efficientnet_lite0  # noqa: E402

# A real photograph every matplotlib install carries (Grace Hopper in uniform, public domain).
GRACE_HOPPER = Path(__import__("matplotlib").get_data_path()) / "sample_data" / "grace_hopper.jpg"
MILITARY_UNIFORM = 652  # its ImageNet class, the classic check of an ImageNet classifier on this photo


def test_the_pretrained_classifier_recognises_a_real_photograph():
    net = build_efficientnet_lite0(classifier=True).eval()
    rgb = cv2.resize(cv2.imread(str(GRACE_HOPPER))[:, :, ::-1], (224, 224), interpolation=cv2.INTER_AREA)
    x = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float() / 255.0
    with torch.inference_mode():
        p = net.imagenet_logits(x).softmax(1)[0]
    assert int(p.argmax()) == MILITARY_UNIFORM and float(p.max()) > 0.2


def test_features_at_five_strides_with_their_channels():
    net = build_efficientnet_lite0(pretrained=False).eval()
    with torch.inference_mode():
        feats = net(torch.rand(1, 3, 96, 128))
    assert [f.shape[1] for f in feats] == list(FEATURE_CHANNELS)
    assert [tuple(f.shape[-2:]) for f in feats] == [(96 // s, 128 // s) for s in (2, 4, 8, 16, 32)]
