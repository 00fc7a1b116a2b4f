"""Analysis (:mod:`ffgen.analysis`): evidence that a controller works.

Simulation, frequency evaluation, tracking metrics, input noise and the precision of the
emitted arithmetic, and the reference steps of the controllers that run in a loop; the
designers that judge candidates by those are :mod:`ffgen.designers`. The names below load
their module on first use,
so ``from ffgen.analysis import blwn`` does not load SciPy or SymPy.

Signals and simulation
----------------------
   blwn                  -- band-limited white noise that starts and ends at rest
   read_reference        -- a reference displacement history from CSV or .npy
   taper                 -- smootherstep ramps at the start (and end) of a signal
   DEFAULT_BLWN          -- the paper's test signal: band, RMS, seconds, seed
   simulate_tracking     -- a virtual tracking test of a controller on a plant
   TrackingRun           -- the result of simulate_tracking
   write_run             -- a run written atomically as .npz or .csv
   HOLDS                 -- hold models of the sampled plant: zoh or none
   DiscretePlant         -- one plant sampled at fs (state space)
   discretize_plant      -- sample a continuous state space with a ZOH or Tustin's rule
   sampled_freqresp      -- the plant's response as the controller sees it (with the hold)
   pulse_schedule        -- 0/1 per sample of a current pulse
   check_pulse           -- a current pulse (plant, frequency, duty) checked

Tracking metrics
----------------
   tracking_metrics      -- every metric below in one dict
   rms_error_percent     -- Eq. 41: RMS error in percent of the reference's
   peak_error_percent    -- peak error in percent of the reference's peak
   j1_delay              -- RTHS benchmark J1: delay of the best correlation (ms)
   j2_percent            -- RTHS benchmark J2: normalized RMS error
   j3_percent            -- RTHS benchmark J3: normalized peak error
   tracking_indicator    -- Mercan-Ricles tracking indicator TI
   fei                   -- frequency evaluation index (amplitude, phase, f_eq, delay)
   convergence_time      -- when the running error of an adaptive loop settles

Frequency evaluation
--------------------
   frequency_grid        -- linear frequency grid up to a band edge
   error_band            -- upper edge of the error figures of a design at fs
   controller_response   -- a discrete controller and its continuous target
   loop_response         -- controller x sampled plant (ideal: 1)
   response_curves       -- magnitude, phase and time lag of a response
   figures_of_merit      -- largest magnitude, phase and time-lag errors in a band
   evaluate_design       -- the figures of merit of one design
   evaluate_designs      -- evaluate_design for several designs
   plot_controllers      -- figure: controllers against their targets (Figs. 5-6)
   plot_loops            -- figure: controller x plant against 1 (Figs. 9-10)

Input noise and precision
-------------------------
   Converter             -- an A/D or D/A: clip and round
   InputNoise            -- the noise on one controller input
   NoiseModel            -- the noise on every input and the D/A on the output
   Prediction            -- what predict finds
   predict               -- command noise, D/A share, in-band and tracking error
   white_rms             -- RMS of a uniform rounding error, q/sqrt(12)
   quantization_spectrum -- spectrum of the rounding error of a quantized signal
   PrecisionOptions      -- assumptions and bounds of the precision report
   parse_converters      -- converter list text -> converter entries
   PrecisionReport       -- the figures of precision_report
   precision_report      -- the precision report of a controller
   REALIZATIONS          -- how a step is evaluated: direct or difference
   exact_taps            -- a design's exact taps as Fractions
   rounded_taps          -- exact taps rounded to double (and float)
   difference_weights    -- taps of B in powers of nabla = 1 - z^-1
   rounding_error        -- expected and worst-case relative command error of rounding

Loops and known trajectories
----------------------------
   AdaptiveRunner        -- the reference step of an adaptive feedforward
   LAWS                  -- adaptation laws: rls or gradient
   offline_command       -- the non-causal command of a known trajectory
   OfflineCommand        -- that command with its reference, derivatives and error figures
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "signals": ("blwn", "read_reference", "taper", "DEFAULT_BLWN"),
        "simulate": ("simulate_tracking", "TrackingRun", "write_run"),
        "plant_sampling": ("HOLDS", "DiscretePlant", "discretize_plant", "sampled_freqresp"),
        "current_pulse": ("pulse_schedule", "check_pulse"),
        "metrics": (
            "tracking_metrics",
            "rms_error_percent",
            "peak_error_percent",
            "j1_delay",
            "j2_percent",
            "j3_percent",
            "tracking_indicator",
            "fei",
            "convergence_time",
        ),
        "freqeval": (
            "frequency_grid",
            "error_band",
            "controller_response",
            "loop_response",
            "response_curves",
            "figures_of_merit",
            "evaluate_design",
            "evaluate_designs",
            "plot_controllers",
            "plot_loops",
        ),
        "input_noise": (
            "Converter",
            "InputNoise",
            "NoiseModel",
            "Prediction",
            "predict",
            "white_rms",
            "quantization_spectrum",
        ),
        "precision_options": ("PrecisionOptions", "parse_converters"),
        "precision": ("PrecisionReport", "precision_report"),
        "rounding": (
            "REALIZATIONS",
            "exact_taps",
            "rounded_taps",
            "difference_weights",
            "rounding_error",
        ),
        "adaptive_step": ("AdaptiveRunner",),
        "choices": ("LAWS",),
        "offline": ("offline_command", "OfflineCommand"),
    },
)
