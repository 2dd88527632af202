"""The pieces of unsupervised domain adaptation that ``training.TorchClassifier`` trains with:
gradient reversal and the domain head (DANN), the CORAL loss (Deep CORAL), the choice of
pseudo-labels (self-training), and the hook that reads a network's penultimate features.

None of them sees a target label: DANN and CORAL read the target windows' features, and
self-training labels target windows by the model's own predictions.

- DANN: Ganin & Lempitsky 2015, "Unsupervised domain adaptation by backpropagation" (ICML);
  Ganin et al. 2016, JMLR 17(59). A domain classifier on the features, through a layer that is
  the identity forward and multiplies the gradient by ``-coeff`` backward, ``coeff`` rising on
  ``dann_coefficient``'s schedule.
- Deep CORAL: Sun & Saenko 2016, "Deep CORAL: correlation alignment for deep domain
  adaptation" (ECCV workshops): ``||C_s - C_t||_F^2 / (4 d^2)`` of the feature covariances.
- Self-training with class-balanced confident pseudo-labels (as Zou et al. 2018, "Domain
  adaptation for semantic segmentation via class-balanced self-training", ECCV).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from brsbench.errors import UserError

#: every ``TorchClassifier.adaptation``
ADAPTATIONS = ("none", "adabn", "dann", "coral", "self_training")
#: the adaptations trained inside the training loop, on target batches beside source batches
IN_LOOP = ("dann", "coral")


class _ReverseGradient(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x, coeff):
        ctx.coeff = coeff
        return x.view_as(x)

    @staticmethod
    def backward(ctx, grad):
        return -ctx.coeff * grad, None


class GradientReversal(nn.Module):
    """The identity forward; backward, the gradient times ``-coeff`` (set before each step)."""

    def __init__(self, coeff: float = 1.0):
        super().__init__()
        self.coeff = coeff

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return _ReverseGradient.apply(x, float(self.coeff))


class DomainClassifier(nn.Module):
    """DANN's domain head: gradient reversal, then ``d -> hidden -> 1`` (ReLU) giving the
    logit that a window is of the target domain. Used in training only, never saved."""

    def __init__(self, n_features: int, hidden: int = 100):
        super().__init__()
        self.reverse = GradientReversal()
        self.net = nn.Sequential(nn.Linear(n_features, hidden), nn.ReLU(),
                                 nn.Linear(hidden, 1))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(self.reverse(features)).squeeze(1)


def dann_coefficient(progress: float, weight: float = 1.0) -> float:
    """The reversal coefficient at training progress ``progress`` in [0, 1]: ``weight`` times
    Ganin & Lempitsky's ``2 / (1 + exp(-10 p)) - 1`` (0 at the start, near 1 at the end)."""
    p = min(max(float(progress), 0.0), 1.0)
    return weight * (2.0 / (1.0 + math.exp(-10.0 * p)) - 1.0)


def coral_loss(source: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Deep CORAL's loss between two batches of features ``(n, d)``: the squared Frobenius
    norm of the difference of their covariances (unbiased, ``n - 1``), over ``4 d^2``."""
    d = source.shape[1]

    def cov(f):
        c = f - f.mean(dim=0, keepdim=True)
        return c.T @ c / (len(f) - 1)

    return ((cov(source) - cov(target)) ** 2).sum() / (4.0 * d * d)


def select_pseudo_labels(proba: np.ndarray, threshold: float,
                         max_per_class: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, classes)`` of the windows self-training labels: those whose largest
    probability is at least ``threshold``, labelled with that class (the model's own
    prediction, nothing else), class-balanced: each predicted class keeps its most confident
    ``n`` windows, ``n`` the count of the class with the fewest confident windows among those
    with any (and at most ``max_per_class``). Rows sorted; classes are column indices."""
    proba = np.asarray(proba, dtype=np.float64)
    conf, pred = proba.max(axis=1), proba.argmax(axis=1)
    sure = conf >= threshold
    present = np.unique(pred[sure])
    if len(present) == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64)
    n = min(int((pred[sure] == c).sum()) for c in present)
    if max_per_class is not None:
        n = min(n, int(max_per_class))
    rows = []
    for c in present:
        idx = np.flatnonzero(sure & (pred == c))
        # the most confident first; ties by row, so the choice is deterministic
        idx = idx[np.lexsort((idx, -conf[idx]))][:n]
        rows.append(idx)
    rows = np.sort(np.concatenate(rows)).astype(np.int64)
    return rows, pred[rows].astype(np.int64)


