"""User files (:mod:`ffgen.files`): bounded reading, atomic writing, test records, measured FRFs.

The lowest layer beside :mod:`ffgen.errors`: it knows file formats, not control. The names
below load their module on first use.

Writing
-------
   write_files           -- write {file name: text or bytes} into a folder, all or none
   write_atomic          -- write one file all or nothing
   WriteResult           -- paths written and paths left alone (equal bytes)
   check_report_folder   -- whether a report folder may be (re)placed
   staged_folder         -- a temporary sibling folder that replaces the target on success

Reading
-------
   read_record           -- an identification test record from CSV or .npy
   Record                -- command and measured displacement sampled at fs
   read_frf_csv          -- a measured plant FRF from a CSV file
   parse_frf_csv         -- CSV text -> FrequencyResponse, row by row
   write_frf_csv         -- an FRF as CSV (re/im, magnitude/phase or dB/phase)
   FrequencyResponse     -- a measured plant frequency response
   read_toml             -- the tables of a TOML file, bounded
   read_npy_columns      -- the columns of a numeric .npy array, read in chunks
   check_regular_file    -- the size of a regular file within a limit
   read_bytes_limited    -- the content of a regular file within a limit
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "atomic": ("write_files", "write_atomic", "WriteResult"),
        "folder": ("check_report_folder", "staged_folder"),
        "records": ("read_record", "Record"),
        "frf": ("read_frf_csv", "parse_frf_csv", "write_frf_csv", "FrequencyResponse"),
        "toml": ("read_toml",),
        "columns": ("read_npy_columns",),
        "limits": ("check_regular_file", "read_bytes_limited"),
    },
)
