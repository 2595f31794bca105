"""``ask-to-act eval``: the offline Ask-to-Act evaluation of one model (``eval-report`` combines
several runs). The selected operating point's metrics go to stdout as JSON, notes to stderr."""

from __future__ import annotations

import argparse
import json

from asktoact.base import AskToActError
from asktoact.cli.args import check_output, nonneg_float, positive_int, seed_int
from asktoact.policy.ask import ASK_POLICIES, DEFAULT_LAMBDA
from asktoact.policy.mechanisms import MECHANISMS
from asktoact.policy.questions import PROTOCOLS

SUMMARY_KEYS = ("tau", "accuracy", "always_act_accuracy", "qe", "answerable_at5", "wasted_at5",
                "ambiguity_at5", "auroc", "auprc", "learned_auroc", "learned_auprc")  # fmt: skip


def register(subparsers) -> None:
    """Add ``eval``."""
    p = subparsers.add_parser("eval", help="offline Ask-to-Act evaluation (Tables II-IV, Fig. 2)")
    p.add_argument("--model", required=True, metavar="DIR", help="a trained model folder")
    p.add_argument("--data", default="embedded", help="a dataset folder, or 'embedded' (default)")
    p.add_argument("--split", default="test", help="the split reported once (default test)")
    p.add_argument("--mechanism", choices=MECHANISMS, default="prune")
    p.add_argument("--policy", choices=tuple(ASK_POLICIES), default="threshold")
    p.add_argument("--lambda", dest="lam", type=nonneg_float, default=DEFAULT_LAMBDA,
                   help="interaction penalty in J = Acc - lambda * Q/E (default 0.02)")  # fmt: skip
    p.add_argument("--k", type=positive_int, default=5, help="top-k candidates (default 5)")
    p.add_argument("--question-map", default=None, metavar="FILE",
                   help="reuse the question map of a policy.json (default: mine on validation)")  # fmt: skip
    p.add_argument("--seed", type=seed_int, default=42)
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the report files")
    q = p.add_argument_group("questions and answers")
    q.add_argument("--protocol", choices=PROTOCOLS, default="paper",
                   help="paper (default): the paper's six question types, a target only as a "
                   "closed choice; open-target: target as an open slot (our extension)")  # fmt: skip
    q.add_argument("--answers", choices=("oracle", "scout"), default="oracle",
                   help="oracle (default), or scout: the SCOUT commanders' real replies on the "
                   "rows where the wizard asked (reported beside the oracle on the same rows)")  # fmt: skip
    q.add_argument("--epsilon", type=float, default=0.0, help="noisy oracle: P(wrong answer)")
    q.add_argument("--delta", type=float, default=0.0, help="noisy oracle: P(no answer)")
    q.add_argument("--noise-seed", type=int, default=0, help="noisy oracle seed (default 0)")
    p.set_defaults(func=run_eval)


def run_eval(args: argparse.Namespace) -> int:
    """Run one evaluation and print the selected operating point's metrics."""
    from asktoact.episodes.evaluation import EvalConfig, evaluate

    if args.lam < 0:
        raise AskToActError("--lambda must be >= 0")
    check_output(args.out, folder=True)
    cfg = EvalConfig(model=args.model, data=args.data, split=args.split, mechanism=args.mechanism,
                     policy=args.policy, lam=args.lam, k=args.k, question_map=args.question_map,
                     seed=args.seed, protocol=args.protocol, epsilon=args.epsilon,
                     delta=args.delta, noise_seed=args.noise_seed)  # fmt: skip
    if args.answers == "scout":
        from asktoact.episodes.scout_answers import evaluate_scout_answers

        print(json.dumps(evaluate_scout_answers(cfg, args.out)["summary"], indent=2))
        print(f"wrote {args.out}/scout_episodes.jsonl and scout_answers.json")
        return 0
    metrics = evaluate(cfg, args.out)
    print(json.dumps({k: metrics.get(k) for k in SUMMARY_KEYS}, indent=2))
    for note in metrics.get("notes", []):
        print(f"note: {note}")
    print(f"wrote {args.out}/episodes.jsonl, metrics.json, policy.json, tables.md, fig2.png")
    return 0
