"""ImageNet weights for the ResNet-18 trunk: a local file, the torch hub cache, or a download.

Looked for in this order: an explicit file (``path``), the torch hub cache
(``$TORCH_HOME/hub/checkpoints/resnet18-*.pth``, default ``~/.cache/torch/hub``), then a
download of the torchvision release file when online (short timeout; skipped when
``$STS_STUDIO_OFFLINE`` is set). When none works the trunk keeps its random initialisation and
a warning says so; the returned source string goes into the model's metadata.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import urllib.request
from pathlib import Path

import torch

from models.errors import ModelsError
from models.resnet import ResNet18Trunk

log = logging.getLogger(__name__)

RESNET18_URL = "https://download.pytorch.org/models/resnet18-f37072fd.pth"
DOWNLOAD_TIMEOUT_S = 5.0
RANDOM = "random"


def hub_checkpoint_dir() -> Path:
    """Where torch hub keeps downloaded checkpoints."""
    return Path(torch.hub.get_dir()) / "checkpoints"


def _cached_files() -> list[Path]:
    return sorted(hub_checkpoint_dir().glob("resnet18-*.pth"))


def _reachable(url: str, timeout_s: float) -> bool:
    """True if a HEAD request to ``url`` answers within ``timeout_s`` (DNS included: it runs in
    a daemon thread, since socket timeouts do not bound name resolution)."""
    result: list[bool] = []

    def probe() -> None:
        try:
            req = urllib.request.Request(url, method="HEAD")
            urllib.request.urlopen(req, timeout=timeout_s).close()
            result.append(True)
        except Exception as exc:  # offline, DNS failure, proxy, timeout: all "not available"
            log.info("ImageNet weights not downloadable (%s: %s)", type(exc).__name__, exc)

    thread = threading.Thread(target=probe, daemon=True, name="imagenet-probe")
    thread.start()
    thread.join(timeout_s)
    return bool(result)


def _download() -> dict[str, torch.Tensor] | None:
    if os.environ.get("STS_STUDIO_OFFLINE") or not _reachable(RESNET18_URL, DOWNLOAD_TIMEOUT_S):
        return None
    previous = socket.getdefaulttimeout()
    try:
        socket.setdefaulttimeout(DOWNLOAD_TIMEOUT_S)
        return torch.hub.load_state_dict_from_url(RESNET18_URL, progress=False, map_location="cpu")
    except Exception as exc:
        log.warning("downloading ImageNet weights failed (%s: %s)", type(exc).__name__, exc)
        return None
    finally:
        socket.setdefaulttimeout(previous)


def _apply(trunk: ResNet18Trunk, state: dict[str, torch.Tensor], source: str) -> None:
    own = trunk.state_dict()
    missing = [k for k in own if k not in state]
    if missing:
        raise ModelsError(
            f"ImageNet weights from {source} lack {len(missing)} ResNet-18 tensors "
            f"(first: {missing[:3]}); expected a torchvision resnet18 state dict"
        )
    bad = [k for k in own if own[k].shape != state[k].shape]
    if bad:
        raise ModelsError(f"ImageNet weights from {source} have other shapes for {bad[:3]}")
    trunk.load_state_dict({k: state[k] for k in own}, strict=True)


def load_imagenet_weights(trunk: ResNet18Trunk, path: Path | None = None) -> str:
    """Fill ``trunk`` with ImageNet weights if any can be found; return where they came from.

    Returns ``"file:<path>"``, ``"hub-cache:<path>"``, ``"download:<url>"`` or ``"random"``.
    An explicit ``path`` that is missing or unreadable is an error (the user asked for it);
    a narrow trunk (width != 64 or fewer than 4 stages) always stays random.
    """
    if not trunk.is_standard:
        log.info(
            "ResNet-18 width %d with %d stages: random init (ImageNet weights do not fit)",
            trunk.width,
            trunk.stages,
        )
        return RANDOM
    if path is not None:
        try:
            state = torch.load(Path(path), map_location="cpu", weights_only=True)
        except Exception as exc:  # missing, truncated, not a torch file, unsafe pickle
            raise ModelsError(
                f"cannot read ImageNet weights file {path} ({type(exc).__name__}); expected "
                "torchvision's resnet18-*.pth"
            ) from exc
        _apply(trunk, state, str(path))
        return f"file:{path}"
    for cached in _cached_files():
        try:
            state = torch.load(cached, map_location="cpu", weights_only=True)
            _apply(trunk, state, str(cached))
            return f"hub-cache:{cached}"
        except Exception as exc:
            log.warning("skipping unusable cached weights %s: %s", cached, exc)
    state = _download()
    if state is not None:
        _apply(trunk, state, RESNET18_URL)
        return f"download:{RESNET18_URL}"
    log.warning(
        "No ImageNet weights for ResNet-18 (no file given, none in %s, no download): "
        "the image encoder starts from RANDOM initialisation",
        hub_checkpoint_dir(),
    )
    return RANDOM
