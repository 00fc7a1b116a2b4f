"""Designers (:mod:`ffgen.designers`): controller kinds whose design uses the analysis.

The LQG feedback (Section 3.2), the adaptive feedforward and the choice of ``--auto``: each
designs a controller from a plant by way of the evidence :mod:`ffgen.analysis` computes (the
ZOH-sampled plant, the input-noise model, simulated signals), so this layer sits above the
analysis and below the code generators. The names below load their module on first use.

Feedback
--------
   design_lqg            -- the LQG feedback of a plant (Section 3.2)
   LQGController         -- a discrete LQG compensator on the tracking error
   DEFAULT_WEIGHTS       -- the LQG's default weights and noise intensities

Adaptive feedforward
--------------------
   design_adaptive       -- an adaptive derivative-form feedforward of an all-pole plant
   AdaptiveFeedforward   -- the adaptive design and its tuning

The choice of --auto
--------------------
   choose_design         -- the candidate with the least predicted tracking error
   candidates            -- every candidate choose_design weighs
   Choice                -- the chosen controller and one row per candidate
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "lqg": ("design_lqg", "LQGController", "DEFAULT_WEIGHTS"),
        "adaptive": ("design_adaptive", "AdaptiveFeedforward"),
        "selection": ("choose_design", "candidates", "Choice"),
    },
)
