"""Referring expressions for goto targets, ranked against the places the robot can reach.

The wizard wrote the place the robot would reach from where it stood, not the commander's
words: "go through the doorway on your left" -> ``move into office hallway``. A text classifier
over targets cannot learn that in general; this module ranks every goto target the model knows
against the robot's command-time pose in its world.

- The candidates are read once by the grammar (:func:`~asktoact.grounding.targets.parse_target`)
  and handed, with the command's words, to the *place source* the app layer installs
  (:func:`set_place_source`; ``asktoact.situated.install`` installs
  :func:`asktoact.sim.referents.place_features`, so this layer imports nothing of the simulator
  but its input types). It gives each candidate its geometry from the observation's pose and
  room: how many doorways away a room is and on which side and compass heading lies the doorway
  it is reached through, whether a doorway is one of the robot's room's, an object's room and
  side, distance ranks overall and per side ("the first doorway on the right"), and the share of
  a place's own name words the command says (see that module).
- :class:`ReferringRanker` scores a candidate by the bilinear form ``g(c)^T W s(x) + b_c`` of
  those features ``g(c)`` and the command's pointing words ``s(x)`` (:data:`SPATIAL`, with a
  constant word, so every feature also has a weight alone): a conditional logit over the
  candidates, fitted by L-BFGS on the training rows whose first clause is a goto, which gives
  ``log p(target | command, pose)``; uniform for a row without a pose or a known world.

The parts model (``PartsConfig.referring``) multiplies its ``goto.target@0`` head with this
distribution, the ranker's weight chosen by the model's validation top-1
(:func:`fit_for_parts`). Live, the runner hands a ``uses_pose`` model ``{"pose": env.pose,
"room": env.room()}``, so the same resolution runs from the robot's current pose.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.optimize import minimize

from asktoact.grounding.labels import normalize_text
from asktoact.grounding.targets import parse_target

ALWAYS = "<always>"
"""The constant word: a feature crossed with it is the feature's weight alone."""
_WORD = re.compile(r"[a-z]+")
SPATIAL = frozenset({
    "left", "right", "ahead", "front", "straight", "forward", "behind", "back", "backwards",
    "around", "closest", "nearest", "near", "close", "first", "second", "third", "next", "other",
    "far", "farthest", "furthest", "last", "end", "opposite", "across", "side", "through",
    "into", "enter", "exit", "leave", "out", "in", "door", "doorway", "doors", "entrance",
    "opening", "room", "hallway", "hall", "corridor", "alley", "object", "thing", "that", "this",
    "there", "where", "came", "start", "starting", "previous", "original", "yellow", "orange",
    "red", "blue", "green", "black", "white", "north", "south", "east", "west", "northeast",
    "northwest", "southeast", "southwest", "up", "down",
})  # fmt: skip
"""The words the ranker crosses with the geometry (words that point, not names: a name is
read by the ``named`` feature and by the target head)."""


def command_words(text: str) -> list[str]:
    """The distinct words of a command (clarification answers included), sorted."""
    return sorted(set(_WORD.findall(normalize_text(str(text)))))


# ------------------------------------------------------------------ the places (app layer)

_SOURCE: list = []
"""The place source the app layer installs (:func:`set_place_source`)."""
_WARNED: list = []  # a missing place source is said once per process


def set_place_source(source) -> None:
    """Install the function that gives candidates their geometry: ``source(phrases, said,
    obs)`` -> (features of each distinct place, each candidate's place) or None
    (``asktoact.sim.referents.place_features``; ``asktoact.situated.install`` installs it).
    Without one the ranker sees no geometry: it learns nothing and predicts uniformly."""
    _SOURCE[:] = [source]


def place_source():
    """The installed place source, or None."""
    return _SOURCE[0] if _SOURCE else None


@lru_cache(maxsize=16)
def _phrases(targets: tuple[str, ...]) -> tuple:
    """The candidates read by the grammar (once per candidate list)."""
    return tuple(parse_target("to", t) for t in targets)


