"""The episode runner: the one place where grounding, the ask policy and the simulator meet.

One episode::

    command (+ command-time frame) -> classifier p(label | command, frame)
      -> AskToAct.decide (act now, or one question)
      -> answer (oracle | scripted | a person at the keyboard) -> slot value via the grammar
      -> AskToAct.resolve -> final label -> Env.execute -> EpisodeRecord

Scripted evaluation (``ask-to-act run``), the demo and interactive use are this same
:class:`EpisodeRunner` with a different answer source and output. Every episode can be logged to
a Rerun recording through :class:`~asktoact.recording.recorder.Recorder`.
"""

from __future__ import annotations

import re
import time
from collections.abc import Iterable
from dataclasses import dataclass, replace

import numpy as np

from asktoact.acting import execute_label, start_options
from asktoact.episodes import voice
from asktoact.episodes.answer_sources import (  # noqa: F401  (the answer sources, re-exported)
    ANSWER_SOURCES,
    KeyboardAnswers,
    OracleAnswers,
    ScriptedAnswers,
    parse_person_answer,
)
from asktoact.episodes.dialogue import (
    CANCELLED,
    NO_ACTION,
    REJECTED,
    UNANSWERED,
    Answer,
    cannot_reach,
    face_target,
    has_answer,
    meaningless,
    named_target,
    other_part_only,
    refuses,
    rejected_words,
    said_as_read,
    said_before_acting,
    said_for_other_part,
    said_without_answer,
    unknown_description,
    unknown_place,
    unstated_turn_question,
)
from asktoact.episodes.record import EpisodeRecord
from asktoact.grounding.labels import (
    ACTION_VERBS,
    actions_of,
    canonicalize,
    normalize_text,
    split_clauses,
)
from asktoact.grounding.numbers import number_problem
from asktoact.grounding.observations import needs_observations
from asktoact.grounding.parts_view import command_parts
from asktoact.grounding.reader import command_text, not_a_command
from asktoact.grounding.replies import stated_slots
from asktoact.policy.choice import LABEL_SLOT, named_option
from asktoact.sim.config import RESET_SEED
from asktoact.sim.render import RenderUnavailable


@dataclass
class EpisodeSpec:
    """One command to run: what was said, and optionally the gold label, answer and start."""

    instruction: str
    gold_label: str | None = None  # for the oracle and for scoring
    # scripted reply: one text, slot -> text, or the texts of each time the question is asked
    answer: str | dict[str, str] | list[str] | tuple[str, ...] | None = None
    start: str | None = None  # start place or room; None continues from the current pose
    id: str = ""
    heard: dict | None = None  # spoken: what the recogniser heard (asktoact.speech Heard.to_dict)

    def __post_init__(self):
        if not isinstance(self.instruction, str) or not self.instruction.strip():
            raise ValueError("an episode needs a non-empty instruction")


# ---------------------------------------------------------------- results

EpisodeResult = EpisodeRecord  # the runner's older name for the one episode record


# ---------------------------------------------------------------- the runner


@dataclass
class RunnerConfig:
    """How episodes run."""

    seed: int = RESET_SEED  # reset seed of every episode
    use_frames: bool = True  # give the command-time frame to models that read images
    record_frames: bool = True  # log command-time and after-action frames


def _elliptical(clauses: list[str]) -> list[str]:
    """A clause said without its verb takes the one before it ("turn right, then right
    again" -> "turn right", "turn right again"; "go forward two feet and then three more")."""
    out: list[str] = []
    for c in clauses:
        words = c.split()
        if out and words and words[0] not in ACTION_VERBS and not _VERBLESS_OK.match(c):
            verb = out[-1].split()[0]
            if verb in ACTION_VERBS and _ELLIPTICAL.search(c):
                c = f"{verb} {_LEADING_JOINERS.sub('', c)}"
        out.append(c)
    return out


_ELLIPTICAL = re.compile(
    r"^(?:(?:and|then|now|again)\s+)*(?:left|right|forward|back|backward|around|\d|one|two|three"
    r"|four|five|six|seven|eight|nine|ten|another|more)\b"
)
_LEADING_JOINERS = re.compile(r"^(?:(?:and|then|now)\s+)+")
_VERBLESS_OK = re.compile(r"^(?:send|take|image|photo|picture)\b")