class PenultimateFeatures:
    """The input of a network's last linear layer (its penultimate features, ``(n, d)``),
    captured on every forward while attached: WDCNN's FC-100 output, ResNet1D's pooled
    features. The last ``nn.Linear`` must give the class scores."""

    def __init__(self, net: nn.Module, n_classes: int, adaptation: str):
        linears = [m for m in net.modules() if isinstance(m, nn.Linear)]
        if not linears or linears[-1].out_features != n_classes:
            found = (f"of {linears[-1].out_features} outputs" if linears
                     else "missing (there is none)")
            raise UserError(f"adaptation={adaptation!r} reads the input of the network's last "
                            f"linear layer as its features, and that layer is {found}, not "
                            f"one of the {n_classes} class scores; end the network with "
                            "nn.Linear(features, n_classes), or use adaptation=adabn")
        self.layer = linears[-1]
        self.value: torch.Tensor | None = None
        self.handle = self.layer.register_forward_pre_hook(self._keep)

    @property
    def n_features(self) -> int:
        return int(self.layer.in_features)

    def _keep(self, module, args):
        self.value = args[0].flatten(1)

    def remove(self) -> None:
        self.handle.remove()
        self.value = None


class InLoopAdaptation:
    """DANN's or Deep CORAL's part of a training step: a batch of target windows as large as
    the source batch (drawn in turn from a permutation of ``target``, reshuffled when spent,
    by a random stream of its own, so the source batches are those of training without
    adaptation), run through the network with the source batch, and the loss on their
    penultimate features: ``coral``, ``weight`` times ``coral_loss``; ``dann``, the domain
    head's binary cross-entropy (source 0, target 1), whose gradient reaches the features
    reversed and scaled by ``dann_coefficient(step / total_steps, weight)``."""

    def __init__(self, method: str, net: nn.Module, n_classes: int, target: torch.Tensor,
                 weight: float, seed: int, total_steps: int, device):
        if method not in IN_LOOP:
            raise ValueError(f"method must be one of {IN_LOOP}, got {method!r}")
        self.method, self.target, self.weight = method, target, float(weight)
        self.features = PenultimateFeatures(net, n_classes, method)
        self.head = (DomainClassifier(self.features.n_features).to(device)
                     if method == "dann" else None)
        self.gen = torch.Generator().manual_seed((int(seed) + 0xDA7A) % 2**63)
        self.order, self.pos = torch.empty(0, dtype=torch.int64), 0
        self.step, self.total_steps = 0, max(int(total_steps), 1)
        self.device = device

    def parameters(self) -> list:
        return [] if self.head is None else list(self.head.parameters())

    def batch(self, n: int) -> torch.Tensor:
        """The next ``n`` target windows."""
        parts = []
        while n > 0:
            if self.pos >= len(self.order):
                self.order, self.pos = torch.randperm(len(self.target), generator=self.gen), 0
            take = self.order[self.pos:self.pos + n]
            self.pos += len(take)
            n -= len(take)
            parts.append(take)
        return self.target[torch.cat(parts)]

    def losses(self, net: nn.Module, xb: torch.Tensor, yb: torch.Tensor, loss_fn
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(classification loss, adaptation loss, what to minimise)`` of one step."""
        ns = len(xb)
        xt = self.batch(ns).to(xb.device)
        out = net(torch.cat([xb, xt]))
        f = self.features.value
        loss = loss_fn(out[:ns], yb)
        if self.method == "coral":
            extra = coral_loss(f[:ns], f[ns:])
            full = loss + self.weight * extra
        else:
            self.head.train()
            self.head.reverse.coeff = dann_coefficient(self.step / self.total_steps,
                                                       self.weight)
            domain = torch.cat([torch.zeros(ns), torch.ones(len(xt))]).to(xb.device)
            extra = nn.functional.binary_cross_entropy_with_logits(self.head(f), domain)
            full = loss + extra
        self.step += 1
        return loss, extra, full

    def remove(self) -> None:
        self.features.remove()