def _read(targets: Sequence[str], text: str, obs):
    source = place_source()
    if source is None and isinstance(obs, dict) and obs.get("pose") and not _WARNED:
        _WARNED.append(True)
        warnings.warn(
            "the goto-target ranker has no place source (call asktoact.situated.install()): "
            "it ranks every target alike",
            RuntimeWarning,
            stacklevel=2,
        )
    if source is None or not isinstance(obs, dict):
        return None
    return source(_phrases(tuple(targets)), frozenset(command_words(text)), obs)


def candidate_features(
    targets: Sequence[str], text: str, obs
) -> list[list[tuple[str, float]]] | None:
    """Each candidate's geometric features (name, value) for one command from the pose of
    ``obs``; None without a pose, a known world or an installed place source."""
    read = _read(targets, text, obs)
    if read is None:
        return None
    feats, which = read
    return [feats[k] for k in which]


# ------------------------------------------------------------------ the ranker


@dataclass
class RankerSettings:
    """The ranker's fit settings."""

    C: float = 1.0  # inverse L2 strength
    max_iter: int = 100  # L-BFGS iterations at most
    min_word_count: int = 5  # a pointing word must occur in this many training goto commands


class ReferringRanker:
    """A conditional logit over candidate targets (module docstring)."""

    def __init__(self, settings: RankerSettings | None = None):
        self.settings = settings if settings is not None else RankerSettings()
        self.words: list[str] = []
        self.features: list[str] = []
        self.W = np.zeros((0, 0))  # (features, words)
        self.bias: dict[str, float] = {}
        self._index: tuple[dict, dict] | None = None  # word and feature columns, built once
        self._bias_of: tuple = ((), np.zeros(0))  # (targets, their biases) of the last call

    # ---------------------------------------------------------- encoding

    def _encode(self, targets: Sequence[str], texts: Sequence[str], obs: Sequence, grow=False):
        """(word matrix (N, words) CSR, place feature index and values (N, P, K), each
        candidate's place (N, C), has-pose (N,)): features are computed once per distinct place
        of the row's world."""
        if grow or self._index is None or len(self._index[1]) != len(self.features):
            self._index = (
                {w: i for i, w in enumerate(self.words)},
                {f: i for i, f in enumerate(self.features)},
            )
        word_index, feat_index = self._index
        rows, cols = [], []
        N, C = len(texts), len(targets)
        per_row, has = [], np.zeros(N, dtype=bool)
        pmap = np.zeros((N, C), dtype=np.int64)
        for n, (text, o) in enumerate(zip(texts, obs, strict=True)):
            for w in (ALWAYS, *command_words(text)):
                if w in word_index:
                    rows.append(n)
                    cols.append(word_index[w])
            read = _read(targets, text, o)
            if read is None:
                per_row.append(None)
                continue
            feats, which = read
            has[n], pmap[n] = True, which
            coded = []
            for fl in feats:
                ids = []
                for name, value in fl:
                    j = feat_index.get(name)
                    if j is None and grow:
                        j = feat_index[name] = len(self.features)
                        self.features.append(name)
                    if j is not None:
                        ids.append((j, value))
                coded.append(ids)
            per_row.append(coded)
        K = max((len(ids) for coded in per_row if coded for ids in coded), default=1)
        P = max((len(coded) for coded in per_row if coded), default=1)
        gidx = np.zeros((N, P, K), dtype=np.int64)
        gval = np.zeros((N, P, K), dtype=np.float64)
        for n, coded in enumerate(per_row):
            for c, ids in enumerate(coded or ()):
                for k, (j, v) in enumerate(ids):
                    gidx[n, c, k], gval[n, c, k] = j, v
        S = sp.csr_matrix(
            (np.ones(len(rows)), (np.asarray(rows, dtype=np.int64), cols)),
            shape=(N, max(len(self.words), 1)),
        )
        return S, gidx, gval, pmap, has

    @staticmethod
    def _place_scores(W, S, gidx, gval) -> np.ndarray:
        V = np.asarray(S @ W.T)  # (N, features)
        n = np.arange(len(V))[:, None, None]
        return (V[n, gidx] * gval).sum(axis=2)  # (N, P)

    # ---------------------------------------------------------- fit and predict

    def fit(self, targets: Sequence[str], texts: Sequence[str], obs: Sequence, gold: Sequence[str]):
        """Fit on rows whose gold target is among ``targets`` and that have a pose."""
        index = {t: i for i, t in enumerate(targets)}
        keep = [i for i, g in enumerate(gold) if g in index]
        texts = [texts[i] for i in keep]
        obs = [obs[i] for i in keep]
        y = np.asarray([index[gold[i]] for i in keep], dtype=np.int64)
        counts: dict[str, int] = {}
        for t in texts:
            for w in command_words(t):
                counts[w] = counts.get(w, 0) + 1
        self.words = [ALWAYS] + sorted(
            w for w, k in counts.items() if k >= self.settings.min_word_count and w in SPATIAL
        )
        self.features = []
        S, gidx, gval, pmap, has = self._encode(targets, texts, obs, grow=True)
        S, gidx, gval, pmap, y = S[has], gidx[has], gval[has], pmap[has], y[has]
        G, Wn, C = len(self.features), S.shape[1], len(targets)
        N, P = len(y), gidx.shape[1]
        if not N or not G:
            self.W, self.bias = np.zeros((G, Wn)), {}
            return self
        lam = 1.0 / (self.settings.C * N)
        rows = np.arange(N)
        flat_g = (rows[:, None, None] * G + gidx).ravel()
        flat_p = (rows[:, None] * P + pmap).ravel()

        def objective(theta):
            W = theta[: G * Wn].reshape(G, Wn)
            b = theta[G * Wn :]
            s = self._place_scores(W, S, gidx, gval)[rows[:, None], pmap] + b[None, :]
            s -= s.max(axis=1, keepdims=True)
            e = np.exp(s)
            Z = e.sum(axis=1)
            loss = (np.log(Z) - s[rows, y]).mean() + 0.5 * lam * (theta @ theta)
            D = e / Z[:, None]
            D[rows, y] -= 1.0
            D /= N
            dP = np.bincount(flat_p, weights=D.ravel(), minlength=N * P).reshape(N, P)
            dV = np.bincount(
                flat_g, weights=(dP[:, :, None] * gval).ravel(), minlength=N * G
            ).reshape(N, G)
            dW = np.asarray((S.T @ dV).T)
            grad = np.concatenate([dW.ravel(), D.sum(axis=0)]) + lam * theta
            return loss, grad

        res = minimize(
            objective,
            np.zeros(G * Wn + C),
            jac=True,
            method="L-BFGS-B",
            options={"maxiter": self.settings.max_iter},
        )
        self.W = res.x[: G * Wn].reshape(G, Wn)
        self.bias = {t: float(v) for t, v in zip(targets, res.x[G * Wn :], strict=True) if v}
        self._bias_of = ((), np.zeros(0))
        return self

    def log_probs(self, targets: Sequence[str], texts: Sequence[str], obs: Sequence) -> np.ndarray:
        """(N, len(targets)) log p(target | command, pose); rows without a pose or world are
        uniform (log 1/C)."""
        N, C = len(texts), len(targets)
        if not C:
            return np.zeros((N, 0))
        out = np.full((N, C), -math.log(C))
        if not self.features or not N:
            return out
        S, gidx, gval, pmap, has = self._encode(targets, texts, obs)
        if not has.any():
            return out
        if self._bias_of[0] != tuple(targets):
            self._bias_of = (tuple(targets), np.asarray([self.bias.get(t, 0.0) for t in targets]))
        b = self._bias_of[1]
        ps = self._place_scores(self.W, S[has], gidx[has], gval[has])
        s = ps[np.arange(int(has.sum()))[:, None], pmap[has]] + b[None, :]
        s -= s.max(axis=1, keepdims=True)
        out[has] = s - np.log(np.exp(s).sum(axis=1, keepdims=True))
        return out

    # ---------------------------------------------------------- storage

    def to_meta(self) -> dict:
        """Words, features and biases (JSON); the matrix is :attr:`W` (weights file)."""
        return {"words": self.words, "features": self.features, "bias": self.bias}

    @classmethod
    def from_meta(cls, meta: dict, W: np.ndarray) -> ReferringRanker:
        """Rebuild a saved ranker; ValueError when the parts do not fit together."""
        r = cls()
        words, features, bias = meta.get("words"), meta.get("features"), meta.get("bias")
        if not (isinstance(words, list) and isinstance(features, list) and isinstance(bias, dict)):
            raise ValueError("the referring ranker's table needs words, features and bias")
        if W.shape != (len(features), max(len(words), 1)) and W.size:
            raise ValueError(
                f"referring weights have shape {W.shape}, expected ({len(features)}, {len(words)})"
            )
        r.words, r.features = [str(w) for w in words], [str(f) for f in features]
        r.bias = {str(k): float(v) for k, v in bias.items()}
        r.W = np.asarray(W, dtype=np.float64).reshape(len(r.features), max(len(r.words), 1))
        return r


