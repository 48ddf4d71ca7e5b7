"""Speech: the spoken command (PocketSphinx over a grammar) and the spoken answer (espeak-ng).

Audio files in and out (:mod:`nao_fusion.speech.audio`), synthesis
(:mod:`nao_fusion.speech.synthesis`), recognition (:mod:`nao_fusion.speech.recognition`) and
speaker adaptation of its acoustic model (:mod:`nao_fusion.speech.adaptation`); thesis
Appendix B.1 (title only), docs/design.md §4.33 and §4.56.
"""
