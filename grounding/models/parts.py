"""The parts model: per-part heads on the command's features, composed into labels.

Features (one matrix for every head): the TF-IDF word and character n-grams of the command (as
``tfidf``; with ``encoder`` = minilm also, or with minilm-only instead, the frozen offline MiniLM
sentence embedding, :mod:`.parts_encoder`), how many numbers it says, and, with ``context``, indicators of the command-time
state (room, heading, the turn a named compass heading implies, each crossed with the
command's words; :mod:`.parts_features`). Heads (:mod:`.parts_universe`): a whole-label head
over the training labels, and one multinomial logistic regression per part, each trained on the
rows whose label has that part (``turn.amount@0`` on rows whose first clause is a turn). An
amount head points at a number the command says (``#0``, ``#1``), at the turn a named heading
implies (``@rel``), or names a value (``=90``), so amounts never seen in training come out.

A candidate label's score is a product of experts over the fixed universe of
:func:`~.parts_universe.label_universe` (training labels and labels composed from part values):

    s(c) = a * log p_whole(c)  +  b * sum over the heads of c of log p_head(value of c)

with ``log p_whole`` = ``unseen`` for a label the whole-label head does not know; ``a``, ``b``,
``unseen`` and a temperature are chosen on the validation rows given to ``fit`` (top-1, then
NLL), never on test. ``predict_proba`` is the softmax of ``s / T`` over ``classes_`` (the
TextClassifier contract); :meth:`PartsClassifier.predict_parts` gives the per-part
distributions (:class:`~asktoact.grounding.parts.PartsPrediction`) for part questions.

Storage (no pickle): ``vocab.json`` (n-gram vocabularies), ``parts.json`` (context terms, head
classes, the whole-label vocabulary, the chosen combination and the text encoder),
``weights.safetensors`` (idf vectors, each head's coefficients and intercepts) and ``model.json``
listing the universe; with ``referring``, ``referring.json`` and ``referring.safetensors`` hold the
goto-target ranker (:mod:`asktoact.grounding.referring`) that multiplies the ``goto.target@0`` head.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from safetensors.numpy import load_file, save_file
from sklearn.feature_extraction.text import TfidfVectorizer

from asktoact.errors import ArtifactError
from asktoact.grounding import referring
from asktoact.grounding.frame_loader import FrameSource
from asktoact.grounding.models.base import (
    TextClassifier,
    config_from,
    label_vocabulary,
    read_vocabularies,
    write_manifest,
)
from asktoact.grounding.models.parts_combination import choose, combined_scores
from asktoact.grounding.models.parts_encoder import (
    ENCODERS,
    SentenceEncoder,
    check_encoder_meta,
    encoder_block,
    encoder_meta,
    uses_minilm,
    uses_tfidf,
)
from asktoact.grounding.models.parts_features import (
    ContextVocabulary,
    amount_target,
    amount_value,
    context_tokens,
    number_tokens,
    observation_state,
    read_numbers,
    relative_turn,
)
from asktoact.grounding.models.parts_universe import (
    AMOUNT_HEADS,
    UniverseIndex,
    head_names,
    head_of,
    head_values,
    label_universe,
)
from asktoact.grounding.models.softmax_lbfgs import fit_softmax
from asktoact.grounding.models.tfidf import TfidfConfig, tfidf_transform
from asktoact.grounding.models.weights import check_weights_file
from asktoact.grounding.parts import PartsPrediction, parts_from_labels

WEIGHTS, VOCAB, PARTS = "weights.safetensors", "vocab.json", "parts.json"
WHOLE = "label"
"""The whole-label head's name."""
FLOOR = 1e-6
"""Probability of a head value the head never predicts (log floor)."""


