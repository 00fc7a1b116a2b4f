"""The RTHS benchmark (:mod:`ffgen.rths`): the closed loop with emitted controllers.

The virtual real-time hybrid simulation of Silva et al. (2020): a 3-story frame split into a
numerical substructure and a one-floor specimen driven by a servo-hydraulic actuator (the
control plant), with sensor noise, 18-bit converters and the force fed back one sample late,
at 4096 Hz (see docs/rths.md). Controllers run as the code ffgen emits (compiled C, else the
generated Python). The names below load their module on first use.

Running the benchmark
---------------------
   evaluate              -- run the loop for each controller on the nominal and perturbed plants
   Benchmark             -- the result of evaluate: settings, one result per controller, traces
   make_setup            -- the validated settings shared by every run
   criteria              -- J1 .. J9 of one run
   J_NAMES               -- the names J1 .. J9
   write_figures         -- PNG figures of a result into a folder

Controllers
-----------
   controller            -- a loop controller from what a user names ("sample", "bdm2+pi", ...)
   parse_name            -- the one grammar of controller names, KIND[:ARG][+pi|+lqg]
   design_controller     -- ffgen.design at 4096 Hz of a model (default: the control plant)
   Controller            -- a controller of the loop
   sample                -- the benchmark's sample controller: PI plus phase lead
   ideal                 -- a perfect transfer system: the floor of J2 and J4
   feedforward           -- a feedforward controller (m -> V) at 4096 Hz
   adaptive              -- an adaptive feedforward controller of the loop
   loop_adaptive         -- the adaptive feedforward designed for the loop
   adaptive_summary      -- one line per adaptive controller of a result
   external_feedforward  -- a controller b, a made elsewhere, as a DiscreteFeedforward

Structure, excitation and plant
-------------------------------
   Frame                 -- the reference structure: M, K, C and the specimen's floor
   GroundMotion          -- a ground-acceleration record
   load_case             -- one of the partitioning cases 1-4
   load_motion           -- a built-in record (elcentro, kobe, morgan) or a file
   CASES                 -- the partitioning cases
   MOTIONS               -- the built-in records
   FS                    -- the loop's sampling rate, 4096 Hz
   Parameters            -- the uncertain parameters of Table 2
   NOMINAL               -- their nominal values
   PERTURBATION_STD      -- their standard deviations (Table 2)
   draw_parameters       -- one perturbed plant's parameters
   control_plant         -- the 5-pole transfer function u -> x_e of the control plant
   CAPACITY_N            -- the actuator's capacity, 8900 N

Examples
--------
>>> from ffgen import rths
>>> rths.control_plant().n_poles
5
>>> result = rths.evaluate(["sample", "ideal"], case=2)
>>> [round(c["nominal"]["J"][3], 1) for c in result.controllers]
[33.1, 2.9]
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "benchmark": ("evaluate", "Benchmark", "make_setup", "controller", "design_controller"),
        "names": ("parse_name",),
        "evaluation": ("criteria", "J_NAMES"),
        "figures": ("write_figures",),
        "controllers": ("Controller", "sample", "ideal", "feedforward", "adaptive"),
        "adaptive_loop": ("loop_adaptive", "adaptive_summary"),
        "external": ("external_feedforward",),
        "frames": ("Frame", "GroundMotion", "load_case", "load_motion", "CASES", "MOTIONS"),
        "model": (
            "FS",
            "Parameters",
            "NOMINAL",
            "PERTURBATION_STD",
            "draw_parameters",
            "control_plant",
            "CAPACITY_N",
        ),
    },
)
