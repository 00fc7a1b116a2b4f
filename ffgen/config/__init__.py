"""The design file: every TOML table declared once, read by one strict loader."""