@dataclass
class PartsConfig(TfidfConfig):
    """TF-IDF settings of the shared features plus the parts model's own."""

    context: bool = True  # read the command-time room and heading (frame records' pose, room)
    context_weight: float = 0.5  # norm of the context block (a TF-IDF block has norm 1)
    context_min_count: int = 2  # a context feature must occur in this many training commands
    frames: str = (
        ""  # frames folder giving dataset rows their pose and room ("" = $ASKTOACT_FRAMES)
    )
    head_C: float = 10.0  # inverse L2 strength of the part heads (C is the whole-label head's)
    # L-BFGS iterations of a part head at most (max_iter is the whole-label head's): a head of a
    # few classes reaches its accuracy in far fewer iterations than its tolerance asks
    head_max_iter: int = 200
    whole_context: bool = False  # the whole-label head reads the context block too (slower)
    context_triples: bool = False  # also room x heading x side word ("on your right") crosses
    # text features of every head: tfidf (n-grams), minilm (n-grams plus the frozen offline
    # all-MiniLM-L6-v2 sentence embedding, mean-pooled and normalised) or minilm-only
    encoder: str = "tfidf"
    encoder_weight: float = 1.0  # norm of the MiniLM block (a TF-IDF block has norm 1)
    # the whole-label head reads the MiniLM block too (with minilm; 4.6-8.9x its training time on
    # the paper split for no gain, docs/grounding.md); minilm-only always gives it the block
    encoder_whole: bool = False
    # multiply the first goto's target head with a ranker of the places reachable from the
    # command-time pose ("the doorway on your left"; grounding/referring.py; needs context)
    referring: bool = True
    referring_C: float = 1.0  # inverse L2 strength of that ranker
    # the chosen combination (set by fit on validation; a saved model keeps its own)
    whole_weight: float = 1.0
    parts_weight: float = 0.5
    unseen_log_prob: float = -8.0
    temperature: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        if self.context_weight < 0 or self.context_min_count < 1 or self.head_C <= 0:
            raise ValueError("context_weight >= 0, context_min_count >= 1 and head_C > 0")
        if self.head_max_iter < 1:
            raise ValueError("head_max_iter must be >= 1")
        if self.encoder not in ENCODERS or self.encoder_weight <= 0:
            raise ValueError(f"encoder must be one of {', '.join(ENCODERS)}; encoder_weight > 0")
        if self.temperature <= 0 or self.whole_weight < 0 or self.parts_weight < 0:
            raise ValueError("temperature > 0 and whole/parts weights >= 0 are required")


def _read_meta(path: Path) -> dict:
    """``parts.json``: context terms, head classes and columns, the whole-label vocabulary."""
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
        ok = isinstance(meta, dict) and isinstance(meta.get("head_classes"), dict)
        ok = ok and all(isinstance(c, list) for c in meta["head_classes"].values())
        ok = ok and isinstance(meta.get("whole_classes"), list)
        ok = ok and isinstance(meta.get("context_terms"), list)
        ok = ok and isinstance(meta.get("head_columns"), dict)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ArtifactError(f"{path}: cannot read the parts model's heads ({exc})") from None
    if not ok:
        raise ArtifactError(f"{path}: not a parts model's head table")
    return meta


def _collapse(X: sp.csr_matrix, y: np.ndarray):
    """Identical (feature row, class) pairs as one weighted row: the same objective."""
    keys: dict[tuple, int] = {}
    first, counts = [], []
    for i in range(X.shape[0]):
        lo, hi = X.indptr[i], X.indptr[i + 1]
        key = (int(y[i]), X.indices[lo:hi].tobytes(), X.data[lo:hi].tobytes())
        j = keys.setdefault(key, len(first))
        if j == len(first):
            first.append(i)
            counts.append(0)
        counts[j] += 1
    idx = np.asarray(first, dtype=np.int64)
    return X[idx], np.asarray(y)[idx], np.asarray(counts, dtype=np.float64)


