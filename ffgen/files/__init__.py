"""User files in and out: bounded reading, atomic writing, test records and measured FRFs.

The lowest layer beside :mod:`ffgen.errors`: it knows file formats, not control.
"""
