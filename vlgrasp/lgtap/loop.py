"""LG-TAP (its Fig. 3) and its baselines as resolvers: `(utterance, observation) → grounding`.

**LG-TAP**: LGP names the detectors the utterance needs and GCI its grounding constraints;
the perception (PRCP) tracks the last `WINDOW0` seconds before the utterance with only those
detectors, *backwards* from the utterance time; NLU grounds the utterance in the tracks'
world and GCC checks the answer.  While the check fails the window grows backwards
(`window_schedule`: doubling from 10 s while the step is at most a sixth of the history, then
steps of a sixth — 10, 20, 40, 70, 100, 130, 160, 180 s for a 180 s history) and only the
frames newly included are perceived — the same tracker continues into the past.  EGU keeps
each factor's world-independent atoms between iterations (`spaces.Context.cache`).

**Exhaustive**: every detector, the whole history tracked forwards as it streamed, NLU over the
full world, no loop.  **Exhaustive + SSP**: the same, with the world's objects pruned after
perception to the types the sentence names (and containers it names), before NLU.

An ordinal or superlative ("the second cup from the left", "the first cylinder that was
moved", "the closest to the bowl") is taken out of the sentence first (`selection`): the DCGs
ground the rest, and the one object it picks among their answer is computed from the tracks.

Every resolver answers with `object_ids` (track ids of the world it grounded in), `objects`
(their type, colour and position), `confidence`, `confident` (a non-empty answer that meets
its constraints at `refusal.THRESHOLD` or above), `constraints`, `satisfied`, `window`,
`iterations`, `world_objects`, `frames_perceived`, `frames_skipped`, `ms` (perception,
grounding, total) and `lexicon` ({word: path} for each word the lexicon read through WordNet,
an inflection or a misspelling, e.g. ``{"carton": "type:box (hypernym: carton → box)"}``; the
confidence is multiplied by the least confidence of those readings).  An empty answer is a
refusal (`refusal`): `object_ids` empty, `confident` false, `confidence`
`refusal.REFUSED_CONFIDENCE`, and `refusal` one sentence saying why ("I do not see a banana
here").  A refusal the words decide (a type the episode's detectors do not
know, a noun that is no catalogue type, an unknown word) comes before any perception.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from vlgrasp.lgtap import refusal as refuse
from vlgrasp.lgtap import relations as rel
from vlgrasp.lgtap.constraints import check, grammatical, readable
from vlgrasp.lgtap.episodes.reader import Episode
from vlgrasp.lgtap.episodes.recorder import CLASSES
from vlgrasp.lgtap.language.graph import HEAD, lexicon_report
from vlgrasp.lgtap.language.models import Models
from vlgrasp.lgtap.language.spaces import Context
from vlgrasp.lgtap.perception.lifting import DepthPerception
from vlgrasp.lgtap.perception.tracking import Tracker
from vlgrasp.lgtap.selection import Selection, pick_ids, plan

WINDOW0 = 10.0  # s: the first window before the utterance
GROWTH = 2.0  # each extension doubles the window ...
STEPS = 6  # ... until the step would exceed 1/STEPS of the history: then steps of that size


def window_schedule(history_s: float, window0: float = WINDOW0, growth: float = GROWTH,
                    steps: int | None = STEPS) -> list[float]:
    """The widths (s) the loop tries, ascending, the last one the whole `history_s`.

    Doubling finds a short lag in few iterations, but its last window can be twice the lag
    needs, and every frame of it is perceived: lags in one octave cost the same.  So the
    growth is geometric only while its step is at most `history_s / steps`, then linear in
    steps of that size, bounding the overshoot to 1/`steps` of the history at the price of at
    most `steps` more iterations (each a grounding, cheap beside perception).  `steps=None`:
    doubling all the way (10, 20, 40, 80, 160 s, ..., then the history)."""
    if history_s <= 0 or window0 <= 0 or growth <= 1:
        raise ValueError(f"window_schedule: needs history_s > 0, window0 > 0, growth > 1; "
                         f"got {history_s}, {window0}, {growth}")
    cap = np.inf if steps is None else history_s / steps
    widths, width = [], window0
    while width < history_s:
        widths.append(width)
        width = width + min(width * (growth - 1.0), max(cap, window0))
    return [*widths, history_s]


@dataclass(frozen=True)
class EpisodeObservation:
    """What a temporal resolver sees: the recorded episode and the utterance time (s)."""

    episode: Episode
    time: float | None = None


class Perceiver:
    """Runs the perception over chosen frames of an episode with a set of detectors."""

    def __init__(self, episode: Episode, classes: tuple[str, ...] | None):
        cam = episode.camera
        self.episode = episode
        self.classes = None if classes is None else frozenset(classes)
        self.depth = DepthPerception(cam.K_array(), cam.T_array(), cam.width, cam.height)
        self.tracker = Tracker()
        self.frames = self.skipped = 0
        self.seconds = 0.0

    def perceive(self, indices) -> None:
        t0 = time.perf_counter()
        ep = self.episode
        for i in indices:
            depth = ep.frame_depth(i)
            if depth is None:
                self.skipped += 1
                continue
            obs = self.depth.observe(depth, ep.detections[i], self.classes)
            self.tracker.step(float(ep.times[i]), obs)
            self.frames += 1
        self.seconds += time.perf_counter() - t0

    def world(self, t: float):
        return self.tracker.world(t, self.episode.camera)


def histories_of(world) -> list[rel.History]:
    return [rel.History.from_samples(o.id, o.type, o.color, o.extent, o.extras["history"])
            for o in world.objects]


def _answer(models: Models, text: str, histories, cache, sel: Selection | None = None
            ) -> tuple[list[str], float]:
    """NLU's head objects and its confidence, times the confidence of the lexicon's readings
    of the words the corpora never used (a WordNet path or a misspelling is a guess) and of
    the selection's word ("closest": the superlative of "close")."""
    ctx = Context(histories, cache)
    result = models.nlu.infer(text, ctx)
    ids = [s[4:] for s in result.symbols.get(HEAD, ()) if s.startswith("obj:")]
    _, read = lexicon_report(text, models.nlu.known_words)
    return ids, result.confidence * read * (sel.confidence if sel is not None else 1.0)