def combine(head_probs: np.ndarray, ref_logp: np.ndarray, head_weight: float, weight: float):
    """The product of the target head and the ranker: softmax(h log p_head + w log p_ref)."""
    s = head_weight * np.log(np.maximum(head_probs, 1e-6)) + weight * ref_logp
    s -= s.max(axis=1, keepdims=True)
    e = np.exp(s)
    return e / e.sum(axis=1, keepdims=True)


# ------------------------------------------------------------------ the parts model's hook

HEAD = "goto.target@0"
"""The head the ranker multiplies: the target of a first-clause goto (the command-time pose is
where that clause starts; a later clause starts wherever the earlier ones end)."""
FILE = "referring.json"
WEIGHTS_FILE = "referring.safetensors"


class ReferringHook:
    """The ranker and its validation-chosen weights, as the parts model uses them."""

    def __init__(self, ranker: ReferringRanker, head_weight: float = 1.0, weight: float = 0.0):
        self.ranker, self.head_weight, self.weight = ranker, float(head_weight), float(weight)
        self.table: dict = {}
        self.fixed: tuple | None = None  # (texts, ranker log-probs) while weights are chosen

    @classmethod
    def fit(cls, values, train_rows, *, C=1.0, threads=0) -> ReferringHook:
        """Fit the ranker on the training rows whose first clause is a goto (targets
        ``values``, the head's vocabulary); weight 0 until :func:`fit_for_parts` chooses it."""
        from threadpoolctl import threadpool_limits

        from asktoact.grounding.models.parts_universe import head_values

        texts, obs, gold = [], [], []
        for r in train_rows:
            target = head_values(r["label"]).get(HEAD)
            if target is not None:
                texts.append(str(r["instruction"]))
                obs.append(r.get("frame"))
                gold.append(target)
        with threadpool_limits(threads if threads > 0 else None):
            ranker = ReferringRanker(RankerSettings(C=C)).fit(values, texts, obs, gold)
        return cls(ranker)

    def apply(self, values, head_probs: np.ndarray, texts, obs) -> np.ndarray:
        """The head's (N, values) probabilities times the ranker's (unchanged at weight 0)."""
        if self.weight == 0.0 and self.head_weight == 1.0:
            return head_probs
        if self.fixed is not None and self.fixed[0] is texts:
            ref = self.fixed[1]
        else:
            ref = self.ranker.log_probs(values, list(texts), list(obs))
        return combine(head_probs, ref, self.head_weight, self.weight)

    def save(self, folder) -> None:
        """``referring.json`` (words, features, biases, weights) and the matrix."""
        import json
        from pathlib import Path

        from safetensors.numpy import save_file

        meta = dict(
            self.ranker.to_meta(),
            head_weight=self.head_weight,
            weight=self.weight,
            selection=self.table,
        )
        Path(folder, FILE).write_text(json.dumps(meta, ensure_ascii=False), encoding="utf-8")
        W = np.ascontiguousarray(self.ranker.W, dtype=np.float32)
        save_file(
            {"W": W if W.size else np.zeros((0, 1), np.float32)}, str(Path(folder, WEIGHTS_FILE))
        )

    @classmethod
    def load(cls, folder) -> ReferringHook:
        """Read a saved hook; ArtifactError naming the file when it is missing or broken."""
        import json
        from pathlib import Path

        from safetensors.numpy import load_file

        from asktoact.errors import ArtifactError
        from asktoact.grounding.models.weights import check_weights_file

        path = Path(folder, FILE)
        try:
            meta = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(meta, dict):
                raise ValueError("not a table")
            n_feat, n_words = len(meta.get("features") or []), len(meta.get("words") or [])
            check_weights_file(Path(folder, WEIGHTS_FILE), {"W": (None, None)})
            W = np.asarray(load_file(str(Path(folder, WEIGHTS_FILE)))["W"], dtype=np.float64)
            if W.size == 0:
                W = np.zeros((n_feat, max(n_words, 1)))
            ranker = ReferringRanker.from_meta(meta, W)
            hook = cls(ranker, float(meta.get("head_weight", 1.0)), float(meta.get("weight", 0.0)))
        except ArtifactError:
            raise
        except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as exc:
            raise ArtifactError(f"{path}: cannot read the referring ranker ({exc})") from None
        hook.table = dict(meta.get("selection") or {})
        return hook


