"""The training and inference steps of the transformer classifier, on CPU or GPU.

Batches are padded per batch (dynamic padding) unless the config asks for fixed-length padding;
with length bucketing, batches are cut from a length-sorted pool so little padding remains. The
frozen-encoder variant runs the encoder once, caches the classification head's input, and trains
only the head on those features.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch import nn

BUCKET_POOL = 50
"""Length bucketing sorts pools of this many batches, so batch order stays random."""


def tokenize(tokenizer, texts: Sequence[str], max_length: int) -> list[list[int]]:
    """Token ids of each text, truncated to ``max_length``, unpadded."""
    enc = tokenizer(list(texts), truncation=True, max_length=max_length, padding=False)
    return [list(ids) for ids in enc["input_ids"]]


def make_batches(
    lengths: Sequence[int],
    batch_size: int,
    *,
    shuffle: bool,
    bucket: bool,
    generator: torch.Generator | None = None,
) -> list[list[int]]:
    """Index batches over rows; shuffled for training, bucketed by length when asked."""
    n = len(lengths)
    order = torch.randperm(n, generator=generator).tolist() if shuffle else list(range(n))
    if bucket:
        pool = batch_size * BUCKET_POOL
        order = [
            i
            for start in range(0, n, pool)
            for i in sorted(order[start : start + pool], key=lambda j: lengths[j])
        ]
    batches = [order[i : i + batch_size] for i in range(0, n, batch_size)]
    if shuffle and bucket:  # keep the length grouping but not the length order
        perm = torch.randperm(len(batches), generator=generator).tolist()
        batches = [batches[i] for i in perm]
    return batches


def collate(ids: Sequence[list[int]], pad_id: int, pad_to: int | None = None) -> dict:
    """Pad one batch to its longest row (or to ``pad_to``); input_ids and attention_mask."""
    width = pad_to or max(len(x) for x in ids)
    input_ids = torch.full((len(ids), width), pad_id, dtype=torch.long)
    mask = torch.zeros((len(ids), width), dtype=torch.long)
    for row, x in enumerate(ids):
        input_ids[row, : len(x)] = torch.tensor(x, dtype=torch.long)
        mask[row, : len(x)] = 1
    return {"input_ids": input_ids, "attention_mask": mask}


def head_module(model) -> nn.Module:
    """The new classification head of a sequence-classification model (the part not in
    ``model.base_model``); BERT/RoBERTa/DistilBERT name it ``classifier``."""
    head = getattr(model, "classifier", None) or getattr(model, "score", None)
    if head is None:
        raise ValueError(f"{type(model).__name__} has no 'classifier' head to train")
    return head


def make_optimizer(model, cfg, total_steps: int, trainable: Sequence[nn.Parameter] | None = None):
    """AdamW with the encoder at ``lr``, the new head at ``head_lr`` (default ``lr``), no weight
    decay on biases and norms, and a linear warm-up then linear decay schedule."""
    head_ids = {id(p) for p in head_module(model).parameters()}
    params = trainable if trainable is not None else [p for p in model.parameters()]
    groups: dict[tuple[float, float], list] = {}
    for p in params:
        if not p.requires_grad:
            continue
        lr = (cfg.head_lr or cfg.lr) if id(p) in head_ids else cfg.lr
        decay = cfg.weight_decay if p.ndim >= 2 else 0.0
        groups.setdefault((lr, decay), []).append(p)
    opt = torch.optim.AdamW(
        [{"params": ps, "lr": lr, "weight_decay": wd} for (lr, wd), ps in groups.items()]
    )
    warmup = math.ceil(cfg.warmup_ratio * total_steps)

    def factor(step: int) -> float:
        if step < warmup:
            return (step + 1) / max(1, warmup)
        return max(0.0, (total_steps - step) / max(1, total_steps - warmup))

    return opt, torch.optim.lr_scheduler.LambdaLR(opt, factor)


def run_epoch(
    step_fn: Callable[[list[int]], torch.Tensor],
    batches: list[list[int]],
    opt,
    sched,
    grad_accum: int,
    params: Sequence[nn.Parameter],
    progress=None,
) -> float:
    """One pass with gradient accumulation; ``step_fn(batch)`` returns the mean loss."""
    total, count = 0.0, 0
    opt.zero_grad(set_to_none=True)
    for i, batch in enumerate(batches, 1):
        loss = step_fn(batch)
        (loss / grad_accum).backward()
        loss = loss.detach()
        total, count = total + loss.item() * len(batch), count + len(batch)
        if i % grad_accum == 0 or i == len(batches):
            torch.nn.utils.clip_grad_norm_(params, 1.0)
            opt.step()
            sched.step()
            opt.zero_grad(set_to_none=True)
        if progress is not None:
            progress.update(1)
            progress.set_postfix(loss=f"{total / count:.3f}", refresh=False)
    return total / max(1, count)


@torch.inference_mode()
def encoder_logits(model, ids: list[list[int]], pad_id: int, batch_size: int) -> np.ndarray:
    """Logits of the whole model for token-id rows, length-sorted batches, input order kept."""
    model.eval()
    order = sorted(range(len(ids)), key=lambda i: len(ids[i]))
    out = np.zeros((len(ids), model.config.num_labels), dtype=np.float32)
    for start in range(0, len(order), batch_size):
        idx = order[start : start + batch_size]
        logits = model(**collate([ids[i] for i in idx], pad_id)).logits
        out[idx] = logits.float().numpy()
    return out


@torch.inference_mode()
def head_features(model, ids: list[list[int]], pad_id: int, batch_size: int) -> torch.Tensor:
    """The classification head's input for each row (encoder run once, in eval mode).

    Sequence outputs (RoBERTa's head reads position 0) are kept as (N, 1, H)."""
    model.eval()
    captured: list[torch.Tensor] = []
    hook = head_module(model).register_forward_pre_hook(lambda _m, inp: captured.append(inp[0]))
    order = sorted(range(len(ids)), key=lambda i: len(ids[i]))
    feats: list[torch.Tensor | None] = [None] * len(ids)
    try:
        for start in range(0, len(order), batch_size):
            idx = order[start : start + batch_size]
            captured.clear()
            model(**collate([ids[i] for i in idx], pad_id))
            x = captured[0]
            x = x[:, :1] if x.ndim == 3 else x
            for j, i in enumerate(idx):
                feats[i] = x[j].clone()
    finally:
        hook.remove()
    return torch.stack(feats)


def head_forward(model, feats: torch.Tensor) -> torch.Tensor:
    """Logits from cached head inputs; BERT-style models apply their dropout first."""
    head = head_module(model)
    dropout = getattr(model, "dropout", None)
    if feats.ndim == 2 and isinstance(dropout, nn.Dropout):
        feats = dropout(feats)
    return head(feats)


def timed(fn: Callable[[], float]) -> tuple[float, float]:
    """Run ``fn`` and return (its result, wall seconds)."""
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start
