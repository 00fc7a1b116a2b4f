"""Design files (:mod:`ffgen.config`): every TOML table declared once (:mod:`.schema`), read
by one strict loader (:mod:`.loader`, :mod:`.designfile`), and the one controller a file
describes (:mod:`.described`). This layer decides and returns typed values (the controller
included); writing reports and running the RTHS loop are the commands' to do.

The names below load their module on first use.

The controller a file describes
-------------------------------
   load_controller       -- the one controller of a design file or model, with its options
   DescribedController   -- the settings, fit arguments, options and the controller
   fit_arguments         -- the keyword arguments of ffgen.fit.fit for a [fit] table
   load_spec             -- the settings of MODEL: a design file, or a plant with defaults
   precision_options     -- the PrecisionOptions of [codegen] settings
   codegen_options       -- the precision/noise settings of a [codegen] table

Design files
------------
   load_design_file      -- read and check a TOML design file (every table, strictly)
   DesignSpec            -- everything a design needs, plus the other tables, typed
   plant_from_table      -- the plant of a loaded [plant] table
   load_table            -- a table dataclass from the TOML table data
   plant_toml            -- the plant TOML of an identification result

Commands' files
---------------
   report_setup          -- the ReportSetup of a DesignSpec and its [report] table
   settings_from_spec    -- conditions, design model and TableSettings of a DesignSpec
   read_frame            -- the frame of a TOML frame file (ffgen rths --frame)
   read_external         -- the controller of a controller file (b, a)
   is_external_file      -- whether a TOML file is a controller file

Tables (the schema)
-------------------
   DesignTable           -- the top level of a design file
   PlantTable            -- [plant]: model, num + den, zeros + poles + gain, physical or file
   PhysicalTable         -- Eq. 7's servo-valve, actuator and specimen parameters
   LowpassTable          -- [lowpass]: the Butterworth filter of the low-pass inverse
   CodegenTable          -- [codegen]: what ffgen generate writes
   FitTable              -- [fit]: a CasADi fit instead of the stencil design
   TrackTable            -- [track]: the virtual tracking test
   BlwnTable             -- the band-limited white noise of [track]
   PulseTable            -- the current pulse of Table 3
   ReportTable           -- [report]: the evaluation report
   LqgTable              -- LQG weights and noise intensities
   IdentificationTable   -- [identification]: how ffgen identify made the plant
   FrameFile             -- a frame file for ffgen rths --frame
   ControllerFile        -- a controller made elsewhere: b, a
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "described": (
            "load_controller",
            "DescribedController",
            "fit_arguments",
            "load_spec",
            "precision_options",
            "codegen_options",
        ),
        "designfile": ("load_design_file", "DesignSpec", "plant_from_table"),
        "loader": ("load_table",),
        "plantfile": ("plant_toml",),
        "report_table": ("report_setup", "settings_from_spec"),
        "rths_files": ("read_frame", "read_external", "is_external_file"),
        "schema": (
            "DesignTable",
            "PlantTable",
            "PhysicalTable",
            "LowpassTable",
            "CodegenTable",
            "FitTable",
            "TrackTable",
            "BlwnTable",
            "PulseTable",
            "ReportTable",
            "LqgTable",
            "IdentificationTable",
            "FrameFile",
            "ControllerFile",
        ),
    },
)
