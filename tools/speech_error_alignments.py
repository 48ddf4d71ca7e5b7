"""Where the recogniser's errors sit in the utterance, off the held-out voices.

docs/design.md §4.48 reports the result. Every command of a grid is recognised with the
shipped recogniser (``speech_commands.recognition_trials`` with its setting only); for each
error, the heard phrase and the phrase actually said are each aligned to the utterance under
the warp the recogniser chose (PocketSphinx's grammar search over that one phrase, after the
priming pass of ``recognition._decode``), and the words' lengths in frames (10 ms) are
compared. Two patterns can be told apart:

* the heard phrase moves the boundaries: a neighbouring word (e.g. "the") stretches over part
  of the colour word, which a duration model of the words would penalise;
* the boundaries stay put (``shift`` of at most a few frames): the acoustic model itself
  prefers the wrong colour word on the same frames, which only a better match of the model to
  the voice (speaker adaptation) could change.

Grids as in ``tools/speech_levers.py``: ``tuning`` (notebook 08's tuning voices and speeds)
and ``development``. The held-out voices are never decoded here.
Usage: ``.venv/bin/python tools/speech_error_alignments.py [tuning|development] [--jobs N]``
(the development grid: about 4 min at 2 jobs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from speech_levers import GRIDS

from nao_fusion.core import colours
from nao_fusion.speech import recognition, synthesis
from nao_fusion.studies import speech_commands as sc


def alignment(pcm: bytes, phrase: str, warp: float) -> list[tuple[str, int, int]]:
    """(word, first frame, last frame) of ``phrase`` aligned to ``pcm`` under ``warp``,
    silences and sentence marks left out."""
    decoder = recognition._decoder(True, warp)
    grammar = f"#JSGF V1.0;\ngrammar one;\npublic <phrase> = {phrase};"
    recognition._decode(decoder, pcm, grammar)
    if decoder.hyp() is None:
        return []
    return [
        (s.word, s.start_frame, s.end_frame)
        for s in decoder.seg()
        if s.word not in ("<s>", "</s>", "<sil>")
    ]


def frames(words, word: str) -> int:
    return next((end - start + 1 for w, start, end in words if w == word), 0)


def colour_span(words, colour_words: set[str]) -> tuple[int, int]:
    return next(((start, end) for w, start, end in words if w in colour_words), (-1, -1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("grid", nargs="?", default="tuning", choices=sorted(GRIDS))
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    voices, speeds = GRIDS[args.grid]
    trials = sc.recognition_trials(
        voices, speeds, settings={sc.OURS: sc.SETTINGS[sc.OURS]}, jobs=args.jobs
    )
    errors = trials[~trials["correct"]]
    print(f"{args.grid} grid: {len(errors)} of {len(trials)} commands heard wrong\n")
    print(
        "| voice | wpm | said | heard | warp | 'the' said / heard | colour word said / heard "
        "| shift |"
    )
    print("|---|---|---|---|---|---|---|---|")
    recogniser = recognition.Recogniser()
    colour_words = set(colours.COLOURS)
    for _, e in errors.iterrows():
        said = e["carrier"].replace("…", e["colour"])
        heard = e["carrier"].replace("…", e["heard"]) if isinstance(e["heard"], str) else None
        rate, samples = synthesis.synthesise(said, e["voice"], int(e["speed_wpm"]))
        pcm = recogniser.decoder_audio(samples, rate)
        true_words = alignment(pcm, said, e["warp"])
        row = f"| {e['voice']} | {e['speed_wpm']} | {said} | {e['heard']} | {e['warp']:g} "
        if heard is None:
            print(row + "| – | – | – |")
            continue
        heard_words = alignment(pcm, heard, e["warp"])
        said_start, said_end = colour_span(true_words, colour_words)
        heard_start, heard_end = colour_span(heard_words, colour_words)
        shift = max(abs(said_start - heard_start), abs(said_end - heard_end))
        print(
            row + f"| {frames(true_words, 'the')} / {frames(heard_words, 'the')} "
            f"| {said_end - said_start + 1} / {heard_end - heard_start + 1} | {shift} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
