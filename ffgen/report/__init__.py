"""Tables for papers and Markdown reports with figures."""
