"""Speech: the spoken command (PocketSphinx over a grammar) and the spoken answer (espeak-ng).

Audio files in and out (:mod:`nao_fusion.speech.audio`), synthesis
(:mod:`nao_fusion.speech.synthesis`) and recognition (:mod:`nao_fusion.speech.recognition`);
thesis Appendix B.1 (title only), docs/design.md §4.33.
"""
