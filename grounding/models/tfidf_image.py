"""TF-IDF features concatenated with a frozen image embedding (and, optionally, the dialogue
context) into one multinomial logistic regression: the cheap multimodal model.

Feature blocks, in column order: the TF-IDF n-grams of the instruction (as ``tfidf``); with
``context``, word n-grams of the previous instruction and of the label the robot last executed
(:mod:`asktoact.grounding.context`), scaled by ``context_weight``; the image embedding of
``image_encoder`` (:mod:`asktoact.grounding.images`), standardised on the training rows and
scaled to norm about ``image_weight``; and a "no image" indicator. ``image_encoder="none"``
leaves only text (and context); ``pose`` gives the no-pixels baseline.

Images arrive as frame records (:mod:`asktoact.grounding.frame_loader`): training rows carry
``row["frame"]``, ``predict_proba(instructions, images=...)`` takes one record, path or RGB
array per instruction. Storage: ``vocab.json``, ``weights.safetensors`` (idf vectors,
coefficients, the image standardisation) and ``model.json`` with the encoder's fingerprint: a
model never loads against an encoder whose weights changed.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from safetensors.numpy import save_file
from sklearn.linear_model import LogisticRegression

from asktoact.errors import ArtifactError
from asktoact.grounding.frame_loader import (
    FrameSource,
    as_frame,
    describe_encoder,
    embed_frames,
)
from asktoact.grounding.images import make_encoder
from asktoact.grounding.models.base import (
    TextClassifier,
    config_from,
    label_indices,
    label_vocabulary,
    softmax,
    write_manifest,
)
from asktoact.grounding.models.tfidf import (
    TfidfConfig,
    _vectorizer,
    expand_sklearn,
    load_blocks,
    tfidf_transform,
)

WEIGHTS, VOCAB = "weights.safetensors", "vocab.json"
CONTEXT_FIELDS = ("prev_instruction", "prev_label")
CONTEXT_PARAMS = {"analyzer": "word", "ngram_range": [1, 2], "sublinear_tf": True,
                  "lowercase": True, "token_pattern": r"(?u)\b\w+\b"}  # fmt: skip


@dataclass
class TfidfImageConfig(TfidfConfig):
    """TF-IDF settings plus the image and context blocks."""

    image_encoder: str = "default"  # see asktoact.grounding.images.make_encoder
    frames: str = ""  # frames folder for dataset rows ("" = $ASKTOACT_FRAMES)
    image_weight: float = 1.0  # norm of the standardised image block
    context: bool = False  # add the dialogue context blocks
    context_weight: float = 0.5  # scale of each context block (TF-IDF rows have norm 1)

    def __post_init__(self):
        super().__post_init__()
        if self.image_weight < 0 or self.context_weight < 0:
            raise ValueError("image_weight and context_weight must be >= 0")


def frame_context(frame: dict) -> dict:
    """The context dict of a frame record (empty strings when absent)."""
    ctx = (frame or {}).get("context") or {}
    return {k: str(ctx.get(k) or "") for k in CONTEXT_FIELDS}


def _collapse(X: sp.csr_matrix, y: np.ndarray):
    """Identical (feature row, label) pairs merged into one weighted row: the same objective,
    fewer rows (a text-only model's repeated commands; rows with images rarely repeat)."""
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
    idx = np.asarray(first)
    return X[idx], np.asarray(y)[idx], np.asarray(counts, dtype=np.float64)


class TfidfImageClassifier(TextClassifier):
    """TF-IDF + frozen image embedding (+ context) into a logistic regression."""

    kind = "tfidf_image"
    uses_images = True  # the live runner passes its rendered command-time frame

    def __init__(self, config: TfidfImageConfig | None = None):
        self.config = config if config is not None else TfidfImageConfig()
        self.classes_: list[str] = []
        self.encoder = make_encoder(self.config.image_encoder)
        self._text_vecs: list = []
        self._ctx_vecs: list = []
        self._coef = self._intercept = self._img_mean = self._img_std = None
        self._coef_t = None

    @classmethod
    def required_files(cls, folder: Path) -> tuple[str, ...]:
        """The files a saved folder must hold."""
        return (VOCAB, WEIGHTS)

    @property
    def uses_context(self) -> bool:
        """True when the model reads the dialogue context."""
        return bool(self.config.context)

    def frame_source(self) -> FrameSource:
        """Where dataset rows' frames come from (the training setting, or the environment)."""
        return FrameSource(self.config.frames or None)

    # ------------------------------------------------------------ features

    def _image_block(self, frames: list[dict], fit: bool = False):
        emb, mask = embed_frames(self.encoder, frames)
        if self.encoder.dim == 0:
            return sp.csr_matrix(1.0 - mask[:, None])
        if fit:
            seen = emb[mask > 0] if mask.any() else emb
            self._img_mean = seen.mean(axis=0).astype(np.float64)
            self._img_std = seen.std(axis=0).astype(np.float64) + 1e-6
        z = (emb - self._img_mean) / self._img_std * mask[:, None]
        z *= self.config.image_weight / np.sqrt(self.encoder.dim)
        return sp.csr_matrix(np.hstack([z, 1.0 - mask[:, None]]))

    def _features(self, texts: Sequence[str], frames: list[dict], fit: bool = False):
        blocks = [tfidf_transform(v, texts) for v in self._text_vecs]
        if self._ctx_vecs:
            ctx = [frame_context(f) for f in frames]
            for vec, field in zip(self._ctx_vecs, CONTEXT_FIELDS, strict=True):
                blocks.append(vec.transform([c[field] for c in ctx]) * self.config.context_weight)
        blocks.append(self._image_block(frames, fit))
        return sp.hstack(blocks).tocsr()

    # ------------------------------------------------------------ training and inference

    def fit(self, train_rows: Sequence[dict], val_rows: Sequence[dict] | None = None):
        """Fit vectorisers, the image standardisation and the regression (``val_rows`` unused)."""
        cfg = self.config
        self.classes_ = label_vocabulary(train_rows)
        texts = [r["instruction"] for r in train_rows]
        frames = [as_frame(r.get("frame")) for r in train_rows]
        y = label_indices(self.classes_, [r["label"] for r in train_rows])
        self._text_vecs = [
            _vectorizer(p, min_df=cfg.min_df).fit(texts) for p in cfg.vectorizer_params()
        ]
        self._ctx_vecs = []
        if cfg.context:
            ctx = [frame_context(f) for f in frames]
            # a vocabulary needs one token; a first turn's empty context gives none
            self._ctx_vecs = [
                _vectorizer(CONTEXT_PARAMS).fit([c[k] for c in ctx] + ["none"])
                for k in CONTEXT_FIELDS
            ]
        X = self._features(texts, frames, fit=True)
        if getattr(cfg, "solver", "sklearn") == "fast":  # the TF-IDF model's fast solver
            from asktoact.grounding.models.softmax_lbfgs import fit_softmax

            X, y, counts = _collapse(X, y)
            self._coef, self._intercept, _ = fit_softmax(
                X,
                y,
                len(self.classes_),
                C=cfg.C,
                max_iter=cfg.max_iter,
                weights=counts,
                tol=cfg.tol,
                threads=cfg.threads,
            )
            self._coef_t = None
            return self
        lr = LogisticRegression(C=cfg.C, max_iter=cfg.max_iter, random_state=cfg.seed)
        lr.fit(X, y)
        self._coef, self._intercept = expand_sklearn(lr, len(self.classes_))
        self._coef_t = None
        return self

    def predict_proba(self, instructions: Sequence[str], images=None) -> np.ndarray:
        """Softmax of the regression scores, (N, len(classes_)); ``images``: one frame record,
        path or RGB array per instruction (None: no image for any)."""
        if self._coef is None:
            raise ArtifactError("the TF-IDF + image model is not fitted")
        texts = [str(t) for t in instructions]
        if images is None:
            images = [None] * len(texts)
        if len(images) != len(texts):
            raise ArtifactError(f"{len(texts)} instructions but {len(images)} images")
        if not texts:
            return np.zeros((0, len(self.classes_)))
        X = self._features(texts, [as_frame(i) for i in images])
        if self._coef_t is None:
            self._coef_t = np.ascontiguousarray(self._coef.T)
        return softmax(X @ self._coef_t + self._intercept)

    # ------------------------------------------------------------ storage

    def save(self, folder: str | Path) -> Path:
        """Vocabularies (JSON), arrays (safetensors), then ``model.json``."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        arrays = {"coef": self._coef, "intercept": self._intercept}
        if self._img_mean is not None:
            arrays.update(img_mean=self._img_mean, img_std=self._img_std)
        vocabs = []
        for i, vec in enumerate([*self._text_vecs, *self._ctx_vecs]):
            vocabs.append(sorted(vec.vocabulary_, key=vec.vocabulary_.get))
            arrays[f"idf_{i}"] = np.asarray(vec.idf_, dtype=np.float64)
        (folder / VOCAB).write_text(json.dumps(vocabs, ensure_ascii=False), encoding="utf-8")
        save_file({k: np.ascontiguousarray(v) for k, v in arrays.items()}, str(folder / WEIGHTS))
        return write_manifest(
            folder,
            self.kind,
            self.classes_,
            config=asdict(self.config),
            modality="text" if self.encoder.kind == "none" else "multimodal",
            inputs=self.modality(),
            image_encoder=describe_encoder(self.encoder),
        )

    def modality(self) -> str:
        """``text``, ``text+image``, ``text+pose``, with ``+context`` when it reads context."""
        mod = {"none": "text", "pose": "text+pose"}.get(self.encoder.kind, "text+image")
        return mod + ("+context" if self.config.context else "")

    @classmethod
    def load(cls, folder: str | Path, manifest: dict) -> TfidfImageClassifier:
        """Rebuild a saved model; its encoder must have the fingerprint it was trained with."""
        folder = Path(folder)
        clf = cls(config_from(TfidfImageConfig, manifest, folder))
        want = (manifest.get("image_encoder") or {}).get("fingerprint")
        if want != clf.encoder.fingerprint:
            raise ArtifactError(
                f"{folder}: image encoder {clf.encoder.spec!r} has changed since "
                "training (fingerprint differs); retrain the model"
            )
        params = clf.config.vectorizer_params()
        params += [CONTEXT_PARAMS] * (len(CONTEXT_FIELDS) if clf.config.context else 0)
        clf.classes_ = list(manifest["classes"])
        dim = clf.encoder.dim
        image = {"img_mean": (dim,), "img_std": (dim,)} if dim else {}
        vecs, arrays = load_blocks(folder, params, len(clf.classes_), dim + 1, image)
        n_text = len(clf.config.vectorizer_params())
        clf._text_vecs, clf._ctx_vecs = vecs[:n_text], vecs[n_text:]
        clf._coef, clf._intercept = arrays["coef"], arrays["intercept"]
        clf._img_mean, clf._img_std = arrays.get("img_mean"), arrays.get("img_std")
        return clf
