"""TF-IDF + logistic regression: the lightweight baseline (paper IV-D), with scikit-learn.

Storage (no pickle): ``model.json`` holds the kind, label vocabulary and settings;
``vocab.json`` the n-gram vocabulary of each vectoriser in column order; ``weights.safetensors``
the idf vectors, the coefficient matrix and intercepts as float64 arrays. Loading rebuilds the
vectorisers from the vocabularies and computes the multinomial softmax directly, so nothing
executable is ever read from disk.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from safetensors.numpy import load_file, save_file
from sklearn.feature_extraction.text import TfidfVectorizer
from sklearn.linear_model import LogisticRegression

from asktoact.errors import ArtifactError
from asktoact.grounding.models.base import (
    TextClassifier,
    config_from,
    label_indices,
    label_vocabulary,
    read_vocabularies,
    softmax,
    write_manifest,
)
from asktoact.grounding.models.softmax_lbfgs import collapse_rows, fit_softmax
from asktoact.grounding.models.weights import check_weights_file
from asktoact.grounding.schema import DEFAULT_SEED

WEIGHTS = "weights.safetensors"
VOCAB = "vocab.json"
SOLVERS = ("fast", "sklearn")


@dataclass
class TfidfConfig:
    """Settings of the TF-IDF + logistic regression baseline."""

    word_ngrams: tuple[int, int] = (1, 2)  # word n-gram range; (0, 0) turns word features off
    char_ngrams: tuple[int, int] = (2, 5)  # char_wb n-gram range; (0, 0) turns them off
    sublinear_tf: bool = True  # 1 + log(tf): long rambling commands do not dominate
    min_df: int = 1  # keep n-grams seen at least this often in training
    C: float = 20.0  # inverse L2 strength of the logistic regression
    max_iter: int = 3000  # L-BFGS iterations at most (both solvers usually stop on tol first)
    seed: int = DEFAULT_SEED
    # "fast": duplicate rows as weights, identical columns merged, float32 L-BFGS on all cores
    # (grounding/models/softmax_lbfgs.py); "sklearn": LogisticRegression(lbfgs), float64, one
    # core, every row; both minimise the same objective (docs/grounding.md, "Training time")
    solver: str = "fast"
    tol: float = 1e-4  # stop when no gradient component of the mean loss exceeds this (sklearn's)
    # torch CPU threads for the fast solver (0 = torch's default, every core: 11 s instead of
    # 22 s on an idle 2-core machine). Workers of the process pool (sweep, eval-exec) get one
    # thread each (parallel.py), so processes x threads never oversubscribe the cores;
    # on a machine busy with other jobs, 1 can be faster (two ran 3x slower than one there)
    threads: int = 0

    def __post_init__(self):
        self.word_ngrams = tuple(int(x) for x in self.word_ngrams)
        self.char_ngrams = tuple(int(x) for x in self.char_ngrams)
        for name in ("word_ngrams", "char_ngrams"):
            lo, hi = getattr(self, name)
            if (lo, hi) != (0, 0) and not 1 <= lo <= hi:
                raise ValueError(f"{name} must be (0, 0) or 1 <= low <= high, got {(lo, hi)}")
        if self.word_ngrams == (0, 0) and self.char_ngrams == (0, 0):
            raise ValueError("at least one of word_ngrams / char_ngrams must be on")
        if self.C <= 0 or self.max_iter < 1 or self.min_df < 1:
            raise ValueError("C must be > 0, max_iter >= 1 and min_df >= 1")
        if self.solver not in SOLVERS or self.tol <= 0 or self.threads < 0:
            raise ValueError(f"solver must be one of {SOLVERS}, tol > 0 and threads >= 0")

    def vectorizer_params(self) -> list[dict]:
        """The keyword arguments of each TfidfVectorizer, in feature-column order."""
        params = []
        for analyzer, rng in (("word", self.word_ngrams), ("char_wb", self.char_ngrams)):
            if rng != (0, 0):
                params.append(
                    {
                        "analyzer": analyzer,
                        "ngram_range": list(rng),
                        "sublinear_tf": self.sublinear_tf,
                        "lowercase": True,
                        "token_pattern": r"(?u)\b\w+\b",  # keep one-character words ("a", "2")
                    }
                )
        return params


def _vectorizer(params: dict, **extra) -> TfidfVectorizer:
    kwargs = dict(params, ngram_range=tuple(params["ngram_range"]))
    if kwargs["analyzer"] != "word":
        kwargs.pop("token_pattern")
    return TfidfVectorizer(**kwargs, **extra)


def tfidf_transform(vectorizer: TfidfVectorizer, texts: Sequence[str]) -> sp.csr_matrix:
    """``vectorizer.transform(texts)`` without scikit-learn's per-call input validation (about
    1.4 ms of a one-command prediction's 2 ms on this machine; ``bench grounding``): the same
    counts (``_count_vocab`` with the fitted vocabulary), sublinear tf, idf and l2 norm, equal
    to ``transform`` (tests/grounding/test_models_tfidf.py checks it on every fitted kind). A
    vectorizer this does not cover (another norm, no idf, a scikit-learn without
    ``_count_vocab``) goes through ``transform``."""
    count = getattr(vectorizer, "_count_vocab", None)
    if count is None or vectorizer.norm not in ("l2", None) or not vectorizer.use_idf:
        return vectorizer.transform(list(texts))
    _, X = count(list(texts), fixed_vocab=True)
    X = X.astype(vectorizer.dtype)
    X.sort_indices()
    if vectorizer.sublinear_tf:
        np.log(X.data, X.data)
        X.data += 1.0
    X.data *= vectorizer.idf_[X.indices]
    if vectorizer.norm == "l2" and X.nnz:
        rows = np.repeat(np.arange(X.shape[0]), np.diff(X.indptr))
        norms = np.sqrt(np.bincount(rows, weights=X.data**2, minlength=X.shape[0]))
        norms[norms == 0.0] = 1.0
        X.data /= norms[rows]
    return X


class TfidfClassifier(TextClassifier):
    """Word and character n-gram TF-IDF features into a multinomial logistic regression."""

    kind = "tfidf"

    def __init__(self, config: TfidfConfig | None = None):
        self.config = config if config is not None else TfidfConfig()
        self.classes_: list[str] = []
        self._vectorizers: list[TfidfVectorizer] = []
        self._coef = np.zeros((0, 0))
        self._intercept = np.zeros(0)
        self._coef_t: np.ndarray | None = None
        self.n_iter_ = 0  # L-BFGS iterations of the last fit

    def _features(self, texts: Sequence[str]):
        return sp.hstack([tfidf_transform(v, texts) for v in self._vectorizers]).tocsr()

    def fit(self, train_rows: Sequence[dict], val_rows: Sequence[dict] | None = None):
        """Fit vectorisers and the regression on the training rows (``val_rows`` unused)."""
        self.classes_ = label_vocabulary(train_rows)
        texts = [r["instruction"] for r in train_rows]
        y = label_indices(self.classes_, [r["label"] for r in train_rows])
        cfg = self.config
        self._vectorizers = [
            _vectorizer(p, min_df=cfg.min_df).fit(texts) for p in cfg.vectorizer_params()
        ]
        if cfg.solver == "fast":
            unique, y_unique, counts = collapse_rows(texts, y)
            self._coef, self._intercept, self.n_iter_ = fit_softmax(
                self._features(unique),
                y_unique,
                len(self.classes_),
                C=cfg.C,
                max_iter=cfg.max_iter,
                weights=counts,
                tol=cfg.tol,
                threads=cfg.threads,
            )
            self._coef_t = None
            return self
        lr = LogisticRegression(C=cfg.C, max_iter=cfg.max_iter, tol=cfg.tol, random_state=cfg.seed)
        lr.fit(self._features(texts), y)
        self.n_iter_ = int(lr.n_iter_[0])
        self._coef, self._intercept = expand_sklearn(lr, len(self.classes_))
        self._coef_t = None
        return self

    def predict_proba(self, instructions: Sequence[str], images=None) -> np.ndarray:
        """Softmax of the regression scores, (N, len(classes_))."""
        if not self._vectorizers:
            raise ArtifactError("the TF-IDF model is not fitted")
        X = self._features([str(t) for t in instructions])
        if self._coef_t is None or self._coef_t.shape[::-1] != self._coef.shape:
            # sparse @ a transposed view copies the whole matrix on every call (~50 ms)
            self._coef_t = np.ascontiguousarray(self._coef.T)
        return softmax(X @ self._coef_t + self._intercept)

    def save(self, folder: str | Path) -> Path:
        """Write vocabularies (JSON), arrays (safetensors) and ``model.json`` (last)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        vocabs = []
        arrays = {"coef": self._coef, "intercept": self._intercept}
        for i, vec in enumerate(self._vectorizers):
            terms = sorted(vec.vocabulary_, key=vec.vocabulary_.get)
            vocabs.append(terms)
            arrays[f"idf_{i}"] = np.asarray(vec.idf_, dtype=np.float64)
        (folder / VOCAB).write_text(json.dumps(vocabs, ensure_ascii=False), encoding="utf-8")
        save_file({k: np.ascontiguousarray(v) for k, v in arrays.items()}, str(folder / WEIGHTS))
        config = asdict(self.config)
        return write_manifest(folder, self.kind, self.classes_, config=config)

    @classmethod
    def load(cls, folder: str | Path, manifest: dict) -> TfidfClassifier:
        """Rebuild a saved model; missing or inconsistent files raise ArtifactError."""
        folder = Path(folder)
        clf = cls(config_from(TfidfConfig, manifest, folder))
        clf.classes_ = list(manifest["classes"])
        params = clf.config.vectorizer_params()
        clf._vectorizers, arrays = load_blocks(folder, params, len(clf.classes_))
        clf._coef, clf._intercept = arrays["coef"], arrays["intercept"]
        return clf