LABEL_GRID = (0.0, 1.0, 2.0)
"""Ranker weights (head weight 1) tried on the parts model's validation labels, each with its
own best label combination (a finer grid costs a combination search per weight)."""


def fit_for_parts(model, train_rows, val_rows) -> ReferringHook | None:
    """The hook of a parts model whose heads and universe are fitted: the ranker over its
    ``goto.target@0`` values, its weight in the product chosen by the whole model's validation
    top-1 (then NLL) over every validation row, each weight with its own best label combination
    (:func:`~asktoact.grounding.models.parts_combination.choose`; the model chooses it again
    after, given the hook); None (and ``referring`` set False) without context or that head."""
    import dataclasses
    import time

    from asktoact.grounding.models.parts_combination import choose

    cfg = model.config
    if not (cfg.referring and cfg.context and HEAD in model.head_classes):
        model.config = dataclasses.replace(cfg, referring=False)
        return None
    start, values = time.perf_counter(), model._index.values[HEAD]
    hook = ReferringHook.fit(values, train_rows, C=cfg.referring_C, threads=cfg.threads)
    val = list(val_rows or [])
    if val:
        texts, obs = [str(r["instruction"]) for r in val], [r.get("frame") for r in val]
        heads = model._head_probs(model._features(texts, obs))
        index = {c: i for i, c in enumerate(model.classes_)}
        gold = np.asarray([index.get(r["label"], -1) for r in val])
        hook.fixed = (texts, hook.ranker.log_probs(values, texts, obs))
        model._referring, best = hook, None
        for w in LABEL_GRID:
            hook.weight = w
            sel = choose(*model._components_from(heads, texts, obs), gold)
            acc, nll = float(sel["val_accuracy"]), float(sel["val_nll"])
            hook.table[str(w)] = (round(acc, 4), round(nll, 4))
            if best is None or (acc, -nll) > best[0]:
                best = ((acc, -nll), w)
        hook.weight, hook.fixed = best[1], None
    if model.log is not None:
        model.log(
            f"parts: referring ranker: {len(hook.ranker.features)} features x "
            f"{len(hook.ranker.words)} words, weight {hook.weight} (validation top-1, "
            f"NLL by weight: {hook.table}), {time.perf_counter() - start:.1f} s"
        )
    return hook