def _read(models: Models, text: str, sel: Selection | None = None) -> dict:
    """The output's `lexicon`: {word as said: the lexicon's path} for every word read through
    WordNet, an inflection or a misspelling ({} when there is none)."""
    try:
        out = dict(lexicon_report(text, models.nlu.known_words)[0])
    except ValueError:  # an empty utterance: nothing was read
        return {}
    if sel is not None and "(lexicon)" not in sel.path:
        out[sel.word] = sel.path
    return out


def _constraints(models: Models, text: str, sel: Selection | None = None) -> list[str]:
    """GCI's symbols with the sentence's grammar applied (`constraints.grammatical`); with a
    selection ("the second cup ...") the count is the selection's, not the candidates', and
    an order by first moves needs the whole history."""
    result = models.gci.infer(text)
    out = grammatical({s for syms in result.symbols.values() for s in syms},
                      models.gci.phrases(text))
    if sel is not None:
        out = [s for s in out if not s.startswith("con:count:")]
        if sel.needs_full_history:
            out = sorted({*out, "con:span:full"})
    return out


def _classes(ep: Episode) -> tuple[str, ...]:
    return ep.classes or CLASSES


def _refusal(models: Models, text: str, ids, histories) -> str | None:
    """Why the answer is refused after grounding, or None (see `refusal`)."""
    reason = refuse.after_perception(text, models.nlu.phrases(text), histories)
    if reason is None and not ids:
        reason = refuse.empty_answer(text)
    return reason


def _detectors(models: Models, text: str, sel: Selection | None = None) -> tuple[str, ...]:
    """LGP's detectors, and those of a selection's landmark ("closest to the bowl")."""
    result = models.lgp.infer(text)
    named = {s[4:] for syms in result.symbols.values() for s in syms}
    if sel is not None:
        named |= set(sel.landmark) & set(CLASSES)
    return tuple(sorted(named))