class PartsClassifier(TextClassifier):
    """Per-part heads composed into labels over a fixed universe (module docstring)."""

    kind = "parts"

    def __init__(self, config: PartsConfig | None = None):
        self.config = config if config is not None else PartsConfig()
        self.classes_: list[str] = []
        self.whole_classes: list[str] = []
        self.head_classes: dict[str, list[str]] = {}
        self._vectorizers: list[TfidfVectorizer] = []
        self._context = ContextVocabulary()
        self._sentence: SentenceEncoder | None = None  # the MiniLM block's encoder, when used
        self._weights: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._stack: tuple | None = None  # every head's coefficients in one matrix
        self._index: UniverseIndex | None = None
        self.selection_: dict = {}
        self._referring: referring.ReferringHook | None = None
        self.log = None

    @classmethod
    def required_files(cls, folder: Path) -> tuple[str, ...]:
        """The files a saved folder must hold."""
        return (VOCAB, PARTS, WEIGHTS)

    @property
    def uses_pose(self) -> bool:
        """True when the model reads the command-time pose and room (observations)."""
        return bool(self.config.context)

    def frame_source(self) -> FrameSource:
        """Where dataset rows' poses and rooms come from (the training setting or environment)."""
        return FrameSource(self.config.frames or None)

    # ------------------------------------------------------------ features

    def _features(self, texts: Sequence[str], obs: Sequence) -> sp.csr_matrix:
        blocks = [tfidf_transform(v, texts) for v in self._vectorizers]
        cfg = self.config
        blocks += self._encoder_blocks(texts)
        tokens = [
            number_tokens(t) + (context_tokens(t, o, cfg.context_triples) if cfg.context else [])
            for t, o in zip(texts, obs, strict=True)
        ]
        blocks.append(self._context.transform(tokens))
        return sp.hstack(blocks, format="csr", dtype=np.float32)

    def _fit_features(self, texts: list[str], obs: list) -> sp.csr_matrix:
        cfg = self.config
        self._vectorizers = []
        for params in cfg.vectorizer_params() if uses_tfidf(cfg.encoder) else []:
            kwargs = dict(params, ngram_range=tuple(params["ngram_range"]), min_df=cfg.min_df)
            if kwargs["analyzer"] != "word":
                kwargs.pop("token_pattern")
            self._vectorizers.append(TfidfVectorizer(**kwargs).fit(texts))
        tokens = [
            number_tokens(t) + (context_tokens(t, o, cfg.context_triples) if cfg.context else [])
            for t, o in zip(texts, obs, strict=True)
        ]
        self._context = ContextVocabulary.fit(tokens, cfg.context_weight, cfg.context_min_count)
        return self._features(texts, obs)

    def _encoder_blocks(self, texts: Sequence[str]) -> list[sp.csr_matrix]:
        """The MiniLM block (:mod:`.parts_encoder`) when the encoder setting asks for it."""
        if not uses_minilm(self.config.encoder):
            return []
        if self._sentence is None:
            self._sentence = SentenceEncoder(threads=self.config.threads)
        start = time.perf_counter()
        block = encoder_block(self._sentence, texts, self.config.encoder_weight)
        if self.log is not None and time.perf_counter() - start > 1.0:
            self.log(
                f"parts: MiniLM embedded {len(texts)} commands in "
                f"{time.perf_counter() - start:.1f} s"
            )
        return [block]

    def _text_width(self, whole: bool = False) -> int:
        """Columns of the text features (n-grams, then the MiniLM block); ``whole``: those the
        whole-label head reads (the MiniLM block only with ``encoder_whole`` or minilm-only)."""
        width = sum(len(v.vocabulary_) for v in self._vectorizers)
        cfg = self.config
        minilm = uses_minilm(cfg.encoder) and (
            not whole or cfg.encoder_whole or not uses_tfidf(cfg.encoder)
        )
        return width + (SentenceEncoder.dim if minilm else 0)

    # ------------------------------------------------------------ training

    def _head_targets(self, texts: list[str], obs: list, labels: list[str]) -> dict[str, list]:
        """Head -> [(row, class)] of the rows the head applies to."""
        out: dict[str, list] = {h: [] for h in head_names()}
        values = {label: head_values(label) for label in set(labels)}
        for i, (text, o, label) in enumerate(zip(texts, obs, labels, strict=True)):
            hv = values[label]
            numbers, rel = None, None
            for head, value in hv.items():
                if head_of(head) in AMOUNT_HEADS:
                    if numbers is None:
                        numbers, rel = (
                            read_numbers(text),
                            relative_turn(text, observation_state(o)[0]),
                        )
                    value = amount_target(value, numbers, rel)
                out[head].append((i, value))
        return out

    def _fit_head(
        self, X: sp.csr_matrix, pairs: list, C: float, max_iter: int, width: int
    ) -> tuple[list[str], tuple]:
        """One head on its rows and on the columns of ``X[:, :width]`` they use (a column no
        row of the head has gets weight 0 under L2: dropping it is exact, and the fit's cost is
        columns x classes); returns (classes, (columns, coef (columns, K), intercept))."""
        classes = sorted({v for _, v in pairs})
        rows = np.asarray([i for i, _ in pairs], dtype=np.int64)
        index = {c: k for k, c in enumerate(classes)}
        y = np.asarray([index[v] for _, v in pairs], dtype=np.int64)
        sub = X[rows][:, :width].tocsc()
        cols = np.flatnonzero(np.diff(sub.indptr)).astype(np.int64)
        if len(classes) == 1 or not len(cols):  # nothing to learn: the one value has p = 1
            return classes, (
                cols[:0],
                np.zeros((0, len(classes)), np.float32),
                np.zeros(len(classes), np.float32),
            )
        Xc, yc, w = _collapse(sub[:, cols].tocsr(), y)
        cfg = self.config
        coef, intercept, _ = fit_softmax(
            Xc,
            yc,
            len(classes),
            C=C,
            max_iter=max_iter,
            weights=w,
            tol=cfg.tol,
            threads=cfg.threads,
        )
        return classes, (cols, coef.T.astype(np.float32), intercept.astype(np.float32))

    def fit(self, train_rows: Sequence[dict], val_rows: Sequence[dict] | None = None):
        """Fit features and heads on the training rows; choose the combination on ``val_rows``
        (the saved settings when there are none)."""
        texts = [str(r["instruction"]) for r in train_rows]
        obs = [r.get("frame") for r in train_rows]
        labels = [r["label"] for r in train_rows]
        self.whole_classes = label_vocabulary(train_rows)
        X = self._fit_features(texts, obs)
        targets = self._head_targets(texts, obs, labels)
        targets[WHOLE] = list(enumerate(labels))
        self._weights, self.head_classes, self._stack = {}, {}, None
        text_width = self._text_width(whole=True)
        for head, pairs in targets.items():
            if not pairs:
                continue
            cfg = self.config
            C, iters = (cfg.C, cfg.max_iter) if head == WHOLE else (cfg.head_C, cfg.head_max_iter)
            # the whole-label head reads the text only, unless whole_context: its cost is
            # columns x 700 labels, and the context's crosses triple the columns
            width = X.shape[1] if head != WHOLE or cfg.whole_context else text_width
            start = time.perf_counter()
            self.head_classes[head], self._weights[head] = self._fit_head(X, pairs, C, iters, width)
            if self.log is not None:
                self.log(
                    f"parts: head {head}: {len(self.head_classes[head])} classes, "
                    f"{len(pairs)} rows, {time.perf_counter() - start:.1f} s"
                )
        self.classes_ = label_universe(labels)
        self._build_index()
        self._referring = referring.fit_for_parts(self, train_rows, val_rows)
        if val_rows:
            self._select(val_rows)
        return self

    def _build_index(self) -> None:
        heads = {
            h: ([] if head_of(h) in AMOUNT_HEADS else list(c))
            for h, c in self.head_classes.items()
            if h != WHOLE
        }
        self._index = UniverseIndex(self.classes_, heads)

    # ------------------------------------------------------------ scoring

    def _stacked(self, width: int) -> tuple[np.ndarray, dict[str, slice]]:
        """Every head's coefficients in one (features, all classes) float32 matrix (zeros off a
        head's columns), built once: one sparse product scores every head (about 65 MB on the
        paper split, against 21 gathers a command)."""
        if self._stack is None or self._stack[0].shape[0] != width:
            total = sum(len(c) for c in self.head_classes.values())
            W = np.zeros((width, total), dtype=np.float32)
            spans, lo = {}, 0
            for head, (cols, coef_t, _) in self._weights.items():
                hi = lo + len(self.head_classes[head])
                if len(cols):
                    W[cols, lo:hi] = coef_t
                spans[head], lo = slice(lo, hi), hi
            self._stack = (W, spans)
        return self._stack

    def _head_probs(self, X: sp.csr_matrix) -> dict[str, np.ndarray]:
        W, spans = self._stacked(X.shape[1])
        S = np.asarray(X @ W, dtype=np.float64)
        out = {}
        for head, (_, _, intercept) in self._weights.items():
            s = S[:, spans[head]] + intercept
            s -= s.max(axis=1, keepdims=True)
            e = np.exp(s)
            out[head] = e / e.sum(axis=1, keepdims=True)
        return out

    def _amount_probs(self, head: str, probs: np.ndarray, texts, obs) -> np.ndarray:
        """(N, values) probabilities over the universe's amounts of an amount head."""
        index = {v: i for i, v in enumerate(self._index.values[head])}
        out = np.zeros((len(texts), len(index)))
        for n, (text, o) in enumerate(zip(texts, obs, strict=True)):
            numbers, rel = read_numbers(text), relative_turn(text, observation_state(o)[0])
            for k, cls in enumerate(self.head_classes[head]):
                value = amount_value(cls, numbers, rel)
                if value in index:
                    out[n, index[value]] += probs[n, k]
        return out

    def components(self, texts: Sequence[str], obs: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """(whole, parts): per candidate, the whole-label log-probability (``unseen`` not
        applied: -inf for a label the whole head lacks) and the sum of head log-probabilities."""
        return self._components_from(self._head_probs(self._features(texts, obs)), texts, obs)

    def _components_from(self, probs: dict[str, np.ndarray], texts, obs):
        n, C = len(texts), len(self.classes_)
        whole = np.full((n, C), -np.inf)
        whole[:, : len(self.whole_classes)] = np.log(np.maximum(probs[WHOLE], FLOOR))
        parts = np.zeros((n, C))
        for head, cand in self._index.cand.items():
            if not len(cand):
                continue
            p = probs[head]
            if head_of(head) in AMOUNT_HEADS:
                p = self._amount_probs(head, p, texts, obs)
            width = len(self._index.values[head])
            if p.shape[1] < width:  # values only the universe has: never predicted
                p = np.hstack([p, np.zeros((n, width - p.shape[1]))])
            if head == referring.HEAD and self._referring is not None:  # the places reachable
                p = self._referring.apply(self._index.values[head], p, texts, obs)
            parts[:, cand] += np.log(np.maximum(p, FLOOR))[:, self._index.col[head]]
        return whole, parts

    def _select(self, val_rows: Sequence[dict]) -> None:
        """Choose the combination on validation (:func:`.parts_combination.choose`)."""
        whole, parts = self.components(
            [str(r["instruction"]) for r in val_rows], [r.get("frame") for r in val_rows]
        )
        index = {c: i for i, c in enumerate(self.classes_)}
        gold = np.asarray([index.get(r["label"], -1) for r in val_rows])
        self.selection_ = choose(whole, parts, gold)
        chosen = {
            k: self.selection_[k]
            for k in ("whole_weight", "parts_weight", "unseen_log_prob", "temperature")
        }
        self.config = dataclasses.replace(self.config, **chosen)
        if self.log is not None:
            self.log(f"parts: chose {self.selection_} on {len(val_rows)} validation rows")

    def _check(self) -> None:
        if self._index is None or not self._weights:
            raise ArtifactError("the parts model is not fitted")

    def predict_proba(self, instructions: Sequence[str], images=None) -> np.ndarray:
        """Softmax of the combined scores over ``classes_`` (N, len(classes_)); ``images`` are
        observations (frame records with ``pose`` and ``room``) or None."""
        self._check()
        texts = [str(t) for t in instructions]
        obs = list(images) if images is not None else [None] * len(texts)
        return self._combine(*self.components(texts, obs))

    def _combine(self, whole: np.ndarray, parts: np.ndarray) -> np.ndarray:
        cfg = self.config
        s = (
            combined_scores(whole, parts, cfg.whole_weight, cfg.parts_weight, cfg.unseen_log_prob)
            / cfg.temperature
        )
        s -= s.max(axis=1, keepdims=True)
        e = np.exp(s)
        return e / e.sum(axis=1, keepdims=True)

    def predict_parts(
        self, instructions: Sequence[str], images=None, min_prob: float = 1e-4
    ) -> list[PartsPrediction]:
        """Per-part distributions of each command: the composed label distribution marginalised
        through the grammar (``source="model"``), with each head's own top values in ``extra``."""
        texts = [str(t) for t in instructions]
        obs = list(images) if images is not None else [None] * len(texts)
        self._check()
        heads = self._head_probs(self._features(texts, obs))
        probs = self._combine(*self._components_from(heads, texts, obs))
        out = []
        for n in range(len(texts)):
            pred = parts_from_labels(self.classes_, probs[n], min_prob=min_prob)
            extra = {}
            for head, p in heads.items():
                if head == WHOLE:
                    continue
                top = np.argsort(-p[n], kind="stable")[:5]
                extra[head] = {self.head_classes[head][k]: round(float(p[n, k]), 6) for k in top}
            out.append(dataclasses.replace(pred, source="model", extra={"heads": extra}))
        return out

    # ------------------------------------------------------------ storage

    def save(self, folder: str | Path) -> Path:
        """Write vocabularies and heads (JSON), arrays (safetensors) and ``model.json`` (last)."""
        self._check()
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        arrays, vocabs = {}, []
        for i, vec in enumerate(self._vectorizers):
            vocabs.append(sorted(vec.vocabulary_, key=vec.vocabulary_.get))
            arrays[f"idf_{i}"] = np.asarray(vec.idf_, dtype=np.float64)
        for head, (_, coef_t, intercept) in self._weights.items():
            arrays[f"coef:{head}"], arrays[f"intercept:{head}"] = coef_t, intercept
        (folder / VOCAB).write_text(json.dumps(vocabs, ensure_ascii=False), encoding="utf-8")
        meta = {
            "context_terms": self._context.terms,
            "head_classes": self.head_classes,
            "whole_classes": self.whole_classes,
            "selection": self.selection_,
            # each head's feature columns (weights files hold floating tensors only)
            "head_columns": {h: w[0].tolist() for h, w in self._weights.items()},
            "encoder": encoder_meta(self.config.encoder),
        }
        (folder / PARTS).write_text(json.dumps(meta, ensure_ascii=False), encoding="utf-8")
        save_file({k: np.ascontiguousarray(v) for k, v in arrays.items()}, str(folder / WEIGHTS))
        if self._referring is not None:
            self._referring.save(folder)
        return write_manifest(folder, self.kind, self.classes_, config=asdict(self.config))

    @classmethod
    def load(cls, folder: str | Path, manifest: dict) -> PartsClassifier:
        """Rebuild a saved model; a missing or inconsistent file raises ArtifactError naming
        it (settings: model.json; vocabularies: vocab.json; heads: parts.json; arrays, with
        the shapes parts.json implies: weights.safetensors)."""
        folder = Path(folder)
        clf = cls(config_from(PartsConfig, manifest, folder))
        params = clf.config.vectorizer_params() if uses_tfidf(clf.config.encoder) else []
        vocabs = read_vocabularies(folder / VOCAB, len(params))
        meta = _read_meta(folder / PARTS)
        check_encoder_meta(meta, clf.config.encoder, folder / PARTS)
        clf.classes_ = list(manifest["classes"])
        clf.whole_classes = list(meta["whole_classes"])
        clf.head_classes = {h: list(c) for h, c in meta["head_classes"].items()}
        clf.selection_ = dict(meta.get("selection") or {})
        clf._context = ContextVocabulary(meta["context_terms"], clf.config.context_weight)
        n_features = sum(len(t) for t in vocabs) + max(len(clf._context.terms), 1)
        n_features += SentenceEncoder.dim if uses_minilm(clf.config.encoder) else 0
        columns = {
            h: np.asarray(meta["head_columns"].get(h, []), dtype=np.int64) for h in clf.head_classes
        }
        if any(len(c) and (c.min() < 0 or c.max() >= n_features) for c in columns.values()):
            raise ArtifactError(f"{folder / PARTS}: a head's columns lie outside the features")
        want = {f"idf_{i}": (len(t),) for i, t in enumerate(vocabs)}
        for head, classes in clf.head_classes.items():
            want[f"coef:{head}"] = (len(columns[head]), len(classes))
            want[f"intercept:{head}"] = (len(classes),)
        check_weights_file(folder / WEIGHTS, want)
        try:
            arrays = load_file(str(folder / WEIGHTS))
        except Exception as exc:  # safetensors raises its own error types
            raise ArtifactError(
                f"{folder / WEIGHTS}: cannot read the parts weights ({exc})"
            ) from None
        for i, (p, terms) in enumerate(zip(params, vocabs, strict=True)):
            kwargs = dict(
                p,
                ngram_range=tuple(p["ngram_range"]),
                vocabulary={t: j for j, t in enumerate(terms)},
            )
            if kwargs["analyzer"] != "word":
                kwargs.pop("token_pattern")
            vec = TfidfVectorizer(**kwargs)
            vec.idf_ = np.asarray(arrays[f"idf_{i}"], dtype=np.float64)
            clf._vectorizers.append(vec)
        for head in clf.head_classes:
            coef_t = np.asarray(arrays[f"coef:{head}"], dtype=np.float32)
            clf._weights[head] = (columns[head], coef_t, arrays[f"intercept:{head}"])
        if WHOLE not in clf._weights or clf.classes_[: len(clf.whole_classes)] != clf.whole_classes:
            raise ArtifactError(f"{folder / PARTS}: the label heads do not match model.json")
        clf._build_index()
        if clf.config.referring and "referring" in manifest.get("config", {}):
            clf._referring = referring.ReferringHook.load(folder)
        else:  # a model saved before the ranker existed
            clf.config = dataclasses.replace(clf.config, referring=False)
        return clf
