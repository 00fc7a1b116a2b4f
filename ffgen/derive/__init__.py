"""Derivation (:mod:`ffgen.derive`): from a plant model to a discrete feedforward controller.

Plant -> inverse and split (Eqs. 12-13, ZPETC, low-pass) -> stencils -> discretization ->
closed forms -> :class:`DiscreteFeedforward`. Everything here is exact (SymPy, Fractions) until
the last rounding to double. The design itself is :func:`ffgen.design` (the module
:mod:`ffgen.derive.design`, which runs the others). The names below load their module on first
use, so ``from ffgen.derive import Plant`` does not load SymPy.

Models
------
   Plant                 -- continuous transfer function G(s) = N(s)/D(s), exact coefficients
   as_plant              -- a Plant from a name, a model string, (num, den) or an LTI object
   parse_model           -- model string -> exact (num, den), descending powers of s
   format_model          -- exact coefficients -> a model string parse_model reads back
   BUILTIN_MODELS        -- the paper's models by name: model string and source
   builtin_names         -- the names of the built-in models
   builtin_model         -- (name, model string, source) of a built-in model
   is_builtin            -- whether a name is a built-in model

Controllers
-----------
   DiscreteFeedforward   -- causal controller G_FF(z) = B(z^-1)/A(z^-1) with its closed forms
   SourcedFeedforward    -- controller u = sum_i G_i(z) x^(i) on x and given derivatives
   design_sources        -- the inverse of an all-pole plant on x .. x^(given), BDM beyond
   INPUT_NAMES           -- names of the inputs x, x', x'', x'''

Multi-actuator controllers
--------------------------
   MimoPlant             -- a p x p transfer matrix with exact entries (maRTHS built in)
   as_mimo_plant         -- a MimoPlant from strings, coefficients, zpk or a state space
   mimo_builtin_names    -- the names of the built-in MIMO plants
   MimoInverse           -- G^-1 = adj(G)/det(G) over one denominator, transmission zeros
   MimoFeedforward       -- the discrete p x p feedforward, one SISO design per entry
   design_mimo           -- the full or decentralized MIMO feedforward of a plant
   CouplingReport        -- sigma_max(I - G H) and per-channel errors over a band
   coupling_report       -- the coupling report of a MIMO design

Design choices
--------------
   METHODS               -- how the improper inverse is made causal (bdm, cdm, lowpass, proper)
   DISCRETIZATIONS       -- how the proper parts are discretized (tustin, matched)
   MAX_ACCURACY          -- highest BDM accuracy order a design accepts
   MAX_GIVEN             -- highest derivative an integrator may provide

Stencils
--------
   Stencil               -- weights on x_{i+offset}, to be divided by dt^derivative
   stencil               -- the BDM or CDM stencil of a derivative
   bdm_stencil           -- backward-difference stencil with error O(dt^accuracy) (Table 1)
   cdm_stencil           -- central-difference stencil with linear acceleration extrapolation

Inverse and discretization
--------------------------
   Target                -- the continuous controller num(s)/den(s), ascending powers of s
   continuous_target     -- the continuous controller a discrete design approximates
   Split                 -- proper part plus derivative terms of an improper inverse (Eq. 12)
   split_improper        -- Eq. 12: split an improper num/den
   polynomial_roots      -- roots of an exact polynomial, with multiplicities
   Discretized           -- discrete b, a and the stencils used
   tustin_constant       -- c in s = c (1 - w)/(1 + w), with optional prewarping

Frequency response
------------------
   continuous_response   -- N(j 2 pi f)/D(j 2 pi f)
   discrete_response     -- B(e^{-j w dt})/A(e^{-j w dt})
   state_space_response  -- C (zI - A)^-1 B + D of a discrete state space

Exact arithmetic and names
--------------------------
   to_rational           -- an exact number as a SymPy Rational
   to_fraction           -- an exact number as a Fraction
   to_float              -- an exact number rounded once to the nearest double
   decimal_fraction      -- a real SymPy number as a Fraction
   expr_str              -- a closed form as text (SymPy's StrPrinter, fast)
   check_name            -- a design name usable as a C identifier, or CodegenError
   default_design_name   -- the name a design gets when the user gives none
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "plant": ("Plant", "as_plant"),
        "parser": ("parse_model", "format_model"),
        "builtins": ("BUILTIN_MODELS", "builtin_names", "builtin_model", "is_builtin"),
        "feedforward": ("DiscreteFeedforward",),
        "sources": ("SourcedFeedforward", "design_sources", "INPUT_NAMES"),
        "mimo_plant": ("MimoPlant", "as_mimo_plant", "mimo_builtin_names"),
        "mimo_inverse": ("MimoInverse",),  # the function shares its module's name
        "mimo_feedforward": ("MimoFeedforward", "design_mimo", "CouplingReport", "coupling_report"),
        "choices": ("METHODS", "DISCRETIZATIONS", "MAX_GIVEN"),
        "design": ("MAX_ACCURACY",),
        "stencils": ("Stencil", "stencil", "bdm_stencil", "cdm_stencil"),
        "inverse": ("Target", "continuous_target", "Split", "split_improper", "polynomial_roots"),
        "discretize": ("Discretized", "tustin_constant"),
        "frequency_response": (
            "continuous_response",
            "discrete_response",
            "state_space_response",
        ),
        "exact": ("to_rational", "to_fraction", "to_float", "decimal_fraction"),
        "printing": ("expr_str",),
        "naming": ("check_name", "default_design_name"),
    },
)