class EpisodeRunner:
    """Runs episodes through model -> agent -> answers -> env, logging each to ``recorder``."""

    def __init__(
        self,
        model,
        agent,
        env,
        answers,
        recorder=None,
        config: RunnerConfig | None = None,
        reject=None,
        probe=None,
    ):
        # (OutcomeProbe, world): where the top candidates leave the robot from its pose, for
        # policies that ask only when the outcomes differ (sim/outcomes.py); None: not asked.
        self.probe = probe
        # policy.reject.RejectOption (the live loop's): commands refused as not understood; with
        # it, a command to a place the world does not have ends unresolved instead of elsewhere.
        self.reject = reject
        self.model, self.agent, self.env = model, agent, env
        self.answers, self.recorder = answers, recorder
        self.config = config if config is not None else RunnerConfig()
        self.classes = list(model.classes_)
        self.count = 0
        if recorder is not None:
            recorder.log_env(env)
        self._last_frame: tuple[bytes, np.ndarray] | None = None  # (robot qpos, front frame)

    @property
    def places(self) -> dict[str, list[str]]:
        """The world's place names by kind (room, doorway, object, start), for the robot's
        voice to offer when a command names something the world does not have."""
        if getattr(self, "_places", None) is None:
            from asktoact.sim.landmarks import named_places
            from asktoact.sim.navigation import place_graph

            try:
                self._places = voice.names_by_kind(named_places(place_graph(self.env)).values())
            except (AttributeError, TypeError):  # a stand-in env without a place graph
                self._places = {}
        return self._places

    def _frame(self) -> np.ndarray | None:
        """The front-camera frame; the last one again when the robot has not moved since (an
        after-action frame is the next command's frame: the world is static)."""
        key = np.asarray(self.env.data.qpos).tobytes()
        if self._last_frame is not None and self._last_frame[0] == key:
            return self._last_frame[1]
        try:
            frame = self.env.render("front")
            self._last_frame = (key, frame)
            return frame
        except RenderUnavailable:  # no GL context: text-only episodes still run
            return None

    def _probs(self, text: str, frame: np.ndarray | None) -> np.ndarray:
        images = self._observation(frame)
        return np.asarray(self.model.predict_proba([text], images=images), dtype=np.float64)[0]

    def _observation(self, frame: np.ndarray | None) -> list[dict] | None:
        """What a multimodal or context model reads beside the text (issue 13): the rendered
        command-time frame, the pose and room, and the previous command with the label the robot
        really executed; None for a text model."""
        m = self.model
        if not needs_observations(m):  # uses_images, uses_pose (the parts model) or uses_context
            return None
        image = frame if getattr(m, "uses_images", False) else None
        obs = {"path": None, "image": image, "pose": self.env.pose, "room": self.env.room()}
        if getattr(m, "uses_context", False):
            obs["context"] = dict(getattr(self, "_dialogue", None) or {})
        return [obs]

    def _outcomes(self, probs: np.ndarray):
        """The top-k candidates' outcomes from the robot's pose (None without a probe)."""
        if self.probe is None:
            return None
        from asktoact.policy.ask import Outcomes
        from asktoact.policy.signals import top_k

        probe, world = self.probe
        labels = tuple(self.classes[i] for i in top_k(probs, self.agent.k))
        return Outcomes(labels, probe.groups(world, self.env.pose, labels))

    def _grounding_fields(self, frame: np.ndarray | None) -> dict:
        """Which model grounded the command and which image it read, for the recording."""
        m = self.model
        desc = getattr(m, "modality", None)
        model = f"{getattr(m, 'kind', type(m).__name__)} ({desc() if callable(desc) else 'text'})"
        enc = getattr(getattr(m, "encoder", None), "spec", None)
        model += f", image encoder {enc}" if enc and enc != "none" else ""
        uses = getattr(m, "uses_images", False) and self.config.use_frames
        image = (
            f"command-time front frame {frame.shape[1]}x{frame.shape[0]}"
            if uses and frame is not None
            else "none"
        )
        return {"grounding_model": model, "grounding_image": image}

    def run(self, spec: EpisodeSpec) -> EpisodeRecord:
        """Run one episode and return its result."""
        t = {"start": time.perf_counter()}
        index, self.count = self.count, self.count + 1
        if spec.start is not None:
            self.env.reset(seed=self.config.seed, options=start_options({"start": spec.start}))
        frame = self._frame() if (self.config.use_frames or self.config.record_frames) else None
        # what the person finally meant: self-repairs applied ("turn right, I mean left"), by
        # the one reader of corrections; the record keeps both what was said and what was used
        text = command_text(spec.instruction)
        probs = self._probs(text, frame if self.config.use_frames else None)
        parts = command_parts(
            self.model, text, self._observation(frame if self.config.use_frames else None)
        )
        t["grounding"] = time.perf_counter()
        decision = self.agent.decide(probs, self.classes, text, outcomes=self._outcomes(probs))
        # talk that is no command ("thanks", "what's two plus two", "where is the kitchen?")
        # moves nothing and is answered as talk, before any place or thing it names is read
        talk = self.reject is not None and not_a_command(text) is not None
        if self.reject is not None and not meaningless(text) and not talk:
            # a way to turn the person did not say is asked, never guessed ("rotate 90"), and
            # asked first when the policy would ask another part of the turn ("turn a little":
            # a set or priced policy's "How far should I turn right?" would turn right unasked)
            turn_q = unstated_turn_question(text, decision.top_labels[0])
            asked_slot = getattr(decision.question, "slot", None) if decision.asked else None
            if turn_q is not None and asked_slot != "direction":
                decision = replace(decision, asked=True, question=turn_q, act=None)
        # a goto to a place the world lacks is said so, not refused as not understood ("go into
        # the garage and take a picture": its unknown word is the place's name)
        place = (
            None
            if self.reject is None or meaningless(text) or talk
            else unknown_place(
                text, decision.top_labels[0], self.env, getattr(self.reject, "vocabulary", None)
            )
        )
        # a thing described as the world has it not ("the red chair"), or named as the world
        # has it where the model's top-1 goes elsewhere ("the chair"): said so, or gone to
        thing = (
            None
            if place is not None or self.reject is None or meaningless(text) or talk
            else unknown_description(text, decision.top_labels[0], self.env)
        )
        if (
            place is None
            and thing is None
            and self.reject is not None
            and not meaningless(text)
            and not talk
        ):
            place = named_target(text, decision.top_labels[0], self.env)
            if place is None:  # "face the door": facing names its thing, nothing is left to ask
                place = face_target(text, decision.top_labels[0], self.env)
            if place is None and decision.asked:  # said word for word as the top-1 reads
                place = said_as_read(text, decision.top_labels[0], self.env)
        refused = talk or (
            place is None
            and thing is None
            and (
                meaningless(text) or (self.reject is not None and refuses(self.reject, probs, text))
            )
        )
        compose = None  # (clause labels, the index of the one clause asked about)
        # a compound refused whole whose every clause is understood alone ("walk forward two
        # feet and snap a picture") is composed from its clauses, not refused
        whole_refused = (
            refused and not talk and not meaningless(text) and number_problem(text) is None
        )
        if not (place or thing) and (not refused or whole_refused):
            got = self._clausewise(
                text, frame if self.config.use_frames else None, decision, whole_refused
            )
            if got is not None:
                refused = False
            if isinstance(got, str):
                place = got
            elif got is not None:  # one clause is vague: the question is about that clause
                decision, compose = got[0], got[1:]
        answer = Answer(None, None)
        if decision.asked and not (refused or place or thing):
            answer = choice_answer(decision.question, self.answers.answer(decision.question, spec))
            if answer.unusable:  # words it cannot use ("hmm", "what?"): the question once more
                answer = choice_answer(
                    decision.question, self.answers.answer(decision.question, spec)
                )
        t["answer"] = time.perf_counter()
        final, said, status = self._outcome(
            spec, text, decision, answer, refused, frame, place, thing
        )
        if compose is not None and final != NO_ACTION:  # the clear clauses around the answer
            labels, i = compose
            final = canonicalize(", ".join([*labels[:i], final, *labels[i + 1 :]]))
            said = [said_before_acting(decision.question, answer, final)] if said else said
        tell = getattr(self.answers, "tell", lambda _: None)
        for words in said:
            tell(words)
        t["policy"] = time.perf_counter()
        asked = decision.asked and not (refused or place or thing)  # a question really asked
        speech = getattr(self.answers, "drain_speech", list)()  # spoken demo, --speak
        self._log_before(index, spec, decision, answer, final, frame, asked, said, speech, parts)
        t["log_before"] = time.perf_counter()
        executed = execute_label(self.env, final)  # NO_ACTION holds still: nothing moves
        self._dialogue = {"prev_instruction": text, "prev_label": final}
        t["execute"] = time.perf_counter()
        result = self._result(index, spec, decision, answer, final, executed)
        result.grounded_text = text if text != spec.instruction else None
        result.parts = parts
        result.status = status or result.status
        if status is None:  # what it did, and how it ended: said after every episode it ran
            said = [*said, voice.report(final, result.status, executed.to_dict(), self.places)]
            tell(said[-1])
        result.said = said
        if not asked:  # nothing was asked: the command itself settled the episode
            result.asked, result.question = False, None
        self._log_after(result, executed, self._grounding_fields(frame))
        t["end"] = time.perf_counter()
        result.seconds = _stage_seconds(t)
        return result

    def _clausewise(self, text: str, frame, decision, whole_refused: bool = False):
        """A command of two or three clauses, each grounded on its own, when the whole
        command's grounding would ask or drops a clause: the composed label when every clause
        is clear enough to act on ("turn left ninety then go forward 4 feet"); (the vague
        clause's decision, the clause labels, its index) when exactly one clause needs a
        question ("turn around and go forward a bit": how far); else None. A label space holds
        few of the compounds people say, but its single clauses compose them. With
        ``whole_refused`` (the reject option refused the whole command) every clause must be
        understood on its own, and the composition is used whatever the whole one read."""
        clauses = _elliptical(split_clauses(normalize_text(text)))
        if not 2 <= len(clauses) <= 3:
            return None
        labels, asked = [], []
        for i, clause in enumerate(clauses):
            probs = self._probs(clause, frame)
            if whole_refused and refuses(self.reject, probs, clause):
                return None
            d = self.agent.decide(probs, self.classes, clause)
            if not d.top_labels:
                return None
            if d.asked:
                asked.append((i, d))
            labels.append(d.top_labels[0])
        if any(a.kind in ("unparsed", "cancel", "stop") for x in labels for a in actions_of(x)):
            return None
        if len(asked) == 1 and (decision.asked or whole_refused) and asked[0][1].question:
            i, d = asked[0]
            if len(actions_of(labels[i])) == 1:  # the clause is one action: the answer fills it
                return d, labels, i
        if asked:
            return None
        composed = canonicalize(", ".join(labels))
        acts = actions_of(composed)
        if any(a.kind in ("unparsed", "cancel", "stop") for a in acts):
            return None
        if (
            not whole_refused
            and not decision.asked
            and len(actions_of(decision.top_labels[0])) >= len(acts)
        ):
            return None  # the whole command's grounding has every clause
        return composed

    def run_all(self, specs: Iterable[EpisodeSpec], on_result=None) -> list[EpisodeRecord]:
        """Run episodes in order; ``on_result(result)`` is called after each."""
        results = []
        for spec in specs:
            results.append(self.run(spec))
            if on_result is not None:
                on_result(results[-1])
        return results

    def _outcome(
        self, spec, text, decision, answer, refused, frame, place=None, thing=None
    ) -> tuple:
        """(final label, what the robot says, a status that replaces the executor's or None):
        a refused command and a called-off answer do nothing; a command to a place the world
        does not have is tried as said (it ends ``unresolved`` with the reason)."""
        if refused:
            return NO_ACTION, [rejected_words(spec.instruction)], REJECTED
        if thing is not None:  # described as the world has it not: nothing moves
            acts = actions_of(text)
            facing = bool(acts) and acts[0].kind == "face"
            return NO_ACTION, [voice.unknown_thing(thing, self.places, facing)], "unresolved"
        if place is not None:  # said after it, from the resolver's reason (voice.report)
            return place, [], None
        if decision.asked and answer.cancel:
            return NO_ACTION, [said_before_acting(decision.question, answer, NO_ACTION)], CANCELLED
        if decision.asked and not has_answer(answer):  # no motion on a guess it asked about
            return NO_ACTION, [said_without_answer(answer)], UNANSWERED
        said_slots = stated_slots(text)
        other = other_part_only(decision.question, answer, said_slots) if decision.asked else None
        if other is not None:  # it answered another part: the asked one would be a guess
            return NO_ACTION, [said_for_other_part(other)], UNANSWERED
        resolution = self.agent.resolve(
            decision,
            answer.value,
            slots=answer.slots or None,
            rerun=lambda text: self._probs(text, frame),
            command=getattr(answer, "command", None),
        )
        if not decision.asked:
            return resolution.final, [], None
        if cannot_reach(resolution.final, self.env):  # never "I'll go" where it cannot
            return resolution.final, [], None  # the report says it does not know the place
        said = said_before_acting(decision.question, answer, resolution.final, stated_slots(text))
        return resolution.final, [said], None

    # ------------------------------------------------------------ logging and records
    def _log_before(
        self, index, spec, decision, answer, final, frame, asked, said, speech=(), parts=None
    ) -> None:
        rec = self.recorder
        if rec is None:
            return
        rec.begin_episode(
            index,
            spec.instruction,
            frame if self.config.record_frames else None,
            pose=self.env.pose,
            episode_id=spec.id,
            state=np.array(self.env.data.qpos),
        )
        rec.log_candidates(
            decision.top_labels, decision.top_probs, decision.margin, decision.entropy, self._tau()
        )
        if parts is not None:  # a parts model: each part's top values beside the candidates
            rec.log_parts(parts)
        q = decision.question if asked else None
        rec.log_decision(asked, q.text if q else None, q.slot if q else None)
        if asked:
            rec.log_answer(answer.text, answer.value, bool(answer.cancel))
        for event in speech:  # what was heard and said aloud (asktoact.speech.spoken)
            samples = event.audio.samples if event.audio is not None else None
            rate = event.audio.rate if event.audio is not None else 16000
            rec.log_speech(event.who, event.text, event.confidence, samples, rate, event.role)
        rec.log_action(final, said)

    def _log_after(self, result: EpisodeRecord, executed, grounding: dict | None = None) -> None:
        if self.recorder is None:
            return
        # the samples as the env took them (a list of its own): rounding them for JSON is work
        # the recording does not need
        record = {**executed.to_dict(), "trajectory": executed.trajectory}
        if self.config.record_frames and getattr(self.recorder, "after_frames", None):
            # rendered off this thread, or the next command's frame when nothing moves between
            state = np.array(self.env.data.qpos)
            duration = self.recorder.log_execution(record, None, state=state)
        else:
            after = self._frame() if self.config.record_frames else None
            duration = self.recorder.log_execution(record, after, render=self.env.render)
        # grounding_model / grounding_image pass through as named values of the episode record
        self.recorder.end_episode({**result.to_dict(), **(grounding or {})}, duration)

    def _tau(self) -> float:
        return float(getattr(self.agent.policy, "tau", float("nan")))

    def _result(self, index, spec, decision, answer, final, executed) -> EpisodeRecord:
        gold = spec.gold_label
        return EpisodeRecord(
            index=index,
            id=spec.id or str(index),
            instruction=spec.instruction,
            gold_label=gold,
            top_labels=list(decision.top_labels),
            top_probs=[float(p) for p in decision.top_probs],
            margin=float(decision.margin),
            entropy=float(decision.entropy),
            tau=self._tau(),
            confidence=float(decision.confidence),
            asked=bool(decision.asked),
            question=decision.question.to_dict() if decision.question else None,
            answer_text=answer.text,
            answer_value=answer.value,
            final_label=final,
            answer_slots=dict(answer.slots),
            correct=None if gold is None else canonicalize(final) == canonicalize(gold),
            status=executed.status,
            start_pose=dict(executed.start_pose),
            end_pose=dict(executed.end_pose),
            sim_seconds=float(executed.sim_seconds),
        )


def choice_answer(question, answer: Answer) -> Answer:
    """A reply to a choice between labels: its value is the option it names (by name, position
    or a slot value only that option has), else None (no usable answer)."""
    if question is None or question.slot != LABEL_SLOT or answer.cancel:
        return answer
    from dataclasses import replace

    return replace(answer, value=named_option(question, answer.value, answer.slots))


def _stage_seconds(t: dict) -> dict:
    """Wall seconds per stage from the stage timestamps."""
    keys = list(t)
    out = {k: round(t[k] - t[p], 6) for p, k in zip(keys, keys[1:], strict=False) if k != "end"}
    out["log_after"] = round(t["end"] - t["execute"], 6)
    out["logging"] = round(out.get("log_before", 0.0) + out["log_after"], 6)
    out["total"] = round(t["end"] - t["start"], 6)
    return out


def specs_from_rows(rows: Iterable[dict], start: str | None = None) -> list[EpisodeSpec]:
    """Episodes from dataset rows (instruction, gold label; the commander's answer when given)."""
    out = []
    for row in rows:
        answer = row.get("commander_answer") or None
        out.append(
            EpisodeSpec(row["instruction"], row.get("label"), answer, start, str(row.get("id", "")))
        )
    return out
