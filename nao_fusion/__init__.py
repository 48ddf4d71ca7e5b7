"""nao-fusion: reproduce, teach and extend T. L. Nguyen's 2017 thesis.

*Multi-sensor information fusion for the NAO humanoid robot* (Université Grenoble Alpes,
2017, HAL tel-01662492). Subpackages are imported on demand so that ``import nao_fusion``
stays cheap: ``from nao_fusion import belief, colours, fuzzy, threshold, masses``.
"""

__version__ = "0.1.0"
