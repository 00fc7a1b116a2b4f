"""Reports (:mod:`ffgen.report`): tables for papers and Markdown reports with figures.

The names below load their module on first use (SymPy for the tables, SciPy and Matplotlib
for the report and its figures).

Tables
------
   stencil_table         -- Table 1 for any ranges of derivative and accuracy orders
   table1_errata         -- every cell of the printed Table 1 that disagrees with the derivation
   PRINTED_TABLE_1       -- Table 1 as printed in the paper
   coefficient_table     -- a design's coefficients like Eq. 34: closed form, exact, double
   sources_table         -- the closed forms of a controller on x, x', x'', ...
   format_stencil        -- one cell of Table 1 as text
   format_stencil_weights -- a Stencil as integer numerators over a common denominator
   parse_range           -- '1-4' -> [1, 2, 3, 4]

Reports
-------
   ReportSetup           -- what a report evaluates
   paper_setup           -- the paper's setting (Section 5.2)
   write_report          -- write the report folder: design, figures, virtual Table 3

Virtual Table 3 (computed by :func:`ffgen.report.virtual_table3.virtual_table3`)
-----------------------------------------------------------------------------
   Condition             -- one specimen condition: a plant (maybe pulsed) and its model
   TableSettings         -- how the virtual Table 3 is computed
   Table3                -- the rows of the virtual Table 3
   paper_conditions      -- Section 5.2: the 0.0 -> 2.5 A pulse, 0.0 A and 2.5 A
   table3_markdown       -- the table in Markdown, optionally beside the paper's values
   PAPER_TABLE3          -- the paper's measured Table 3

Figures
-------
   plot_lqg_tracking     -- figure: tracking response with and without the LQG feedback
   plot_pulse_history    -- figure: tracking during the current pulse (Fig. 11)
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "tables": (
            "stencil_table",
            "table1_errata",
            "PRINTED_TABLE_1",
            "coefficient_table",
            "sources_table",
            "format_stencil",
            "format_stencil_weights",
            "parse_range",
        ),
        "document": ("ReportSetup", "paper_setup", "write_report"),
        "virtual_table3": (
            "Condition",
            "TableSettings",
            "Table3",
            "paper_conditions",
            "table3_markdown",
            "PAPER_TABLE3",
        ),
        "figures": ("plot_lqg_tracking", "plot_pulse_history"),
    },
)