def load_blocks(
    folder: Path, params: list[dict], n_classes: int, extra: int = 0, shapes: dict | None = None
) -> tuple[list[TfidfVectorizer], dict]:
    """The vectorisers (one per ``params``) and the checked arrays of a saved TF-IDF kind:
    ``coef`` (classes, n-grams + ``extra`` columns), ``intercept`` and one ``idf_i`` per
    vocabulary, floating and finite, plus the ``shapes`` the kind adds. Raises ArtifactError
    naming the file that is wrong."""
    vocabs = read_vocabularies(folder / VOCAB, len(params))
    n_features = sum(len(t) for t in vocabs) + extra
    want = {"coef": (n_classes, n_features), "intercept": (n_classes,), **(shapes or {})}
    want.update({f"idf_{i}": (len(t),) for i, t in enumerate(vocabs)})
    check_weights_file(folder / WEIGHTS, want)
    try:
        arrays = {
            k: np.asarray(v, dtype=np.float64) for k, v in load_file(str(folder / WEIGHTS)).items()
        }
        vecs = []
        for i, (p, terms) in enumerate(zip(params, vocabs, strict=True)):
            vec = _vectorizer(p, vocabulary={t: j for j, t in enumerate(terms)})
            vec.idf_ = arrays[f"idf_{i}"]
            vecs.append(vec)
    except Exception as exc:  # safetensors and scikit-learn raise their own error types
        raise ArtifactError(f"{folder / WEIGHTS}: cannot read the TF-IDF weights ({exc})") from None
    return vecs, arrays


def expand_sklearn(lr: LogisticRegression, n_classes: int) -> tuple[np.ndarray, np.ndarray]:
    """(coef (K, F), intercept (K,)) over all ``n_classes`` from a fitted sklearn regression,
    which keeps rows only for the classes it saw (one row for two classes); an unseen class gets
    a -1e9 intercept, so its probability is 0."""
    coef = np.zeros((n_classes, lr.coef_.shape[1]))
    intercept = np.full(n_classes, -1e9)
    if len(lr.classes_) == 2 and lr.coef_.shape[0] == 1:  # binary: sklearn keeps one row
        coef[lr.classes_[1]], intercept[lr.classes_[1]] = lr.coef_[0], lr.intercept_[0]
        intercept[lr.classes_[0]] = 0.0
    else:
        coef[lr.classes_], intercept[lr.classes_] = lr.coef_, lr.intercept_
    return coef, intercept