def _output(name, ids, confidence, constraints, ok, window, iterations, histories,
            perceiver, t_start, grounding_s, extra=None, refusal=None) -> dict:
    """The answer dict (the module's keys); a `refusal` sentence empties it."""
    by_id = {h.id: h for h in histories}
    if refusal is not None:
        ids, confidence, ok = [], refuse.REFUSED_CONFIDENCE, False
    total = (time.perf_counter() - t_start) * 1000.0
    confident = bool(ids) and bool(ok) and confidence >= refuse.THRESHOLD
    out = {"resolver": name, "object_ids": ids,
           "objects": [{"id": i, "type": by_id[i].type, "color": by_id[i].color,
                        "position": [round(float(v), 4) for v in by_id[i].now]}
                       for i in ids if i in by_id],
           "confidence": round(float(confidence), 4), "confident": confident,
           "constraints": readable(constraints),
           "satisfied": bool(ok), "window": [round(window[0], 3), round(window[1], 3)],
           "iterations": iterations, "world_objects": len(histories),
           "world_span_s": round(float(np.mean([h.times[-1] - h.times[0] for h in histories]))
                                 if histories else 0.0, 3),
           "frames_perceived": perceiver.frames, "frames_skipped": perceiver.skipped,
           "skipped_detection_lines": len(perceiver.episode.skipped_lines),
           "ms": {"perception": round(perceiver.seconds * 1000.0, 3),
                  "grounding": round(grounding_s * 1000.0, 3), "total": round(total, 3)}}
    out.update(extra or {})
    if refusal is not None:
        out["refusal"] = refusal
    return out


class LGTAP:
    """The closed loop (see the module); `use_lgp` / `use_egu` switch the ablation's parts."""

    name = "lgtap"

    def __init__(self, models: Models, use_lgp: bool = True, use_egu: bool = True,
                 window0: float = WINDOW0, growth: float = GROWTH, steps: int | None = STEPS):
        self.models, self.use_lgp, self.use_egu = models, use_lgp, use_egu
        self.window0, self.growth, self.steps = window0, growth, steps

    def __call__(self, utterance: str, observation: EpisodeObservation) -> dict:
        t_start = time.perf_counter()
        ep = observation.episode
        t = ep.check_time(observation.time)
        g0 = time.perf_counter()
        text, sel = plan(utterance)
        detectors = _detectors(self.models, text, sel) if self.use_lgp else ep.classes
        constraints = _constraints(self.models, text, sel)
        said = refuse.before_perception(text, self.models.nlu.known_words, _classes(ep))
        read = _read(self.models, utterance, sel)
        grounding_s = time.perf_counter() - g0
        perceiver = Perceiver(ep, detectors)
        if said is not None:  # the words decide: nothing to perceive
            return _output(self.name, [], 0.0, constraints, False, (t, t), 0, [], perceiver,
                           t_start, grounding_s, {"detectors": list(detectors),
                                                  "unsatisfied": [], "lexicon": read}, said)
        cache = {} if self.use_egu else None
        last = ep.frame_index(t)
        done_from = last + 1  # frames [done_from, last] are perceived
        schedule = window_schedule(max(t - ep.t0, 1e-6), self.window0, self.growth,
                                   self.steps)
        iterations = 0
        for width in schedule:
            iterations += 1
            t0 = max(ep.t0, t - width)
            first = int(np.searchsorted(ep.times, t0 - 1e-9))
            perceiver.perceive(range(done_from - 1, first - 1, -1))
            done_from = min(done_from, first)
            g0 = time.perf_counter()
            histories = histories_of(perceiver.world(t))
            ids, confidence = _answer(self.models, text, histories, cache, sel)
            ids = pick_ids(sel, ids, histories)
            result = check(constraints, ids, {h.id: h for h in histories},
                           (float(ep.times[first]), t), ep.t0)
            grounding_s += time.perf_counter() - g0
            if result.satisfied or first == 0:
                break
        return _output(self.name, ids, confidence, constraints, result.satisfied,
                       (float(ep.times[first]), t), iterations, histories, perceiver, t_start,
                       grounding_s, {"detectors": list(detectors),
                                     "unsatisfied": list(result.failed), "lexicon": read},
                       _refusal(self.models, text, ids, histories))


class Exhaustive:
    """Every detector over the whole history, NLU once; `ssp` prunes by the sentence's types.

    `reuse_perception`: the exhaustive perception does not depend on the utterance (it tracked
    the stream before anyone spoke), so a study may run it once per episode and utterance
    time; each answer still reports that run's measured perception time and adds it to its
    total, exactly as a fresh run would."""

    def __init__(self, models: Models, ssp: bool = False, reuse_perception: bool = False):
        self.models, self.ssp = models, ssp
        self.name = "exhaustive-ssp" if ssp else "exhaustive"
        self._perceived = {} if reuse_perception else None

    def share_perception(self, other: Exhaustive) -> None:
        """Reuse `other`'s perception runs (the same detectors over the same frames)."""
        self._perceived = other._perceived = (other._perceived if other._perceived is not None
                                              else {})

    def _perceive(self, ep: Episode, t: float) -> Perceiver:
        key = (str(ep.folder), ep.frame_index(t))
        if self._perceived is not None and key in self._perceived:
            return self._perceived[key]
        perceiver = Perceiver(ep, None)
        perceiver.perceive(range(0, ep.frame_index(t) + 1))
        if self._perceived is not None:
            self._perceived.clear()  # one episode at a time
            self._perceived[key] = perceiver
        return perceiver

    def __call__(self, utterance: str, observation: EpisodeObservation) -> dict:
        ep = observation.episode
        t = ep.check_time(observation.time)
        text, sel = plan(utterance)
        said = refuse.before_perception(text, self.models.nlu.known_words, _classes(ep))
        read = _read(self.models, utterance, sel)
        if said is not None:  # the words decide: nothing to perceive
            t_start = time.perf_counter()
            return _output(self.name, [], 0.0, _constraints(self.models, text, sel), False,
                           (ep.t0, t), 0, [], Perceiver(ep, None), t_start, 0.0,
                           {"unsatisfied": [], "lexicon": read}, said)
        perceiver = self._perceive(ep, t)
        # the total charges the perception's measured time, reused or not
        t_start = time.perf_counter() - perceiver.seconds
        g0 = time.perf_counter()
        histories = histories_of(perceiver.world(t))
        if self.ssp:
            named = {ty for p in self.models.nlu.phrases(text).values() for ty in p.types()}
            named |= set(sel.landmark) if sel is not None else set()
            histories = [h for h in histories if h.type in named]
        constraints = _constraints(self.models, text, sel)
        ids, confidence = _answer(self.models, text, histories, None, sel)
        ids = pick_ids(sel, ids, histories)
        result = check(constraints, ids, {h.id: h for h in histories}, (ep.t0, t), ep.t0)
        grounding_s = time.perf_counter() - g0
        return _output(self.name, ids, confidence, constraints, result.satisfied, (ep.t0, t),
                       1, histories, perceiver, t_start, grounding_s,
                       {"unsatisfied": list(result.failed), "lexicon": read},
                       _refusal(self.models, text, ids, histories))


# The registry's factories (`vlgrasp.resolvers`: lgtap, exhaustive, exhaustive-ssp); without
# `models` they train or load the shipped ones (`language.models.build_models`).
def lgtap_resolver(models: Models | None = None, use_lgp: bool = True, use_egu: bool = True,
                   window0: float = WINDOW0, growth: float = GROWTH,
                   steps: int | None = STEPS) -> LGTAP:
    """``lgtap``: the closed loop (its ablations as `LGTAP` takes them)."""
    return LGTAP(_models(models), use_lgp=use_lgp, use_egu=use_egu, window0=window0,
                 growth=growth, steps=steps)


def exhaustive_resolver(models: Models | None = None,
                        reuse_perception: bool = False) -> Exhaustive:
    """``exhaustive``: every detector over the whole history."""
    return Exhaustive(_models(models), reuse_perception=reuse_perception)


def exhaustive_ssp_resolver(models: Models | None = None,
                            reuse_perception: bool = False) -> Exhaustive:
    """``exhaustive-ssp``: the same, the world pruned to the sentence's types."""
    return Exhaustive(_models(models), ssp=True, reuse_perception=reuse_perception)


def _models(models: Models | None) -> Models:
    if models is None:
        from vlgrasp.lgtap.language.models import build_models
        models = build_models()
    return models
